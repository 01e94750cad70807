//! `sffr sim` and `sffr compare` end to end, as a user runs them.

use std::path::PathBuf;
use std::process::Command;

fn sffr() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sffr"));
    // cargo test built every binary and holds the build lock: the
    // launcher must not rebuild its siblings under it.
    c.env_remove("CARGO");
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sffr-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn short_capture_run_writes_summary_and_timeseries_deterministically() {
    let run = |dir: &PathBuf| {
        let out = sffr()
            .args(["sim", "--config", "launch.toml", "--set", "mission.duration_s=3", "--no-timing", "--out"])
            .arg(dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        std::fs::read_to_string(dir.join("summary.json")).unwrap()
    };
    let (a, b) = (out_dir("det-a"), out_dir("det-b"));
    let first = run(&a);
    let second = run(&b);
    assert_eq!(first, second, "same seed, byte-identical summary");
    // 3 s end before the reach: its end-effector errors are NaN, null in JSON, and read back.
    let s: msgs::summary::Summary = serde_json::from_str(&first).expect("the summary reads back as its type");
    assert!(!s.ee_error_final_m.is_empty() && s.ee_error_final_m.iter().all(|e| e.is_nan()), "{s:?}");
    let v: serde_json::Value = serde_json::from_str(&first).unwrap();
    for key in [
        "scenario",
        "controller",
        "estimator",
        "base_actuators",
        "duration_s",
        "energy_j",
        "nominal_energy_j",
        "cif",
        "tracking_rms",
        "tracking_max",
        "ee_error_final_m",
        "ee_error_max_after_settle_m",
        "total_variation",
        "sign_changes_u",
        "onoff_switches",
        "thruster_impulse_ns",
        "estimator_error",
        "control_step_us",
        "diverged",
        "success",
    ] {
        assert!(v.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(v["scenario"], "capture");
    assert_eq!(v["controller"], "rsmc");
    assert!((v["duration_s"].as_f64().unwrap() - 3.0).abs() < 1e-9);
    assert_eq!(v["tracking_rms"].as_array().unwrap().len(), 14);
    assert_eq!(v["diverged"], false);
    assert!(v["energy_j"].as_f64().unwrap() > 0.0);
    // Table-1 sub-systems are among the reported estimator errors.
    let ee = v["estimator_error"].as_array().unwrap();
    for (i, j) in [(2, 7), (5, 12), (8, 14)] {
        assert!(ee.iter().any(|e| e["output"] == i && e["input"] == j), "({i},{j}) missing");
    }
    let ts = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    assert!(ts.starts_with("time_s,y1,"));
    assert!(ts.lines().count() > 100);
    // A different seed changes the flight model's mass error, and so the run.
    let c = out_dir("det-c");
    let out = sffr()
        .args(["sim", "--set", "mission.duration_s=3", "--set", "mission.seed=2", "--no-timing", "--out"])
        .arg(&c)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_ne!(std::fs::read_to_string(c.join("summary.json")).unwrap(), first);
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn compare_writes_tables_for_all_cases() {
    let dir = out_dir("compare");
    let out =
        sffr().args(["compare", "--baselines", "--set", "mission.duration_s=2", "--out"]).arg(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(dir.join("compare.md")).unwrap();
    assert!(md.contains("Table 2") && md.contains("Table 1"));
    assert!(
        md.contains("| capture/onoff | ST-SMC |")
            && md.contains("| sine | CTC-PD |")
            && md.contains("| capture/servo | BL-SMC |"),
        "{md}"
    );
    // The report's figures for each case, all five controllers in them.
    for f in ["capture_servo_fig06_sliding.png", "capture_onoff_fig16_onoff_base.png", "sine_fig13_energy.png"] {
        assert!(dir.join(f).metadata().unwrap().len() > 1000, "{f}");
        assert!(md.contains(f), "{f} not in compare.md");
    }
    assert!(md.contains("capture/onoff") && md.contains("sine"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    for c in cases {
        assert_eq!(c["csmc"]["controller"], "csmc");
        assert_eq!(c["rsmc"]["controller"], "rsmc");
        let b: Vec<&str> =
            c["baselines"].as_array().unwrap().iter().map(|s| s["controller"].as_str().unwrap()).collect();
        assert_eq!(b, ["bl-smc", "st-smc", "ctc-pd"]);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_mission_file_is_a_clear_error_with_exit_2() {
    let dir = out_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        ("[mission]\nscenario = \"orbit\"\n", "bad.toml:2:"),
        ("[mission]\ncontroler = \"rsmc\"\n", "unknown field `controler`"),
        ("[flight]\nrate_hz = -5.0\n", "flight.rate_hz: must be a positive number"),
        ("[control]\nlambda = [1.0]\n", "control.lambda: needs 14 entries"),
    ];
    for (text, msg) in cases {
        let p = dir.join("bad.toml");
        std::fs::write(&p, text).unwrap();
        let out = sffr().args(["sim", "--config"]).arg(&p).arg("--out").arg(dir.join("o")).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(msg), "{text}: {err}");
        assert!(!err.contains("panicked"));
    }
    let out = sffr().args(["sim", "--set", "nokey"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_small_sweep_runs_end_to_end_and_repeats_exactly() {
    let dirs = [out_dir("sweep-a"), out_dir("sweep-b")];
    for d in &dirs {
        let out = sffr()
            .args([
                "sweep",
                "--runs",
                "4",
                "--controllers",
                "rsmc,bl-smc,st-smc,ctc-pd,csmc",
                "--out",
                d.to_str().unwrap(),
            ])
            .args(["--set", "mission.duration_s=2"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let a = std::fs::read_to_string(dirs[0].join("sweep.json")).unwrap();
    let b = std::fs::read_to_string(dirs[1].join("sweep.json")).unwrap();
    assert_eq!(a, b, "same seeds, same sweep.json");
    let v: serde_json::Value = serde_json::from_str(&a).unwrap();
    assert_eq!(v["outcomes"].as_array().unwrap().len(), 20);
    assert_eq!(v["aggregates"].as_array().unwrap().len(), 5);
    // Every run differs from the others in its draw.
    let d = v["draws"].as_array().unwrap();
    assert_ne!(d[0]["overrides"], d[1]["overrides"]);
    for f in ["sweep.md", "sweep_cif.png", "sweep_ee_error.png", "sweep_energy.png"] {
        assert!(dirs[0].join(f).metadata().unwrap().len() > 100, "{f}");
    }
    // Sharded: three shards of the same campaign (run r in shard r mod 3),
    // merged in any order, give the same bytes as the whole run.
    let shards: Vec<_> = (0..3).map(|k| out_dir(&format!("sweep-shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        let out = sffr()
            .args([
                "sweep",
                "--runs",
                "4",
                "--controllers",
                "rsmc,bl-smc,st-smc,ctc-pd,csmc",
                "--shard",
                &format!("{k}/3"),
                "--out",
                d.to_str().unwrap(),
            ])
            .args(["--set", "mission.duration_s=2"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let merged = out_dir("sweep-merged");
    let merge = |dirs: &[&std::path::PathBuf]| {
        sffr()
            .args(["sweep", "merge", "--out", merged.to_str().unwrap()])
            .args(dirs.iter().map(|d| d.as_os_str()))
            .output()
            .unwrap()
    };
    let out = merge(&[&shards[2], &shards[0], &shards[1]]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(merged.join("sweep.json")).unwrap(),
        a,
        "merged shards = the whole campaign's sweep.json"
    );
    assert_eq!(
        std::fs::read_to_string(merged.join("sweep.md")).unwrap(),
        std::fs::read_to_string(dirs[0].join("sweep.md")).unwrap()
    );
    for (dirs, why) in [
        (vec![&shards[0], &shards[1]], "shard 2/3 is missing"),
        (vec![&shards[0], &shards[1], &shards[1], &shards[2]], "shard 1/3 given twice"),
    ] {
        let out = merge(&dirs);
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains(why), "{}", String::from_utf8_lossy(&out.stderr));
    }
    // A bad controller name is bad input.
    let out = sffr().args(["sweep", "--runs", "1", "--controllers", "pid"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown controller 'pid'"));
}

/// The GNU-parallel recipe of docs/guide/campaigns.md for a sharded campaign, run as
/// written (two local shards, `parallel -j2 sffr sweep … --shard {}/2`),
/// then `sffr sweep merge`: the same `sweep.json` and `sweep.md` bytes as
/// the campaign in one run. Without GNU parallel the test says so and
/// passes, unless SFFR_REQUIRE_GNU_PARALLEL=1 (CI installs it and sets it).
#[test]
fn the_gnu_parallel_recipe_gives_the_campaign_of_one_run() {
    let required = std::env::var("SFFR_REQUIRE_GNU_PARALLEL").is_ok_and(|v| v == "1");
    let found = Command::new("parallel")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).contains("GNU parallel"));
    if !found {
        assert!(!required, "SFFR_REQUIRE_GNU_PARALLEL=1 but GNU parallel is not on PATH");
        eprintln!("skipped: GNU parallel is not installed (Debian: apt-get install parallel)");
        return;
    }
    let campaign = ["--runs", "4", "--controllers", "rsmc,csmc", "--set", "mission.duration_s=2"];
    let whole = out_dir("par-whole");
    let out = sffr().arg("sweep").args(campaign).arg("--out").arg(&whole).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let root = out_dir("par-shards");
    std::fs::create_dir_all(&root).unwrap();
    let out = Command::new("parallel")
        .args(["--will-cite", "--halt", "now,fail=1", "-j2", env!("CARGO_BIN_EXE_sffr"), "sweep"])
        .args(campaign)
        .args(["--shard", "{}/2", "--out"])
        .arg(root.join("shard{}"))
        .args([":::", "0", "1"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("CARGO")
        .output()
        .unwrap();
    assert!(out.status.success(), "parallel: {}", String::from_utf8_lossy(&out.stderr));
    let merged = out_dir("par-merged");
    let out = sffr()
        .args(["sweep", "merge"])
        .arg(root.join("shard0"))
        .arg(root.join("shard1"))
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["sweep.json", "sweep.md"] {
        assert_eq!(
            std::fs::read_to_string(merged.join(f)).unwrap(),
            std::fs::read_to_string(whole.join(f)).unwrap(),
            "{f}: two shards under GNU parallel, merged, against one run"
        );
    }
    for d in [whole, root, merged] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `[flight.pwpf]` on a rated on-off base: every base command the
/// controller sends is 0 or ± the axis's rated thrust, the pulses come
/// and go, and the capture succeeds (`sffr sim`); without the modulator
/// the same mission's commands are the law's continuous ones.
#[test]
fn the_pwpf_modulator_sends_whole_pulses_of_the_rated_thrust() {
    const RATED: [f64; 6] = [5.4, 0.8, 0.6, 0.08, 0.22, 0.38];
    let sets = |pwpf: bool| {
        vec![
            "mission.base_actuators=onoff".to_string(),
            "actuators.onoff.amplitude=[5.4,0.8,0.6,0.08,0.22,0.38]".into(),
            format!("flight.pwpf.enabled={pwpf}"),
        ]
    };
    // The controller's own commands, period by period (the flight's side
    // of the link; the timeseries has the valves' outputs, pulses either way).
    let commands = |pwpf: bool| -> Vec<[f64; 6]> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let cfg = msgs::LaunchConfig::load(&root.join("launch.toml"), &sets(pwpf)).unwrap();
        let mut l = sffr::sim::Lockstep::new(&cfg, root).unwrap();
        (0..5000)
            .map(|_| {
                let u = l.control();
                l.advance(&u).unwrap();
                std::array::from_fn(|k| u[k])
            })
            .collect()
    };
    let u = commands(true);
    for row in &u {
        for (k, x) in row.iter().enumerate() {
            assert!(*x == 0.0 || x.abs() == RATED[k], "axis {k}: command {x}, not 0 or ±{}", RATED[k]);
        }
    }
    let pulses = u.windows(2).filter(|w| w[0][0] == 0.0 && w[1][0] != 0.0).count();
    assert!(pulses > 10, "{pulses} pulses on the x thruster in 20 s");
    let raw = commands(false);
    assert!(
        raw.iter().any(|r| r[0] != 0.0 && r[0].abs() != RATED[0]),
        "without the modulator the commands are continuous"
    );
    let dir = out_dir("pwpf");
    let out = sffr()
        .args(["sim", "--no-timing", "--out"])
        .arg(&dir)
        .args(sets(true).iter().flat_map(|s| ["--set".to_string(), s.clone()]))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["success"], true, "{v}");
}

/// A twelve-thruster cluster flies the capture: every tick the base gets
/// exactly what open thrusters of the rating make where they sit (per
/// axis pair, F(l₊ + l₋) along the axis and −dF(l₊ − l₋) about its moment
/// axis, each l in {−1, 0, 1}), and the fuel figure counts every firing,
/// the couples that make moments included, so it exceeds the net impulse.
#[test]
fn the_thruster_cluster_flies_the_capture_and_counts_every_firing() {
    const F: f64 = 1.0;
    const D: f64 = 0.3;
    let sets = [
        "mission.base_actuators=onoff".to_string(),
        format!("actuators.onoff.cluster.thrust_n={F}"),
        format!("actuators.onoff.cluster.arm_m={D}"),
    ];
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = msgs::LaunchConfig::load(&root.join("launch.toml"), &sets).unwrap();
    let mut l = sffr::sim::Lockstep::new(&cfg, root).unwrap();
    let whole = |x: f64| (x - x.round()).abs() < 1e-9 && x.round().abs() <= 1.0;
    let mut firing = 0;
    for _ in 0..5000 {
        let u = l.control();
        l.advance(&u).unwrap();
        let a = &l.plant.truth.applied;
        for i in 0..3 {
            let (f, m) = (a[i] / F, a[3 + (i + 2) % 3] / (D * F));
            assert!(
                whole((f - m) / 2.0) && whole((f + m) / 2.0),
                "axis {i}: force {} N, moment {} N·m are no valve pattern",
                a[i],
                a[3 + (i + 2) % 3]
            );
        }
        firing += a.rows(0, 6).iter().any(|&x| x != 0.0) as usize;
    }
    assert!(firing > 100, "the thrusters fired in {firing} of 5000 periods");
    let (fuel, net) = (l.plant.truth.thruster_impulse_ns(), l.plant.truth.energy.thruster_impulse_ns());
    assert!(fuel > 1.05 * net && net > 0.0, "propellant {fuel} N·s against the net impulse {net} N·s");
    let dir = out_dir("cluster");
    let out = sffr()
        .args(["sim", "--no-timing", "--out"])
        .arg(&dir)
        .args(sets.iter().flat_map(|s| ["--set".to_string(), s.clone()]))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["success"], true, "{v}");
    assert_eq!(
        v["onoff_amplitude"],
        serde_json::json!([2.0 * F, 2.0 * F, 2.0 * F, 2.0 * D * F, 2.0 * D * F, 2.0 * D * F])
    );
    let (imp, nom) = (v["thruster_impulse_ns"].as_f64().unwrap(), v["nominal_impulse_ns"].as_f64().unwrap());
    assert!(imp > nom && nom > 0.0, "propellant {imp} N·s, its nominal {nom} N·s");
}

/// The example law of docs/design/adding-a-law.md, flown as a user would after
/// adding it: `sffr sim` with it, and `sffr compare --also` beside RSMC/CSMC.
#[test]
fn the_example_law_flies_through_sim_and_compare() {
    let dir = out_dir("tanh");
    let out = sffr()
        .args(["sim", "--no-timing", "--set", "mission.controller=tanh-smc", "--set", "mission.duration_s=6", "--out"])
        .arg(dir.join("sim"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sim/summary.json")).unwrap()).unwrap();
    assert_eq!(s["controller"], "tanh-smc");
    assert_eq!(s["diverged"], false);
    let worst = s["tracking_rms"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).fold(0.0f64, f64::max);
    assert!(worst < 1e-3, "tanh-smc tracks: worst RMS {worst}");
    let out = sffr()
        .args(["compare", "--no-figures", "--also", "tanh-smc", "--set", "mission.duration_s=2", "--out"])
        .arg(dir.join("cmp"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("cmp/compare.json")).unwrap()).unwrap();
    for c in v["cases"].as_array().unwrap() {
        assert_eq!(c["baselines"][0]["controller"], "tanh-smc");
    }
    // Its gains come from its own table; bad ones are bad input.
    let out = sffr()
        .args(["sim", "--set", "laws.tanh-smc.epsilon=[1.0, 2.0]", "--out"])
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("laws.tanh-smc: epsilon: needs 14 entries"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = sffr().args(["sim", "--set", "laws.pid.kp=1.0", "--out"]).arg(dir.join("bad")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("laws.pid: no such law"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Tracking is scored on the truth by the plant side: with noise-free
/// sensors it equals what the flight saw; with noisy sensors it does not
/// (the flight's sensed figures and the truth's are separate columns).
#[test]
fn tracking_is_scored_on_the_truth() {
    let run = |name: &str, extra: &[&str]| {
        let dir = out_dir(name);
        let out = sffr()
            .args(["sim", "--set", "mission.duration_s=44", "--no-timing", "--out"])
            .arg(&dir)
            .args(extra.iter().flat_map(|s| ["--set", s]))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        let col = |k: &str| v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<_>>();
        assert_eq!(v["tracking_source"], "truth");
        (col("tracking_rms"), col("sensed_tracking_rms"), col("ee_error_final_m"), col("sensed_ee_error_final_m"))
    };
    let (t, s, ee, see) = run("truth-clean", &["profile=noise-free"]);
    assert_eq!(t, s, "noise-free sensors: truth and sensed tracking are the same samples");
    // The flight aims at its fitted target, the truth scores against the
    // real one: the same up to the fit's rounding.
    assert!(ee.iter().zip(&see).all(|(a, b)| (a - b).abs() < 1e-12), "{ee:?} vs {see:?}");
    assert_eq!(ee.len(), 2, "release at 40 s: end-effector errors are scored");
    let noise = ["profile=noise-free", "plant.sensors.position_m=1e-4", "plant.sensors.velocity_mps=1e-4"];
    let (t, s, ee, see) = run("truth-noisy", &noise);
    assert!(
        t.iter().zip(&s).any(|(a, b)| (a - b).abs() > 1e-3 * b.abs()),
        "noisy sensors: truth {t:?} vs sensed {s:?}"
    );
    // The flight plans the grasp points from its first (noisy) target
    // velocity reading; the truth measures against the real target.
    assert!(ee.iter().zip(&see).all(|(a, b)| a != b), "{ee:?} vs {see:?}");
}

/// The paper's claim on the real plant: the identified one-step gains of
/// each output's dominant input match the truth's (sine, sensor noise on,
/// second half of the mission; measured 7 % median, 22 % p95).
#[test]
fn identified_gains_match_the_truth_on_the_sine_mission_with_noise() {
    let dir = out_dir("gains");
    let out = sffr()
        .args(["sim", "--no-timing", "--set", "mission.scenario=sine", "--out"])
        .arg(&dir)
        .args(
            [
                "plant.sensors.position_m=1e-5",
                "plant.sensors.velocity_mps=1e-5",
                "plant.sensors.angle_rad=1e-5",
                "plant.sensors.rate_radps=1e-5",
            ]
            .iter()
            .flat_map(|s| ["--set", s]),
        )
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let g = &v["gain_error"];
    let median = g["median"].as_f64().unwrap();
    assert!(median < 0.2, "median relative gain error {median}");
    assert!(g["samples"].as_u64().unwrap() > 100);
    assert_eq!(g["per_output_median"].as_array().unwrap().len(), 14);
    assert_eq!(v["success"], true);
}

/// Golden figures of the default mission (`launch.toml`: capture, servo,
/// RSMC, rpem), measured with `sffr sim --no-timing`, in its two settings:
///
/// * `--profile noise-free`, the paper's (2026-12-14; CIF and nominal
///   energy re-measured 2026-12-15 when the nominal's base velocity gained
///   the target's motion: nominal 0.6557 → 0.8747 J, CIF 1.352 → 1.013;
///   re-measured 2026-12-17 when the plant's time became ticks × dt, which
///   had put the arms' release at 40.004 s instead of 40.000 s — CIF
///   1.013321 → 1.013793 — and RK4 began stepping once a control period
///   over held outputs, `plant.max_step_s`: 6e-9 relative);
/// * the defaults, flight-grade sensors with the navigation filter
///   (2026-12-17, when they became the defaults): CIF 1.672, energy
///   1.462 J, end-effector errors 1.6e-5 / 1.2e-5 m on the truth.
///
/// The runs are deterministic (seeded noise), so the tolerance only
/// absorbs a compiler's different rounding (1e-9 relative on energy and
/// CIF; the end-effector errors are a difference of near-equal positions:
/// 1e-3 relative). A change that moves any of them fails here:
/// re-measure, say why in the commit, and re-run the results (`sffr results run`).
#[test]
fn the_default_missions_headline_figures_are_pinned() {
    let golden = |name: &str, sets: &[&str], cif: f64, energy: f64, ee_m: [f64; 2]| {
        let dir = out_dir(name);
        let out = sffr()
            .args(["sim", "--no-timing", "--out"])
            .arg(&dir)
            .args(sets.iter().flat_map(|s| ["--set", s]))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", s[k]));
        let close = |got: f64, want: f64, rel: f64, what: &str| {
            assert!((got - want).abs() <= rel * want.abs(), "{name}: {what}: {got:e}, pinned {want:e}")
        };
        close(f("cif"), cif, 1e-9, "CIF");
        close(f("energy_j"), energy, 1e-9, "energy (J)");
        close(f("nominal_energy_j"), 0.8747065554211183, 1e-9, "nominal energy (J)");
        assert_eq!(s["success"], true, "{name}");
        assert_eq!(s["diverged"], false, "{name}");
        let ee: Vec<f64> = s["ee_error_final_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        close(ee[0], ee_m[0], 1e-3, "EE 1 error (m)");
        close(ee[1], ee_m[1], 1e-3, "EE 2 error (m)");
    };
    golden(
        "golden-paper",
        &["profile=noise-free"],
        1.0137928756183943,
        0.8867712741426359,
        [1.179185478036062e-08, 1.3140262025235897e-08],
    );
    golden("golden", &[], 1.67198597171622, 1.4624970900323262, [1.5769983400232663e-05, 1.2293647745968785e-05]);
}

/// Stepping RK4 once a control period where the actuators' outputs are
/// held (`plant.max_step_s = 0.004`, the default) keeps the mission's
/// figures those of one RK4 step a 1 ms tick (`plant.max_step_s = 0.001`,
/// the reference): CIF and energy within 0.1 %, end-effector errors within
/// 1e-6 m, the same valve events — on capture/servo, capture/onoff (valves
/// that switch mid-period split the step) and sine. Measured 2026-12-17:
/// CIF differs by 6e-9, -1.2e-6 and 1.2e-8 relative; end-effector errors
/// by < 1e-13 m. Also: a phase switch lands on the same cycle whatever the
/// plant rate (250 Hz integrates every tick as one step of 4 ms).
#[test]
fn stepping_once_a_period_over_held_outputs_keeps_the_figures_of_stepping_every_tick() {
    let run = |name: &str, sets: &[&str]| -> serde_json::Value {
        let dir = out_dir(name);
        let mut c = sffr();
        c.args(["sim", "--no-timing", "--out"]).arg(&dir);
        for s in sets {
            c.args(["--set", s]);
        }
        let out = c.output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let nums = |v: &serde_json::Value, k: &str| -> Vec<f64> {
        v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    // The default minimum on-time (20 ms) ends on period boundaries; 11 ms
    // ends mid-period, so the valves switch inside a period there (a merge
    // that ignored it: CIF off by 1.6 %, 4 818 valve events against 3 931).
    // Noise-free sensors: this is the integrator's fidelity; with the
    // default (flight-grade) noise a 1e-15 state difference can move a
    // valve event by a period, and the end-effector error (~1.6e-5 m) is
    // the noise's (onoff, held: 1.3e-6 m off the reference).
    let cases: [(&str, &[&str]); 4] = [
        ("servo", &["profile=noise-free"]),
        ("onoff", &["profile=noise-free", "mission.base_actuators=onoff"]),
        ("onoff-mid-period", &["profile=noise-free", "mission.base_actuators=onoff", "actuators.onoff.min_on_s=0.011"]),
        ("sine", &["profile=noise-free", "mission.scenario=sine"]),
    ];
    for (case, sets) in cases {
        let with = |extra: &'static str| -> Vec<&'static str> { sets.iter().copied().chain([extra]).collect() };
        let reference = run(&format!("fidelity-{case}-tick"), &with("plant.max_step_s=0.001"));
        let mut runs = vec![("held", run(&format!("fidelity-{case}-held"), sets))];
        // At 250 Hz the valves act on 4 ms ticks: an 11 ms minimum is 12 ms there.
        if case != "onoff-mid-period" {
            runs.push(("250 Hz", run(&format!("fidelity-{case}-250"), &with("plant.rate_hz=250"))));
        }
        for (what, v) in runs {
            for k in ["cif", "energy_j"] {
                let (a, b) = (v[k].as_f64().unwrap(), reference[k].as_f64().unwrap());
                assert!((a / b - 1.0).abs() <= 1e-3, "{case}, {what}: {k} {a} against {b} stepping every tick");
            }
            for k in ["ee_error_final_m", "ee_error_max_after_settle_m"] {
                for (a, b) in nums(&v, k).iter().zip(nums(&reference, k)) {
                    assert!((a - b).abs() <= 1e-6, "{case}, {what}: {k} {a} m against {b} m");
                }
            }
            assert_eq!(v["success"], reference["success"], "{case}, {what}");
            if what == "held" {
                assert_eq!(v["onoff_switches"], reference["onoff_switches"], "{case}: valve events");
            }
        }
    }
}

/// The figure of merit's denominator is the energy of the planned motion:
/// with the exact model, ideal actuators (no threshold, no resolution) and
/// computed torque tracking the plan, the executed motion costs its nominal
/// energy, so CIF = E / E_nom is 1 within 1 % — on sine, on the default
/// capture, and with the target starting elsewhere, receding, approaching
/// and crossing. (Before the nominal's base velocity included the target's
/// motion, the default capture gave 1.334 and the approaching target 0.822.)
#[test]
fn tracking_the_plan_exactly_costs_the_nominal_energy() {
    let exact = [
        "mission.controller=ctc-pd",
        "mission.estimator=model",
        "estimator.model.mass_error=0",
        "actuators.base_force.threshold=0",
        "actuators.base_force.resolution=0",
        "actuators.base_moment.threshold=0",
        "actuators.base_moment.resolution=0",
        "actuators.joint.threshold=0",
        "actuators.joint.resolution=0",
    ];
    let cases: [(&str, &[&str]); 5] = [
        ("sine", &["mission.scenario=sine"]),
        ("capture", &[]),
        ("approaching", &["target.position_m=[3.0, -0.4, 0.3]", "target.velocity_mps=[-0.01, 0.01, 0.005]"]),
        ("receding", &["target.position_m=[2.2, 0.5, 0.1]", "target.velocity_mps=[0.02, -0.01, 0.0]"]),
        ("crossing", &["target.position_m=[2.8, -0.2, -0.3]", "target.velocity_mps=[0.0, 0.015, 0.008]"]),
    ];
    let mut failures = Vec::new();
    for (name, extra) in cases {
        let dir = out_dir(&format!("nominal-{name}"));
        let out = sffr()
            .args(["sim", "--no-timing", "--out"])
            .arg(&dir)
            .args(exact.iter().chain(extra).flat_map(|s| ["--set", *s]))
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        let cif = s["cif"].as_f64().unwrap();
        eprintln!("{name}: CIF {cif:.4} (E {} J, E_nom {} J)", s["energy_j"], s["nominal_energy_j"]);
        if (cif - 1.0).abs() > 0.01 {
            failures.push(format!("{name}: CIF {cif:.4}"));
        }
        let _ = std::fs::remove_dir_all(dir);
    }
    assert!(failures.is_empty(), "executed energy ≠ nominal: {failures:?}");
}

/// With noisy sensors the reach aims at the target fitted from every frame
/// before release, not at the first frame's extrapolation: scored on the
/// truth against the real target, the end-effectors end micrometres from
/// the grasp points instead of the first reading's velocity error × 80 s
/// (measured 2026-12-15, σ = 1e-5 on every sensor kind: 1.9 µm vs 1.0 mm).
#[test]
fn the_reach_aims_at_the_target_fitted_from_the_live_readings() {
    let noise = [
        "plant.sensors.position_m=1e-5",
        "plant.sensors.velocity_mps=1e-5",
        "plant.sensors.angle_rad=1e-5",
        "plant.sensors.rate_radps=1e-5",
    ];
    let ee = |estimate: &str| {
        let dir = out_dir(&format!("aim-{estimate}"));
        let out = sffr()
            .args(["sim", "--no-timing", "--set", &format!("capture.target_estimate={estimate}"), "--out"])
            .arg(&dir)
            .args(noise.iter().flat_map(|s| ["--set", *s]))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        let _ = std::fs::remove_dir_all(dir);
        v["ee_error_final_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).fold(0.0f64, f64::max)
    };
    let (fit, first) = (ee("fit"), ee("first-frame"));
    eprintln!("worst end-effector error at the end: fit {fit:.2e} m, first frame {first:.2e} m");
    assert!(fit < 2e-5, "fit: {fit:e} m");
    assert!(first > 10.0 * fit, "first frame {first:e} m vs fit {fit:e} m");
}

/// `sffr pareto` sweeps each law's own knob, marks the fronts, and every
/// point it reports replays with `sffr sim` and its recorded overrides.
#[test]
fn pareto_sweeps_each_laws_knob_and_its_points_replay() {
    let dir = out_dir("pareto");
    let out = sffr()
        .args([
            "pareto",
            "--points",
            "2",
            "--cases",
            "sine",
            "--conditions",
            "nominal,disturbed",
            "--controllers",
            "rsmc,csmc",
            "--set",
            "mission.duration_s=2",
            "--no-figures",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pareto.json")).unwrap()).unwrap();
    let pts = v["points"].as_array().unwrap();
    // RSMC: 2 η0 × 2 s*_act; RSMC with its noise band and CSMC: 2 η0; two conditions.
    assert_eq!(pts.len(), 16);
    let of = |law: &str, cond: &str| pts.iter().filter(|p| p["law"] == law && p["condition"] == cond).count();
    assert_eq!(
        (
            of("rsmc", "nominal"),
            of("rsmc-nb", "nominal"),
            of("csmc", "nominal"),
            of("rsmc", "disturbed"),
            of("csmc", "disturbed")
        ),
        (4, 2, 2, 4, 2)
    );
    for cond in ["nominal", "disturbed"] {
        assert!(pts.iter().any(|p| p["condition"] == cond && p["on_front"] == true), "{cond}: no common front");
        for law in ["rsmc", "csmc"] {
            assert!(
                pts.iter().any(|p| p["condition"] == cond && p["law"] == law && p["on_law_front"] == true),
                "{cond}/{law}: no front"
            );
        }
    }
    // The disturbed runs differ from the nominal ones at the same knob.
    let cif = |cond: &str| {
        pts.iter().find(|p| p["condition"] == cond && p["law"] == "csmc").unwrap()["cif"].as_f64().unwrap()
    };
    assert_ne!(cif("nominal"), cif("disturbed"));
    let md = std::fs::read_to_string(dir.join("pareto.md")).unwrap();
    assert!(md.contains("## Verdicts") && md.contains("| sine | disturbed |"), "{md}");
    // Replay one disturbed RSMC point.
    let p = pts.iter().find(|p| p["condition"] == "disturbed" && p["law"] == "rsmc").unwrap();
    let replay = out_dir("pareto-replay");
    let mut cmd = sffr();
    cmd.args(["sim", "--no-timing", "--set", "mission.duration_s=2", "--out"]).arg(&replay);
    for o in p["overrides"].as_array().unwrap() {
        cmd.args(["--set", o.as_str().unwrap()]);
    }
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(replay.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["cif"].as_f64(), p["cif"].as_f64(), "replay of {p}");
    for d in [dir, replay] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// The disturbances the flight model does not know reach the truth: on
/// capture the payload is attached at grasp (logged), the joints' friction
/// costs energy, and the mission is still flown to the end.
#[test]
fn a_disturbed_capture_grasps_a_payload_and_pays_for_friction() {
    let run = |name: &str, extra: &[&str]| {
        let dir = out_dir(name);
        let out = sffr()
            .args(["sim", "--no-timing", "--out"])
            .arg(&dir)
            .args(extra.iter().flat_map(|s| ["--set", *s]))
            .env("RUST_LOG", "info")
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        let _ = std::fs::remove_dir_all(dir);
        (s, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (clean, log) = run("dist-clean", &[]);
    assert!(!log.contains("payload attached"), "{log}");
    let (heavy, log) =
        run("dist-payload", &["plant.disturbance.payload_kg=10", "plant.disturbance.grasp_impulse_ns=[-0.05,0,0]"]);
    assert!(log.contains("payload attached"), "no grasp event in the log: {log}");
    assert_ne!(heavy["energy_j"], clean["energy_j"]);
    let (rough, _) =
        run("dist-friction", &["plant.disturbance.joint_coulomb_nm=0.05", "plant.disturbance.joint_viscous_nms=0.05"]);
    let e = |s: &serde_json::Value| s["energy_j"].as_f64().unwrap();
    assert!(e(&rough) > e(&clean), "friction is free: {} J vs {} J", e(&rough), e(&clean));
    for s in [&clean, &heavy, &rough] {
        assert_eq!(s["diverged"], false);
    }
}

/// RSMC's noise band (beyond the paper): with σ = 1e-5 on every sensor,
/// sgn(s) switches on noise alone; sizing a band from the noise the law
/// measures on s costs less energy, with fewer sign changes and no worse
/// tracking (measured 2026-12-16 on this 20 s sine: CIF 1.231 → 1.059,
/// worst RMS 1.84e-5 → 1.25e-5).
#[test]
fn the_noise_band_spends_less_on_noise_and_tracks_no_worse() {
    let run = |name: &str, band: &str| {
        let dir = out_dir(name);
        let out = sffr()
            .args(["sim", "--no-timing", "--out"])
            .arg(&dir)
            .args([
                "--set",
                "mission.scenario=sine",
                "--set",
                "mission.duration_s=20",
                "--set",
                &format!("laws.rsmc.noise_band_sigmas={band}"),
            ])
            .args(
                [
                    "plant.sensors.position_m=1e-5",
                    "plant.sensors.velocity_mps=1e-5",
                    "plant.sensors.angle_rad=1e-5",
                    "plant.sensors.rate_radps=1e-5",
                ]
                .iter()
                .flat_map(|s| ["--set", *s]),
            )
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        let _ = std::fs::remove_dir_all(dir);
        let worst = s["tracking_rms"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).fold(0.0, f64::max);
        let switches: u64 = s["sign_changes_u"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).sum();
        (s["cif"].as_f64().unwrap(), worst, switches)
    };
    let (cif0, rms0, sw0) = run("band-off", "0");
    let (cif1, rms1, sw1) = run("band-on", "1.5");
    eprintln!(
        "paper's RSMC: CIF {cif0:.4}, RMS {rms0:.2e}, {sw0} sign changes; with the band: {cif1:.4}, {rms1:.2e}, {sw1}"
    );
    assert!(cif1 < 1.0 + 0.5 * (cif0 - 1.0), "the band saves less than half the excess energy: {cif1} vs {cif0}");
    assert!(rms1 <= rms0, "tracking worse with the band: {rms1:e} vs {rms0:e}");
    assert!(sw1 < sw0, "no fewer sign changes: {sw1} vs {sw0}");
}

/// `sffr doctor --json` reports this host's real-time readiness: every
/// item with a verdict, a remedy wherever it is not ok, and the worst
/// verdict as the whole.
#[test]
fn doctor_reports_each_real_time_item_with_its_verdict_and_remedy() {
    let out = sffr().args(["doctor", "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let checks = v["checks"].as_array().unwrap();
    let rank = |s: &str| ["ok", "note", "warn"].iter().position(|x| *x == s).unwrap();
    for item in [
        "kernel preemption",
        "CPU idle",
        "CPU frequency governor",
        "CPU isolation",
        "RT throttling",
        "SCHED_FIFO",
        "mlockall",
        "CPU idle-latency request",
    ] {
        let c = checks.iter().find(|c| c["item"] == item).unwrap_or_else(|| panic!("{item} not checked: {v}"));
        let verdict = c["verdict"].as_str().unwrap();
        assert_eq!(rank(verdict) > 0, !c["remedy"].as_str().unwrap().is_empty(), "{c}");
    }
    let worst = checks.iter().map(|c| rank(c["verdict"].as_str().unwrap())).max().unwrap();
    assert_eq!(rank(v["verdict"].as_str().unwrap()), worst);
}
