//! docs/design/reference.md §2 physics checks as properties over random states.

use crate::common::*;
use dynamics::coords::{generalized_force_map, paper_from_state, state_from_paper, PaperDynamics};
use dynamics::{aba, bias, crba, forward_kinematics, kinetic_energy, momentum, rnea, Data, Rk4, State};
use nalgebra::{DMatrix, DVector, Vector3};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Check 1: H symmetric positive definite.
    #[test]
    fn mass_matrix_is_spd(s in arb_state()) {
        let m = model();
        let mut d = Data::new(&m);
        let h = crba(&m, &mut d, s.q.as_slice()).clone();
        prop_assert!(max_abs(&(&h - h.transpose())) < 1e-12);
        let eig = h.symmetric_eigenvalues();
        prop_assert!(eig.min() > 1e-6, "min eigenvalue {}", eig.min());
        // The base block is the whole robot's spatial inertia: total mass on the diagonal.
        for k in 0..3 { prop_assert!((h[(k, k)] - m.total_mass).abs() < 1e-9); }
    }

    /// H and b from CRBA/RNEA agree with RNEA column by column.
    #[test]
    fn crba_matches_rnea(s in arb_state()) {
        let m = model();
        let mut d = Data::new(&m);
        let h = crba(&m, &mut d, s.q.as_slice()).clone();
        let zero = DVector::zeros(14);
        for i in 0..14 {
            let mut e = DVector::zeros(14);
            e[i] = 1.0;
            let col = rnea(&m, &mut d, s.q.as_slice(), zero.as_slice(), e.as_slice()).clone();
            prop_assert!((col - h.column(i)).amax() < 1e-10);
        }
        let b = bias(&m, &mut d, s.q.as_slice(), s.v.as_slice()).clone();
        let b2 = rnea(&m, &mut d, s.q.as_slice(), s.v.as_slice(), zero.as_slice()).clone();
        prop_assert!((b - b2).amax() < 1e-12);
    }

    /// inverse(forward(τ)) == τ, and ABA agrees with the Cholesky solve of H.
    #[test]
    fn inverse_of_forward_is_identity(s in arb_state(), tau in arb_tau()) {
        let m = model();
        let mut d = Data::new(&m);
        let qdd = aba(&m, &mut d, s.q.as_slice(), s.v.as_slice(), tau.as_slice()).unwrap().clone();
        let back = rnea(&m, &mut d, s.q.as_slice(), s.v.as_slice(), qdd.as_slice()).clone();
        prop_assert!((&back - &tau).amax() < 1e-9, "residual {}", (&back - &tau).amax());
        let h = crba(&m, &mut d, s.q.as_slice()).clone();
        let b = bias(&m, &mut d, s.q.as_slice(), s.v.as_slice()).clone();
        let qdd2 = h.cholesky().unwrap().solve(&(&tau - b));
        prop_assert!((qdd - qdd2).amax() < 1e-8);
    }

    /// Kinetic energy ½vᵀHv; linear momentum = M · (CoM velocity) = base block of H v.
    #[test]
    fn energy_and_momentum_consistent_with_h(s in arb_state()) {
        let m = model();
        let mut d = Data::new(&m);
        let h = crba(&m, &mut d, s.q.as_slice()).clone();
        forward_kinematics(&m, &mut d, s.q.as_slice(), s.v.as_slice());
        let ke = kinetic_energy(&m, &d);
        prop_assert!((ke - 0.5 * s.v.dot(&(&h * &s.v))).abs() < 1e-10 * (1.0 + ke));
        let mo = momentum(&m, &d);
        // H v's base part is the spatial momentum in base axes about C0.
        let hv = &h * &s.v;
        let r0 = d.x_world[0].rot;
        let lin_w = r0 * Vector3::new(hv[0], hv[1], hv[2]);
        prop_assert!((lin_w - mo.linear).norm() < 1e-10);
        let ang_c0_w = r0 * Vector3::new(hv[3], hv[4], hv[5]);
        let c0 = d.x_world[0].trans;
        let ang_com = ang_c0_w - (mo.com - c0).cross(&mo.linear);
        prop_assert!((ang_com - mo.angular_com).norm() < 1e-9);
    }

    /// Paper coordinates: round trip, H_p = Tᵀ H T gives the same kinetic
    /// energy, and H_p q̈ + C_p = J_Q τ for the accelerations of ABA.
    #[test]
    fn paper_coordinates_agree_with_twist_coordinates(s in arb_state(), tau in arb_tau()) {
        let m = model();
        let mut qp = vec![0.0; 14];
        let mut qdp = vec![0.0; 14];
        paper_from_state(s.q.as_slice(), s.v.as_slice(), &mut qp, &mut qdp);
        prop_assume!(qp[4].cos().abs() > 0.2); // away from the Euler singularity
        let (mut q2, mut v2) = (vec![0.0; 15], vec![0.0; 14]);
        state_from_paper(&qp, &qdp, &mut q2, &mut v2);
        let sign = if q2[6] * s.q[6] + q2[3] * s.q[3] + q2[4] * s.q[4] + q2[5] * s.q[5] < 0.0 { -1.0 } else { 1.0 };
        for k in 0..15 { let f = if (3..7).contains(&k) { sign } else { 1.0 }; prop_assert!((q2[k] * f - s.q[k]).abs() < 1e-9); }
        for k in 0..14 { prop_assert!((v2[k] - s.v[k]).abs() < 1e-9); }

        let mut pd = PaperDynamics::new(&m);
        pd.compute(&m, &qp, &qdp);
        let qdv = DVector::from_column_slice(&qdp);
        let mut d = Data::new(&m);
        let h = crba(&m, &mut d, s.q.as_slice()).clone();
        let ke = 0.5 * s.v.dot(&(&h * &s.v));
        prop_assert!((0.5 * qdv.dot(&(&pd.h * &qdv)) - ke).abs() < 1e-9 * (1.0 + ke));

        // q̈ from v̇ by differentiating v = T q̇ numerically along the motion.
        let vd = aba(&m, &mut d, s.q.as_slice(), s.v.as_slice(), tau.as_slice()).unwrap().clone();
        let eps = 1e-6;
        let qdd = paper_acceleration(&m, &s, &vd, eps);
        let mut jq = DMatrix::zeros(14, 14);
        generalized_force_map(&qp, &mut jq);
        let lhs = &pd.h * &qdd + &pd.c;
        let rhs = &jq * &tau;
        prop_assert!((&lhs - &rhs).amax() < 1e-5 * (1.0 + rhs.amax()), "residual {}", (&lhs - &rhs).amax());
    }
}

