//! Figures of merit (docs/design/reference.md §4.5), accumulated cycle by cycle on the truth.

use crate::types::VecN;

/// Per-cycle accumulators. Feed the truth's tracking error and the applied
/// outputs each control cycle.
#[derive(Clone, Debug)]
pub struct Metrics {
    pub cycles: u64,
    sum_e2: VecN,
    pub tracking_max: VecN,
    pub total_variation: VecN,
    pub sign_changes_u: Vec<u64>,
    pub sign_changes_s: Vec<u64>,
    /// Cycles with |s_i| ≥ s*_act,i ([`Metrics::with_s_act`]; none without it).
    pub beyond_s_act: Vec<u64>,
    s_act: VecN,
    prev_u: Option<VecN>,
    prev_s: Option<VecN>,
    /// Largest end-effector error to its grasp point after release + settle (m).
    pub ee_error_max_after_settle_m: Vec<f64>,
    pub ee_error_final_m: Vec<f64>,
    /// Per arm with `pose`: its hand's attitude error at the last frame
    /// after release (rad; none: [`Metrics::with_attitudes`] not asked).
    pub ee_attitude_error_final_rad: Vec<f64>,
    /// Any non-finite value or an error beyond the divergence limit.
    pub diverged: bool,
    pub divergence_limit: f64,
}

fn sign_changed(a: f64, b: f64) -> bool {
    (a > 0.0 && b < 0.0) || (a < 0.0 && b > 0.0)
}

impl Metrics {
    /// Over `n` outputs and `end_effectors`; `divergence_limit`: |e|
    /// beyond it on any output marks the run diverged (output units: m or
    /// rad).
    pub fn new(n: usize, end_effectors: usize, divergence_limit: f64) -> Self {
        Self {
            cycles: 0,
            sum_e2: VecN::zeros(n),
            tracking_max: VecN::zeros(n),
            total_variation: VecN::zeros(n),
            sign_changes_u: vec![0; n],
            sign_changes_s: vec![0; n],
            beyond_s_act: vec![0; n],
            s_act: VecN::from_element(n, f64::INFINITY),
            prev_u: None,
            prev_s: None,
            ee_error_max_after_settle_m: vec![0.0; end_effectors],
            ee_error_final_m: vec![f64::NAN; end_effectors],
            ee_attitude_error_final_rad: Vec::new(),
            diverged: false,
            divergence_limit,
        }
    }

    /// Also keep the attitude error of `arms` hands (the arms with `pose`).
    pub fn with_attitudes(mut self, arms: usize) -> Self {
        self.ee_attitude_error_final_rad = vec![f64::NAN; arms];
        self
    }

    /// Also count the cycles each sliding distance is at or beyond its ERP
    /// activity margin `s_act`.
    pub fn with_s_act(mut self, s_act: &[f64]) -> Self {
        self.s_act = VecN::from_column_slice(s_act);
        self
    }

    /// Fraction of the recorded cycles with |s_i| ≥ s*_act,i, per output.
    pub fn beyond_s_act_fraction(&self) -> Vec<f64> {
        self.beyond_s_act.iter().map(|&n| n as f64 / self.cycles.max(1) as f64).collect()
    }

    /// One control cycle: tracking error `e`, sliding distance `s`, applied
    /// outputs `u` over the cycle.
    pub fn record(&mut self, e: &VecN, s: &VecN, u: &VecN) {
        self.record_tracking(e);
        if !s.iter().chain(u.iter()).all(|x| x.is_finite()) {
            self.diverged = true;
        }
        if let Some(p) = &self.prev_u {
            for i in 0..u.len() {
                self.total_variation[i] += (u[i] - p[i]).abs();
                self.sign_changes_u[i] += sign_changed(p[i], u[i]) as u64;
            }
        }
        for i in 0..s.len() {
            self.beyond_s_act[i] += (s[i].abs() >= self.s_act[i]) as u64;
        }
        if let Some(p) = &self.prev_s {
            for i in 0..s.len() {
                self.sign_changes_s[i] += sign_changed(p[i], s[i]) as u64;
            }
        }
        self.prev_u = Some(*u);
        self.prev_s = Some(*s);
    }

    /// The tracking error `e` of one cycle alone (the truth side, which has
    /// no sliding distance or command of its own).
    pub fn record_tracking(&mut self, e: &VecN) {
        self.cycles += 1;
        for i in 0..e.len() {
            self.sum_e2[i] += e[i] * e[i];
            self.tracking_max[i] = self.tracking_max[i].max(e[i].abs());
        }
        if !e.iter().all(|x| x.is_finite()) || e.amax() > self.divergence_limit {
            self.diverged = true;
        }
    }

    /// End-effector errors to the grasp points (m); `settled` once past
    /// release + reach + settle.
    pub fn record_ee(&mut self, err: &[f64], settled: bool) {
        for k in 0..self.ee_error_final_m.len() {
            if settled {
                self.ee_error_max_after_settle_m[k] = self.ee_error_max_after_settle_m[k].max(err[k]);
            }
            self.ee_error_final_m[k] = err[k];
        }
    }

    /// The hands' attitude errors (rad), per arm with `pose`.
    pub fn record_ee_attitude(&mut self, err: &[f64]) {
        self.ee_attitude_error_final_rad.iter_mut().zip(err).for_each(|(f, e)| *f = *e);
    }

    /// The tracking figures of the report (end-effector errors for a
    /// `capture` mission only).
    pub fn tracking(&self, capture: bool) -> msgs::summary::Tracking {
        msgs::summary::Tracking {
            tracking_rms: self.tracking_rms().iter().copied().collect(),
            tracking_max: self.tracking_max.iter().copied().collect(),
            ee_error_final_m: if capture { self.ee_error_final_m.clone() } else { Vec::new() },
            ee_error_max_after_settle_m: if capture { self.ee_error_max_after_settle_m.clone() } else { Vec::new() },
            ee_attitude_error_final_rad: if capture { self.ee_attitude_error_final_rad.clone() } else { Vec::new() },
        }
    }

    pub fn tracking_rms(&self) -> VecN {
        if self.cycles == 0 {
            return self.sum_e2.zeros_like();
        }
        (self.sum_e2 / self.cycles as f64).map(f64::sqrt)
    }
}

crate::state_fields!(Metrics {
    cycles,
    sum_e2,
    tracking_max,
    total_variation,
    sign_changes_u,
    sign_changes_s,
    beyond_s_act,
    prev_u,
    prev_s,
    ee_error_max_after_settle_m,
    ee_error_final_m,
    ee_attitude_error_final_rad,
    diverged,
} unsaved { s_act, divergence_limit });
