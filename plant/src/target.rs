//! The passive target: a point moving at constant velocity in the inertial
//! frame (SPEC §2 capture geometry).

use nalgebra::{Matrix3, Vector3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Centre at t = 0, inertial frame (m).
    pub position_m: Vector3<f64>,
    /// Constant velocity, inertial frame (m/s).
    pub velocity_mps: Vector3<f64>,
    /// One grasp point per end-effector from the centre, in the axes of
    /// the base at its goal attitude (m): `target.grasp_points()`.
    pub grasp_points_m: msgs::Bounded<[f64; 3], { msgs::EE_MAX }>,
}

impl Default for Target {
    fn default() -> Self {
        Self::from_config(&msgs::config::Target::default(), Vector3::zeros())
    }
}

impl Target {
    /// From the mission file; `base_origin` is C0 at t = 0 (the file gives
    /// the target relative to it).
    pub fn from_config(c: &msgs::config::Target, base_origin: Vector3<f64>) -> Self {
        Self {
            position_m: base_origin + Vector3::from(c.position_m),
            velocity_mps: Vector3::from(c.velocity_mps),
            grasp_points_m: msgs::Bounded::from_slice(&c.grasp_points()).unwrap_or_default(),
        }
    }
    /// Centre at time `t` (s).
    pub fn position(&self, t: f64) -> Vector3<f64> {
        self.position_m + self.velocity_mps * t
    }
    /// Grasp point `i` (end-effector `i`'s) at time `t`, inertial, for a
    /// base whose goal attitude turns base axes to inertial by `goal`.
    pub fn grasp_point(&self, i: usize, t: f64, goal: &Matrix3<f64>) -> Vector3<f64> {
        self.position(t) + goal * Vector3::from(self.grasp_points_m[i])
    }
}
