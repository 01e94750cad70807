//! The passive target: a point moving at constant velocity in the inertial
//! frame, not rotating, with two grasp points fixed to it.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Centre at t = 0, inertial frame (m).
    pub position_m: [f64; 3],
    /// Constant velocity, inertial frame (m/s).
    pub velocity_mps: [f64; 3],
    /// Grasp points relative to the centre, in the target frame, whose axes
    /// are the inertial axes (= the base axes at t = 0, level start) (m).
    pub grasp_offsets_m: [[f64; 3]; 2],
}

impl Default for Target {
    /// SPEC §2 capture geometry.
    fn default() -> Self {
        Self {
            position_m: [2.5, 0.3, -0.2],
            velocity_mps: [0.01, 0.005, -0.003],
            grasp_offsets_m: [[0.0, 0.15, 0.0], [0.0, -0.15, 0.0]],
        }
    }
}

impl Target {
    /// Centre at time `t` (s).
    pub fn position(&self, t: f64) -> Vector3<f64> {
        Vector3::from(self.position_m) + Vector3::from(self.velocity_mps) * t
    }
    pub fn velocity(&self) -> Vector3<f64> {
        Vector3::from(self.velocity_mps)
    }
    /// Grasp point `i` (0 or 1) at time `t`, inertial frame.
    pub fn grasp_point(&self, i: usize, t: f64) -> Vector3<f64> {
        self.position(t) + Vector3::from(self.grasp_offsets_m[i])
    }
}
