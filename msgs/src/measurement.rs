//! What the flight side receives each control cycle: the sensor readings
//! of one instant plus the plant's bookkeeping (the payload of the
//! `SensorFrame`). Fixed-size, `repr(C)`, no heap: the per-robot arrays
//! are [`Bounded`], their lengths the robot's [`Dims`].

use crate::{Bounded, Dims, EE_MAX, J_MAX, N_MAX};
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Sensor readings at `time_s`. Inertial axes unless noted.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct Measurement {
    /// Simulated time of the readings (s).
    pub time_s: f64,
    /// Base C0 position (m).
    pub base_position_m: [f64; 3],
    /// Base attitude, unit quaternion `[x, y, z, w]` (base → inertial).
    pub base_quat_xyzw: [f64; 4],
    /// Base twist in **base axes**: `[v_lin (m/s), w (rad/s)]`.
    pub base_twist: [f64; 6],
    /// Joint angles (rad) and rates (rad/s).
    pub joint_angle_rad: Bounded<f64, J_MAX>,
    pub joint_rate_radps: Bounded<f64, J_MAX>,
    /// End-effector positions (m) and velocities (m/s), as a metrology
    /// camera measures them.
    pub ee_position_m: Bounded<[f64; 3], EE_MAX>,
    pub ee_velocity_mps: Bounded<[f64; 3], EE_MAX>,
    /// End-effector attitudes, unit quaternions `[x, y, z, w]` (its link's
    /// axes → inertial), and angular velocities (rad/s, inertial), as the
    /// same camera measures them: what an `arm.K` output with `pose`
    /// controls after release.
    pub ee_quat_xyzw: Bounded<[f64; 4], EE_MAX>,
    pub ee_rate_radps: Bounded<[f64; 3], EE_MAX>,
    /// Target centre relative to C0 (m) and its relative velocity (m/s).
    pub target_rel_position_m: [f64; 3],
    pub target_rel_velocity_mps: [f64; 3],
    /// Actuator outputs really applied, averaged over the last control
    /// period, actuator order (N, N·m).
    pub applied: Bounded<f64, N_MAX>,
    /// Cumulative energy of all actuators (J), the fuel figure (N·s: Σ
    /// over base force axes of ∫|F|dt, or with a thruster cluster Σ
    /// thrust × time open over its thrusters), and on-off valve events per
    /// base channel (with a cluster, of the four thrusters firing along
    /// each base force axis; entries 3-5 zero).
    pub energy_j: f64,
    pub thruster_impulse_ns: f64,
    pub switches: [u64; 6],
}

/// `len` zeros; `Dims` are within the capacities by construction.
pub(crate) fn zeroed<T: crate::bounded::Item, const CAP: usize>(len: usize) -> Bounded<T, CAP> {
    Bounded::zeroed(len).expect("Dims are within the capacities")
}

impl Measurement {
    /// All zero, the arrays of `dims`' lengths.
    pub fn zeroed(dims: Dims) -> Self {
        Self {
            joint_angle_rad: zeroed(dims.joints),
            joint_rate_radps: zeroed(dims.joints),
            ee_position_m: zeroed(dims.end_effectors),
            ee_velocity_mps: zeroed(dims.end_effectors),
            ee_quat_xyzw: zeroed(dims.end_effectors),
            ee_rate_radps: zeroed(dims.end_effectors),
            applied: zeroed(dims.dof),
            ..Self::default()
        }
    }

    /// Every array of `dims`' length, nothing past it.
    pub fn has_shape(&self, dims: Dims) -> bool {
        let joints = [&self.joint_angle_rad, &self.joint_rate_radps];
        let ees = [&self.ee_position_m, &self.ee_velocity_mps, &self.ee_rate_radps];
        joints.iter().all(|a| a.len() == dims.joints && a.is_canonical())
            && ees.iter().all(|a| a.len() == dims.end_effectors && a.is_canonical())
            && self.ee_quat_xyzw.len() == dims.end_effectors
            && self.ee_quat_xyzw.is_canonical()
            && self.applied.len() == dims.dof
            && self.applied.is_canonical()
    }

    /// Every number finite (a frame with NaN or Inf is never used).
    pub fn is_finite(&self) -> bool {
        // Slice by slice: a chain of thirteen iterators costs more than the checks.
        let scalars = [self.time_s, self.energy_j, self.thruster_impulse_ns];
        [
            &scalars[..],
            &self.base_position_m,
            &self.base_quat_xyzw,
            &self.base_twist,
            self.joint_angle_rad.as_slice(),
            self.joint_rate_radps.as_slice(),
            self.ee_position_m.as_slice().as_flattened(),
            self.ee_velocity_mps.as_slice().as_flattened(),
            self.ee_quat_xyzw.as_slice().as_flattened(),
            self.ee_rate_radps.as_slice().as_flattened(),
            &self.target_rel_position_m,
            &self.target_rel_velocity_mps,
            self.applied.as_slice(),
        ]
        .iter()
        .all(|s| s.iter().all(|x| x.is_finite()))
    }
}
