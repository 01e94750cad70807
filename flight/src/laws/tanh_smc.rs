//! `tanh-smc`: the minimal example law of `docs/design/adding-a-law.md` — sliding
//! mode with a smooth robust term, w = K ⊙ tanh(s/ε). Like the boundary
//! layer it does not switch near s = 0, but it is smooth everywhere.
//! Conventional constant η0 (the default [`ControlLaw::eta`]).

use super::{check_per_output, ControlLaw, LawError};
use msgs::config::{ControllerKind, LaunchConfig};
use reference::types::VecN;
use serde::{Deserialize, Serialize};

/// `[laws.tanh-smc]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TanhGains {
    /// Smoothing widths ε per output (output units / s); default 5e-4 (as
    /// the boundary layer's Φ).
    pub epsilon: Vec<f64>,
}

impl Default for TanhGains {
    fn default() -> Self {
        Self { epsilon: vec![5e-4] }
    }
}

pub struct TanhSmc {
    pub epsilon: VecN,
}

impl ControlLaw for TanhSmc {
    fn robust_term(&mut self, s: &VecN, k: &VecN, _period_s: f64) -> VecN {
        VecN::from_fn(s.len(), |i| k[i] * (s[i] / self.epsilon[i]).tanh())
    }
}

pub fn build(cfg: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    let g: TanhGains = super::gains(cfg, ControllerKind::TanhSmc)?;
    Ok(Box::new(TanhSmc { epsilon: check_per_output("tanh-smc", "epsilon", &g.epsilon, false, super::outputs(cfg))? }))
}

reference::state_fields!(TanhSmc {} unsaved { epsilon });

#[cfg(test)]
mod tests {
    use super::*;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;

    #[test]
    fn smooth_and_bounded_by_k() {
        let mut law = TanhSmc { epsilon: VecN::from_element(N, 0.01) };
        let k = VecN::from_element(N, 2.0);
        let w = law.robust_term(&VecN::from_element(N, 1.0), &k, 0.004);
        assert!((w[0] - 2.0).abs() < 1e-9, "saturates at K far from the surface");
        let w0 = law.robust_term(&VecN::zeros(N), &k, 0.004);
        assert_eq!(w0[0], 0.0);
        let w_small = law.robust_term(&VecN::from_element(N, 1e-4), &k, 0.004);
        assert!((w_small[0] - 2.0 * 0.01).abs() < 1e-4, "linear near s = 0 (slope K/ε)");
    }
}
