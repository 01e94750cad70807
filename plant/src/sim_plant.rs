//! The simulated plant behind any transport (in process, iceoryx2, the HIL
//! rig emulator): truth, sensors, frame numbering, command admission.

use crate::score::TruthScore;
use crate::setup::{Setup, SetupError};
use crate::{SensorModel, Truth};
use msgs::config::{LaunchConfig, Scenario};
use msgs::messages::{ActuatorCommand, Header, Mode, RobotId, SensorFrame, SCHEMA_VERSION};
use msgs::summary::PlantReport;
use reference::VecN;
use runtime::clock::mono_ns;
use std::path::Path;

/// Commands beyond this many times the actuator limit are corrupt, not
/// merely saturating.
pub const COMMAND_LIMIT_FACTOR: f64 = 10.0;

/// A command the plant may apply: right schema, for this `robot`, finite,
/// within [`COMMAND_LIMIT_FACTOR`] × the actuator limits, a known mode.
pub fn command_is_valid(c: &ActuatorCommand, limits: &[f64], robot: &RobotId) -> bool {
    c.header.schema_version == SCHEMA_VERSION
        && c.header.robot == *robot
        && c.has_shape()
        && c.command.iter().zip(limits).all(|(u, l)| u.is_finite() && u.abs() <= COMMAND_LIMIT_FACTOR * l)
        && Mode::try_from(c.mode).is_ok()
}

/// Actuator limits of the mission, actuator order.
pub fn limits(cfg: &LaunchConfig, dof: usize) -> VecN {
    VecN::from_fn(dof, |i| cfg.actuators.limit(i))
}

/// The plant's integrator failed (a non-physical state).
#[derive(Debug, thiserror::Error)]
#[error("plant dynamics failed at t = {time_s:.3} s: {source}")]
pub struct DynamicsFailure {
    pub time_s: f64,
    pub source: dynamics::DynamicsError,
}

/// The truth side's report before the mission: the nominal energy of the
/// planned motion on the true robot, the on-off amplitudes.
pub fn base_report(cfg: &LaunchConfig, setup: &Setup) -> PlantReport {
    PlantReport {
        plant_rate_hz: cfg.plant.rate_hz,
        time_s: 0.0,
        energy_per_actuator_j: vec![0.0; setup.robot.dof as usize],
        nominal_energy_j: setup.nominal.energy_j,
        nominal_ik_residual: setup.nominal.max_ik_residual,
        onoff_switches: vec![0; 6],
        onoff_amplitude: setup.onoff_amplitude.to_vec(),
        thruster_impulse_ns: 0.0,
        nominal_impulse_ns: setup.nominal_impulse_ns,
        truth: None,
        sensor_to_command_us: None,
        rig_to_command_us: None,
        realtime_setup: None,
        zero_command_s: 0.0,
        command_timeouts: 0,
        r#loop: None,
    }
}

/// The truth side's report from the bookkeeping of the last frame a rig
/// sent (HIL: the rig is the truth; the nominal is this mission's).
pub fn report_from_frame(base: &PlantReport, f: &SensorFrame) -> PlantReport {
    PlantReport {
        time_s: f.header.sim_time_s,
        energy_per_actuator_j: f.energy_per_actuator_j.to_vec(),
        onoff_switches: f.measurement.switches.to_vec(),
        thruster_impulse_ns: f.measurement.thruster_impulse_ns,
        ..base.clone()
    }
}

/// The simulated plant behind any transport: truth, sensors, frame
/// numbering, command validation.
pub struct SimPlant {
    pub truth: Truth,
    pub sensors: SensorModel,
    pub seq: u64,
    pub rejected: u64,
    limits: VecN,
    /// This plant's robot: commands of another are refused.
    pub robot: RobotId,
    dt: f64,
    substeps: usize,
    /// Longest RK4 step over held outputs (s), `plant.max_step_s`.
    max_step_s: f64,
    /// The truth side's figures that do not change during the mission.
    report0: PlantReport,
    /// Tracking on the truth against the flight's reference.
    score: TruthScore,
    hold: Hold,
    /// What the ground is told of the mission; its header numbers the sends.
    info: msgs::MissionInfo,
}

/// The zero-order hold of a plant on its own clock: the newest command
/// as admitted, until `runtime.command_timeout_periods` control periods
/// pass without a valid one; then zero (a silent flight leaves no
/// thruster firing). Counted in plant steps, so exact in mission time.
#[derive(Clone, Copy, Debug)]
struct Hold {
    u: VecN,
    steps_since_valid: u64,
    timeout_steps: u64,
    /// Steps held at zero for the timeout, and the times that began.
    zero_steps: u64,
    timeouts: u64,
}

impl SimPlant {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SetupError> {
        Ok(Self::from_setup(cfg, &Setup::new(cfg, base_dir)?))
    }

