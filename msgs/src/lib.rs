//! `msgs`: the contract between the SFFR processes and their operator.
//!
//! * [`config`]: the mission file (`launch.toml`) schema, its defaults and
//!   its loader with `--set key=value` overrides.
//! * [`measurement`]: the sensor readings the flight side receives.
//! * [`messages`]: the on-board messages and service names.

pub mod config;
pub mod measurement;
pub mod messages;

pub use measurement::Measurement;
pub use messages::{ActuatorCommand, Event, Header, SensorFrame, Telemetry};

pub use config::{ConfigError, LaunchConfig};
