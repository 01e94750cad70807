//! Robots other than sffr14, flown from their URDF and mission file alone
//! (`robots/arm9`, `robots/dual-arm12`, `robots/arm13`, `robots/dual-arm20`):
//! the stack sizes itself from the robot (docs/design/robot.md).

use crate::common::{cmd, free_udp_url, instance, out_dir, sffr, spawn, wait_ok, wait_output, Cleanup};
use serde_json::Value;
use std::time::Duration;

const ARM9: &str = "robots/arm9.toml";
const DUAL_ARM12: &str = "robots/dual-arm12.toml";
const ARM13: &str = "robots/arm13.toml";
const DUAL_ARM20: &str = "robots/dual-arm20.toml";
const ARM13_POSE: &str = "robots/arm13-pose.toml";

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `sffr sim` of the robot of mission file `config` with `sets`: its summary.
fn sim(config: &str, name: &str, sets: &[&str]) -> Value {
    sim_in(config, &out_dir(name), sets)
}

/// As [`sim`], its output in `dir`.
fn sim_in(config: &str, dir: &std::path::Path, sets: &[&str]) -> Value {
    let mut args = vec!["sim", "--config", config, "--no-timing", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = sffr().args(&args).output().unwrap();
    assert!(out.status.success(), "sffr sim {config} {sets:?}: {}", String::from_utf8_lossy(&out.stderr));
    summary(dir)
}

/// As many outputs and actuators as the robot's DOF, every figure per
/// output of that length, one end-effector error per end-effector, and
/// the mission a success: capture and sine, servo and on-off, on 9 DOF
/// (one 3-joint arm), 12 (sffr14 without its antenna), 13 (one 7-joint
/// arm) and 20 (two 7-joint arms).
#[test]
fn robots_of_nine_to_twenty_dof_and_one_or_two_arms_fly_capture_and_sine_with_servos_and_thrusters() {
    let cases: [(&str, usize, &[&str]); 13] = [
        (ARM9, 9, &[]),
        (ARM9, 9, &["mission.scenario=sine"]),
        (ARM9, 9, &["mission.base_actuators=onoff"]),
        (DUAL_ARM12, 12, &[]),
        (DUAL_ARM12, 12, &["mission.scenario=sine"]),
        (DUAL_ARM12, 12, &["mission.base_actuators=onoff"]),
        (DUAL_ARM12, 12, &["mission.estimator=model"]),
        (ARM13, 13, &[]),
        (ARM13, 13, &["mission.scenario=sine"]),
        (ARM13, 13, &["mission.base_actuators=onoff"]),
        (DUAL_ARM20, 20, &[]),
        (DUAL_ARM20, 20, &["mission.scenario=sine"]),
        (DUAL_ARM20, 20, &["mission.base_actuators=onoff"]),
    ];
    for (config, dof, sets) in cases {
        let s = sim(config, "robot", sets);
        assert_eq!(s["success"], true, "{config} {sets:?}: {s}");
        for key in ["tracking_rms", "energy_per_actuator_j", "sign_changes_u", "beyond_s_act_fraction"] {
            assert_eq!(s[key].as_array().map(Vec::len), Some(dof), "{config} {sets:?}: {key}");
        }
        let arms = if config == ARM9 || config == ARM13 { 1 } else { 2 };
        let capture = !sets.contains(&"mission.scenario=sine");
        let ee = s["ee_error_final_m"].as_array().map(Vec::len);
        assert_eq!(ee, Some(if capture { arms } else { 0 }), "{config} {sets:?}: ee_error_final_m");
    }
}

/// Column `name` of `dir/timeseries.csv`, row by row.
fn column(dir: &std::path::Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let i = lines.next().unwrap().split(',').position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    lines.map(|l| l.split(',').nth(i).unwrap().parse().unwrap()).collect()
}

/// An arm with `pose = true` flies its hand's position and attitude
/// (outputs 7-9 and 10-12 after release): it keeps the attitude it had
/// at release, or turns to `target.grasp_attitudes_rad`, and ends within
/// `capture.success_tolerance_rad` of it on the truth (and in the flight's
/// outputs), capture with servos and thrusters, and sine.
#[test]
fn an_arm_with_pose_flies_its_hands_attitude_to_the_grasp() {
    let turn = "target.grasp_attitudes_rad=[[0.3, -0.7, 0.2]]";
    let cases: [&[&str]; 4] = [&[], &[turn], &[turn, "mission.base_actuators=onoff"], &["mission.scenario=sine"]];
    for sets in cases {
        let dir = out_dir("arm13-pose");
        let s = sim_in(ARM13_POSE, &dir, sets);
        assert_eq!(s["success"], true, "{sets:?}: {s}");
        assert_eq!(s["tracking_rms"].as_array().map(Vec::len), Some(13), "{sets:?}");
        if sets.contains(&"mission.scenario=sine") {
            assert!(s.get("ee_attitude_error_final_rad").is_none(), "{s}");
            continue;
        }
        let att = s["ee_attitude_error_final_rad"].as_array().unwrap();
        assert!(att.len() == 1 && att[0].as_f64().is_some_and(|a| a <= 0.01), "{sets:?}: the truth's {att:?}");
        let t = column(&dir, "time_s");
        let release = t.iter().position(|&x| x >= 40.0).unwrap();
        let mut turned = 0.0f64;
        for row in 10..=12 {
            let (y, want) = (column(&dir, &format!("y{row}")), column(&dir, &format!("y_des{row}")));
            let end = y.len() - 1;
            assert!((y[end] - want[end]).abs() < 1e-2, "{sets:?}: y{row} {} for {}", y[end], want[end]);
            turned = turned.max((want[end] - want[release]).abs());
        }
        let expected = if sets.contains(&turn) { 0.1..1.0 } else { 0.0..1e-12 };
        assert!(expected.contains(&turned), "{sets:?}: the hand turned {turned} rad after release");
    }
}

/// The three processes (plant, flight, launcher) fly a robot to the
/// in-process run's figures, bit for bit.
fn separate_processes_equal_the_lockstep_run(config: &str, name: &str, duration: &str) -> Value {
    let one = sim(config, &format!("{name}-one"), &[duration]);
    let dir = out_dir(&format!("{name}-launch"));
    let inst = instance(name);
    let args = ["launch", "--config", config, "--set", duration, "--instance", &inst, "--out", dir.to_str().unwrap()];
    wait_ok(spawn(&args), Duration::from_secs(120), "launch");
    let three = summary(&dir);
    for key in ["energy_j", "cif", "tracking_rms", "ee_error_final_m", "ee_attitude_error_final_rad", "diverged"] {
        assert_eq!(three[key], one[key], "{name}: {key}");
    }
    three
}

#[test]
fn the_twelve_dof_robot_as_separate_processes_equals_its_lockstep_run() {
    separate_processes_equal_the_lockstep_run(DUAL_ARM12, "dual-arm12", "mission.duration_s=10");
}

/// One end-effector over the bus, past release: the frames and the
/// plant's score carry one grasp error.
#[test]
fn the_one_arm_robot_as_separate_processes_equals_its_lockstep_run() {
    let s = separate_processes_equal_the_lockstep_run(ARM13, "arm13", "mission.duration_s=45");
    let ee = s["ee_error_final_m"].as_array().unwrap();
    assert!(ee.len() == 1 && ee[0].as_f64().is_some_and(f64::is_finite), "{s}");
}

/// A hand's attitude over the bus: the frames carry the end-effectors'
/// attitudes and rates, the plant scores the hand's on the truth.
#[test]
fn the_arm_with_pose_as_separate_processes_equals_its_lockstep_run() {
    let s = separate_processes_equal_the_lockstep_run(ARM13_POSE, "arm13-pose", "mission.duration_s=45");
    let att = s["ee_attitude_error_final_rad"].as_array().unwrap();
    assert!(att.len() == 1 && att[0].as_f64().is_some_and(f64::is_finite), "{s}");
}

/// A mission file whose per-output lists are another robot's is refused
/// at load, naming the key and both counts.
#[test]
fn lists_sized_for_another_robot_are_refused_naming_the_key_and_both_counts() {
    let out = sffr().args(["sim", "--config", DUAL_ARM12, "--set", "control.lambda=[1.0, 1.0]"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("control.lambda: needs 12 entries (one per output of this 12-DOF robot), got 2"), "{err}");
}

/// A URDF the stack cannot fly is refused at load, its link or joint
/// named, before any process starts: a joint type it does not support, a
/// moving link without mass, a closed chain (a link with two parents),
/// two inertial blocks on one link.
#[test]
fn urdfs_that_cannot_be_flown_are_refused_naming_the_link_or_joint() {
    let good = std::fs::read_to_string("robots/arm13.urdf").unwrap();
    let loop_joint = r#"<joint name="closing" type="revolute"><parent link="hand_1"/><child link="shoulder_1"/><axis xyz="0 0 1"/></joint></robot>"#;
    let second_inertial = r#"<link name="wrist_1"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#;
    let cases = [
        (good.replacen(r#"type="revolute""#, r#"type="prismatic""#, 1), "joint 'k1_shoulder_yaw' has type prismatic"),
        (good.replacen(r#"<mass value="5" />"#, r#"<mass value="0" />"#, 1), "link 'shoulder_1' has mass 0 kg"),
        (good.replace("</robot>", loop_joint), "link 'shoulder_1' has two parent joints"),
        (good.replace(r#"<link name="wrist_1">"#, second_inertial), "link 'wrist_1' has 2 <inertial> blocks"),
    ];
    let dir = out_dir("bad-urdf");
    std::fs::create_dir_all(&dir).unwrap();
    for (k, (urdf, want)) in cases.iter().enumerate() {
        assert_ne!(urdf, &good, "case {k} changed nothing");
        let path = dir.join(format!("bad{k}.urdf"));
        std::fs::write(&path, urdf).unwrap();
        let set = format!("robot.urdf={}", path.display());
        let out =
            sffr().args(["sim", "--config", ARM13, "--set", &set, "--out", dir.to_str().unwrap()]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "case {k}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "case {k}: want {want:?} in {err}");
    }
}

/// The one-arm robot's recording draws as that robot: its scene names one
/// end-effector and one grasp point and no antenna, and the report's
/// animation and stills are made from it.
#[test]
fn the_one_arm_robots_recording_draws_one_end_effector_and_no_antenna() {
    let dir = out_dir("arm13-scene");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap");
    let (f, d) = (file.to_str().unwrap(), dir.to_str().unwrap());
    let args = ["sim", "--config", ARM13, "--no-timing", "--set", "mission.duration_s=45", "--out", d, "--record", f];
    let out = sffr().args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rec = ground::Recording::open(&file).unwrap();
    let spec = ground::scene::SceneSpec::from_recording(&rec).unwrap().expect("a scene record");
    assert_eq!((spec.end_effectors.len(), spec.grasp_points_m.len(), spec.antenna_link.as_str()), (1, 1, ""));
    let rep = dir.join("report");
    let r =
        cmd(&["ground", "report", f, "--out", rep.to_str().unwrap(), "--animate", "--every", "500"]).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for still in ["animation.gif", "start.png", "end.png", "fig10_ee_error.png"] {
        assert!(rep.join(still).exists(), "{still}");
    }
}

/// Four of arm13's arms on its base, one on each side face (±x, ±y), each
/// upper-arm roll fixed: 6 + 4 × 6 = 30 DOF and four end-effectors with
/// `pose`, so the outputs stay square. Writes the URDF and its mission
/// file into `dir`; returns the mission file.
fn four_arm_robot(dir: &std::path::Path) -> std::path::PathBuf {
    let src = std::fs::read_to_string("robots/arm13.urdf").unwrap();
    let body = &src[src.find("<robot").unwrap()..src.rfind("</robot>").unwrap()];
    let (base, arm) = body.split_at(body.find("</link>").unwrap() + "</link>".len());
    let faces = [
        ("0.375 0 0", "0 0 0"),
        ("-0.375 0 0", "0 0 3.14159265"),
        ("0 0.375 0", "0 0 1.5707963"),
        ("0 -0.375 0", "0 0 -1.5707963"),
    ];
    let mut urdf = format!("<?xml version=\"1.0\"?>\n{base}");
    for (k, (xyz, rpy)) in (1..).zip(faces) {
        let roll = |kind: &str| format!(r#"<joint name="k{k}_upper_roll" type="{kind}">"#);
        let a = arm.replace("_1\"", &format!("_{k}\"")).replace("\"k1_", &format!("\"k{k}_"));
        let a = a.replace(&roll("revolute"), &roll("fixed"));
        urdf += &a.replacen(
            r#"<origin xyz="0.375 0 0" rpy="0 0 0" />"#,
            &format!(r#"<origin xyz="{xyz}" rpy="{rpy}" />"#),
            1,
        );
    }
    std::fs::write(dir.join("four-arm30.urdf"), urdf + "</robot>\n").unwrap();
    let joints = ["shoulder_yaw", "shoulder_pitch", "elbow_pitch", "fore_roll", "wrist_pitch", "wrist_yaw"];
    let arm = |k: usize| {
        let names: Vec<String> = joints.iter().map(|j| format!("\"k{k}_{j}\"")).collect();
        format!("{{ joints = [{}], end_effector = {}, pose = true }}", names.join(", "), k - 1)
    };
    let ee = |k: usize| format!(r#"{{ link = "hand_{k}", point_m = [0.1, 0.0, 0.0] }}"#);
    let each = |x: f64| format!("{:?}", vec![x; 30]);
    let mission = format!(
        r#"[robot]
urdf = "four-arm30.urdf"
home_rad = {home:?}
antenna_link = ""
end_effectors = [{ees}]
arms = [{arms}]
[robot.outputs]
sine = ["base.position", "base.attitude", "arm.0", "arm.1", "arm.2", "arm.3"]
capture = ["base.attitude", "base.target_offset", "arm.0", "arm.1", "arm.2", "arm.3"]
[target]
grasp_points_m = [[-0.15, 0.0, 0.0], [0.15, 0.0, 0.0], [0.0, -0.15, 0.0], [0.0, 0.15, 0.0]]
[estimator.rpem]
couplings = []
[control]
lambda = {one}
eta0 = {eta}
s_act = {s_act}
f_bound = {f}
[sine]
amplitude = {amp}
frequency_hz = {freq}
phase_rad = {zero}
[laws.ctc-pd]
omega = {one}
"#,
        home = [0.0, 1.0, -2.0, 0.0, 0.0, 0.0].repeat(4),
        ees = (1..=4).map(ee).collect::<Vec<_>>().join(", "),
        arms = (1..=4).map(arm).collect::<Vec<_>>().join(", "),
        one = each(1.0),
        eta = each(0.05),
        s_act = each(0.02),
        f = each(1e-4),
        amp = each(0.02),
        freq = each(0.05),
        zero = each(0.0),
    );
    let path = dir.join("four-arm30.toml");
    std::fs::write(&path, mission).unwrap();
    path
}

/// A robot whose frames outgrow a HIL datagram flies on board (shared
/// memory has no such limit) and is refused, with its sizes and bytes, by
/// each process that would put its frames on the wire: the bridge, the rig
/// emulator, and `launch` with the HIL plant.
#[test]
fn a_robot_too_large_for_a_hil_datagram_flies_on_board_and_is_refused_over_hil() {
    let _cleanup = Cleanup;
    let dir = out_dir("four-arm30");
    std::fs::create_dir_all(&dir).unwrap();
    let mission = four_arm_robot(&dir);
    let config = mission.to_str().unwrap();
    let sine = ["mission.scenario=sine", "mission.duration_s=2"];
    assert_eq!(sim_in(config, &dir, &sine)["success"], true);
    let want = "a 30-DOF robot of 4 end-effectors sends frames of up to 1578 bytes, over HIL's 1472-byte datagram";
    let url = free_udp_url();
    let (inst, out) = (instance("four-arm30"), dir.to_str().unwrap());
    let rig_set = format!("runtime.rig={url}");
    let runs: [Vec<&str>; 3] = [
        vec!["plant", "hil", "--rig", &url, "--instance", &inst],
        vec!["plant", "rig-emulator", "--listen", &url, "--idle-timeout-s", "5"],
        vec!["launch", "--set", "runtime.plant=hil", "--set", &rig_set, "--instance", &inst, "--out", out],
    ];
    for args in runs {
        let mut all = args.clone();
        all.extend(["--config", config, "--set", sine[0], "--set", sine[1]]);
        let run = wait_output(spawn(&all), Duration::from_secs(60));
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success() && err.contains(want), "{args:?}: {err}");
    }
}
