//! `rsmc` and `csmc`: the robust term w = K ⊙ sgn(s) of classical sliding
//! mode. They differ in η alone: CSMC keeps the constant reaching gain η0;
//! RSMC regulates it with the Etta Regulating Procedure (paper Eq. 30:
//! η = η0 |1 − e^{−|s|}| inside the activity margin |s| < s*_act, η0
//! beyond; Eq. 31: regulated everywhere), so the switching gain shrinks
//! near the surface, where a large gain only chatters. Their gains
//! (λ, η0, s*_act, the ERP variant) are the shared `[control]` table.
//!
//! Beyond the paper, RSMC may carry a noise band (`[laws.rsmc]`,
//! off by default): near the surface sgn(s) switches on sensor noise
//! alone, and every switch is a full ±K step. With the band, w =
//! K ⊙ sat(s / φ) where φ_i = n·σ̂_i is sized from the noise the law
//! sees on s_i: white noise n on s puts n_k − 2n_{k−1} + n_{k−2} into the
//! second difference Δ²s_k, whose lag-1 autocovariance is then −4σ², so
//! σ̂² = max(−E[Δ²s_k Δ²s_{k−1}] / 4, 0). Second differences, because a
//! smooth s's first differences (ṡT) would swamp a small σ; its second
//! ones (s̈T²) do not. Noise-free, σ̂ stays near 0 and the law is the paper's.

use super::{sgn, ControlLaw, LawError};
use crate::controller::Gains;
use crate::sliding::erp_eta;
use msgs::config::{ControllerKind, LaunchConfig};
use reference::types::VecN;
use serde::{Deserialize, Serialize};

/// `[laws.rsmc]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RsmcGains {
    /// Band width in σ̂ of the noise on s (−). Default 0: sgn, the paper's law.
    pub noise_band_sigmas: f64,
    /// Time constant of the σ̂ average (s). Default 1 s: hundreds of cycles.
    pub noise_time_s: f64,
}

impl Default for RsmcGains {
    fn default() -> Self {
        Self { noise_band_sigmas: 0.0, noise_time_s: 1.0 }
    }
}

/// The running estimate of the noise on each s_i.
#[derive(Clone, Debug, Default)]
pub struct NoiseBand {
    pub sigmas: f64,
    pub time_s: f64,
    prev_s: Option<VecN>,
    prev_ds: Option<VecN>,
    prev_dds: Option<VecN>,
    /// E[Δ²s_k Δ²s_{k−1}] per output (sized by the first s).
    cov1: VecN,
}

impl NoiseBand {
    pub fn new(sigmas: f64, time_s: f64) -> Self {
        Self { sigmas, time_s, prev_s: None, prev_ds: None, prev_dds: None, cov1: VecN::zeros(0) }
    }

    /// Take this cycle's s; returns the band widths φ (output units / s).
    pub fn update(&mut self, s: &VecN, period_s: f64) -> VecN {
        if self.cov1.len() != s.len() {
            self.cov1 = s.zeros_like();
        }
        if let Some(p) = self.prev_s {
            let ds = s - p;
            if let Some(pd) = self.prev_ds {
                let dds = ds - pd;
                if let Some(pdd) = self.prev_dds {
                    let a = (period_s / self.time_s).min(1.0);
                    self.cov1 = self.cov1 * (1.0 - a) + dds.component_mul(&pdd) * a;
                }
                self.prev_dds = Some(dds);
            }
            self.prev_ds = Some(ds);
        }
        self.prev_s = Some(*s);
        self.width()
    }

    /// φ = n·σ̂.
    pub fn width(&self) -> VecN {
        self.cov1.map(|c| self.sigmas * (-c / 4.0).max(0.0).sqrt())
    }

    /// The outputs changed: the next difference would span two of them.
    /// The noise level is kept.
    pub fn restart(&mut self) {
        self.prev_s = None;
        self.prev_ds = None;
        self.prev_dds = None;
    }
}

