//! The target's motion from the live readings: a least-squares
//! constant-velocity line `p(t) = p0 + v t` (inertial, m and m/s) through
//! every sensor frame's target position `C0 + (target − C0)` before the
//! arms are released, and the capture plan re-aimed at it then
//! ([`crate::plan::CapturePlan::refit_target`]).
//!
//! Why: the plan extrapolates the target from the first frame, so a
//! velocity reading off by σ_v puts the grasp points σ_v · 80 s away
//! (millimetres at the campaign's noise); the fit over N frames of
//! position noise σ_p is off by ~σ_p · 2/√N at the ends of its window.
//! The truth side runs the same tracker on the frames it sent, so it
//! scores against the reference the flight flew.

use crate::plan::Plan;
use msgs::Measurement;
use nalgebra::Vector3;

/// Running sums of a per-axis straight-line fit (O(1) memory, no allocation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineFit3 {
    n: f64,
    st: f64,
    stt: f64,
    sx: Vector3<f64>,
    stx: Vector3<f64>,
}

impl LineFit3 {
    pub fn add(&mut self, t: f64, x: &Vector3<f64>) {
        self.n += 1.0;
        self.st += t;
        self.stt += t * t;
        self.sx += x;
        self.stx += x * t;
    }

    pub fn samples(&self) -> usize {
        self.n as usize
    }

    /// `(p0, v)` of the least-squares line; None with fewer than two
    /// distinct times.
    pub fn solve(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let den = self.n * self.stt - self.st * self.st;
        if self.n < 2.0 || !(den > 0.0) {
            return None;
        }
        let v = (self.stx * self.n - self.sx * self.st) / den;
        let p0 = (self.sx - v * self.st) / self.n;
        Some((p0, v))
    }
}

/// Feeds the fit before release and re-aims the plan once at release.
#[derive(Clone, Debug, Default)]
pub struct TargetTracker {
    fit: LineFit3,
    refitted: bool,
}

impl TargetTracker {
    /// The mission's tracker: `Some` when `capture.target_estimate = "fit"`.
    /// The flight and the truth-side scorer build theirs here, so both aim
    /// at the same fitted target.
    pub fn for_mission(cfg: &msgs::config::LaunchConfig) -> Option<Self> {
        (cfg.capture.target_estimate == msgs::config::TargetEstimate::Fit).then(Self::default)
    }

    /// The frame `m` the plan is about to be evaluated on.
    pub fn on_frame(&mut self, plan: &mut Plan, m: &Measurement) {
        let Plan::Capture(p) = plan else { return };
        if self.refitted {
            return;
        }
        if m.time_s < p.t_release_s {
            let x = Vector3::from(m.base_position_m) + Vector3::from(m.target_rel_position_m);
            if x.iter().all(|c| c.is_finite()) {
                self.fit.add(m.time_s, &x);
            }
        } else {
            self.refitted = true;
            if let Some((p0, v)) = self.fit.solve() {
                p.refit_target(p0, v);
            }
        }
    }
}

crate::state_fields!(LineFit3 { n, st, stt, sx, stx });
crate::state_fields!(TargetTracker { fit, refitted });

impl TargetTracker {
    /// After a checkpoint was loaded into a tracker and the plan it was
    /// built beside: the re-aim it had made at release, made again (the
    /// fit decides it, so the plan comes out as it was).
    pub fn reapply(&self, plan: &mut Plan) {
        if let (true, Plan::Capture(p), Some((p0, v))) = (self.refitted, plan, self.fit.solve()) {
            p.refit_target(p0, v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Exact samples of a line give the line back.
        #[test]
        fn a_line_is_recovered(p0 in prop::array::uniform3(-5.0f64..5.0), v in prop::array::uniform3(-0.05f64..0.05), n in 2usize..2000) {
            let (p0, v) = (Vector3::from(p0), Vector3::from(v));
            let mut f = LineFit3::default();
            for k in 0..n {
                let t = k as f64 * 0.004;
                f.add(t, &(p0 + v * t));
            }
            let (q0, w) = f.solve().unwrap();
            prop_assert!((q0 - p0).amax() < 1e-9, "{q0} vs {p0}");
            prop_assert!((w - v).amax() < 1e-9 / (n as f64 * 0.004).max(1e-3), "{w} vs {v}");
        }
    }

    #[test]
    fn one_sample_is_not_a_line() {
        let mut f = LineFit3::default();
        assert!(f.solve().is_none());
        f.add(1.0, &Vector3::zeros());
        assert!(f.solve().is_none());
    }
}
