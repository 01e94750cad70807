//! The robust term of each sliding-mode variant: the law asks the plant
//! for ṡ = −w, with
//!
//! * `rsmc`, `csmc`: w = K ⊙ sgn(s) (K from the sliding condition with η
//!   regulated by the ERP, or constant η0);
//! * `bl-smc`: w = K ⊙ sat(s/Φ): linear inside the boundary layer |s| < Φ,
//!   so no switching once inside (at the price of |s| ≲ Φ instead of 0);
//! * `st-smc`: super-twisting, w = k1 |s|^½ sgn(s) − v, v̇ = −k2 sgn(s):
//!   the discontinuity sits under an integrator, so w is continuous.
//!   Explicit Euler at the control period T (the standard sampled form: it
//!   keeps the O(T²) accuracy of second-order sliding); |v| is held within
//!   the sliding-condition gain K (anti-windup: v only has to cancel the
//!   disturbance, which K bounds).
//!
//! `ctc-pd` has no robust term (the controller uses PD on e instead).

use crate::types::{V14, N};
use msgs::config::{ControllerKind, LaunchConfig};

#[derive(Clone, Debug)]
pub struct Switching {
    pub kind: ControllerKind,
    /// Boundary-layer widths Φ (output units / s).
    pub phi: V14,
    pub k1: V14,
    pub k2: V14,
    /// Super-twisting integral state v (output units / s²).
    pub v: V14,
}

pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Switching {
    pub fn new(kind: ControllerKind, phi: V14, k1: V14, k2: V14) -> Self {
        Self { kind, phi, k1, k2, v: V14::zeros() }
    }

    pub fn from_config(cfg: &LaunchConfig) -> Self {
        let c = &cfg.control;
        Self::new(cfg.mission.controller, V14::from_column_slice(&c.boundary_layer), V14::from_column_slice(&c.st_k1), V14::from_column_slice(&c.st_k2))
    }

    /// The term w for sliding distances `s` and gains `k`; advances the
    /// super-twisting state by `period_s`.
    pub fn term(&mut self, s: &V14, k: &V14, period_s: f64) -> V14 {
        match self.kind {
            ControllerKind::Rsmc | ControllerKind::Csmc => V14::from_fn(|i, _| k[i] * sgn(s[i])),
            ControllerKind::BlSmc => V14::from_fn(|i, _| k[i] * (s[i] / self.phi[i]).clamp(-1.0, 1.0)),
            ControllerKind::StSmc => {
                let mut w = V14::zeros();
                for i in 0..N {
                    w[i] = self.k1[i] * s[i].abs().sqrt() * sgn(s[i]) - self.v[i];
                    let lim = k[i].max(0.0);
                    self.v[i] = (self.v[i] - period_s * self.k2[i] * sgn(s[i])).clamp(-lim, lim);
                }
                w
            }
            ControllerKind::CtcPd => V14::zeros(),
        }
    }

    /// Forget the integral state (a change of outputs).
    pub fn reset(&mut self) {
        self.v = V14::zeros();
    }
}

