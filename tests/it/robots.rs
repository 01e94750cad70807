//! Robots other than sffr14, flown from their URDF and mission file alone
//! (`robots/dual-arm12`, `robots/dual-arm20`):
//! the stack sizes itself from the robot (docs/design/robot.md).

use crate::common::{instance, out_dir, sffr, spawn, wait_ok};
use serde_json::Value;
use std::time::Duration;

const DUAL_ARM12: &str = "robots/dual-arm12.toml";
const DUAL_ARM20: &str = "robots/dual-arm20.toml";

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `sffr sim` of the robot of mission file `config` with `sets`: its summary.
fn sim(config: &str, name: &str, sets: &[&str]) -> Value {
    let dir = out_dir(name);
    let mut args = vec!["sim", "--config", config, "--no-timing", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = sffr().args(&args).output().unwrap();
    assert!(out.status.success(), "sffr sim {config} {sets:?}: {}", String::from_utf8_lossy(&out.stderr));
    summary(&dir)
}

/// As many outputs and actuators as the robot's DOF, every figure per
/// output of that length, and the mission a success: capture and sine,
/// servo and on-off, on 12 DOF (sffr14 without its antenna) and 20 (two
/// 7-joint arms).
#[test]
fn robots_of_twelve_and_twenty_dof_fly_capture_and_sine_with_servos_and_thrusters() {
    let cases: [(&str, usize, &[&str]); 7] = [
        (DUAL_ARM12, 12, &[]),
        (DUAL_ARM12, 12, &["mission.scenario=sine"]),
        (DUAL_ARM12, 12, &["mission.base_actuators=onoff"]),
        (DUAL_ARM12, 12, &["mission.estimator=model"]),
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
    }
}

/// The three processes (plant, flight, launcher) fly the 12-DOF robot to
/// the in-process run's figures, bit for bit.
#[test]
fn the_twelve_dof_robot_as_separate_processes_equals_its_lockstep_run() {
    let one = sim(DUAL_ARM12, "dual-arm12-one", &["mission.duration_s=10"]);
    let dir = out_dir("dual-arm12-launch");
    let inst = instance("dual-arm12");
    let args = [
        "launch",
        "--config",
        DUAL_ARM12,
        "--set",
        "mission.duration_s=10",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ];
    wait_ok(spawn(&args), Duration::from_secs(120), "launch");
    let three = summary(&dir);
    for key in ["energy_j", "cif", "tracking_rms", "ee_error_final_m", "diverged"] {
        assert_eq!(three[key], one[key], "{key}");
    }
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
