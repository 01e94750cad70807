//! Bad mission files: each case gives one line naming the file, the key or
//! the line, and exit code 2 — from every entry point that reads the file.

use std::process::Command;

fn sffr() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sffr"));
    // cargo test built every binary and holds the build lock: the
    // launcher must not rebuild its siblings under it.
    c.env_remove("CARGO");
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

const CASES: &[(&str, &str)] = &[
    ("[mission]\nscenery = \"capture\"\n", "bad.toml:2:1: unknown field `scenery`"),
    ("[mission]\nscenario = \"orbit\"\n", "bad.toml:2:12: unknown variant `orbit`"),
    ("[mission]\nseed = \"one\"\n", "bad.toml:2:8: invalid type: string \"one\", expected u64"),
    ("[flight]\nrate_hz = -250.0\n", "bad.toml: flight.rate_hz: must be a positive number, got -250"),
    ("[flight]\nrate_hz = 2000.0\n", "bad.toml: flight.rate_hz: 2000 Hz is above plant.rate_hz = 1000 Hz"),
    ("[flight]\nrate_hz = 300.0\n", "bad.toml: flight.rate_hz: plant.rate_hz / flight.rate_hz = 3.3333333333333335 must be a whole number"),
    ("[robot]\nurdf = \"robots/missing.urdf\"\n", "robot: cannot read robot file"),
    ("[robot]\nurdf = \"launch.toml\"\n", "robot: robot description does not parse"),
    ("[control]\nlambda = [1.0, 2.0]\n", "control.lambda: needs 14 entries (one per output of this 14-DOF robot), got 2"),
    ("[control]\neta0 = [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, -1.0]\n", "bad.toml: control.eta0: entry 14 must be > 0"),
    ("[control]\nd_diag = 1.5\n", "bad.toml: control.d_diag: must be < 1 for the sliding condition to have a solution, got 1.5"),
    ("[estimator.rpem]\norders = [2, 3, 1, 1, 1, 2]\n", "bad.toml: estimator.rpem.orders: nk = 2 is not supported"),
    ("[estimator.rpem]\nprominent = [[1, 99]]\n", "estimator.rpem.prominent: needs 14 input lists"),
    ("[actuators.onoff]\noff_fraction = 0.9\n", "bad.toml: actuators.onoff.off_fraction: must be in [0, on_fraction = 0.5], got 0.9"),
    ("[actuators]\njoint = { limit = 0.0, threshold = 0.0004, resolution = 0.0001 }\n", "bad.toml: actuators.joint.limit: must be a positive number, got 0"),
    ("[capture]\napproach_s = 50.0\n", "bad.toml: capture.approach_s: 50 s ends after capture.t_release_s = 40 s"),
    ("[runtime]\nmode = \"fast\"\n", "bad.toml:2:8: unknown variant `fast`"),
    ("[runtime]\nrig = \"tcp://1.2.3.4\"\n", "bad.toml: runtime.rig: 'tcp://1.2.3.4' is not udp://IP:PORT"),
    ("[mission]\ninstance = \"a/b\"\n", "bad.toml: mission.instance: 'a/b' must be non-empty ASCII letters"),
    ("[plant.sensors]\nposition_m = -1.0\n", "bad.toml: plant.sensors.position_m: must be ≥ 0, got -1"),
    ("[actuators.onoff]\ndelay_s = -0.001\n", "bad.toml: actuators.onoff.delay_s: must be ≥ 0, got -0.001"),
    ("[actuators.onoff]\nmin_off_s = -1.0\n", "bad.toml: actuators.onoff.min_off_s: must be ≥ 0, got -1"),
    ("[actuators.onoff]\namplitude = [5.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n", "bad.toml: actuators.onoff.amplitude: all six > 0 (a rating per base axis) or all 0 (derived), got [5.0, 0.0, 0.0, 0.0, 0.0, 0.0]"),
    ("[flight.pwpf]\nenabled = true\n", "bad.toml: flight.pwpf.enabled: the modulator drives on-off thrusters: needs mission.base_actuators = \"onoff\""),
    ("[mission]\nbase_actuators = \"onoff\"\n[flight.pwpf]\nenabled = true\n", "bad.toml: flight.pwpf.enabled: the modulator pulses at the rated thrust: needs actuators.onoff.amplitude (six values > 0) or actuators.onoff.cluster.thrust_n > 0"),
    ("[actuators.onoff.cluster]\nthrust_n = -1.0\n", "bad.toml: actuators.onoff.cluster.thrust_n: must be ≥ 0, got -1"),
    ("[actuators.onoff.cluster]\narm_m = 0.0\n", "bad.toml: actuators.onoff.cluster.arm_m: must be a positive number, got 0"),
    ("[actuators.onoff]\namplitude = [5.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n[actuators.onoff.cluster]\nthrust_n = 1.0\n", "bad.toml: actuators.onoff.amplitude: a thruster cluster (cluster.thrust_n = 1) sets the thrust; leave the per-axis rating at 0, got [5.0, 1.0, 1.0, 1.0, 1.0, 1.0]"),
    ("[flight.pwpf]\nu_off = 0.5\n", "bad.toml: flight.pwpf.u_off: must be in [0, u_on = 0.45), got 0.5"),
    ("[capture]\nsettle_s = nan\n", "bad.toml: capture.settle_s: must be a finite number, got NaN"),
    ("[actuators.onoff]\non_fraction = -inf\n", "bad.toml: actuators.onoff.on_fraction: must be a finite number, got -inf"),
    ("mission = 3\n", "bad.toml:1:11: invalid type: integer `3`, expected struct Mission"),
    ("[mission\n", "bad.toml:1:"),
];

#[test]
fn every_bad_mission_file_case_has_its_one_line_message_and_exit_2() {
    let dir = std::env::temp_dir().join(format!("sffr-badcfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Relative URDF paths resolve from the mission file's directory: keep
    // the file in the repository root for the URDF cases.
    for (i, (text, msg)) in CASES.iter().enumerate() {
        let in_root = text.contains("urdf");
        let path = if in_root {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("bad-{}.toml", std::process::id()))
        } else {
            dir.join("bad.toml")
        };
        std::fs::write(&path, text).unwrap();
        let out = sffr()
            .args(["sim", "--no-timing", "--out"])
            .arg(dir.join("o"))
            .arg("--config")
            .arg(&path)
            .output()
            .unwrap();
        if in_root {
            let _ = std::fs::remove_file(&path);
        }
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {i}: {text}\n{err}");
        assert!(err.contains(msg), "case {i}: {text}\nwanted: {msg}\ngot: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "case {i}: one line: {err}");
        assert!(!err.contains("panicked"), "case {i}");
    }
    let _ = std::fs::remove_dir_all(dir);
}