/// `ctc-pd`'s commanded output acceleration: q̈_des − 2ω ė − ω² e
/// (critically damped error dynamics with natural frequency ω).
pub fn ctc_pd_accel(qdd_des: &V14, e: &V14, ed: &V14, omega: &V14) -> V14 {
    V14::from_fn(|i, _| qdd_des[i] - 2.0 * omega[i] * ed[i] - omega[i] * omega[i] * e[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ctc_pd_tracks_a_double_integrator_without_disturbance() {
        // ẍ = a (the computed-torque inversion is exact without disturbance).
        let (dt, w) = (1e-3, V14::from_element(2.0));
        let (mut x, mut xd) = (0.3, 0.0);
        let mut t: f64 = 0.0;
        let mut worst_tail = 0.0f64;
        while t < 12.0 {
            let (r, rd, rdd) = ((0.5 * t).sin(), 0.5 * (0.5 * t).cos(), -0.25 * (0.5 * t).sin());
            let a = ctc_pd_accel(&V14::from_element(rdd), &V14::from_element(x - r), &V14::from_element(xd - rd), &w)[0];
            x += dt * xd + 0.5 * dt * dt * a;
            xd += dt * a;
            t += dt;
            if t > 8.0 {
                worst_tail = worst_tail.max((x - (0.5 * t).sin()).abs());
            }
        }
        // e(t) ~ 0.3 (1 + ωt) e^{−ωt} ≈ 2e-6 at 8 s with ω = 2, plus the
        // O(dt) error of holding a over each 1 ms step: 3000× below e(0).
        assert!(worst_tail < 1e-4, "tracking error {worst_tail}");
    }

    /// Double integrator ẍ = u + d with a known disturbance d(t) and the
    /// sliding variable s = ẋ + λx: ṡ = u + d + λẋ. The law u = −λẋ − w
    /// (no knowledge of d) leaves ṡ = d − w. Returns (s, |Δw|) histories.
    fn run(kind: ControllerKind, t_end: f64) -> (Vec<f64>, Vec<f64>) {
        let (dt, lam) = (1e-3, 1.0);
        let k = V14::from_element(0.5);
        let mut sw = Switching::new(kind, V14::from_element(0.01), V14::from_element(1.5 * 0.3f64.sqrt()), V14::from_element(1.1 * 0.3));
        let (mut x, mut xd) = (0.2, 0.0);
        let mut s_hist = Vec::new();
        let mut dw = Vec::new();
        let mut w_prev = 0.0;
        let mut t = 0.0;
        while t < t_end {
            let d = 0.1 * (2.0 * t).sin() + 0.05; // |ḋ| ≤ 0.2 ≤ L = 0.3
            let s = xd + lam * x;
            let w = sw.term(&V14::from_element(s), &k, dt)[0];
            let u = -lam * xd - w;
            let xdd = u + d;
            x += dt * xd + 0.5 * dt * dt * xdd;
            xd += dt * xdd;
            s_hist.push(s);
            dw.push((w - w_prev).abs());
            w_prev = w;
            t += dt;
        }
        (s_hist, dw)
    }

    #[test]
    fn bl_smc_converges_into_its_boundary_layer_without_switching() {
        let (s, dw) = run(ControllerKind::BlSmc, 10.0);
        let tail = &s[8000..];
        assert!(tail.iter().all(|x| x.abs() < 0.01), "|s| max {}", tail.iter().fold(0.0f64, |a, x| a.max(x.abs())));
        // Inside the layer w is linear in s: no jumps of size 2K.
        assert!(dw[8000..].iter().all(|&d| d < 0.05), "max |Δw| {}", dw[8000..].iter().fold(0.0f64, |a, &x| a.max(x)));
    }

    #[test]
    fn st_smc_reaches_s_zero_in_finite_time_with_a_continuous_term() {
        let (s, dw) = run(ControllerKind::StSmc, 10.0);
        // s from 0.2 to the sampling accuracy band O(T²)-O(T) within a few seconds.
        let reach = s.iter().position(|x| x.abs() < 1e-3).expect("s reaches its band");
        assert!(reach < 5000, "reached at {} ms", reach);
        let tail = &s[6000..];
        assert!(tail.iter().all(|x| x.abs() < 2e-3), "|s| max {}", tail.iter().fold(0.0f64, |a, x| a.max(x.abs())));
        // No sgn-rate chattering: w moves by far less than 2K per step.
        let max_dw = dw[6000..].iter().fold(0.0f64, |a, &x| a.max(x));
        assert!(max_dw < 0.1 * 2.0 * 0.5, "max |Δw| {max_dw}");
        // CSMC on the same plant switches by 2K every few steps.
        let (_, dw_c) = run(ControllerKind::Csmc, 10.0);
        assert!(dw_c[6000..].iter().filter(|&&d| d > 0.9).count() > 100);
    }
}
