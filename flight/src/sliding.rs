//! Sliding-mode pieces: the Etta Regulating Procedure (paper Eqs. 30-31) and the
//! switching gain K from the MIMO sliding condition.

use msgs::config::ErpVariant;
use reference::types::{MatN, VecN};

/// RSMC's reaching gain by the Etta Regulating Procedure: Eq. (30)
/// `η0 |1 − e^{−|s|}|` inside the activity margin `|s| < s*_act`, η0
/// beyond; Eq. (31) regulated everywhere.
pub fn erp_eta(erp: ErpVariant, eta0: f64, s_act: f64, s: f64) -> f64 {
    let regulated = eta0 * (1.0 - (-s.abs()).exp()).abs();
    match erp {
        ErpVariant::Eq30 if s.abs() >= s_act => eta0,
        _ => regulated,
    }
}

/// Outcome of the switching-gain solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gain {
    pub k: VecN,
    /// The sliding-condition system had no positive solution; the fallback
    /// `K_i = (F_i + D_ii|ν_i| + η_i)/(1 − D_ii)`, ignoring the cross terms,
    /// was used.
    pub fallback: bool,
}

/// `M⁻¹` for the sliding-condition system with `M = diag(1 − D_ii) −
/// offdiag(D)`, or `None` if M is singular.
pub fn switching_inverse(d: &MatN) -> Option<MatN> {
    let mut m = -d;
    for i in 0..d.n() {
        m[(i, i)] = 1.0 - d[(i, i)];
    }
    m.try_inverse()
}

/// Solve `(1 − D_ii) K_i − Σ_{j≠i} D_ij K_j = F_i + Σ_j D_ij |ν_j| + η_i`
/// (Slotine & Li §7.4) with `ν = q̂̈_des − λė − f̂`, the equivalent output
/// acceleration. `d` holds D (|Δ_ij| ≤ D_ij), `m_inv` its
/// [`switching_inverse`].
pub fn switching_gain(m_inv: Option<&MatN>, f_bound: &VecN, d: &MatN, nu: &VecN, eta: &VecN) -> Gain {
    let mut rhs = *f_bound + *eta + d * nu.abs();
    if let Some(m_inv) = m_inv {
        let k = m_inv * rhs;
        if k.iter().all(|&x| x >= 0.0 && x.is_finite()) {
            return Gain { k, fallback: false };
        }
    }
    for i in 0..d.n() {
        let denom = (1.0 - d[(i, i)]).max(1e-3);
        rhs[i] = (f_bound[i] + d[(i, i)] * nu[i].abs() + eta[i]) / denom;
    }
    Gain { k: rhs, fallback: true }
}

