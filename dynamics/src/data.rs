//! Per-evaluation workspace (Pinocchio's `Data`): everything the algorithms
//! write, sized once for a [`Model`] so that no call allocates.

use crate::model::Model;
use crate::spatial::{Force, Motion, Pose};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

#[derive(Clone, Debug)]
pub struct Data {
    /// Body frame → parent frame at the current joint angles.
    pub x_parent: Vec<Pose>,
    /// Body frame → inertial frame.
    pub x_world: Vec<Pose>,
    /// Body spatial velocity, body frame.
    pub v: Vec<Motion>,
    /// Body spatial acceleration, body frame.
    pub a: Vec<Motion>,
    /// Velocity-product acceleration `v × S θ̇` (ABA), body frame.
    pub c: Vec<Motion>,
    /// Net body force (RNEA) or articulated bias force (ABA), body frame.
    pub f: Vec<Force>,
    /// Articulated-body (ABA) or composite (CRBA) inertias, body frame.
    pub inertia: Vec<Matrix6<f64>>,
    /// ABA: `U = I^A S`.
    pub u: Vec<Vector6<f64>>,
    /// ABA: `D = Sᵀ U`.
    pub d: Vec<f64>,
    /// ABA: `τ − Sᵀ p^A`.
    pub u_tau: Vec<f64>,
    /// Joint-space mass matrix (CRBA), nv × nv.
    pub h: DMatrix<f64>,
    /// Bias vector: all velocity-dependent generalized forces, nv.
    pub bias: DVector<f64>,
    /// Generalized forces (RNEA output), nv.
    pub tau: DVector<f64>,
    /// Generalized accelerations (ABA output), nv: `d/dt` of `v` component-wise.
    pub qdd: DVector<f64>,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies.len();
        let nv = model.nv();
        Self {
            x_parent: vec![Pose::identity(); nb],
            x_world: vec![Pose::identity(); nb],
            v: vec![Motion::zeros(); nb],
            a: vec![Motion::zeros(); nb],
            c: vec![Motion::zeros(); nb],
            f: vec![Force::zeros(); nb],
            inertia: vec![Matrix6::zeros(); nb],
            u: vec![Vector6::zeros(); nb],
            d: vec![0.0; nb],
            u_tau: vec![0.0; nb],
            h: DMatrix::zeros(nv, nv),
            bias: DVector::zeros(nv),
            tau: DVector::zeros(nv),
            qdd: DVector::zeros(nv),
        }
    }
}
