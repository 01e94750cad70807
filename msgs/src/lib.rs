//! `msgs`: the contract between the SFFR processes and their operator.
//!
//! * [`config`]: the mission file (`launch.toml`) schema, its defaults and
//!   its loader with `--set key=value` overrides.
//! * [`measurement`]: the sensor readings the flight side receives.
//! * [`messages`]: the on-board messages and service names.
//! * [`summary`]: the figures of merit, flight half and truth half.
//! * [`hil`]: the HIL wire protocol codec.
//! * [`telecommand`]: ground → flight commands and their acknowledgements.

#[macro_use]
mod wire_enum;
pub mod config;
pub mod hil;
pub mod measurement;
pub mod messages;
pub mod summary;
pub mod telecommand;

pub use measurement::Measurement;
pub use messages::{ActuatorCommand, Event, Header, SensorFrame, Telemetry};

pub use config::{ConfigError, LaunchConfig};
