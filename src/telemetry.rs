//! The flight telemetry message, built the same way by the flight process
//! and by the in-process simulator (`sffr sim --record`).

use crate::record::ee_errors;
use flight::controller::{Controller, Estimator};
use msgs::config::{ControllerKind, EstimatorKind, LaunchConfig, Scenario};
use msgs::messages::{controller, phase, Header, LoopStats, SensorFrame, Telemetry, SCHEMA_VERSION};

/// What the telemetry needs beyond the controller and the frame: constant
/// per mission.
#[derive(Clone, Copy, Debug)]
pub struct TelemetryContext {
    pub scenario: Scenario,
    pub t_release_s: f64,
    pub reach_s: f64,
    /// Nominal (chattering-free) mission energy (J), the CIF's denominator.
    pub nominal_energy_j: f64,
    pub controller: u32,
    pub estimator: u32,
}

/// The code of `mission.controller` in [`Telemetry::controller`].
pub fn controller_code(k: ControllerKind) -> u32 {
    controller::NAMES.iter().position(|n| *n == k.name()).unwrap_or(u32::MAX as usize) as u32
}

/// The flight side's publishers; each numbers its messages from 0.
#[derive(Clone, Copy, Debug)]
pub enum FlightTopic {
    Command = 0,
    Telemetry = 1,
    Event = 2,
}

/// Headers of the flight side's messages (the flight process, and the
/// in-process simulator's recording of the same bus).
#[derive(Clone, Copy, Debug, Default)]
pub struct FlightHeaders {
    next: [u64; 3],
}

impl FlightHeaders {
    pub fn next(&mut self, topic: FlightTopic, sim_time_s: f64) -> Header {
        let i = topic as usize;
        let sequence = self.next[i];
        self.next[i] += 1;
        Header { schema_version: SCHEMA_VERSION, sequence, sim_time_s, sender_mono_ns: crate::runtime::clock::mono_ns() }
    }
}

impl TelemetryContext {
    pub fn new(cfg: &LaunchConfig, nominal_energy_j: f64) -> Self {
        Self {
            scenario: cfg.mission.scenario,
            t_release_s: cfg.capture.t_release_s,
            reach_s: cfg.capture.reach_s,
            nominal_energy_j,
            controller: controller_code(cfg.mission.controller),
            // The order of `estimator::NAMES`.
            estimator: match cfg.mission.estimator {
                _ if cfg.mission.controller == ControllerKind::CtcPd => 1,
                EstimatorKind::Rpem => 0,
                EstimatorKind::Model => 1,
            },
        }
    }

    /// The mission phase at `t` (s).
    pub fn phase(&self, t: f64) -> u32 {
        match self.scenario {
            Scenario::Sine => phase::TRACK,
            Scenario::Capture if t < self.t_release_s => phase::APPROACH,
            Scenario::Capture if t < self.t_release_s + self.reach_s => phase::REACH,
            Scenario::Capture => phase::HOLD,
        }
    }
}

/// Counters of the flight side's sensor link and loop (zeros in process).
#[derive(Clone, Copy, Debug, Default)]
pub struct LinkCounters {
    pub frames: u64,
    pub rejected: u64,
    pub gaps: u64,
    pub duplicates: u64,
    pub cycle: u64,
    pub last_frame_cycle: u64,
    pub safe_entered_cycle: u64,
    pub safe_entries: u64,
}

/// Telemetry of the controller's last cycle on `frame`.
pub fn telemetry(header: Header, cx: &TelemetryContext, ctl: &Controller, frame: &SensorFrame, safe: bool, link: &LinkCounters, loop_stats: LoopStats) -> Telemetry {
    let c = &ctl.last;
    let a = |v: &flight::V14| -> [f64; 14] { std::array::from_fn(|i| v[i]) };
    let mut rpem_a1 = [0.0; 14];
    let mut rpem_b0 = [0.0; 14];
    let resets = match &ctl.estimator {
        Estimator::Rpem { model, .. } => {
            for (i, m) in model.models.iter().enumerate().take(14) {
                rpem_a1[i] = m.a().first().copied().unwrap_or(0.0);
                rpem_b0[i] = if m.n_inputs() > 0 { m.b(0).first().copied().unwrap_or(0.0) } else { 0.0 };
            }
            model.resets()
        }
        Estimator::Model(_) => 0,
    };
    let energy_j = frame.measurement.energy_j;
    Telemetry {
        header,
        outputs: a(&c.y),
        desired: a(&c.desired.q),
        s: a(&c.s),
        eta: a(&c.eta),
        k: a(&c.k),
        command: a(&c.command),
        energy_j,
        ee_error_m: ee_errors(&ctl.plan, &frame.measurement).unwrap_or([0.0; 2]),
        estimator_resets: resets,
        safe: safe as u32,
        sensor_frames: link.frames,
        sensor_rejected: link.rejected,
        sensor_gaps: link.gaps,
        sensor_duplicates: link.duplicates,
        cycle: link.cycle,
        last_frame_cycle: link.last_frame_cycle,
        safe_entered_cycle: link.safe_entered_cycle,
        safe_entries: link.safe_entries,
        loop_stats,
        phase: cx.phase(header.sim_time_s),
        controller: cx.controller,
        estimator: cx.estimator,
        cif: if cx.nominal_energy_j > 0.0 { energy_j / cx.nominal_energy_j } else { 0.0 },
        rpem_a1,
        rpem_b0,
    }
}
