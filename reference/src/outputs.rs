//! Controlled outputs q̂ and their rates from the sensor readings alone
//! (docs/design/reference.md §4.1) — what the `rpem` mode uses: no kinematics, no Jacobians.

use crate::layout::{Kind, Layout};
use crate::types::{ArmOutputs, Desired, VecN};
use dynamics::coords::{euler_rate_matrix, euler_zyx_from_quat};
use msgs::Measurement;
use nalgebra::Vector3;

/// Measured outputs `(q̂, q̂̇)` in `layout`'s rows.
pub fn measured_outputs(m: &Measurement, layout: &Layout, arms: ArmOutputs) -> (VecN, VecN) {
    let mut y = VecN::zeros(layout.dof);
    let mut yd = VecN::zeros(layout.dof);
    let w = Vector3::new(m.base_twist[3], m.base_twist[4], m.base_twist[5]);
    let (e, ed) = euler_and_rate(&m.base_quat_xyzw, &w);
    let r = dynamics::coords::rot_from_euler_zyx(&e);
    let c0_dot = r * Vector3::new(m.base_twist[0], m.base_twist[1], m.base_twist[2]);
    let mut put = |row: usize, value: f64, rate: f64| {
        y[row] = value;
        yd[row] = rate;
    };
    for entry in &layout.entries {
        let r = entry.row;
        match &entry.kind {
            Kind::BasePosition => (0..3).for_each(|k| put(r + k, m.base_position_m[k], c0_dot[k])),
            Kind::BaseAttitude => (0..3).for_each(|k| put(r + k, e[k], ed[k])),
            Kind::BaseTargetOffset => {
                (0..3).for_each(|k| put(r + k, -m.target_rel_position_m[k], -m.target_rel_velocity_mps[k]))
            }
            &Kind::Joint(j) => put(r, m.joint_angle_rad[j], m.joint_rate_radps[j]),
            Kind::Arm { joints, .. } if arms == ArmOutputs::Joints => {
                for (i, &j) in joints.iter().enumerate() {
                    put(r + i, m.joint_angle_rad[j], m.joint_rate_radps[j]);
                }
            }
            &Kind::Arm { end_effector: ee, pose, .. } => {
                (0..3).for_each(|k| put(r + k, m.ee_position_m[ee][k], m.ee_velocity_mps[ee][k]));
                if pose {
                    let q = &m.ee_quat_xyzw[ee];
                    let w_link = dynamics::coords::rot_from_quat(q).transpose() * Vector3::from(m.ee_rate_radps[ee]);
                    let (a, ad) = euler_and_rate(q, &w_link);
                    (0..3).for_each(|k| put(r + 3 + k, a[k], ad[k]));
                }
            }
        }
    }
    (y, yd)
}

/// The ZYX Euler angles δ of a unit quaternion `[x, y, z, w]` and their
/// rates δ̇ = E(δ)⁻¹ ω for `w_body`, the angular velocity in the body's
/// own axes (zero rates at the singular pitch ±π/2).
pub fn euler_and_rate(quat_xyzw: &[f64; 4], w_body: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let e = euler_zyx_from_quat(quat_xyzw);
    let ed = euler_rate_matrix(&e).lu().solve(w_body).unwrap_or_else(Vector3::zeros);
    (e, ed)
}

/// Wrap an angle difference into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + std::f64::consts::TAU
    } else {
        w
    }
}

/// Tracking errors `e = q̂ − q̂_des` (Euler angles wrapped) and `ė`.
pub fn tracking_errors(y: &VecN, yd: &VecN, des: &Desired, layout: &Layout) -> (VecN, VecN) {
    let mut e = y - des.q;
    for k in layout.angle_rows() {
        e[k] = wrap_angle(e[k]);
    }
    (e, yd - des.qd)
}
