//! `[runtime]`: how the processes keep time and talk, and the real-time
//! setup type the plant and flight loops each take.

use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

/// How the processes keep time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimingMode {
    /// The plant advances one control period per command: deterministic,
    /// as fast as the processes go.
    Lockstep,
    /// The plant runs on its own clock, the flight loop on absolute deadlines.
    Realtime,
}

/// Optional real-time setup of one realtime loop (`[plant.realtime]`,
/// `[flight.realtime]`); falls back with a warning where not permitted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(Default)]
pub struct RealtimeSetup {
    /// SCHED_FIFO priority 1-99; 0 = normal scheduling.
    pub sched_fifo_priority: i32,
    /// Lock all pages in memory (mlockall).
    pub mlockall: bool,
    /// CPUs to pin the loop to; empty = no pinning.
    pub cpu_affinity: Vec<usize>,
    /// CPU idle-latency request (µs), held on `/dev/cpu_dma_latency` (the
    /// kernel's PM QoS interface) for the process's lifetime, in lockstep
    /// too: without it an idle CPU may enter a deep idle state (a halted
    /// vCPU under `haltpoll`) and wake milliseconds late. 0 keeps the CPUs
    /// out of every idle state with an exit latency; negative = no request.
    pub cpu_dma_latency_us: i32,
}

/// Which plant `sffr launch` starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The simulated plant (`plant run`).
    Sim,
    /// The HIL bridge to `runtime.rig` (`plant hil`).
    Hil,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Runtime {
    pub mode: TimingMode,
    pub plant: PlantKind,
    /// The rig for `plant = "hil"`: udp://HOST:PORT.
    pub rig: String,
    /// Flight enters SAFE after this many control periods without a new
    /// valid sensor frame. Must stand above the host's worst scheduling
    /// stall of the plant, or a stall reads as a dead plant: 6 periods
    /// (24 ms at 250 Hz) clear the 13-17 ms stalls this VM shows.
    pub stale_cycles: u32,
    /// Plant zeroes all actuation after this many control periods without
    /// a new command (realtime mode).
    pub command_timeout_periods: u32,
    /// Publish telemetry every n-th control cycle.
    pub telemetry_every: u32,
    /// Lockstep only: how long (µs) the plant and the flight poll for the
    /// other's answer before blocking on its event (0 = always block).
    pub lockstep_spin_us: u32,
    /// Realtime flight only: its control period starts this long (µs)
    /// before the sensor frame is expected, and each cycle runs on its
    /// frame's arrival (waiting at most half a period, then flying on the
    /// held frame); the period's phase is
    /// locked to the frames' stamps. 0 = the flight's clock keeps its own
    /// phase and each cycle takes whatever frame is pending at its tick.
    /// Less than half a control period.
    pub frame_lead_us: u32,
    /// Realtime loops (plant, flight): sleep until this long (µs) before
    /// each period starts, then spin on the clock to it (a busy CPU for
    /// that margin each period); 0 = sleep only. Never used in lockstep.
    pub realtime_spin_us: u32,
    /// How `sffr launch` restarts a flight process that dies.
    pub restart: RestartPolicy,
}

/// `[runtime.restart]`: `sffr launch` restarts a flight process that exits
/// abnormally (a signal, a panic, an unexpected code) — at most
/// `max_restarts` within any `window_s`; one more and the mission is
/// aborted (END from the last checkpoint, the plant at zero).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RestartPolicy {
    /// Restarts allowed within the window (0 = a dead flight ends the mission).
    pub max_restarts: u32,
    /// The window (s, wall clock).
    pub window_s: f64,
}

impl Default for RestartPolicy {
    fn default() -> Self {
        Self { max_restarts: 3, window_s: 60.0 }
    }
}

impl Default for Runtime {
    fn default() -> Self {
        Self {
            mode: TimingMode::Lockstep,
            plant: PlantKind::Sim,
            rig: "udp://127.0.0.1:47100".into(),
            stale_cycles: 6,
            command_timeout_periods: 3,
            telemetry_every: 25,
            lockstep_spin_us: 200,
            frame_lead_us: 300,
            realtime_spin_us: 0,
            restart: RestartPolicy::default(),
        }
    }
}

impl RealtimeSetup {
    pub(super) fn validate(&self, c: &Check, key: &str) -> Result<(), ConfigError> {
        if !(0..=99).contains(&self.sched_fifo_priority) {
            return Err(c.bad(
                &format!("{key}.sched_fifo_priority"),
                format!("must be 0 (off) or 1-99, got {}", self.sched_fifo_priority),
            ));
        }
        if self.cpu_dma_latency_us > 2_000_000_000 {
            return Err(c.bad(
                &format!("{key}.cpu_dma_latency_us"),
                format!("must be at most 2e9 µs (negative: no request), got {}", self.cpu_dma_latency_us),
            ));
        }
        Ok(())
    }
}

impl Runtime {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        let rig_ok = self.rig.strip_prefix("udp://").is_some_and(|a| a.parse::<std::net::SocketAddr>().is_ok());
        if !rig_ok {
            return Err(c.bad("runtime.rig", format!("'{}' is not udp://IP:PORT", self.rig)));
        }
        if self.stale_cycles == 0 || self.command_timeout_periods == 0 || self.telemetry_every == 0 {
            return Err(
                c.bad("runtime", "stale_cycles, command_timeout_periods and telemetry_every must be ≥ 1".into())
            );
        }
        if !(self.restart.window_s > 0.0) {
            return Err(c.bad("runtime.restart.window_s", format!("must be > 0 s, got {}", self.restart.window_s)));
        }
        Ok(())
    }
}
