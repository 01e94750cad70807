//! Fixed-size vectors of the N outputs / actuators (no heap in the loop).

use nalgebra::{SMatrix, SVector};

pub use msgs::{N, N_BASE, N_JOINTS};
/// A vector over the outputs or the actuators (their order: docs/design/reference.md §4.1).
pub type VecN = SVector<f64, N>;
/// A matrix over outputs × actuators (an input gain) or outputs × outputs.
pub type MatN = SMatrix<f64, N, N>;

/// Desired outputs and their first two derivatives at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired {
    pub q: VecN,
    pub qd: VecN,
    pub qdd: VecN,
}

/// Which outputs the arms contribute (docs/design/reference.md §4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmOutputs {
    /// Joint angles (sine scenario, capture before release).
    Joints,
    /// End-effector positions, inertial (capture after release).
    EndEffectors,
}
