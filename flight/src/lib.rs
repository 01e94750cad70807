//! `flight`: the SFFR flight algorithms and the flight application. Pure
//! code, no I/O, no allocation per control cycle; driven by the `flight`
//! binary (`src/bin/flight/`, over iceoryx2) and by the in-process
//! simulator (`sffr sim`, in memory). It sees only its configuration, its
//! own mismatched model ([`flight_model`]) and sensor frames.
//!
//! * [`plan`]: the scenarios' desired outputs (analytic derivatives).
//! * [`target_fit`]: the target's motion fitted from the live readings; the reach re-aimed at release.
//! * [`navigation`]: complementary filters between the sensor frames and the law.
//! * [`outputs`]: measured outputs and tracking errors.
//! * [`output_model`]: the flight's explicit model (J_q̂, H, C).
//! * [`rpem`]: the recursive prediction-error estimator.
//! * [`direct_model`]: the paper's direct model u → s, one RPEM per output.
//! * [`sliding`]: ERP and the switching gain.
//! * [`laws`]: the control laws behind one trait (RSMC, CSMC, boundary layer, super-twisting, computed torque, the tanh example), one file each.
//! * [`modulation`]: sigma-delta shaping of sub-threshold commands.
//! * [`controller`]: the control law on either estimator.
//! * [`nominal`]: inverse kinematics and dynamics along the plan, E_nom.
//! * [`metrics`]: figures of merit.
//! * [`record`]: the flight side's half of the summary.
//! * [`telemetry`]: the telemetry message and the flight side's headers.
//! * [`commanding`]: the telecommand gate (rate limit, replay, window, mode rules).
//! * [`app`]: one cycle of the rate group (link, SAFE, law, telemetry, events).
//! * [`flight_model`]: the flight side's own robot model.

pub mod app;
pub mod commanding;
pub mod controller;
pub mod direct_model;
pub mod flight_model;
pub mod laws;
pub mod metrics;
pub mod modulation;
pub mod navigation;
pub mod nominal;
pub mod output_model;
pub mod outputs;
pub mod plan;
pub mod quintic;
pub mod record;
pub mod rpem;
pub mod sliding;
pub mod target_fit;
pub mod telemetry;
pub mod types;

pub use app::{FlightApp, FlightPorts, Link, Outcome};
pub use controller::{Controller, Cycle, Estimator};
pub use types::{ArmOutputs, Desired, M14, N, V14};