    /// From an already-built [`Setup`].
    pub fn from_setup(cfg: &LaunchConfig, setup: &Setup) -> Self {
        let mut truth =
            Truth::new(setup.truth_model.clone(), setup.initial.clone(), setup.actuators.clone(), setup.target);
        let d = cfg.plant.disturbance;
        if d.any() {
            let grasp = (cfg.mission.scenario == Scenario::Capture).then(|| cfg.capture.grasp_s());
            truth.disturbance = Some(crate::disturbance::Disturbance::new(d, grasp, setup.end_effectors.clone()));
        }
        let sensors = SensorModel::new(&truth, cfg.plant.sensors, setup.end_effectors.clone(), cfg.mission.seed);
        let report0 = base_report(cfg, setup);
        let score = TruthScore::new(cfg, setup.flight_model.clone(), &truth, &sensors);
        let dof = setup.robot.dof as usize;
        let info = reference::mission::mission_info(cfg, &setup.flight_model.layout, setup.nominal.energy_j);
        Self {
            info,
            truth,
            sensors,
            seq: 0,
            rejected: 0,
            limits: limits(cfg, dof),
            robot: setup.robot,
            dt: 1.0 / cfg.plant.rate_hz,
            substeps: cfg.substeps(),
            max_step_s: cfg.plant.max_step_s,
            report0,
            score,
            hold: Hold {
                u: VecN::zeros(dof),
                steps_since_valid: 0,
                timeout_steps: cfg.runtime.command_timeout_periods as u64 * cfg.substeps() as u64,
                zero_steps: 0,
                timeouts: 0,
            },
        }
    }

    /// The robot this plant flies (its sizes, in every frame's header).
    pub fn robot(&self) -> RobotId {
        self.robot
    }

    /// The truth side's half of the summary, now.
    pub fn report(&self) -> PlantReport {
        PlantReport {
            time_s: self.truth.time_s,
            energy_per_actuator_j: self.truth.energy.per_actuator_j.to_vec(),
            onoff_switches: self.truth.switches().to_vec(),
            thruster_impulse_ns: self.truth.thruster_impulse_ns(),
            truth: Some(self.score.report()),
            zero_command_s: self.hold.zero_steps as f64 * self.dt,
            command_timeouts: self.hold.timeouts,
            ..self.report0.clone()
        }
    }

    /// The zero command of this plant's robot (no actuator acting).
    pub fn zero(&self) -> VecN {
        self.limits.zeros_like()
    }

    /// What the ground is told of the running mission, stamped now
    /// (numbered from 0 apart from the frames).
    pub fn mission_info(&mut self) -> msgs::MissionInfo {
        let (robot, sim_time_s, sender_mono_ns) = (self.robot, self.truth.time_s, mono_ns());
        self.info.stamped(Header { schema_version: SCHEMA_VERSION, robot, sequence: 0, sim_time_s, sender_mono_ns })
    }

    /// The next sensor frame (numbered from 0).
    pub fn frame(&mut self, applied_mean: &[f64]) -> SensorFrame {
        let m = self.sensors.measure(&self.truth, applied_mean);
        self.score.frame(&self.truth, &m);
        let e = msgs::Bounded::from_slice(&self.truth.energy.per_actuator_j).expect("the robot is within capacity");
        let frame = SensorFrame {
            header: Header {
                schema_version: SCHEMA_VERSION,
                robot: self.robot,
                sequence: self.seq,
                sim_time_s: self.truth.time_s,
                sender_mono_ns: mono_ns(),
            },
            measurement: m,
            energy_per_actuator_j: e,
            rejected_commands: self.rejected,
        };
        self.seq += 1;
        frame
    }

    /// What the actuators get for a command: itself if valid and NORMAL,
    /// zeros for SAFE or anything invalid (counted).
    pub fn admit(&mut self, c: &ActuatorCommand) -> VecN {
        if command_is_valid(c, &self.limits, &self.robot) {
            if c.mode == Mode::Normal.code() {
                return VecN::from_column_slice(&c.command);
            }
        } else {
            self.rejected += 1;
        }
        self.limits.zeros_like()
    }

    /// A command arrived at a plant on its own clock: admitted
    /// ([`SimPlant::admit`]) and held until the next; a valid one restarts
    /// the command timeout.
    pub fn hold(&mut self, c: &ActuatorCommand) {
        if command_is_valid(c, &self.limits, &self.robot) {
            self.hold.steps_since_valid = 0;
        }
        self.hold.u = self.admit(c);
    }

    /// No valid command for longer than the command timeout.
    pub fn command_timed_out(&self) -> bool {
        self.hold.steps_since_valid > self.hold.timeout_steps
    }

    /// What the actuators get now: the held command, or zero after the timeout.
    pub fn held(&self) -> VecN {
        if self.command_timed_out() {
            self.limits.zeros_like()
        } else {
            self.hold.u
        }
    }

    /// One plant step under `u`.
    pub fn step(&mut self, u: &[f64]) -> Result<&nalgebra::DVector<f64>, DynamicsFailure> {
        if self.command_timed_out() {
            self.hold.zero_steps += 1;
        }
        self.hold.steps_since_valid += 1;
        if self.hold.steps_since_valid == self.hold.timeout_steps + 1 {
            self.hold.timeouts += 1;
        }
        let time_s = self.truth.time_s;
        self.truth.step(u, self.dt).map_err(|source| DynamicsFailure { time_s, source })
    }

    /// One control period under `u` (RK4 steps of up to
    /// `plant.max_step_s` where the outputs are held, [`Truth::advance`]);
    /// returns the mean applied outputs.
    pub fn advance_period(&mut self, u: &[f64]) -> Result<VecN, DynamicsFailure> {
        self.score.commit();
        self.hold.steps_since_valid += self.substeps as u64;
        let mut sum = self.limits.zeros_like();
        let time_s = self.truth.time_s;
        self.truth
            .advance(u, self.dt, self.substeps, self.max_step_s, &mut sum)
            .map_err(|source| DynamicsFailure { time_s, source })?;
        Ok(sum / self.substeps as f64)
    }
}
