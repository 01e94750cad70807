//! The output / actuator vector types and the desired outputs.

pub use crate::dense::{MatN, VecN};
pub use msgs::N_BASE;

/// Desired outputs and their first two derivatives at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired {
    pub q: VecN,
    pub qd: VecN,
    pub qdd: VecN,
}

impl Desired {
    /// All zero, `n` outputs.
    pub fn zeros(n: usize) -> Self {
        Self { q: VecN::zeros(n), qd: VecN::zeros(n), qdd: VecN::zeros(n) }
    }
}

/// An end-effector's position and its link's attitude, inertial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EePose {
    /// m
    pub position: nalgebra::Vector3<f64>,
    /// ZYX Euler angles (rad), link → inertial.
    pub euler: nalgebra::Vector3<f64>,
}

/// Which outputs the arms contribute (docs/design/reference.md §4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmOutputs {
    /// Joint angles (sine scenario, capture before release).
    Joints,
    /// End-effector positions (and attitudes, for `pose` arms), inertial
    /// (capture after release).
    EndEffectors,
}
