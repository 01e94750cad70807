//! `st-smc`: super-twisting (second-order) sliding mode (Levant 1993):
//! w = k1 |s|^½ sgn(s) − v, v̇ = −k2 sgn(s). The discontinuity sits under
//! an integrator, so w is continuous. Explicit Euler at the control period
//! T (the standard sampled form: it keeps the O(T²) accuracy of
//! second-order sliding); |v| is held within the sliding-condition gain K
//! (anti-windup: v only has to cancel the disturbance, which K bounds).
//! Conventional constant η0.

use super::{check_per_output, sgn, ControlLaw, LawError};
use msgs::config::{ControllerKind, LaunchConfig};
use reference::types::VecN;
use serde::{Deserialize, Serialize};

/// `[laws.st-smc]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuperTwistingGains {
    /// k1 per output. Default 0.3 = 1.5 √L with L = 0.04 (Levant's rule).
    pub k1: Vec<f64>,
    /// k2 per output. Default 0.044 = 1.1 L.
    pub k2: Vec<f64>,
}

impl Default for SuperTwistingGains {
    fn default() -> Self {
        Self { k1: vec![0.3], k2: vec![0.044] }
    }
}

pub struct SuperTwisting {
    pub k1: VecN,
    pub k2: VecN,
    /// Integral state v (output units / s²).
    pub v: VecN,
}

impl SuperTwisting {
    pub fn new(k1: VecN, k2: VecN) -> Self {
        Self { v: k1.zeros_like(), k1, k2 }
    }
}

impl ControlLaw for SuperTwisting {
    fn robust_term(&mut self, s: &VecN, k: &VecN, period_s: f64) -> VecN {
        let mut w = s.zeros_like();
        for i in 0..s.len() {
            w[i] = self.k1[i] * s[i].abs().sqrt() * sgn(s[i]) - self.v[i];
            let lim = k[i].max(0.0);
            self.v[i] = (self.v[i] - period_s * self.k2[i] * sgn(s[i])).clamp(-lim, lim);
        }
        w
    }

    fn reset(&mut self) {
        self.v = self.v.zeros_like();
    }
}

pub fn build(cfg: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    let g: SuperTwistingGains = super::gains(cfg, ControllerKind::StSmc)?;
    Ok(Box::new(SuperTwisting::new(
        check_per_output("st-smc", "k1", &g.k1, true, super::outputs(cfg))?,
        check_per_output("st-smc", "k2", &g.k2, true, super::outputs(cfg))?,
    )))
}

reference::state_fields!(SuperTwisting { v } unsaved { k1, k2 });
