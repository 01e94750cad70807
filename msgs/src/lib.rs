//! `msgs`: the contract between the SFFR processes and their operator.
//!
//! * [`config`]: the mission file (`launch.toml`) schema, its defaults and
//!   its loader with `--set key=value` overrides.
//! * [`measurement`]: the sensor readings the flight side receives.

pub mod config;
pub mod measurement;

pub use measurement::Measurement;

pub use config::{ConfigError, LaunchConfig};
