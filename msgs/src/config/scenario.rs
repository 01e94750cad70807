//! `[target]`, `[sine]`, `[capture]`: the scenarios' geometry and timing.

use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Target {
    /// Centre at t = 0 relative to the base C0, inertial axes (m).
    pub position_m: [f64; 3],
    /// Constant velocity, inertial (m/s).
    pub velocity_mps: [f64; 3],
    /// Grasp points at ± this along the base y axis from the centre (m),
    /// for a robot of two end-effectors that lists no `grasp_points_m`.
    pub grasp_half_span_m: f64,
    /// One grasp point per end-effector (`robot.end_effectors` order), from
    /// the target centre in the base axes of the capture's goal attitude
    /// (m); empty: `[0, ±grasp_half_span_m, 0]` for two end-effectors.
    pub grasp_points_m: Vec<[f64; 3]>,
    /// The end-effectors' attitude at grasp, for arms with `pose`: per
    /// end-effector (`robot.end_effectors` order) ZYX Euler angles of its
    /// link relative to the base axes at the goal attitude (rad); empty:
    /// each keeps the attitude it has at release.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub grasp_attitudes_rad: Vec<[f64; 3]>,
    /// Base C0 stand-off from the target along the base x axis (m).
    pub standoff_m: f64,
    /// Inertial direction the antenna dish z axis keeps (normalized on use).
    pub antenna_direction: [f64; 3],
}

impl Default for Target {
    fn default() -> Self {
        Self {
            position_m: [2.5, 0.3, -0.2],
            velocity_mps: [0.01, 0.005, -0.003],
            grasp_half_span_m: 0.15,
            grasp_points_m: Vec::new(),
            grasp_attitudes_rad: Vec::new(),
            standoff_m: 1.6,
            antenna_direction: [-1.0, 0.0, 0.3],
        }
    }
}

/// `sine` scenario: `q̂_des,i = q̂_home,i + A_i sin(2π f_i t + φ_i)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sine {
    /// Amplitudes (m for positions, rad for angles).
    pub amplitude: Vec<f64>,
    pub frequency_hz: Vec<f64>,
    pub phase_rad: Vec<f64>,
}

impl Default for Sine {
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Self {
            // q order: base position, base Euler angles, joints.
            amplitude: [[0.05; 3].as_slice(), &[5.0 * deg; 3], &[15.0 * deg; 8]].concat(),
            frequency_hz: vec![0.02, 0.025, 0.03, 0.03, 0.035, 0.04, 0.05, 0.06, 0.07, 0.055, 0.065, 0.075, 0.08, 0.1],
            phase_rad: vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 0.3, 0.8, 1.3, 1.8, 2.3, 2.8, 0.6],
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Capture {
    /// Phase-2 start: the arms are released (s).
    pub t_release_s: f64,
    /// Phase-1 approach: attitude and stand-off blends last this long (s).
    pub approach_s: f64,
    /// Antenna blend from home to the pointing direction (s).
    pub antenna_blend_s: f64,
    /// Phase-2 reach: end-effectors blend onto the grasp points (s).
    pub reach_s: f64,
    /// Settling allowance after the reach for the "max after settle" figures (s).
    pub settle_s: f64,
    /// Success: both end-effectors within this of their grasp points at the end (m).
    pub success_tolerance_m: f64,
    /// … and every hand an arm with `pose` flies within this of its
    /// attitude at the end (rad, the angle of the rotation between them).
    pub success_tolerance_rad: f64,
    /// Where the reach aims: the first frame's target motion, or a fit
    /// through the frames before release (default).
    pub target_estimate: super::TargetEstimate,
}

impl Default for Capture {
    fn default() -> Self {
        Self {
            t_release_s: 40.0,
            approach_s: 30.0,
            antenna_blend_s: 20.0,
            reach_s: 20.0,
            settle_s: 5.0,
            success_tolerance_m: 0.005,
            success_tolerance_rad: 0.01,
            target_estimate: super::TargetEstimate::Fit,
        }
    }
}

impl Target {
    /// The grasp points of `target.grasp_points_m`, or the two at
    /// `± grasp_half_span_m` along y.
    pub fn grasp_points(&self) -> Vec<[f64; 3]> {
        if self.grasp_points_m.is_empty() {
            let h = self.grasp_half_span_m;
            return vec![[0.0, h, 0.0], [0.0, -h, 0.0]];
        }
        self.grasp_points_m.clone()
    }

    /// `end_effectors`: `robot.end_effectors`' count, one grasp point each.
    pub(super) fn validate(&self, c: &Check, end_effectors: usize) -> Result<(), ConfigError> {
        c.positive("target.standoff_m", self.standoff_m)?;
        let n = self.grasp_points().len();
        if n != end_effectors {
            let given = if self.grasp_points_m.is_empty() {
                "none (grasp_half_span_m places 2)".into()
            } else {
                format!("got {n}")
            };
            let points = if end_effectors == 1 { "point" } else { "points" };
            let message = format!("needs {end_effectors} {points} (one per end-effector), {given}");
            return Err(c.bad("target.grasp_points_m", message));
        }
        let a = self.grasp_attitudes_rad.len();
        if a != 0 && a != end_effectors {
            let message = format!("{a} attitudes for {end_effectors} end-effectors (one each, or none)");
            return Err(c.bad("target.grasp_attitudes_rad", message));
        }
        if self.grasp_attitudes_rad.iter().flatten().any(|x| !x.is_finite()) {
            return Err(c.bad("target.grasp_attitudes_rad", "must be finite".into()));
        }
        let d = self.antenna_direction;
        if !(d.iter().map(|x| x * x).sum::<f64>() > 1e-12) {
            return Err(c.bad("target.antenna_direction", "must be a non-zero vector".into()));
        }
        Ok(())
    }
}

impl Sine {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        c.per_output("sine.amplitude", &self.amplitude)?;
        c.per_output("sine.frequency_hz", &self.frequency_hz)?;
        c.per_output("sine.phase_rad", &self.phase_rad)
    }
}

impl Capture {
    /// The end of the reach: the end-effectors are on the grasp points (s).
    pub fn grasp_s(&self) -> f64 {
        self.t_release_s + self.reach_s
    }

    /// From here on the end-effector error counts as "after settling" (s).
    pub fn settled_s(&self) -> f64 {
        self.grasp_s() + self.settle_s
    }

    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        c.positive("capture.approach_s", self.approach_s)?;
        c.positive("capture.reach_s", self.reach_s)?;
        c.positive("capture.antenna_blend_s", self.antenna_blend_s)?;
        c.positive("capture.success_tolerance_rad", self.success_tolerance_rad)?;
        if self.approach_s > self.t_release_s {
            return Err(c.bad(
                "capture.approach_s",
                format!("{} s ends after capture.t_release_s = {} s", self.approach_s, self.t_release_s),
            ));
        }
        Ok(())
    }
}
