//! `msgs`: the contract between the SFFR processes and their operator.
//!
//! * [`Dims`], [`bounded`]: a robot's sizes and the fixed-capacity arrays
//!   the messages carry them in.
//! * [`config`]: the mission file (`launch.toml`) schema, its defaults and
//!   its loader with `--set key=value` overrides.
//! * [`measurement`]: the sensor readings the flight side receives.
//! * [`messages`]: the on-board messages and service names.
//! * [`timing`]: a loop's timing figures (deadlines, phases, high-water marks).
//! * [`mission_info`]: what the truth side tells the ground of the running
//!   mission (its hash, nominal energy, output names).
//! * [`summary`]: the figures of merit, flight half and truth half.
//! * [`hil`]: the HIL wire protocol codec.
//! * [`telecommand`]: ground → flight commands and their acknowledgements.

#![forbid(unsafe_code)]

#[macro_use]
mod wire_enum;

/// The base's share of the outputs and actuators (3 force, 3 moment):
/// `dof = N_BASE + joints` ([`Dims`]).
pub const N_BASE: usize = 6;

/// Capacity of a message's per-DOF arrays (outputs, actuators): a robot of
/// more degrees of freedom is refused at load, naming it.
pub const N_MAX: usize = 32;
/// Capacity of a message's per-joint arrays.
pub const J_MAX: usize = N_MAX - N_BASE;
/// Capacity of a message's per-end-effector arrays.
pub const EE_MAX: usize = 4;

/// A robot's sizes, as Pinocchio's `model.nv`: what every per-DOF,
/// per-joint and per-end-effector buffer is sized from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Dims {
    // Private: `Dims::new` is the only way in, so every `Dims` is within
    // the capacities the messages' constructors rely on.
    dof: usize,
    joints: usize,
    end_effectors: usize,
}

impl Dims {
    /// The largest robot the messages carry (a schema's sample).
    pub const CAPACITY: Dims = Dims { dof: N_MAX, joints: J_MAX, end_effectors: EE_MAX };

    /// The sizes of a robot of `joints` joints and `end_effectors`
    /// end-effectors, or why the messages cannot carry it.
    pub fn new(joints: usize, end_effectors: usize) -> Result<Self, String> {
        if joints > J_MAX {
            return Err(format!("{joints} joints; the messages carry at most {J_MAX} (msgs::N_MAX = {N_MAX} DOF)"));
        }
        if end_effectors > EE_MAX {
            return Err(format!("{end_effectors} end-effectors; the messages carry at most {EE_MAX} (msgs::EE_MAX)"));
        }
        Ok(Self { dof: N_BASE + joints, joints, end_effectors })
    }

    /// Degrees of freedom, 6 + joints: outputs, actuators, `v`.
    pub fn dof(&self) -> usize {
        self.dof
    }

    pub fn joints(&self) -> usize {
        self.joints
    }

    pub fn end_effectors(&self) -> usize {
        self.end_effectors
    }
}

pub mod bounded;
pub mod config;
pub mod hil;
pub mod measurement;
pub mod messages;
pub mod mission_info;
pub mod summary;
pub mod telecommand;
pub mod timing;

pub use bounded::Bounded;
pub use measurement::Measurement;
pub use messages::{ActuatorCommand, Event, Header, SensorFrame, Telemetry};
pub use mission_info::MissionInfo;

pub use config::{ConfigError, LaunchConfig};
