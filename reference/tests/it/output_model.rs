//! The flight side's output kinematics against finite differences of its
//! own outputs: `J_q̂ q̇` is the outputs' rate and `J̇_q̂ q̇` their
//! acceleration at `q̈ = 0`, after release, for sffr14's end-effector
//! positions and for an arm that flies its hand's attitude too
//! (`robots/arm13-pose.toml`, whose rows 10-12 are Euler angles).

use msgs::config::LaunchConfig;
use nalgebra::Vector3;
use proptest::prelude::*;
use reference::output_model::OutputModel;
use reference::outputs::wrap_angle;
use reference::{ArmOutputs, VecN};
use std::path::Path;

fn model(mission: Option<&str>) -> OutputModel {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let cfg = match mission {
        Some(m) => LaunchConfig::load(&root.join(m), &[]).unwrap(),
        None => LaunchConfig::default(),
    };
    let dir = match mission {
        Some(m) => root.join(m).parent().unwrap().to_path_buf(),
        None => root.clone(),
    };
    reference::robot::flight_model(&cfg, &dir).unwrap()
}

/// `(y(q + h q̇) − y(q − h q̇)) / 2h`, angles wrapped.
fn rate_by_difference(om: &mut OutputModel, qp: &VecN, qdp: &VecN, h: f64) -> VecN {
    let target = Vector3::zeros();
    let (a, b) = (qp + qdp * h, qp - qdp * h);
    let (ya, yb) = (
        om.outputs(a.as_slice(), ArmOutputs::EndEffectors, &target),
        om.outputs(b.as_slice(), ArmOutputs::EndEffectors, &target),
    );
    let mut d = ya - yb;
    for k in om.layout.angle_rows().collect::<Vec<_>>() {
        d[k] = wrap_angle(d[k]);
    }
    d / (2.0 * h)
}

fn check(om: &mut OutputModel, home: &[f64], dq: &[f64], rates: &[f64]) -> Result<(), TestCaseError> {
    let n = om.dof();
    let mut qp = VecN::zeros(n);
    for (j, h) in home.iter().enumerate() {
        qp[6 + j] = h + dq[j % dq.len()];
    }
    (3..6).for_each(|k| qp[k] = dq[k] * 0.5);
    let qdp = VecN::from_fn(n, |i| rates[i % rates.len()]);
    let (j, jdq) = om.output_jacobian(qp.as_slice(), qdp.as_slice(), ArmOutputs::EndEffectors);
    let by_diff = rate_by_difference(om, &qp, &qdp, 1e-6);
    let jq = &j * &qdp;
    for r in 0..n {
        prop_assert!(
            (jq[r] - by_diff[r]).abs() < 1e-6 * (1.0 + by_diff[r].abs()),
            "row {r}: J q̇ {} by difference {}",
            jq[r],
            by_diff[r]
        );
    }
    // J̇ q̇ = d/dt (J q̇) along q̇ at fixed q̇.
    let h = 1e-5;
    let (ja, jb) = (
        om.jacobian((qp + qdp * h).as_slice(), ArmOutputs::EndEffectors),
        om.jacobian((qp - qdp * h).as_slice(), ArmOutputs::EndEffectors),
    );
    let jd = (&ja * &qdp - &jb * &qdp) / (2.0 * h);
    for r in 0..n {
        prop_assert!(
            (jdq[r] - jd[r]).abs() < 1e-5 * (1.0 + jd[r].abs()),
            "row {r}: J̇ q̇ {} by difference {}",
            jdq[r],
            jd[r]
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn the_hands_attitude_rows_are_the_derivatives_of_its_euler_angles(
        dq in prop::collection::vec(-0.3f64..0.3, 7),
        rates in prop::collection::vec(-0.5f64..0.5, 13),
    ) {
        let mut om = model(Some("robots/arm13-pose.toml"));
        prop_assert_eq!(om.layout.ee_attitude_rows.clone(), vec![9, 10, 11]);
        check(&mut om, &[0.0, 1.0, 0.0, -2.0, 0.0, 0.0, 0.0], &dq, &rates)?;
    }

    #[test]
    fn sffr14s_end_effector_rows_are_the_derivatives_of_their_positions(
        dq in prop::collection::vec(-0.3f64..0.3, 8),
        rates in prop::collection::vec(-0.5f64..0.5, 14),
    ) {
        let mut om = model(None);
        check(&mut om, &LaunchConfig::default().robot.home_rad, &dq, &rates)?;
    }
}
