//! The passive target: a point moving at constant velocity in the inertial
//! frame (SPEC §2 capture geometry).

use nalgebra::Vector3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Centre at t = 0, inertial frame (m).
    pub position_m: Vector3<f64>,
    /// Constant velocity, inertial frame (m/s).
    pub velocity_mps: Vector3<f64>,
    /// Grasp points at ± this along the base y axis from the centre (m).
    pub grasp_half_span_m: f64,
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
            grasp_half_span_m: c.grasp_half_span_m,
        }
    }
    /// Centre at time `t` (s).
    pub fn position(&self, t: f64) -> Vector3<f64> {
        self.position_m + self.velocity_mps * t
    }
    /// Grasp point `i` (0: +y side, arm 1; 1: −y side, arm 2) at time `t`
    /// for a base whose y axis is `base_y` (unit, inertial).
    pub fn grasp_point(&self, i: usize, t: f64, base_y: &Vector3<f64>) -> Vector3<f64> {
        let sign = if i == 0 { 1.0 } else { -1.0 };
        self.position(t) + base_y * (sign * self.grasp_half_span_m)
    }
}