/// `rsmc` (regulated) or `csmc` (constant η0).
pub struct SlidingMode {
    pub regulated: bool,
    /// RSMC's optional noise band.
    pub band: Option<NoiseBand>,
}

impl ControlLaw for SlidingMode {
    fn eta(&self, g: &Gains, i: usize, s: f64) -> f64 {
        if self.regulated {
            erp_eta(g.erp, g.eta0[i], g.s_act[i], s)
        } else {
            g.eta0[i]
        }
    }

    fn robust_term(&mut self, s: &VecN, k: &VecN, period_s: f64) -> VecN {
        match &mut self.band {
            None => VecN::from_fn(s.len(), |i| k[i] * sgn(s[i])),
            Some(b) => {
                let phi = b.update(s, period_s);
                VecN::from_fn(s.len(), |i| {
                    k[i] * if phi[i] > 0.0 { (s[i] / phi[i]).clamp(-1.0, 1.0) } else { sgn(s[i]) }
                })
            }
        }
    }

    fn reset(&mut self) {
        if let Some(b) = &mut self.band {
            b.restart();
        }
    }
}

pub fn build_rsmc(cfg: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    let g: RsmcGains = super::gains(cfg, ControllerKind::Rsmc)?;
    let bad = |message: String| LawError::Gains { law: "rsmc", message };
    if !(g.noise_band_sigmas.is_finite() && g.noise_band_sigmas >= 0.0) {
        return Err(bad(format!("noise_band_sigmas: must be ≥ 0, got {}", g.noise_band_sigmas)));
    }
    if !(g.noise_time_s.is_finite() && g.noise_time_s > 0.0) {
        return Err(bad(format!("noise_time_s: must be > 0, got {}", g.noise_time_s)));
    }
    let band = (g.noise_band_sigmas > 0.0).then(|| NoiseBand::new(g.noise_band_sigmas, g.noise_time_s));
    Ok(Box::new(SlidingMode { regulated: true, band }))
}

pub fn build_csmc(_: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    Ok(Box::new(SlidingMode { regulated: false, band: None }))
}

reference::state_fields!(NoiseBand { prev_s, prev_ds, prev_dds, cov1 } unsaved { sigmas, time_s });
reference::state_fields!(SlidingMode { band } unsaved { regulated });

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;

    proptest! {
        /// On a smooth s plus white noise of σ, the band's σ̂ converges to
        /// σ (within 20 % after 10 time constants of 2 s, ~1000 effective
        /// samples); noise-free it stays ≈ 0.
        #[test]
        fn the_band_measures_the_noise_on_s(sigma in 1e-6f64..1e-3, seed in 0u64..1000, slope in -1e-2f64..1e-2) {
            use rand::{RngExt, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let (t, tau) = (0.004, 2.0);
            let mut noisy = NoiseBand::new(1.0, tau);
            let mut clean = NoiseBand::new(1.0, tau);
            for k in 0..(10.0 * tau / t) as usize {
                let smooth = slope * (k as f64 * t).sin();
                // Box-Muller: a standard normal from two uniforms.
                let (u1, u2) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
                let n = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                noisy.update(&VecN::from_element(N, smooth + sigma * n), t);
                clean.update(&VecN::from_element(N, smooth), t);
            }
            let est = noisy.width()[0];
            prop_assert!((est / sigma - 1.0).abs() < 0.2, "σ̂ {est:e} for σ {sigma:e}");
            prop_assert!(clean.width()[0] < 1e-3 * sigma.max(1e-6), "noise-free σ̂ {:e}", clean.width()[0]);
        }
    }

    #[test]
    fn without_a_band_rsmc_is_the_papers_law() {
        let cfg = LaunchConfig::default();
        let mut law = build_rsmc(&cfg).unwrap();
        let s = VecN::from_fn(N, |i| (i as f64 - 6.5) * 1e-7);
        let k = VecN::from_element(N, 2.0);
        let w = law.robust_term(&s, &k, 0.004);
        assert!((0..N).all(|i| w[i] == 2.0 * sgn(s[i])));
    }
}
