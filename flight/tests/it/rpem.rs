//! The RPEM estimator on its own, on simulated systems with known parameters.

use flight::rpem::{is_stable, Orders, Rpem};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
/// sffr14's joints.
const N_JOINTS: usize = 8;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[test]
fn stability_test_knows_roots() {
    assert!(is_stable(&[]));
    assert!(is_stable(&[-0.9])); // root 0.9
    assert!(!is_stable(&[-1.1])); // root 1.1
    assert!(is_stable(&[-1.5, 0.7])); // |roots| = √0.7
    assert!(!is_stable(&[-2.0, 1.0])); // double root at 1
    assert!(!is_stable(&[0.0, 1.2])); // roots ±i√1.2
    assert!(is_stable(&[-0.5, 0.3, -0.1]));
}

/// The polynomials of `A y = B/F u + C/D e` (nk = 1), each without its
/// leading 1 (but B, whose first coefficient is the gain).
struct Truth<'a> {
    a: &'a [f64],
    b: &'a [f64],
    f: &'a [f64],
    c: &'a [f64],
    d: &'a [f64],
}

/// Simulate the system `t` with a ±1 random input and white noise of
/// `sigma`, and identify it; every parameter must come within 5 % of the
/// truth.
fn identify(orders: Orders, t: Truth, sigma: f64, steps: usize) {
    let Truth { a, b, f, c, d } = t;
    let n = orders.n_params(1);
    let mut est =
        Rpem::new(orders, 1, DVector::zeros(n), DMatrix::identity(n, n) * 10.0, DVector::zeros(n), sigma * sigma)
            .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut y, mut u, mut w, mut e, mut nz) =
        (vec![0.0; N_JOINTS], vec![0.0; N_JOINTS], vec![0.0; N_JOINTS], vec![0.0; N_JOINTS], vec![0.0; N_JOINTS]);
    let push = |h: &mut Vec<f64>, x: f64| {
        h.rotate_right(1);
        h[0] = x;
    };
    for _ in 0..steps {
        let et = sigma * normal(&mut rng);
        // w(t) = Σ b_k u(t−k) − Σ f_k w(t−k); noise D n = C e; A y = w + n.
        let wt: f64 = b.iter().enumerate().map(|(k, bk)| bk * u[k]).sum::<f64>()
            - f.iter().enumerate().map(|(k, fk)| fk * w[k]).sum::<f64>();
        let nt: f64 = et + c.iter().enumerate().map(|(k, ck)| ck * e[k]).sum::<f64>()
            - d.iter().enumerate().map(|(k, dk)| dk * nz[k]).sum::<f64>();
        let yt = wt + nt - a.iter().enumerate().map(|(k, ak)| ak * y[k]).sum::<f64>();
        est.update(yt, &[u[0]]);
        let ut = if rng.random::<bool>() { 1.0 } else { -1.0 };
        push(&mut y, yt);
        push(&mut u, ut);
        push(&mut w, wt);
        push(&mut e, et);
        push(&mut nz, nt);
    }
    let truth: Vec<f64> = [a, b, f, c, d].concat();
    for (k, (&t, &g)) in truth.iter().zip(est.theta().iter()).enumerate() {
        assert!(
            (g - t).abs() <= 0.05 * t.abs(),
            "parameter {k}: estimated {g}, true {t}; all {:?}",
            est.theta().as_slice()
        );
    }
}

/// Box-Jenkins: y = (1.0 + 0.4q⁻¹)q⁻¹/(1 − 0.6q⁻¹) u + (1 + 0.4q⁻¹)/(1 − 0.3q⁻¹) e.
#[test]
fn identifies_box_jenkins_within_5_percent() {
    let orders = Orders { na: 0, nb: 2, nc: 1, nd: 1, nf: 1, nk: 1 };
    identify(orders, Truth { a: &[], b: &[1.0, 0.4], f: &[-0.6], c: &[0.4], d: &[-0.3] }, 0.3, 40_000);
}

/// ARMAX: (1 − 1.5q⁻¹ + 0.7q⁻²) y = (1.0 + 0.5q⁻¹)q⁻¹ u + (1 − 0.5q⁻¹) e.
#[test]
fn identifies_armax_within_5_percent() {
    let orders = Orders { na: 2, nb: 2, nc: 1, nd: 0, nf: 0, nk: 1 };
    identify(orders, Truth { a: &[-1.5, 0.7], b: &[1.0, 0.5], f: &[], c: &[-0.5], d: &[] }, 0.3, 40_000);
}

