//! `flight`: the SFFR flight algorithms. Pure code, no I/O, no allocation
//! per control cycle; shared by the flight process and the in-process
//! simulator.
//!
//! * [`plan`]: the scenarios' desired outputs (analytic derivatives).
//! * [`outputs`]: measured outputs and tracking errors.
//! * [`output_model`]: the flight's explicit model (J_q̂, H, C).
//! * [`rpem`]: the recursive prediction-error estimator.
//! * [`direct_model`]: the paper's direct model u → s, one RPEM per output.
//! * [`sliding`]: ERP and the switching gain.
//! * [`switching`]: the robust term of each variant (sgn, boundary layer, super-twisting).
//! * [`modulation`]: sigma-delta shaping of sub-threshold commands.
//! * [`controller`]: the control law on either estimator.
//! * [`nominal`]: inverse kinematics and dynamics along the plan, E_nom.
//! * [`metrics`]: figures of merit.

pub mod types;
pub mod quintic;
pub mod plan;
pub mod outputs;
pub mod output_model;
pub mod rpem;
pub mod direct_model;
pub mod sliding;
pub mod switching;
pub mod modulation;
pub mod controller;
pub mod nominal;
pub mod metrics;

pub use controller::{Controller, Cycle, Estimator};
pub use types::{ArmOutputs, Desired, M14, N, V14};
