//! `rsmc` and `csmc`: the robust term w = K ⊙ sgn(s) of classical sliding
//! mode. They differ in η alone: CSMC keeps the constant reaching gain η0;
//! RSMC regulates it with the Etta Regulating Procedure (paper Eq. 30:
//! η = η0 |1 − e^{−|s|}| inside the activity margin |s| < s*_act, η0
//! beyond; Eq. 31: regulated everywhere), so the switching gain shrinks
//! near the surface, where a large gain only chatters. Their gains
//! (λ, η0, s*_act, the ERP variant) are the shared `[control]` table.

use super::{sgn, ControlLaw, LawError};
use crate::controller::Gains;
use crate::sliding::erp_eta;
use crate::types::V14;
use msgs::config::LaunchConfig;

/// `rsmc` (regulated) or `csmc` (constant η0).
pub struct SlidingMode {
    pub regulated: bool,
}

impl ControlLaw for SlidingMode {
    fn eta(&self, g: &Gains, i: usize, s: f64) -> f64 {
        if self.regulated {
            erp_eta(g.erp, g.eta0[i], g.s_act[i], s)
        } else {
            g.eta0[i]
        }
    }

    fn robust_term(&mut self, s: &V14, k: &V14, _period_s: f64) -> V14 {
        V14::from_fn(|i, _| k[i] * sgn(s[i]))
    }
}

pub fn build_rsmc(_: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    Ok(Box::new(SlidingMode { regulated: true }))
}

pub fn build_csmc(_: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    Ok(Box::new(SlidingMode { regulated: false }))
}