/// Output error with the paper's default orders' input part:
/// y = (0.5 + 0.2q⁻¹ − 0.1q⁻²)q⁻¹/(1 − 0.7q⁻¹) u + e.
#[test]
fn identifies_output_error_within_5_percent() {
    let orders = Orders { na: 0, nb: 3, nc: 0, nd: 0, nf: 1, nk: 1 };
    identify(orders, Truth { a: &[], b: &[0.5, 0.2, -0.1], f: &[-0.7], c: &[], d: &[] }, 0.1, 40_000);
}

/// ARX with a slowly drifting input gain: with R1 > 0 the estimate follows.
#[test]
fn tracks_a_drifting_parameter_with_r1() {
    let orders = Orders { na: 1, nb: 1, nc: 0, nd: 0, nf: 0, nk: 1 };
    let run = |r1: f64| {
        let mut est = Rpem::new(
            orders,
            1,
            DVector::from_vec(vec![0.0, 0.5]),
            DMatrix::identity(2, 2),
            DVector::from_element(2, r1),
            0.01,
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut y1, mut u1) = (0.0, 0.0);
        let steps = 20_000;
        let mut b = 1.0;
        for t in 0..steps {
            b = 1.0 + 0.5 * t as f64 / steps as f64;
            let y = 0.7 * y1 + b * u1 + 0.1 * normal(&mut rng);
            est.update(y, &[u1]);
            let u = normal(&mut rng);
            (y1, u1) = (y, u);
        }
        (est.theta()[1] - b).abs() / b
    };
    let with = run(1e-5);
    let without = run(0.0);
    assert!(with < 0.03, "relative error with R1: {with}");
    assert!(with < without, "R1 > 0 must track better: {with} vs {without}");
}