/// q̈ in paper coordinates from the twist-coordinate acceleration, by a
/// central difference of q̇_p along the flow (v̇ given, q̇ from v).
fn paper_acceleration(m: &dynamics::Model, s: &State, vd: &DVector<f64>, eps: f64) -> DVector<f64> {
    let mut qdot = vec![0.0; 15];
    dynamics::integrator::config_rate(s.q.as_slice(), s.v.as_slice(), &mut qdot);
    let at = |h: f64| {
        let mut q = s.q.clone();
        for k in 0..15 {
            q[k] += h * qdot[k];
        }
        let n = q.rows(3, 4).norm();
        q.rows_mut(3, 4).unscale_mut(n);
        let v = &s.v + vd * h;
        let (mut qp, mut qdp) = (vec![0.0; 14], vec![0.0; 14]);
        paper_from_state(q.as_slice(), v.as_slice(), &mut qp, &mut qdp);
        DVector::from_vec(qdp)
    };
    let _ = m;
    (at(eps) - at(-eps)) / (2.0 * eps)
}

/// Internal joint torques only: a PD about a random posture plus a bias.
fn internal_torque(s: &State, t: f64, k: &[f64], tau: &mut DVector<f64>) {
    tau.fill(0.0);
    for j in 0..8 {
        tau[6 + j] = -2.0 * (s.q[7 + j] - k[j]) - 1.0 * s.v[6 + j] + 0.5 * (t * (1.0 + j as f64)).sin();
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]

    /// Check 2: momentum conserved over 10 s at 1 kHz RK4 with internal
    /// torques only, to 1e-9 relative.
    #[test]
    fn momentum_is_conserved(s0 in arb_state(), k in prop::collection::vec(-1.5f64..1.5, 8)) {
        let m = model();
        let mut d = Data::new(&m);
        let mut rk = Rk4::new(&m);
        let mut s = s0.clone();
        forward_kinematics(&m, &mut d, s.q.as_slice(), s.v.as_slice());
        let m0 = momentum(&m, &d);
        let mut tau = DVector::zeros(14);
        let dt = 1e-3;
        for i in 0..10_000 {
            internal_torque(&s, i as f64 * dt, &k, &mut tau);
            rk.step(&m, &mut s, tau.as_slice(), dt).unwrap();
        }
        forward_kinematics(&m, &mut d, s.q.as_slice(), s.v.as_slice());
        let m1 = momentum(&m, &d);
        let rel_l = (m1.linear - m0.linear).norm() / m0.linear.norm().max(1e-6);
        let rel_h = (m1.angular_com - m0.angular_com).norm() / m0.angular_com.norm().max(1e-6);
        prop_assert!(rel_l < 1e-9, "linear momentum drift {rel_l:e}");
        prop_assert!(rel_h < 1e-9, "angular momentum drift {rel_h:e}");
        // The CoM moves uniformly.
        let com_pred = m0.com + m0.linear / m.total_mass * 10.0;
        prop_assert!((m1.com - com_pred).norm() < 1e-8);
    }

    /// Check 3: d(KE)/dt = τ·v along a simulated run (central differences).
    #[test]
    fn power_balance(s0 in arb_state(), tau in arb_tau()) {
        let m = model();
        let mut d = Data::new(&m);
        let mut rk = Rk4::new(&m);
        // Central difference of KE: its error is h²·KE'''/6, so h is small
        // (light links under 10 N·m accelerate at ~100 rad/s²).
        let dt = 1e-5;
        let mut s = s0.clone();
        let mut ke = Vec::new();
        let mut power = Vec::new();
        for _ in 0..3 {
            forward_kinematics(&m, &mut d, s.q.as_slice(), s.v.as_slice());
            ke.push(kinetic_energy(&m, &d));
            power.push(tau.dot(&s.v));
            rk.step(&m, &mut s, tau.as_slice(), dt).unwrap();
        }
        let dke = (ke[2] - ke[0]) / (2.0 * dt);
        prop_assert!((dke - power[1]).abs() < 1e-6 * (1.0 + power[1].abs()), "dKE/dt {dke} vs power {}", power[1]);
    }

    /// Check 4: Euler-Lagrange residual d/dt(∂T/∂q̇) − ∂T/∂q − Q ≈ 0 in the
    /// paper's coordinates, T = ½ q̇ᵀ H_p(q) q̇, by finite differences.
    #[test]
    fn euler_lagrange_residual(s in arb_state(), tau in arb_tau()) {
        let m = model();
        let mut qp = vec![0.0; 14];
        let mut qdp = vec![0.0; 14];
        paper_from_state(s.q.as_slice(), s.v.as_slice(), &mut qp, &mut qdp);
        prop_assume!(qp[4].cos().abs() > 0.3);
        let mut d = Data::new(&m);
        let vd = aba(&m, &mut d, s.q.as_slice(), s.v.as_slice(), tau.as_slice()).unwrap().clone();
        let qdd = paper_acceleration(&m, &s, &vd, 1e-6);
        let mut pd = PaperDynamics::new(&m);
        let mut hp = |q: &[f64]| { pd.compute(&m, q, &qdp); pd.h.clone() };
        let qv = DVector::from_column_slice(&qp);
        let qdv = DVector::from_column_slice(&qdp);
        let eps = 1e-5;
        // d/dt (H_p q̇) along q(t) ≈ q + q̇ t + ½ q̈ t², q̇(t) ≈ q̇ + q̈ t.
        let at = |h: f64, hp: &mut dyn FnMut(&[f64]) -> DMatrix<f64>| {
            let q = &qv + &qdv * h + &qdd * (0.5 * h * h);
            let qd = &qdv + &qdd * h;
            hp(q.as_slice()) * qd
        };
        let ddt = (at(eps, &mut hp) - at(-eps, &mut hp)) / (2.0 * eps);
        let mut dtdq = DVector::zeros(14);
        for k in 0..14 {
            let mut qa = qv.clone(); qa[k] += eps;
            let mut qb = qv.clone(); qb[k] -= eps;
            let ta = 0.5 * qdv.dot(&(hp(qa.as_slice()) * &qdv));
            let tb = 0.5 * qdv.dot(&(hp(qb.as_slice()) * &qdv));
            dtdq[k] = (ta - tb) / (2.0 * eps);
        }
        let mut jq = DMatrix::zeros(14, 14);
        generalized_force_map(&qp, &mut jq);
        let q_gen = &jq * &tau;
        let r = ddt - dtdq - &q_gen;
        prop_assert!(r.amax() < 1e-4 * (1.0 + q_gen.amax()), "E-L residual {}", r.amax());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Point Jacobians: J v equals the point velocity, which equals the
    /// time derivative of the point position along the motion.
    #[test]
    fn point_jacobian_matches_velocity(s in arb_state()) {
        let m = model();
        let mut d = Data::new(&m);
        let mut j = DMatrix::zeros(6, 14);
        for (link, p) in dynamics::SFFR14_END_EFFECTORS {
            let bp = m.body_point(link, Vector3::from(p)).unwrap();
            forward_kinematics(&m, &mut d, s.q.as_slice(), s.v.as_slice());
            dynamics::point_jacobian(&m, &d, &bp, &mut j);
            let v = dynamics::point_velocity(&d, &bp);
            let jv = &j * &s.v;
            prop_assert!((Vector3::new(jv[0], jv[1], jv[2]) - v).norm() < 1e-12);
            let w_world = d.x_world[bp.body].rot * dynamics::spatial::ang(&d.v[bp.body]);
            prop_assert!((Vector3::new(jv[3], jv[4], jv[5]) - w_world).norm() < 1e-12);
            let mut qdot = vec![0.0; 15];
            dynamics::integrator::config_rate(s.q.as_slice(), s.v.as_slice(), &mut qdot);
            let eps = 1e-6;
            let mut pos = |h: f64| {
                let mut q = s.q.clone();
                for k in 0..15 { q[k] += h * qdot[k]; }
                dynamics::forward_kinematics_pose(&m, &mut d, q.as_slice());
                dynamics::point_position(&d, &bp)
            };
            let fd = (pos(eps) - pos(-eps)) / (2.0 * eps);
            prop_assert!((fd - v).norm() < 1e-7);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Point acceleration equals the derivative of the point velocity along
    /// the motion with the given generalized acceleration.
    #[test]
    fn point_acceleration_matches_finite_difference(s in arb_state(), tau in arb_tau()) {
        let m = model();
        let mut d = Data::new(&m);
        let (link, p) = dynamics::SFFR14_END_EFFECTORS[0];
        let bp = m.body_point(link, Vector3::from(p)).unwrap();
        let vd = aba(&m, &mut d, s.q.as_slice(), s.v.as_slice(), tau.as_slice()).unwrap().clone();
        forward_kinematics(&m, &mut d, s.q.as_slice(), s.v.as_slice());
        dynamics::body_accelerations(&m, &mut d, s.v.as_slice(), vd.as_slice());
        let acc = dynamics::point_acceleration(&d, &bp);
        let mut qdot = vec![0.0; 15];
        dynamics::integrator::config_rate(s.q.as_slice(), s.v.as_slice(), &mut qdot);
        let eps = 1e-6;
        let mut vel = |h: f64| {
            let mut q = s.q.clone();
            for k in 0..15 { q[k] += h * qdot[k]; }
            let v = &s.v + &vd * h;
            forward_kinematics(&m, &mut d, q.as_slice(), v.as_slice());
            dynamics::point_velocity(&d, &bp)
        };
        let fd = (vel(eps) - vel(-eps)) / (2.0 * eps);
        prop_assert!((fd - acc).norm() < 1e-6 * (1.0 + acc.norm()), "{fd} vs {acc}");
    }
}
