//! The plan: analytic derivatives agree with finite differences, phases join
//! continuously in position, rate and acceleration, and the inverse
//! kinematics reproduces the planned outputs.

use dynamics::Model;
use msgs::config::LaunchConfig;
use nalgebra::Vector3;
use reference::nominal::{inverse_kinematics, IkScratch};
use reference::output_model::OutputModel;
use reference::plan::{InitialState, Plan};
use reference::types::N_BASE;
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
/// sffr14's joints.
const N_JOINTS: usize = 8;
use reference::{ArmOutputs, VecN};

fn capture_plan() -> (LaunchConfig, Plan, OutputModel) {
    let cfg = LaunchConfig::default();
    let mut om = reference::robot::output_model(&cfg, Model::sffr14()).unwrap();
    let layout = om.layout.clone();
    let init = InitialState {
        base_position_m: Vector3::zeros(),
        base_quat_xyzw: [0.0, 0.0, 0.0, 1.0],
        target_rel_m: Vector3::from(cfg.target.position_m),
        target_velocity_mps: Vector3::from(cfg.target.velocity_mps),
    };
    let plan = Plan::new(&cfg, &layout, &init, |c, e, j| om.ee_poses(c, e, j));
    (cfg, plan, om)
}

#[test]
fn derivatives_are_consistent_with_the_plan() {
    let (_, plan, _) = capture_plan();
    let h = 1e-5;
    for i in 1..800 {
        let t = i as f64 * 0.1 + 0.0123;
        if (t - 40.0).abs() < 2.0 * h {
            continue; // the arm outputs change meaning at release
        }
        let d = plan.desired(t);
        let (a, b) = (plan.desired(t - h), plan.desired(t + h));
        let fd1 = (b.q - a.q) / (2.0 * h);
        let fd2 = (b.qd - a.qd) / (2.0 * h);
        assert!((fd1 - d.qd).amax() < 1e-6, "rate at t = {t}: {}", (fd1 - d.qd).amax());
        assert!((fd2 - d.qdd).amax() < 1e-6, "acceleration at t = {t}: {}", (fd2 - d.qdd).amax());
    }
}

#[test]
fn phases_join_continuously() {
    let (cfg, plan, mut om) = capture_plan();
    let c = &cfg.capture;
    let eps = 1e-9;
    // Blend ends: position, rate, acceleration continuous.
    for t in [c.approach_s, c.antenna_blend_s, c.t_release_s + c.reach_s] {
        let (a, b) = (plan.desired(t - eps), plan.desired(t + eps));
        assert!((a.q - b.q).amax() < 1e-8 && (a.qd - b.qd).amax() < 1e-8 && (a.qdd - b.qdd).amax() < 1e-6, "at {t}");
    }
    // At release the arm outputs switch from joints to end-effector
    // positions: the planned end-effector position then is the forward
    // kinematics of the planned pose at release, and its rate the target's.
    let Plan::Capture(p) = &plan else { unreachable!() };
    let after = plan.desired(c.t_release_s);
    let before = plan.desired(c.t_release_s - 1e-6);
    let ee = om.ee_positions(&(p.target(c.t_release_s) + p.rel_goal), &p.euler_goal, &p.home);
    for arm in 0..2 {
        for k in 0..3 {
            assert!((after.q[6 + 3 * arm + k] - ee[arm][k]).abs() < 1e-12);
            assert!((after.qd[6 + 3 * arm + k] - p.target_velocity[k]).abs() < 1e-12);
            assert_eq!(after.qdd[6 + 3 * arm + k], 0.0);
        }
    }
    for k in 6..12 {
        assert_eq!(before.qd[k], 0.0);
        assert_eq!(before.q[k], cfg.robot.home_rad[k - 6]);
    }
    // At the end the end-effectors are on their grasp points.
    let end = plan.desired(80.0);
    for arm in 0..2 {
        let g = p.grasp_point(arm, 80.0);
        for k in 0..3 {
            assert!((end.q[6 + 3 * arm + k] - g[k]).abs() < 1e-12);
        }
    }
    assert_eq!(plan.arm_outputs(c.t_release_s - 1e-6), ArmOutputs::Joints);
    assert_eq!(plan.arm_outputs(c.t_release_s), ArmOutputs::EndEffectors);
}

#[test]
fn inverse_kinematics_reproduces_the_planned_outputs() {
    let (cfg, plan, mut om) = capture_plan();
    let mut qp = reference::VecN::zeros(N);
    qp[N_BASE..N].copy_from_slice(&cfg.robot.home_rad);
    let mut ik = IkScratch::new(N);
    let Plan::Capture(p) = &plan else { unreachable!() };
    for i in 0..=80 {
        let t = i as f64;
        let d = plan.desired(t);
        let res = inverse_kinematics(&mut om, &plan, t, &d.q, &mut qp, &mut ik);
        assert!(res < 1e-10, "IK residual {res} at t = {t}");
        let y = om.outputs(&qp, plan.arm_outputs(t), &p.target(t));
        assert!((y - d.q).amax() < 1e-10);
    }
    // Once blended in, the dish z axis — from the robot's own kinematics
    // at the configuration that realises the plan — points along the
    // mission's inertial direction.
    let model = Model::sffr14();
    let dish =
        vec![model.body_point("dish", Vector3::zeros()).unwrap(), model.body_point("dish", Vector3::z()).unwrap()];
    let layout = om.layout.clone();
    let mut axis_model = OutputModel::new(model, dish, layout);
    let want = Vector3::from(cfg.target.antenna_direction).normalize();
    for t in [cfg.capture.antenna_blend_s, 30.0, 50.0, 80.0] {
        let d = plan.desired(t);
        assert!(inverse_kinematics(&mut om, &plan, t, &d.q, &mut qp, &mut ik) < 1e-10);
        let mut joints = [0.0; N_JOINTS];
        joints.copy_from_slice(&qp[N_BASE..N]);
        let p =
            axis_model.ee_positions(&Vector3::new(qp[0], qp[1], qp[2]), &Vector3::new(qp[3], qp[4], qp[5]), &joints);
        let err = (p[1] - p[0]).normalize().dot(&want).clamp(-1.0, 1.0).acos();
        assert!(err < 1e-6, "antenna {err:e} rad off its direction at t = {t}");
    }
    // Before the blend starts it is at home, not pointing.
    let d0 = plan.desired(0.0);
    assert_eq!(d0.q[12], cfg.robot.home_rad[6]);
    let _ = VecN::zeros(N);
}
