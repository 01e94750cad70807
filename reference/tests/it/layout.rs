//! The output list of the mission file resolved against the robot: sffr14's
//! default is the layout the code had by hand (rows, prominent inputs), and
//! a list that does not fit the robot is refused with its key named.

use dynamics::Model;
use msgs::config::{LaunchConfig, OutputName, Scenario};
use reference::robot::output_model;
use reference::Layout;

fn layout(scenario: Scenario) -> Layout {
    let mut cfg = LaunchConfig::default();
    cfg.mission.scenario = scenario;
    Layout::new(&cfg, &Model::sffr14()).unwrap()
}

fn refused(cfg: &LaunchConfig) -> String {
    match output_model(cfg, Model::sffr14()) {
        Ok(_) => panic!("accepted {:?}", cfg.robot.outputs),
        Err(e) => e.to_string(),
    }
}

#[test]
fn sffr14s_default_capture_layout_is_spec_4_1() {
    let l = layout(Scenario::Capture);
    assert_eq!(l.dof, 14);
    assert_eq!(l.attitude, Some(0..3));
    assert_eq!(l.target_offset, Some(3..6));
    assert_eq!(l.arm_rows, (6..12).collect::<Vec<_>>());
    assert_eq!(l.antenna.unwrap().joints, [(12, 6), (13, 7)]);
    assert_eq!(l.row_name(7), "arm.0[1]");
    assert_eq!(l.row_name(13), "joint.j8_dish_elevation");
    assert_eq!(l.coordinate(4), None, "C0 − target is not a coordinate");
}

#[test]
fn sffr14s_default_sine_outputs_are_the_coordinates_in_order() {
    let l = layout(Scenario::Sine);
    assert_eq!(l.attitude, Some(3..6));
    assert_eq!(l.target_offset, None);
    assert_eq!((0..14).map(|r| l.coordinate(r)).collect::<Vec<_>>(), (0..14).map(Some).collect::<Vec<_>>());
}

/// The table the code held as literals before the layout was data.
fn literal_prominent(scenario: Scenario) -> Vec<Vec<usize>> {
    let (first, second) = match scenario {
        Scenario::Sine => (vec![0, 1, 2], vec![3, 4, 5]),
        Scenario::Capture => (vec![3, 4, 5], vec![0, 1, 2]),
    };
    let mut p = vec![first.clone(), first.clone(), first, second.clone(), second.clone(), second];
    p.extend(std::iter::repeat_n(vec![6, 7, 8], 3));
    p.extend(std::iter::repeat_n(vec![9, 10, 11], 3));
    p.extend(std::iter::repeat_n(vec![12, 13], 2));
    for (i, j) in [(1, 6), (4, 11), (7, 13)] {
        p[i].push(j);
    }
    p
}

#[test]
fn default_prominent_inputs_are_the_papers_table() {
    let rpem = LaunchConfig::default().estimator.rpem;
    for scenario in [Scenario::Sine, Scenario::Capture] {
        assert_eq!(layout(scenario).prominent_inputs(&rpem), literal_prominent(scenario), "{scenario:?}");
    }
}

#[test]
fn a_list_short_of_the_robots_dof_is_refused_with_both_counts() {
    let mut cfg = LaunchConfig::default();
    cfg.robot.outputs.capture.pop();
    assert_eq!(refused(&cfg), "robot.outputs.capture: 13 outputs for a 14-DOF robot (sffr14)");
}

#[test]
fn a_joint_named_twice_or_unknown_is_refused() {
    let mut cfg = LaunchConfig::default();
    cfg.robot.outputs.capture[5] = OutputName::Joint("j3_fore1_pitch".into());
    assert_eq!(refused(&cfg), "robot.outputs.capture: joint 'j3_fore1_pitch' is an output twice");
    cfg.robot.outputs.capture[5] = OutputName::Joint("j9_wrist".into());
    assert_eq!(refused(&cfg), "robot.outputs.capture: no joint 'j9_wrist' in the robot");
    let mut cfg = LaunchConfig::default();
    cfg.robot.arms[1].joints[0] = "j4_shoulder".into();
    assert_eq!(refused(&cfg), "robot.arms[1]: no joint 'j4_shoulder' in the robot");
}

#[test]
fn an_antenna_whose_joints_are_not_outputs_is_refused() {
    let mut cfg = LaunchConfig::default();
    cfg.robot.antenna_link = "fore_1".into();
    assert_eq!(
        refused(&cfg),
        "robot.antenna_link: 'fore_1' is pointed by joint 'j2_upper1_pitch', which robot.outputs.capture does not list"
    );
}

#[test]
fn a_stretched_arm_is_singular_at_home_along_its_reach() {
    let mut cfg = LaunchConfig::default();
    cfg.robot.home_rad[..3].copy_from_slice(&[0.0, 0.0, 0.0]);
    let e = refused(&cfg);
    assert!(e.starts_with("robot.outputs.capture: singular at home after release along "), "{e}");
    assert!(e.contains("arm.0["), "the stretched arm is named: {e}");
    // Its joints alone are not singular: the sine flies them.
    cfg.mission.scenario = Scenario::Sine;
    assert!(output_model(&cfg, Model::sffr14()).is_ok());
}

/// The ground's names, units and fig. 5 panels for sffr14 are the ones it
/// had by hand (so the reports' figures do not move).
#[test]
fn sffr14s_labels_and_panels_are_the_ones_the_ground_drew() {
    let capture = layout(Scenario::Capture).labels();
    let want: Vec<&str> = vec![
        "roll", "pitch", "yaw", "C0 x", "C0 y", "C0 z", "EE1 x", "EE1 y", "EE1 z", "EE2 x", "EE2 y", "EE2 z", "ant az",
        "ant el",
    ];
    assert_eq!(capture.names, want);
    let units: Vec<&str> = (0..14).map(|i| if (3..12).contains(&i) { "m" } else { "rad" }).collect();
    assert_eq!(capture.units, units);
    let panels = |v: &[(usize, usize, &str)]| v.iter().map(|&(a, b, t)| (a, b, t.to_string())).collect::<Vec<_>>();
    assert_eq!(
        capture.panels,
        panels(&[
            (0, 3, "base attitude (rad)"),
            (3, 6, "C0 relative to target (m)"),
            (6, 12, "end-effector positions (m)"),
            (12, 14, "antenna angles (rad)"),
        ])
    );
    // The scene's desired end-effectors: the rows the scene read as 6..9 and 9..12.
    assert_eq!(capture.end_effector_rows, [6, 9]);
    let sine = layout(Scenario::Sine).labels();
    assert!(sine.end_effector_rows.is_empty());
    let want: Vec<&str> =
        vec!["C0 x", "C0 y", "C0 z", "roll", "pitch", "yaw", "θ1", "θ2", "θ3", "θ4", "θ5", "θ6", "θ7", "θ8"];
    assert_eq!(sine.names, want);
    assert_eq!(sine.units[..3], ["m", "m", "m"]);
    assert!(sine.units[3..].iter().all(|u| u == "rad"));
    assert_eq!(
        sine.panels,
        panels(&[
            (0, 3, "base position (m)"),
            (3, 6, "base attitude (rad)"),
            (6, 10, "joints 1-4 (rad)"),
            (10, 14, "joints 5-8 (rad)"),
        ])
    );
}
