//! Geometric Jacobians of points on bodies.

use crate::data::Data;
use crate::model::{BodyPoint, Model};
use crate::spatial::skew;
use nalgebra::{DMatrix, Vector3};

/// 6 × nv Jacobian of a point: rows 0-2 map `v` to the point's linear
/// velocity, rows 3-5 to its body's angular velocity, both in inertial axes.
/// Needs [`crate::kinematics::forward_kinematics_pose`] first; writes `out`.
pub fn point_jacobian(model: &Model, data: &Data, point: &BodyPoint, out: &mut DMatrix<f64>) {
    out.fill(0.0);
    let base = &data.x_world[0];
    let p_world = data.x_world[point.body].act_point(&point.point_body);
    // Base twist [v_lin; w] in base axes: ṗ = R0 (v_lin + w × r_b).
    let r_b = base.rot.transpose() * (p_world - base.trans);
    out.view_mut((0, 0), (3, 3)).copy_from(&base.rot);
    out.view_mut((0, 3), (3, 3)).copy_from(&(-(base.rot * skew(&r_b))));
    out.view_mut((3, 3), (3, 3)).copy_from(&base.rot);
    let mut b = point.body;
    while b != 0 {
        let x = &data.x_world[b];
        let axis_w: Vector3<f64> = x.rot * model.bodies[b].axis;
        let lin = axis_w.cross(&(p_world - x.trans));
        let c = Model::v_index(b);
        for r in 0..3 {
            out[(r, c)] = lin[r];
            out[(r + 3, c)] = axis_w[r];
        }
        b = model.bodies[b].parent.unwrap_or(0);
    }
}
