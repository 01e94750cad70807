//! Robots other than sffr14, flown from their URDF and mission file alone:
//! the stack sizes itself from the robot (docs/design/robot.md).

use crate::common::{instance, out_dir, sffr, spawn, wait_ok};
use serde_json::Value;
use std::time::Duration;

const DUAL_ARM12: &str = "robots/dual-arm12.toml";

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `sffr sim` of the 12-DOF robot with `sets`: its summary.
fn sim(name: &str, sets: &[&str]) -> Value {
    let dir = out_dir(name);
    let mut args = vec!["sim", "--config", DUAL_ARM12, "--no-timing", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = sffr().args(&args).output().unwrap();
    assert!(out.status.success(), "sffr sim {sets:?}: {}", String::from_utf8_lossy(&out.stderr));
    summary(&dir)
}

/// Twelve outputs, twelve actuators, every figure per output of that
/// length, and the mission a success: capture and sine, servo and on-off.
#[test]
fn a_twelve_dof_robot_flies_capture_and_sine_with_servos_and_thrusters() {
    for sets in [&[][..], &["mission.scenario=sine"], &["mission.base_actuators=onoff"], &["mission.estimator=model"]] {
        let s = sim("dual-arm12", sets);
        assert_eq!(s["success"], true, "{sets:?}: {s}");
        for key in ["tracking_rms", "energy_per_actuator_j", "sign_changes_u", "beyond_s_act_fraction"] {
            assert_eq!(s[key].as_array().map(Vec::len), Some(12), "{sets:?}: {key}");
        }
    }
}

/// The three processes (plant, flight, launcher) fly the 12-DOF robot to
/// the in-process run's figures, bit for bit.
#[test]
fn the_twelve_dof_robot_as_separate_processes_equals_its_lockstep_run() {
    let one = sim("dual-arm12-one", &["mission.duration_s=10"]);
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
