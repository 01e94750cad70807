//! The flight telemetry message and the headers of everything the flight
//! side publishes.

use crate::controller::{Controller, Estimator};
use crate::record::ee_errors;
use msgs::config::{LaunchConfig, Scenario};
use msgs::messages::{Header, LoopStats, Phase, RobotId, SensorFrame, Telemetry, SCHEMA_VERSION};
use msgs::{Bounded, N_MAX};
use reference::types::VecN;

/// What the telemetry needs beyond the controller and the frame: constant
/// per mission.
#[derive(Clone, Copy, Debug)]
pub struct TelemetryContext {
    pub scenario: Scenario,
    pub t_release_s: f64,
    pub reach_s: f64,
    pub controller: u32,
    pub estimator: u32,
    /// The mission file's hash, named in every telemetry.
    pub mission_hash: u64,
}

/// The flight side's publishers; each numbers its messages from 0.
#[derive(Clone, Copy, Debug)]
pub(crate) enum FlightTopic {
    Command = 0,
    Telemetry = 1,
    Event = 2,
    Ack = 3,
}

/// Headers of the flight side's messages. `sender_mono_ns` is stamped by
/// the port that sends them (the flight process, or 0 in one process).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct FlightHeaders {
    next: [u64; 4],
    robot: RobotId,
}

impl FlightHeaders {
    /// Headers naming `robot`, numbered from 0 per topic.
    pub fn for_robot(robot: RobotId) -> Self {
        Self { next: [0; 4], robot }
    }

    pub fn next(&mut self, topic: FlightTopic, sim_time_s: f64) -> Header {
        let i = topic as usize;
        let sequence = self.next[i];
        self.next[i] += 1;
        let robot = self.robot;
        Header {
            schema_version: SCHEMA_VERSION,
            robot,
            sequence,
            sim_time_s,
            sender_mono_ns: runtime::clock::mono_ns(),
        }
    }
}

impl TelemetryContext {
    pub fn new(cfg: &LaunchConfig) -> Self {
        Self {
            scenario: cfg.mission.scenario,
            t_release_s: cfg.capture.t_release_s,
            reach_s: cfg.capture.reach_s,
            controller: cfg.mission.controller.code(),
            estimator: crate::controller::estimator_kind(cfg).code(),
            mission_hash: reference::mission::mission_hash(cfg),
        }
    }

    /// The mission phase at `t` (s).
    pub fn phase(&self, t: f64) -> u32 {
        match self.scenario {
            Scenario::Sine => Phase::Track.code(),
            Scenario::Capture if t < self.t_release_s => Phase::Approach.code(),
            Scenario::Capture if t < self.t_release_s + self.reach_s => Phase::Reach.code(),
            Scenario::Capture => Phase::Hold.code(),
        }
    }
}

/// Counters of the flight side's sensor link and loop.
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

/// What the flight really sent last.
#[derive(Clone, Copy, Debug)]
pub struct Sent {
    /// The command (zeros in SAFE), actuator order.
    pub command: VecN,
    pub safe: bool,
}

/// Telemetry of the controller's last cycle on `frame`, with what was
/// really `sent`.
pub fn telemetry(
    header: Header,
    cx: &TelemetryContext,
    ctl: &Controller,
    frame: &SensorFrame,
    sent: &Sent,
    link: &LinkCounters,
    loop_stats: LoopStats,
) -> Telemetry {
    let c = &ctl.last();
    let a = |v: &VecN| -> Bounded<f64, N_MAX> { (*v).into() };
    let mut rpem_a1 = c.y.zeros_like();
    let mut rpem_b0 = c.y.zeros_like();
    let resets = match &ctl.estimator() {
        Estimator::Rpem { model, .. } => {
            for i in 0..c.y.len() {
                rpem_a1[i] = model.models[model.primary[i]].a().first().copied().unwrap_or(0.0);
                rpem_b0[i] = c.b1_dominant[i];
            }
            model.resets()
        }
        Estimator::Model(..) => 0,
    };
    Telemetry {
        header,
        outputs: a(&c.y),
        desired: a(&c.desired.q),
        s: a(&c.s),
        eta: a(&c.eta),
        k: a(&c.k),
        command: sent.command.into(),
        energy_j: frame.measurement.energy_j,
        ee_error_m: ee_errors(ctl.plan(), &frame.measurement)
            .unwrap_or_else(|| Bounded::zeroed(frame.measurement.ee_position_m.len()).unwrap_or_default()),
        estimator_resets: resets,
        safe: sent.safe as u32,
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
        cif: 0.0,
        mission_hash: cx.mission_hash,
        rpem_a1: rpem_a1.into(),
        rpem_b0: rpem_b0.into(),
    }
}

reference::state_fields!(FlightHeaders { next } unsaved { robot });
reference::state_fields!(LinkCounters {
    frames,
    rejected,
    gaps,
    duplicates,
    cycle,
    last_frame_cycle,
    safe_entered_cycle,
    safe_entries,
});
