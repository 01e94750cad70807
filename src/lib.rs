//! `sffr`: the umbrella of the SFFR flight stack — the in-process lockstep
//! simulator (plant truth and flight loop in one process, the same library
//! code the separate processes run), the controller comparison, and the
//! command line.

pub mod setup;
pub mod sim_plant;
pub mod sim;
pub mod summary;
pub mod record;
pub mod telemetry;
pub mod compare;
pub mod sweep;
pub mod runtime;
