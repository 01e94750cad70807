//! `bl-smc`: boundary-layer sliding mode, w = K ⊙ sat(s/Φ). Linear inside
//! the layer |s| < Φ, so no switching once inside, at the price of
//! |s| ≲ Φ instead of 0 (Slotine & Li, *Applied Nonlinear Control*, §7.3).
//! Conventional constant η0.

use super::{check_per_output, ControlLaw, LawError};
use msgs::config::{ControllerKind, LaunchConfig};
use reference::types::VecN;
use serde::{Deserialize, Serialize};

/// `[laws.bl-smc]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoundaryLayerGains {
    /// Layer widths Φ per output (output units / s). Default 5e-4: twice
    /// the CSMC chattering band K·T, far below s*_act.
    pub boundary_layer: Vec<f64>,
}

impl Default for BoundaryLayerGains {
    fn default() -> Self {
        Self { boundary_layer: vec![5e-4] }
    }
}

pub struct BoundaryLayer {
    pub phi: VecN,
}

impl ControlLaw for BoundaryLayer {
    fn robust_term(&mut self, s: &VecN, k: &VecN, _period_s: f64) -> VecN {
        VecN::from_fn(s.len(), |i| k[i] * (s[i] / self.phi[i]).clamp(-1.0, 1.0))
    }
}

pub fn build(cfg: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    let g: BoundaryLayerGains = super::gains(cfg, ControllerKind::BlSmc)?;
    Ok(Box::new(BoundaryLayer {
        phi: check_per_output("bl-smc", "boundary_layer", &g.boundary_layer, false, super::outputs(cfg))?,
    }))
}

reference::state_fields!(BoundaryLayer {} unsaved { phi });
