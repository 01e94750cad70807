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
    let e = euler_zyx_from_quat(&m.base_quat_xyzw);
    let w = Vector3::new(m.base_twist[3], m.base_twist[4], m.base_twist[5]);
    let ed = euler_rate_matrix(&e).lu().solve(&w).unwrap_or_else(Vector3::zeros);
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
            &Kind::Arm { end_effector: ee, .. } => {
                (0..3).for_each(|k| put(r + k, m.ee_position_m[ee][k], m.ee_velocity_mps[ee][k]))
            }
        }
    }
    (y, yd)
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
    for k in layout.attitude.clone().unwrap_or_default() {
        e[k] = wrap_angle(e[k]);
    }
    (e, yd - des.qd)
}
