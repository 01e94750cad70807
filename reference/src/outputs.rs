//! Controlled outputs q̂ and their rates from the sensor readings alone
//! (docs/design/reference.md §4.1) — what the `rpem` mode uses: no kinematics, no Jacobians.

use crate::types::{ArmOutputs, Desired, VecN};
use dynamics::coords::{euler_rate_matrix, euler_zyx_from_quat};
use msgs::config::Scenario;
use msgs::Measurement;
use nalgebra::Vector3;

/// Measured outputs `(q̂, q̂̇)`.
pub fn measured_outputs(m: &Measurement, scenario: Scenario, arms: ArmOutputs) -> (VecN, VecN) {
    let mut y = VecN::zeros();
    let mut yd = VecN::zeros();
    let e = euler_zyx_from_quat(&m.base_quat_xyzw);
    let w = Vector3::new(m.base_twist[3], m.base_twist[4], m.base_twist[5]);
    let ed = euler_rate_matrix(&e).lu().solve(&w).unwrap_or_else(Vector3::zeros);
    let r = dynamics::coords::rot_from_euler_zyx(&e);
    let c0_dot = r * Vector3::new(m.base_twist[0], m.base_twist[1], m.base_twist[2]);
    for k in 0..3 {
        match scenario {
            // q̂ = q = (R_C0, δ0, θ)
            Scenario::Sine => {
                y[k] = m.base_position_m[k];
                yd[k] = c0_dot[k];
                y[3 + k] = e[k];
                yd[3 + k] = ed[k];
            }
            // q̂ = (δ0, C0 − target, ...)
            Scenario::Capture => {
                y[k] = e[k];
                yd[k] = ed[k];
                y[3 + k] = -m.target_rel_position_m[k];
                yd[3 + k] = -m.target_rel_velocity_mps[k];
            }
        }
    }
    match arms {
        ArmOutputs::Joints => {
            for k in 0..6 {
                y[6 + k] = m.joint_angle_rad[k];
                yd[6 + k] = m.joint_rate_radps[k];
            }
        }
        ArmOutputs::EndEffectors => {
            for arm in 0..2 {
                for k in 0..3 {
                    y[6 + 3 * arm + k] = m.ee_position_m[arm][k];
                    yd[6 + 3 * arm + k] = m.ee_velocity_mps[arm][k];
                }
            }
        }
    }
    for k in 0..2 {
        y[12 + k] = m.joint_angle_rad[6 + k];
        yd[12 + k] = m.joint_rate_radps[6 + k];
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

/// Indices of the base Euler-angle outputs.
pub fn euler_outputs(scenario: Scenario) -> std::ops::Range<usize> {
    match scenario {
        Scenario::Sine => 3..6,
        Scenario::Capture => 0..3,
    }
}

/// Tracking errors `e = q̂ − q̂_des` (Euler angles wrapped) and `ė`.
pub fn tracking_errors(y: &VecN, yd: &VecN, des: &Desired, scenario: Scenario) -> (VecN, VecN) {
    let mut e = y - des.q;
    for k in euler_outputs(scenario) {
        e[k] = wrap_angle(e[k]);
    }
    (e, yd - des.qd)
}
