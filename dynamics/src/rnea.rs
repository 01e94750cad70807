//! Recursive Newton-Euler inverse dynamics: `τ = H(q) a + b(q, v)`.

use crate::data::Data;
use crate::kinematics::{forward_kinematics, joint_motion};
use crate::model::Model;
use crate::spatial::{ang, cross_force, cross_motion, Motion};
use nalgebra::DVector;

/// Generalized forces for acceleration `a` (component-wise `d/dt` of `v`).
/// The base part is the wrench at the base origin in base axes. Writes and
/// returns `data.tau`.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> &'d DVector<f64> {
    newton_euler(model, data, q, v, Some(a));
    &data.tau
}

/// Bias vector `b(q, v)`: all velocity-dependent generalized forces (no
/// gravity in orbit). Writes and returns `data.bias`.
pub fn bias<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> &'d DVector<f64> {
    newton_euler(model, data, q, v, None);
    data.bias.copy_from(&data.tau);
    &data.bias
}

/// Both passes; `a = None` means zero acceleration.
fn newton_euler(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: Option<&[f64]>) {
    forward_kinematics(model, data, q, v);
    let nb = model.bodies.len();
    let acc = |i: usize| a.map_or(0.0, |a| a[i]);
    for b in 0..nb {
        if b == 0 {
            data.a[0] = a.map_or(Motion::zeros(), |a| Motion::from_column_slice(&a[0..6]));
        } else {
            let p = model.bodies[b].parent.unwrap_or(0);
            let i = Model::v_index(b);
            let vj = joint_motion(model, b, v[i]);
            data.a[b] = data.x_parent[b].inv_act_motion(&data.a[p])
                + joint_motion(model, b, acc(i))
                + cross_motion(&data.v[b], &vj);
        }
        let inertia = &model.bodies[b].inertia;
        data.f[b] = inertia.momentum(&data.a[b]) + cross_force(&data.v[b], &inertia.momentum(&data.v[b]));
    }
    for b in (1..nb).rev() {
        let p = model.bodies[b].parent.unwrap_or(0);
        data.tau[Model::v_index(b)] = model.bodies[b].axis.dot(&ang(&data.f[b]));
        let fp = data.x_parent[b].act_force(&data.f[b]);
        data.f[p] += fp;
    }
    data.tau.rows_mut(0, 6).copy_from(&data.f[0]);
}