/// The relative uncertainty D of Eq. (29) from absolute bounds `delta`
/// on the entries of the estimated input gain `b_est`: with
/// B = B̂ + δB, |δB_ik| ≤ delta_ik, the true gain is (I + Δ) B̂ with
/// Δ = δB B̂⁻¹, so |Δ_ij| ≤ Σ_k delta_ik |B̂⁻¹_kj| — D = delta·|B̂⁻¹|, each
/// D_ii at most `d_max` (< 1: the condition needs it). `None` if B̂ is
/// singular.
pub(crate) fn relative_uncertainty(delta: &MatN, b_est: &MatN, d_max: f64) -> Option<MatN> {
    let inv = b_est.try_inverse()?;
    let mut d = delta * inv.abs();
    for i in 0..d.n() {
        d[(i, i)] = d[(i, i)].min(d_max);
    }
    d.iter().all(|x| x.is_finite()).then_some(d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;

    proptest! {
        /// K satisfies the sliding condition for random admissible
        /// uncertainties: with B = (I + Δ) B_est, |Δ_ij| ≤ D_ij and
        /// |f − f̂| ≤ F, the law gives
        /// ṡ = (f − f̂) + Δ (ν − K∘sgn s) − K∘sgn s, and s_i ṡ_i ≤ −η_i |s_i|.
        #[test]
        fn k_satisfies_the_sliding_condition(
            x in prop::collection::vec(-1.0f64..1.0, 4 * N + N * N),
            dd in 0.0f64..0.2, doff in 0.0f64..0.02,
        ) {
            let mut d = MatN::from_element(N, doff);
            for i in 0..N { d[(i, i)] = dd; }
            let f = VecN::from_fn(N, |i| 0.1 * x[i].abs());
            let nu = VecN::from_fn(N, |i| x[N + i]);
            let eta_v = VecN::from_fn(N, |i| 0.05 + 0.05 * x[2 * N + i].abs());
            let g = switching_gain(switching_inverse(&d).as_ref(), &f, &d, &nu, &eta_v);
            prop_assert!(!g.fallback);
            let s = VecN::from_fn(N, |i| x[3 * N + i]);
            let delta = MatN::from_fn(N, |i, j| d[(i, j)] * x[4 * N + i * N + j]);
            let f_err = VecN::from_fn(N, |i| f[i] * x[(i + 5) % N].signum() * x[(i + 7) % N].abs());
            let ksgn = g.k.component_mul(&s.map(sgn));
            let sdot = f_err + &delta * (nu - ksgn) - ksgn;
            for i in 0..N {
                prop_assert!(s[i] * sdot[i] <= -eta_v[i] * s[i].abs() + 1e-12, "output {i}");
            }
        }
    }

    proptest! {
        /// D = delta·|B̂⁻¹| bounds Δ = δB B̂⁻¹ for every δB within delta,
        /// so B = (I + Δ) B̂ with |Δ_ij| ≤ D_ij (unclamped entries).
        #[test]
        fn estimated_d_bounds_the_relative_gain_error(
            x in prop::collection::vec(-1.0f64..1.0, 3 * N * N),
            scale in 1e-6f64..1e3,
        ) {
            let b = MatN::from_fn(N, |i, j| scale * (if i == j { 4.0 } else { 0.0 } + x[i * N + j]));
            let delta = MatN::from_fn(N, |i, j| 0.01 * scale * x[N * N + i * N + j].abs());
            let db = MatN::from_fn(N, |i, j| delta[(i, j)] * x[2 * N * N + i * N + j]);
            let d = relative_uncertainty(&delta, &b, 1e9).expect("B̂ invertible");
            let rel = &db * b.try_inverse().unwrap();
            for i in 0..N {
                for j in 0..N {
                    prop_assert!(rel[(i, j)].abs() <= d[(i, j)] * (1.0 + 1e-9) + 1e-15, "({i}, {j})");
                }
            }
            let capped = relative_uncertainty(&(delta * 1e3), &b, 0.9).unwrap();
            prop_assert!((0..N).all(|i| capped[(i, i)] <= 0.9));
        }
    }

    #[test]
    fn estimated_d_needs_an_invertible_gain() {
        assert!(relative_uncertainty(&MatN::from_element(N, 0.1), &MatN::zeros(N), 0.9).is_none());
    }

    fn sgn(x: f64) -> f64 {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    }

    #[test]
    fn erp_properties() {
        let e = ErpVariant::Eq30;
        assert_eq!(erp_eta(e, 2.0, 0.5, 0.0), 0.0);
        assert!(erp_eta(e, 2.0, 0.5, 1e-6) < 1e-5); // → 0 as s → 0
        assert_eq!(erp_eta(e, 2.0, 0.5, 0.6), 2.0); // η0 beyond the margin
        assert_eq!(erp_eta(e, 2.0, 0.5, -0.6), 2.0);
        let inside = erp_eta(e, 2.0, 0.5, 0.3);
        assert!((inside - 2.0 * (1.0 - (-0.3f64).exp())).abs() < 1e-15);
        // Eq. 31 regulates everywhere.
        assert!(erp_eta(ErpVariant::Eq31, 2.0, 0.5, 0.6) < 2.0);
        // Monotone in |s| inside the margin.
        let mut last = 0.0;
        for i in 1..50 {
            let v = erp_eta(e, 2.0, 0.5, i as f64 * 0.01);
            assert!(v > last);
            last = v;
        }
    }
}
