//! `msgs`: the contract between the SFFR processes and their operator.
//!
//! * [`config`]: the mission file (`launch.toml`) schema, its defaults and
//!   its loader with `--set key=value` overrides.
//! * [`measurement`]: the sensor readings the flight side receives.
//! * [`messages`]: the on-board messages and service names.
//! * [`summary`]: the figures of merit, flight half and truth half.
//! * [`hil`]: the HIL wire protocol codec.
//! * [`telecommand`]: ground → flight commands and their acknowledgements.

#![forbid(unsafe_code)]

#[macro_use]
mod wire_enum;

/// The robot's dimensions, named once: a robot of another size is a change
/// here (and its URDF), not a search for numbers.
///
/// Outputs and actuators: the base (force 3, moment 3, base axes) then one
/// per joint; every per-output and per-actuator array has `N` entries.
pub const N: usize = 14;
/// The base's share of the outputs and actuators (3 force, 3 moment).
pub const N_BASE: usize = 6;
/// Joints of the robot (two arms of three, a two-axis antenna).
pub const N_JOINTS: usize = N - N_BASE;
pub mod config;
pub mod hil;
pub mod measurement;
pub mod messages;
pub mod summary;
pub mod telecommand;

pub use measurement::Measurement;
pub use messages::{ActuatorCommand, Event, Header, SensorFrame, Telemetry};

pub use config::{ConfigError, LaunchConfig};
