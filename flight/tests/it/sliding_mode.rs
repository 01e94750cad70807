//! The switching law on a double integrator with known bounds: s reaches
//! zero in finite time and stays there (up to the sampling band).

use flight::sliding::{erp_eta, switching_gain, switching_inverse};
use msgs::config::ErpVariant;
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use reference::{MatN, VecN};

/// ẍ = f(t) + b u with the estimates f̂ = 0 and b̂ = 1.2 b (so |Δ| ≤ 0.2 with
/// D = 0.25) and |f − f̂| ≤ F; tracking x_d = sin t. Returns (time s first
/// reached the band, max |s| after it).
/// `regulated`: RSMC's ERP η, else CSMC's constant η0.
fn run(regulated: bool, dt: f64) -> (f64, f64) {
    let (lambda, eta0, f_bound, b, b_est) = (2.0, 0.5, 0.3, 1.0, 1.2);
    let mut d = MatN::zeros(N);
    for i in 0..N {
        d[(i, i)] = 0.25;
    }
    let m_inv = switching_inverse(&d);
    let (mut x, mut v) = (0.5, 0.0); // start off the surface: s(0) = 1 + ...
    let band = 5.0 * dt * 2.0; // K·dt-sized chattering band
    let mut reached = f64::NAN;
    let mut after_max: f64 = 0.0;
    let steps = (20.0 / dt) as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        let (xd, vd, ad) = (t.sin(), t.cos(), -t.sin());
        let (e, ed) = (x - xd, v - vd);
        let s = ed + lambda * e;
        let nu = ad - lambda * ed; // f̂ = 0
        let eta_i = if regulated { erp_eta(ErpVariant::Eq30, eta0, 0.1, s) } else { eta0 };
        let mut fv = VecN::zeros(N);
        fv[0] = f_bound;
        let mut nuv = VecN::zeros(N);
        nuv[0] = nu;
        let mut etav = VecN::zeros(N);
        etav[0] = eta_i;
        let g = switching_gain(m_inv.as_ref(), &fv, &d, &nuv, &etav);
        let u = (nu - g.k[0] * s.signum()) / b_est;
        let f = 0.3 * (3.0 * t).sin(); // unknown, |f| ≤ F
        let a = f + b * u;
        v += a * dt;
        x += v * dt;
        if reached.is_nan() && s.abs() < band {
            reached = t;
        }
        if !reached.is_nan() {
            after_max = after_max.max(s.abs());
        }
    }
    (reached, after_max)
}

#[test]
fn csmc_reaches_the_surface_in_finite_time_and_stays() {
    let (t_reach, after) = run(false, 1e-4);
    // |s(0)| ≈ 1 + λ·0.5 = 2 and ṡ·sgn s ≤ −η0: reached by 2 / η0 = 4 s.
    assert!(t_reach <= 4.0, "reached at {t_reach}");
    assert!(after < 0.01, "left the surface: {after}");
}

#[test]
fn rsmc_reaches_the_surface_and_stays() {
    // The ERP keeps η0 outside the margin, so reaching is as fast there;
    // inside, F (the known bound) still holds the sliding condition.
    let (t_reach, after) = run(true, 1e-4);
    assert!(t_reach <= 4.0, "reached at {t_reach}");
    assert!(after < 0.01, "left the surface: {after}");
}