/// ARX special case: the KF gain with P = R2·P_rls is recursive least squares.
#[test]
fn matches_recursive_least_squares_for_arx() {
    let orders = Orders { na: 2, nb: 2, nc: 0, nd: 0, nf: 0, nk: 1 };
    let r2 = 0.25;
    let mut est =
        Rpem::new(orders, 1, DVector::zeros(4), DMatrix::identity(4, 4) * (100.0 * r2), DVector::zeros(4), r2).unwrap();
    let mut theta = DVector::<f64>::zeros(4);
    let mut p = DMatrix::<f64>::identity(4, 4) * 100.0;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..500 {
        let y = 1.2 * y1 - 0.5 * y2 + 0.8 * u1 + 0.3 * u2 + 0.5 * normal(&mut rng);
        est.update(y, &[u1]);
        let phi = DVector::from_vec(vec![-y1, -y2, u1, u2]);
        let pphi = &p * &phi;
        let k = &pphi / (1.0 + phi.dot(&pphi));
        theta += &k * (y - theta.dot(&phi));
        p -= &k * pphi.transpose();
        let u = normal(&mut rng);
        (y2, y1, u2, u1) = (y1, y, u1, u);
    }
    assert!((est.theta() - &theta).amax() < 1e-9, "{} vs {}", est.theta(), theta);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The stored form (P = D Q D, the cap rescaling D) is the textbook
    /// update of the full matrix: ARX (ψ = φ), drift R1, the variance cap
    /// as the congruence S P S with S_kk = √(cap_k / P_kk) where P_kk
    /// exceeds its cap — θ and P equal to rounding after 400 steps, with
    /// R1 large enough that the cap acts on most steps (and at the larger
    /// drifts D is folded back into Q every few steps).
    #[test]
    fn the_scaled_covariance_is_the_kalman_update_with_the_cap(seed in 0u64..1000, drift in 0.3f64..10.0, cap in 0.2f64..1.0) {
        let orders = Orders { na: 2, nb: 2, nc: 0, nd: 0, nf: 0, nk: 1 };
        let n = 4;
        let r2 = 0.1;
        let p0 = DMatrix::<f64>::identity(n, n) * 10.0;
        let r1 = DVector::from_element(n, 10.0 * drift);
        let mut est = Rpem::new(orders, 1, DVector::zeros(n), p0.clone(), r1.clone(), r2).unwrap().with_cap(cap);
        let caps = p0.diagonal() * cap;
        let (mut theta, mut p) = (DVector::<f64>::zeros(n), p0);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
        let mut capped_steps = 0;
        for _ in 0..400 {
            let y = 1.2 * y1 - 0.5 * y2 + 0.8 * u1 + 0.3 * u2 + 0.3 * normal(&mut rng);
            est.update(y, &[u1]);
            let phi = DVector::from_vec(vec![-y1, -y2, u1, u2]);
            let pphi = &p * &phi;
            let s = r2 + phi.dot(&pphi);
            theta += &pphi * ((y - theta.dot(&phi)) / s);
            p = &p - &pphi * pphi.transpose() / s + DMatrix::from_diagonal(&r1);
            let scale = DVector::from_fn(n, |k, _| if p[(k, k)] > caps[k] { (caps[k] / p[(k, k)]).sqrt() } else { 1.0 });
            capped_steps += scale.iter().any(|&x| x < 1.0) as u32;
            p = DMatrix::from_diagonal(&scale) * p * DMatrix::from_diagonal(&scale);
            let u = normal(&mut rng);
            (y2, y1, u2, u1) = (y1, y, u1, u);
        }
        prop_assert!(capped_steps > 200, "the cap acted on {capped_steps} of 400 steps");
        prop_assert_eq!(est.resets, 0);
        let (tol_t, tol_p) = (1e-9 * theta.amax().max(1.0), 1e-9 * p.amax());
        prop_assert!((est.theta() - &theta).amax() <= tol_t, "θ {} vs {}", est.theta(), theta);
        prop_assert!((est.covariance() - &p).amax() <= tol_p, "P {} vs {}", est.covariance(), p);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Whatever the data, the projection keeps C, D and F stable.
    #[test]
    fn projection_keeps_noise_and_input_filters_stable(seed in 0u64..1000, scale in 0.1f64..100.0) {
        let orders = Orders { na: 2, nb: 3, nc: 1, nd: 1, nf: 1, nk: 1 };
        let n = orders.n_params(2);
        let mut theta0 = DVector::zeros(n);
        theta0[6] = 0.95; // f of input 0 close to the boundary
        let mut est = Rpem::new(orders, 2, theta0, DMatrix::identity(n, n) * 1e3, DVector::from_element(n, 1e-3), 1e-4).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..300 {
            let y = scale * normal(&mut rng) + if rng.random::<f64>() < 0.05 { 1e3 } else { 0.0 };
            est.update(y, &[scale * normal(&mut rng), normal(&mut rng)]);
            prop_assert!(is_stable(est.c()) && is_stable(est.d()));
            prop_assert!(is_stable(est.f(0)) && is_stable(est.f(1)));
            prop_assert!(est.theta().iter().all(|x| x.is_finite()));
        }
    }
}

#[test]
fn divergence_resets_to_prior() {
    let orders = Orders { na: 1, nb: 1, nc: 0, nd: 0, nf: 0, nk: 1 };
    let prior = DVector::from_vec(vec![-0.5, 2.0]);
    let mut est = Rpem::new(orders, 1, prior.clone(), DMatrix::identity(2, 2), DVector::zeros(2), 1.0).unwrap();
    est.update(1.0, &[1.0]);
    est.update(f64::NAN, &[1.0]);
    assert_eq!(est.resets, 1);
    assert_eq!(*est.theta(), prior);
}

/// A rejected sample (non-finite y, which resets the estimator) still
/// advances every history by one step: on a noise-free system equal to
/// the prior the predictions are exact again right after it. (Before the
/// fix the u history got a sample the y, w, e, v histories did not.)
#[test]
fn a_reset_keeps_every_history_aligned() {
    let orders = Orders { na: 2, nb: 2, nc: 1, nd: 1, nf: 1, nk: 1 };
    // y(t) = 1.5 y(t−1) − 0.7 y(t−2) + 0.8 u(t−1) + 0.4 u(t−2), no noise.
    let prior = DVector::from_vec(vec![-1.5, 0.7, 0.8, 0.4, 0.0, 0.0, 0.0]);
    let n = prior.len();
    let mut est = Rpem::new(orders, 1, prior.clone(), DMatrix::identity(n, n) * 1e-12, DVector::zeros(n), 1.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
    let mut worst_after = 0.0f64;
    for t in 0..400 {
        let y = 1.5 * y1 - 0.7 * y2 + 0.8 * u1 + 0.4 * u2;
        let fed = if t == 200 { f64::NAN } else { y };
        let eps = est.update(fed, &[u1]);
        if t > 200 {
            worst_after = worst_after.max(eps.abs());
        }
        let u = normal(&mut rng);
        (y2, y1, u2, u1) = (y1, y, u1, u);
    }
    assert_eq!(est.resets, 1);
    assert!(worst_after < 1e-9, "prediction error after the reset: {worst_after}");
}

/// The covariance update is exactly symmetric, and with drift R1 > 0 but
/// no excitation the variances stop at their cap instead of winding up.
#[test]
fn no_excitation_no_wind_up() {
    let orders = Orders { na: 1, nb: 2, nc: 0, nd: 0, nf: 0, nk: 1 };
    let prior = DVector::from_vec(vec![-1.0, 2.6e-5, -2.6e-5]);
    // P(0) and R1 in each parameter's scale: R1 = 15 × P(0) per step, the
    // case the absolute R1 produced for a base-force gain.
    let p0 = DVector::from_vec(vec![1e-4, 1e-4 * 2.6e-5f64.powi(2), 1e-4 * 2.6e-5f64.powi(2)]);
    let r1 = &p0 * 15.0;
    let mut est = Rpem::new(orders, 1, prior, DMatrix::from_diagonal(&p0), r1, 1e-10).unwrap();
    for _ in 0..5000 {
        est.update(0.0, &[0.0]);
    }
    for k in 0..3 {
        assert!(est.variance(k) <= p0[k] * (1.0 + 1e-12), "P[{k}{k}] = {} > cap {}", est.variance(k), p0[k]);
    }
    assert!(est.cap_events > 0, "the cap must have acted");
    assert_eq!(est.resets, 0);
    let eig = est.covariance().symmetric_eigenvalues();
    assert!(eig.iter().all(|&l| l >= -1e-12 * eig.amax()), "P positive semi-definite: eigenvalues {eig}");
}

/// Slowly drifting parameters under low excitation (small input, noise
/// comparable to the input's effect): P stays bounded, the estimate
/// converges within 5 % and follows the drift.
#[test]
fn low_excitation_drift_is_tracked_without_wind_up() {
    let orders = Orders { na: 1, nb: 1, nc: 0, nd: 0, nf: 0, nk: 1 };
    let (a, b0) = (-0.9, 0.5);
    let prior = DVector::from_vec(vec![a, b0]);
    let p0 = DVector::from_vec(vec![1e-2 * a * a, 1e-2 * b0 * b0]);
    let mut est = Rpem::new(orders, 1, prior, DMatrix::from_diagonal(&p0), &p0 * 1e-5, 1e-6).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut y1, mut u1) = (0.0, 0.0);
    let steps = 40_000;
    let mut worst_late = 0.0f64;
    for t in 0..steps {
        let b = b0 * (1.0 + 0.3 * t as f64 / steps as f64);
        let y = -a * y1 + b * u1 + 1e-3 * normal(&mut rng);
        est.update(y, &[u1]);
        if t > steps / 4 {
            worst_late = worst_late.max((est.theta()[1] - b).abs() / b);
        }
        for k in 0..2 {
            assert!(est.variance(k) <= p0[k] * (1.0 + 1e-12));
        }
        u1 = 2e-3 * normal(&mut rng);
        y1 = y;
    }
    assert!(worst_late < 0.05, "worst relative error of b over the last 3/4: {worst_late}");
    assert_eq!(est.resets, 0);
}

/// `covariance_every = k`: P moves on every k-th update only (θ on every
/// one), and k = 1 is the paper's estimator, bit for bit.
#[test]
fn the_covariance_moves_every_kth_update_with_the_option() {
    let o = Orders::from_array([2, 3, 1, 1, 1, 1]);
    let n = o.n_params(2);
    let mut theta = DVector::zeros(n);
    theta[0] = -1.0;
    theta[2] = 0.01;
    let new = || Rpem::new(o, 2, theta.clone(), DMatrix::identity(n, n) * 1e-4, DVector::from_element(n, 1e-12), 1e-10);
    let (mut paper, mut every1, mut every4) =
        (new().unwrap(), new().unwrap().with_covariance_every(1), new().unwrap().with_covariance_every(4));
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut last_p = every4.covariance();
    for step in 1..=40 {
        let u = [normal(&mut rng), normal(&mut rng)];
        let y = 0.01 * u[0] + 1e-4 * normal(&mut rng);
        let theta_before = every4.theta().clone();
        assert_eq!(paper.update(y, &u).to_bits(), every1.update(y, &u).to_bits());
        assert_eq!(paper.theta(), every1.theta());
        assert_eq!(paper.covariance(), every1.covariance());
        every4.update(y, &u);
        let p = every4.covariance();
        assert_eq!(p != last_p, step % 4 == 0, "update {step}: P moved only on every 4th");
        assert_ne!(*every4.theta(), theta_before, "update {step}: θ moves every update");
        last_p = p;
    }
}

/// The orders compiled in as constants are the mission file's default,
/// so the default mission flies the fast path.
#[test]
fn the_compiled_orders_are_the_mission_files_default() {
    assert_eq!(Orders::from_array(msgs::config::Rpem::default().orders), Orders::DEFAULT);
}
