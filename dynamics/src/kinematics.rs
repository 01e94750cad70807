//! Forward kinematics: link poses and velocities, points on bodies.

use crate::data::Data;
use crate::model::{BodyPoint, Model};
use crate::spatial::{ang, lin, spatial, Motion, Pose};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Base pose from `q[0..7] = [p, quat xyzw]` (the quaternion is normalized).
#[inline]
pub fn base_pose(q: &[f64]) -> Pose {
    let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    Pose::new(quat.to_rotation_matrix().into_inner(), Vector3::new(q[0], q[1], q[2]))
}

/// Joint motion subspace of body `b ≥ 1` times `rate`: `[0; axis·rate]`.
#[inline]
pub(crate) fn joint_motion(model: &Model, b: usize, rate: f64) -> Motion {
    spatial(Vector3::zeros(), model.bodies[b].axis * rate)
}

/// Link poses from the configuration `q`: fills `x_parent` and `x_world`.
pub fn forward_kinematics_pose(model: &Model, data: &mut Data, q: &[f64]) {
    data.x_world[0] = base_pose(q);
    for b in 1..model.bodies.len() {
        let p = model.bodies[b].parent.unwrap_or(0);
        data.x_parent[b] = model.joint_pose(b, q[6 + b]);
        data.x_world[b] = data.x_world[p].compose(&data.x_parent[b]);
    }
}

/// Link poses and body velocities (body frame) from `q` and `v`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    forward_kinematics_pose(model, data, q);
    body_velocities(model, data, v);
}

/// Joint poses relative to their parents and body velocities only (no
/// inertial poses): all the forward-dynamics recursion needs.
pub fn forward_kinematics_local(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    for b in 1..model.bodies.len() {
        data.x_parent[b] = model.joint_pose(b, q[6 + b]);
    }
    body_velocities(model, data, v);
}

/// Body velocities (body frame) from `v`, after the joint poses
/// `x_parent` are set ([`forward_kinematics_pose`] or
/// [`forward_kinematics_local`]): the second half of [`forward_kinematics`].
pub fn body_velocities(model: &Model, data: &mut Data, v: &[f64]) {
    data.v[0] = Motion::from_column_slice(&v[0..6]);
    for b in 1..model.bodies.len() {
        let p = model.bodies[b].parent.unwrap_or(0);
        data.v[b] = data.x_parent[b].inv_act_motion(&data.v[p]) + joint_motion(model, b, v[Model::v_index(b)]);
    }
}

/// Point position in the inertial frame (after [`forward_kinematics_pose`]).
#[inline]
pub fn point_position(data: &Data, p: &BodyPoint) -> Vector3<f64> {
    data.x_world[p.body].act_point(&p.point_body)
}

/// Point velocity in the inertial frame (after [`forward_kinematics`]).
#[inline]
pub fn point_velocity(data: &Data, p: &BodyPoint) -> Vector3<f64> {
    let v = &data.v[p.body];
    data.x_world[p.body].rot * (lin(v) + ang(v).cross(&p.point_body))
}

/// Body accelerations (body frame) for the generalized acceleration `a`
/// (component-wise `d/dt` of `v`), after [`forward_kinematics`].
pub fn body_accelerations(model: &Model, data: &mut Data, v: &[f64], a: &[f64]) {
    data.a[0] = Motion::from_column_slice(&a[0..6]);
    for b in 1..model.bodies.len() {
        let p = model.bodies[b].parent.unwrap_or(0);
        let i = Model::v_index(b);
        data.a[b] = data.x_parent[b].inv_act_motion(&data.a[p])
            + joint_motion(model, b, a[i])
            + crate::spatial::cross_motion(&data.v[b], &joint_motion(model, b, v[i]));
    }
}

/// Classical acceleration of a point, inertial axes, after
/// [`body_accelerations`].
#[inline]
pub fn point_acceleration(data: &Data, p: &BodyPoint) -> Vector3<f64> {
    let (v, a) = (&data.v[p.body], &data.a[p.body]);
    let w = ang(v);
    let r = &p.point_body;
    data.x_world[p.body].rot * (lin(a) + ang(a).cross(r) + w.cross(&(lin(v) + w.cross(r))))
}
