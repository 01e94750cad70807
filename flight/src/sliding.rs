//! Sliding-mode pieces (SPEC §4.2): the Etta Regulating Procedure and the
//! switching gain K from the MIMO sliding condition.

use crate::types::{M14, V14, N};
use msgs::config::{ControllerKind, ErpVariant};

/// η_i: CSMC constant η0; RSMC by the ERP, Eq. (30)
/// `η0 |1 − e^{−|s|}|` inside the activity margin `|s| < s*_act`, η0
/// beyond; Eq. (31) regulated everywhere.
pub fn eta(kind: ControllerKind, erp: ErpVariant, eta0: f64, s_act: f64, s: f64) -> f64 {
    match kind {
        ControllerKind::Csmc => eta0,
        ControllerKind::Rsmc => {
            let regulated = eta0 * (1.0 - (-s.abs()).exp()).abs();
            match erp {
                ErpVariant::Eq30 if s.abs() >= s_act => eta0,
                _ => regulated,
            }
        }
    }
}

/// Outcome of the switching-gain solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gain {
    pub k: V14,
    /// The sliding-condition system had no positive solution; the fallback
    /// `K_i = (F_i + D_ii|ν_i| + η_i)/(1 − D_ii)`, ignoring the cross terms,
    /// was used.
    pub fallback: bool,
}

/// Solve `(1 − D_ii) K_i − Σ_{j≠i} D_ij K_j = F_i + Σ_j D_ij |ν_j| + η_i`
/// (Slotine & Li §7.4) with `ν = q̂̈_des − λė − f̂`, the equivalent output
/// acceleration. `d` holds D (|Δ_ij| ≤ D_ij).
pub fn switching_gain(f_bound: &V14, d: &M14, nu: &V14, eta: &V14) -> Gain {
    let mut m = -d;
    let mut rhs = *f_bound + *eta + d * nu.abs();
    for i in 0..N {
        m[(i, i)] = 1.0 - d[(i, i)];
    }
    if let Some(k) = m.lu().solve(&rhs) {
        if k.iter().all(|&x| x >= 0.0 && x.is_finite()) {
            return Gain { k, fallback: false };
        }
    }
    for i in 0..N {
        let denom = (1.0 - d[(i, i)]).max(1e-3);
        rhs[i] = (f_bound[i] + d[(i, i)] * nu[i].abs() + eta[i]) / denom;
    }
    Gain { k: rhs, fallback: true }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erp_properties() {
        let (k, e) = (ControllerKind::Rsmc, ErpVariant::Eq30);
        assert_eq!(eta(k, e, 2.0, 0.5, 0.0), 0.0);
        assert!(eta(k, e, 2.0, 0.5, 1e-6) < 1e-5); // → 0 as s → 0
        assert_eq!(eta(k, e, 2.0, 0.5, 0.6), 2.0); // η0 beyond the margin
        assert_eq!(eta(k, e, 2.0, 0.5, -0.6), 2.0);
        let inside = eta(k, e, 2.0, 0.5, 0.3);
        assert!((inside - 2.0 * (1.0 - (-0.3f64).exp())).abs() < 1e-15);
        // Eq. 31 regulates everywhere; CSMC never does.
        assert!(eta(k, ErpVariant::Eq31, 2.0, 0.5, 0.6) < 2.0);
        assert_eq!(eta(ControllerKind::Csmc, e, 2.0, 0.5, 0.0), 2.0);
        // Monotone in |s| inside the margin.
        let mut last = 0.0;
        for i in 1..50 {
            let v = eta(k, e, 2.0, 0.5, i as f64 * 0.01);
            assert!(v > last);
            last = v;
        }
    }
}
