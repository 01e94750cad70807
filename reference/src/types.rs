//! Fixed-size vectors of the 14 outputs / actuators (no heap in the loop).

use nalgebra::{SMatrix, SVector};

/// Number of controlled outputs = actuators of the reference robot.
pub const N: usize = msgs::config::N;
pub type V14 = SVector<f64, N>;
pub type M14 = SMatrix<f64, N, N>;

/// Desired outputs and their first two derivatives at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired {
    pub q: V14,
    pub qd: V14,
    pub qdd: V14,
}

/// Which outputs the arms contribute (docs/reference.md §4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmOutputs {
    /// Joint angles (sine scenario, capture before release).
    Joints,
    /// End-effector positions, inertial (capture after release).
    EndEffectors,
}

pub fn v14(slice: &[f64]) -> V14 {
    V14::from_column_slice(slice)
}
