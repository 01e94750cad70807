//! The simulated plant behind any transport (in process, iceoryx2, the HIL
//! rig emulator): truth, sensors, frame numbering, command admission.

use crate::runtime::clock::mono_ns;
use crate::runtime::plant_proc::command_is_valid;
use crate::setup::{Setup, SetupError};
use msgs::config::LaunchConfig;
use msgs::messages::{mode, ActuatorCommand, Header, SensorFrame, SCHEMA_VERSION};
use plant::{SensorModel, Truth};
use std::path::Path;

/// The plant's integrator failed (a non-physical state).
#[derive(Debug, thiserror::Error)]
#[error("plant dynamics failed at t = {time_s:.3} s: {source}")]
pub struct DynamicsFailure {
    pub time_s: f64,
    pub source: plant::DynamicsError,
}

/// The simulated plant behind any transport: truth, sensors, frame
/// numbering, command validation.
pub struct SimPlant {
    pub truth: Truth,
    pub sensors: SensorModel,
    pub seq: u64,
    pub rejected: u64,
    limits: [f64; 14],
    dt: f64,
    substeps: usize,
}

impl SimPlant {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SetupError> {
        Ok(Self::from_setup(cfg, &Setup::new(cfg, base_dir)?))
    }

    /// From an already-built [`Setup`].
    pub fn from_setup(cfg: &LaunchConfig, setup: &Setup) -> Self {
        let truth = Truth::new(setup.truth_model.clone(), setup.initial.clone(), setup.actuators.clone(), setup.target);
        let sensors = SensorModel::new(&truth, cfg.plant.sensors, setup.end_effectors, cfg.mission.seed);
        let l = flight::controller::actuator_limits(cfg);
        let limits = std::array::from_fn(|i| l[i]);
        Self { truth, sensors, seq: 0, rejected: 0, limits, dt: 1.0 / cfg.plant.rate_hz, substeps: cfg.substeps() }
    }

    /// The next sensor frame (numbered from 0).
    pub fn frame(&mut self, applied_mean: &[f64; 14]) -> SensorFrame {
        let m = self.sensors.measure(&self.truth, applied_mean);
        let mut e = [0.0; 14];
        e.copy_from_slice(&self.truth.energy.per_actuator_j);
        let frame = SensorFrame {
            header: Header { schema_version: SCHEMA_VERSION, sequence: self.seq, sim_time_s: self.truth.time_s, sender_mono_ns: mono_ns() },
            measurement: m,
            energy_per_actuator_j: e,
            rejected_commands: self.rejected,
        };
        self.seq += 1;
        frame
    }

    /// What the actuators get for a command: itself if valid and NORMAL,
    /// zeros for SAFE or anything invalid (counted).
    pub fn admit(&mut self, c: &ActuatorCommand) -> [f64; 14] {
        if command_is_valid(c, &self.limits) {
            if c.mode == mode::NORMAL {
                return c.command;
            }
        } else {
            self.rejected += 1;
        }
        [0.0; 14]
    }

    /// One plant step under `u`.
    pub fn step(&mut self, u: &[f64; 14]) -> Result<&nalgebra::DVector<f64>, DynamicsFailure> {
        let time_s = self.truth.time_s;
        self.truth.step(u, self.dt).map_err(|source| DynamicsFailure { time_s, source })
    }

    /// One control period under `u`; returns the mean applied outputs.
    pub fn advance_period(&mut self, u: &[f64; 14]) -> Result<[f64; 14], DynamicsFailure> {
        let mut sum = [0.0; 14];
        for _ in 0..self.substeps {
            let a = self.step(u)?;
            for i in 0..14 {
                sum[i] += a[i];
            }
        }
        Ok(sum.map(|x| x / self.substeps as f64))
    }
}

