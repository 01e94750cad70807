//! Articulated-body algorithm: forward dynamics in O(n).

use crate::data::Data;
use crate::kinematics::{forward_kinematics_local, joint_motion};
use crate::model::Model;
use crate::spatial::{ang, cross_force, cross_motion, Motion};
use nalgebra::{DVector, Vector6};

/// What went wrong in forward dynamics.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    #[error("articulated inertia of the base is not positive definite")]
    SingularBaseInertia,
}

/// Accelerations `qdd` (component-wise `d/dt` of `v`) under generalized
/// forces `tau` (base wrench at the base origin in base axes, then joint
/// torques). Writes and returns `data.qdd`.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    // Gravity-free and expressed in body frames: no inertial pose needed.
    forward_kinematics_local(model, data, q, v);
    let nb = model.bodies.len();
    for b in 0..nb {
        let body = &model.bodies[b];
        data.c[b] = if b == 0 {
            Motion::zeros()
        } else {
            cross_motion(&data.v[b], &joint_motion(model, b, v[Model::v_index(b)]))
        };
        data.inertia[b] = body.inertia6;
        data.f[b] = cross_force(&data.v[b], &body.inertia.momentum(&data.v[b]));
    }
    for b in (1..nb).rev() {
        let axis = model.bodies[b].axis;
        let p = model.bodies[b].parent.unwrap_or(0);
        let u: Vector6<f64> = data.inertia[b].fixed_view::<6, 3>(0, 3) * axis;
        let d = axis.dot(&ang(&u));
        let ut = tau[Model::v_index(b)] - axis.dot(&ang(&data.f[b]));
        let ia = data.inertia[b] - u * (u.transpose() / d);
        let pa = data.f[b] + ia * data.c[b] + u * (ut / d);
        let iap = data.x_parent[b].inertia_to_parent(&ia);
        data.inertia[p] += iap;
        let pap = data.x_parent[b].act_force(&pa);
        data.f[p] += pap;
        data.u[b] = u;
        data.d[b] = d;
        data.u_tau[b] = ut;
    }
    let rhs = Vector6::from_column_slice(&tau[0..6]) - data.f[0];
    let chol = data.inertia[0].cholesky().ok_or(DynamicsError::SingularBaseInertia)?;
    data.a[0] = chol.solve(&rhs);
    for b in 1..nb {
        let p = model.bodies[b].parent.unwrap_or(0);
        let a = data.x_parent[b].inv_act_motion(&data.a[p]) + data.c[b];
        let qdd = (data.u_tau[b] - data.u[b].dot(&a)) / data.d[b];
        data.a[b] = a + joint_motion(model, b, qdd);
        data.qdd[Model::v_index(b)] = qdd;
    }
    data.qdd.rows_mut(0, 6).copy_from(&data.a[0]);
    Ok(&data.qdd)
}
