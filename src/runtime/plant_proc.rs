//! The plant process: the truth behind the on-board services. `lockstep`
//! advances one control period per command (woken by iceoryx2 events);
//! `realtime` runs its own fixed-rate clock with a zero-order hold of the
//! newest valid command and zeroes actuation when commands stop.

use super::clock::{mono_ns, Ticker};
use super::transport::{drain, send, wait, Bus, BusError};
use crate::setup::SetupError;
pub use crate::sim_plant::SimPlant;
use msgs::config::{LaunchConfig, TimingMode};
use msgs::messages::{mode, topic, ActuatorCommand, SensorFrame, SCHEMA_VERSION};
use std::path::Path;
use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Dynamics(#[from] crate::sim_plant::DynamicsFailure),
    #[error("timer: {0}")]
    Timer(#[from] std::io::Error),
    #[error("{0}")]
    Protocol(String),
}

/// A command the plant may apply: right schema, finite, within 10× the
/// actuator limits (beyond that it is corrupt, not merely saturating).
pub fn command_is_valid(c: &ActuatorCommand, limits: &[f64; 14]) -> bool {
    c.header.schema_version == SCHEMA_VERSION
        && c.command.iter().zip(limits).all(|(u, l)| u.is_finite() && u.abs() <= 10.0 * l)
        && c.mode <= mode::END
}

struct PlantSide {
    sim: SimPlant,
    frames: super::transport::Pub<SensorFrame>,
    ready: iceoryx2::port::notifier::Notifier<iceoryx2::prelude::ipc::Service>,
}

impl PlantSide {
    fn publish(&mut self, applied_mean: &[f64; 14]) -> Result<(), RuntimeError> {
        let frame = self.sim.frame(applied_mean);
        send(&self.frames, frame)?;
        let _ = self.ready.notify();
        Ok(())
    }
}

fn limits(cfg: &LaunchConfig) -> [f64; 14] {
    let l = flight::controller::actuator_limits(cfg);
    std::array::from_fn(|i| l[i])
}

/// Run the plant until the flight process ends the mission (or a signal).
pub fn run(cfg: &LaunchConfig, base_dir: &Path) -> Result<(), RuntimeError> {
    let sim = SimPlant::new(cfg, base_dir)?;
    let bus = Bus::new(&cfg.mission.instance, "plant")?;
    let commands = bus.subscriber::<ActuatorCommand>(topic::COMMAND)?;
    let command_ready = bus.listener(topic::COMMAND_READY)?;
    let mut p = PlantSide { sim, frames: bus.publisher::<SensorFrame>(topic::SENSOR)?, ready: bus.notifier(topic::SENSOR_READY)? };
    let lim = limits(cfg);
    let substeps = cfg.substeps();
    let mut applied_mean = [0.0; 14];
    p.publish(&applied_mean)?;
    match cfg.runtime.mode {
        TimingMode::Lockstep => loop {
            if bus.terminated() {
                return Ok(());
            }
            if !wait(&command_ready, Duration::from_millis(100))? {
                // Nobody answered: a flight process may have connected since
                // the last frame; hand it the history (the newest frame).
                use iceoryx2::port::update_connections::UpdateConnections;
                let _ = p.frames.update_connections();
                let _ = p.ready.notify();
            }
            // The command for the newest frame (sequence seq − 1).
            let mut cmd = None;
            let want = p.sim.seq - 1;
            drain(&commands, |c| {
                if c.sensor_sequence == want {
                    cmd = Some(c);
                }
            })?;
            let Some(c) = cmd else { continue };
            if c.mode == mode::END {
                return Ok(());
            }
            let u = p.sim.admit(&c);
            applied_mean = p.sim.advance_period(&u)?;
            p.publish(&applied_mean)?;
        },
        TimingMode::Realtime => {
            // The plant's clock needs the same protection as the flight loop.
            for w in super::clock::realtime_setup(&cfg.runtime.realtime) {
                eprintln!("plant: warning: {w}; continuing without it");
            }
            let period_ns = (1e9 / cfg.plant.rate_hz).round() as u64;
            let timeout_ns = (cfg.runtime.command_timeout_periods as f64 * cfg.control_period() * 1e9) as u64;
            let mut ticker = Ticker::new(period_ns)?;
            let mut hold = [0.0; 14];
            let mut last_cmd_ns: Option<u64> = None;
            let mut sum = [0.0; 14];
            let mut n = 0usize;
            // Without a flight process the plant still stops eventually.
            let give_up_s = cfg.mission.duration() + 30.0;
            loop {
                ticker.wait()?;
                if bus.terminated() {
                    return Ok(());
                }
                let mut newest = None;
                drain(&commands, |c| newest = Some(c))?;
                if let Some(c) = newest {
                    if c.mode == mode::END {
                        return Ok(());
                    }
                    if command_is_valid(&c, &lim) {
                        last_cmd_ns = Some(mono_ns());
                    }
                    hold = p.sim.admit(&c);
                }
                // Flight silent: no thruster left firing.
                if last_cmd_ns.is_none_or(|t| mono_ns().saturating_sub(t) > timeout_ns) {
                    hold = [0.0; 14];
                }
                let a = p.sim.step(&hold)?;
                for i in 0..14 {
                    sum[i] += a[i];
                }
                n += 1;
                if n == substeps {
                    applied_mean = sum.map(|x| x / n as f64);
                    sum = [0.0; 14];
                    n = 0;
                    p.publish(&applied_mean)?;
                }
                if p.sim.truth.time_s > give_up_s {
                    return Err(RuntimeError::Protocol(format!("no END from flight {give_up_s:.0} s into the mission")));
                }
            }
        }
    }
}
