//! `reference`: what the flight and the truth must agree on about a
//! mission, derived from the mission file alone. Pure code on [`msgs`] and
//! [`dynamics`]; both `flight` and `plant` build on it, neither on the other.
//!
//! The flight flies this reference from its sensor frames; the truth scores
//! against the same reference rebuilt from the frames it sent, so a change
//! here moves both sides together.
//!
//! * [`dense`]: vectors and matrices over the robot's n (fixed capacity,
//!   bit for bit nalgebra's arithmetic).
//! * [`types`]: the desired outputs and the arms' output kind.
//! * [`quintic`]: the smooth 0 → 1 blends the plans are made of.
//! * [`plan`]: the scenarios' desired outputs, analytic derivatives
//!   (docs/design/reference.md §4.4).
//! * [`target_fit`]: the target's motion fitted from the readings; the
//!   reach re-aimed at release.
//! * [`layout`]: the mission's output list resolved against the robot:
//!   which rows of q̂ each entry fills (docs/design/robot.md §3).
//! * [`outputs`]: measured outputs and tracking errors (§4.1).
//! * [`output_model`]: the explicit model J_q̂, H, C of Eq. (8).
//! * [`linalg`]: n × n LU, Cholesky and Gram products, bit for bit
//!   nalgebra's, on fixed arrays.
//! * [`robot`]: the robot a mission file describes, and the flight's
//!   mismatched copy of it.
//! * [`nominal`]: inverse kinematics and dynamics along the plan, `E_nom`
//!   (§4.5).
//! * [`mission`]: a mission file's start and nominal motion (what the
//!   truth starts from; the nominal energy without the truth).
//! * [`metrics`]: the figures of merit (§4.5).
//! * [`state`]: the codec of the flight's warm-restart checkpoints.

pub mod dense;
pub mod layout;
pub mod linalg;
pub mod metrics;
pub mod mission;
pub mod nominal;
pub mod output_model;
pub mod outputs;
pub mod plan;
pub mod quintic;
pub mod robot;
pub mod state;
pub mod target_fit;
pub mod types;

pub use layout::{Layout, LayoutError};
pub use mission::PlannedMission;
pub use nominal::Nominal;
pub use output_model::OutputModel;
pub use plan::{InitialState, Plan};
pub use robot::RobotError;
pub use types::{ArmOutputs, Desired, MatN, VecN};
