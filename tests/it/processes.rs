//! The runtime as users run it: real `plant run`, `flight run`
//! and `sffr launch` processes over iceoryx2. Every test has its own
//! instance (service-name prefix), so tests run in parallel; a killed
//! process's resources are cleaned by the next start (dead-node cleanup).

use crate::common::*;
use serde_json::Value;
use std::time::Duration;

fn separate_processes(plant_first: bool, name: &str) {
    let _cleanup = Cleanup;
    let inst = instance(name);
    let dir = out_dir(name);
    let common = ["--set", "mission.duration_s=4", "--instance", inst.as_str()];
    let mut plant_args = vec!["plant", "run", "--out", dir.to_str().unwrap()];
    plant_args.extend(common);
    let mut flight_args = vec!["flight", "run", "--no-timing", "--out", dir.to_str().unwrap()];
    flight_args.extend(common);
    let (plant, flight) = if plant_first {
        let p = spawn(&plant_args);
        std::thread::sleep(Duration::from_millis(300));
        (p, spawn(&flight_args))
    } else {
        let f = spawn(&flight_args);
        std::thread::sleep(Duration::from_millis(300));
        (spawn(&plant_args), f)
    };
    wait_ok(flight, Duration::from_secs(120), "flight");
    wait_ok(plant, Duration::from_secs(10), "plant");
    let got = joined_summary(&dir, &["mission.duration_s=4"]);
    let want = sim_summary(&["mission.duration_s=4"], &format!("{name}-sim"));
    assert_same(&got, &want, "summary");
    assert_eq!(got["loop"]["cycles"], 1000);
}

#[test]
fn plant_then_flight_equals_the_in_process_simulator() {
    separate_processes(true, "pf");
}

#[test]
fn flight_then_plant_equals_the_in_process_simulator() {
    separate_processes(false, "fp");
}

/// `sffr summary` on the halves of separately started processes writes
/// the `summary.json` that `sffr launch` writes for the same mission (CIF
/// included), to the digit but for the timing figures.
#[test]
fn summary_of_separate_processes_equals_the_launchers() {
    let _cleanup = Cleanup;
    let (inst, dir) = (instance("sum"), out_dir("sum"));
    let common = ["--set", "mission.duration_s=3", "--instance", inst.as_str()];
    let mut plant_args = vec!["plant", "run", "--out", dir.to_str().unwrap()];
    plant_args.extend(common);
    let mut flight_args = vec!["flight", "run", "--out", dir.to_str().unwrap()];
    flight_args.extend(common);
    let plant = spawn(&plant_args);
    wait_ok(spawn(&flight_args), Duration::from_secs(120), "flight");
    wait_ok(plant, Duration::from_secs(10), "plant");
    let got = joined_summary(&dir, &["mission.duration_s=3"]);
    let (linst, ldir) = (instance("sum-launch"), out_dir("sum-launch"));
    let l = spawn(&["launch", "--set", "mission.duration_s=3", "--instance", &linst, "--out", ldir.to_str().unwrap()]);
    wait_ok(l, Duration::from_secs(120), "launch");
    let want: Value = serde_json::from_str(&std::fs::read_to_string(ldir.join("summary.json")).unwrap()).unwrap();
    assert_same(&got, &want, "summary");
    assert!(got["cif"].as_f64().is_some_and(|c| c > 0.0), "{got}");
}

#[test]
fn two_instances_side_by_side_do_not_see_each_other() {
    // Different seeds, so cross-talk would change the numbers.
    let (a, b) = (instance("ia"), instance("ib"));
    let (da, db) = (out_dir("ia"), out_dir("ib"));
    let la = spawn(&[
        "launch",
        "--set",
        "mission.duration_s=3",
        "--set",
        "mission.seed=3",
        "--instance",
        &a,
        "--out",
        da.to_str().unwrap(),
    ]);
    // b blocks on every event (no lockstep spin): both wait paths fly the same mission.
    let lb = spawn(&[
        "launch",
        "--set",
        "mission.duration_s=3",
        "--set",
        "mission.seed=4",
        "--set",
        "runtime.lockstep_spin_us=0",
        "--instance",
        &b,
        "--out",
        db.to_str().unwrap(),
    ]);
    wait_ok(la, Duration::from_secs(120), "launch a");
    wait_ok(lb, Duration::from_secs(120), "launch b");
    for (d, seed, n) in [(&da, "mission.seed=3", "ia-sim"), (&db, "mission.seed=4", "ib-sim")] {
        let got: Value = serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        assert_same(&got, &sim_summary(&["mission.duration_s=3", seed], n), "summary");
    }
}

/// `--profile` reaches every child `launch` starts: the three processes
/// fly the in-process simulator's noisy mission, not the noise-free one.
#[test]
fn a_profile_reaches_every_process() {
    let inst = instance("prof");
    let dir = out_dir("prof");
    let l = spawn(&[
        "launch",
        "--profile",
        "realistic-sensors",
        "--set",
        "mission.duration_s=3",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    wait_ok(l, Duration::from_secs(120), "launch");
    let got: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_same(&got, &sim_summary(&["profile=realistic-sensors", "mission.duration_s=3"], "prof-sim"), "summary");
    let quiet = sim_summary(&["mission.duration_s=3"], "prof-quiet");
    assert!(
        (got["cif"].as_f64().unwrap() - quiet["cif"].as_f64().unwrap()).abs() > 0.1,
        "the noisy CIF {} should differ from the noise-free {}",
        got["cif"],
        quiet["cif"]
    );
}

#[test]
fn realtime_mission_reports_loop_statistics() {
    let inst = instance("rt");
    let dir = out_dir("rt");
    let l = spawn(&[
        "launch",
        "--set",
        "mission.duration_s=2",
        "--set",
        "runtime.mode=realtime",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    wait_ok(l, Duration::from_secs(60), "realtime launch");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let lp = &s["loop"];
    // Every period of the mission is a cycle that ran or one the loop skipped.
    assert_eq!(lp["cycles"].as_u64().unwrap() + lp["skipped_cycles"].as_u64().unwrap(), 500, "{lp}");
    for k in ["wakeup_us", "frame_wait_us", "compute_us", "law_us", "sensor_age_us", "sensor_to_command_us"] {
        let p: Vec<f64> = ["p50", "p99", "p999", "max"].iter().map(|p| lp[k][p].as_f64().unwrap()).collect();
        assert!(p[0] > 0.0, "{k}: p50 {} — recorded", p[0]);
        assert!(p.windows(2).all(|w| w[0] <= w[1]), "{k}: percentiles out of order {p:?}");
        // A 4 ms period: a median beyond it would be a broken clock or unit.
        assert!(p[0] < 4000.0, "{k}: p50 {} µs", p[0]);
    }
    // Sensor → command at the flight: from the frame's stamp to the end of
    // the cycle, so never less than the frame's age at the cycle start.
    let age = lp["sensor_age_us"]["p50"].as_f64().unwrap();
    assert!(lp["sensor_to_command_us"]["p50"].as_f64().unwrap() >= age, "{lp}");
    // The law's step alone is timed too (the report's samples and the
    // loop's histogram), and it is part of the cycle: no quantile of it can
    // exceed the cycle's (each cycle's step ≤ its compute).
    let law = &s["control_step_us"];
    for k in ["p50", "p99"] {
        let (step, cycle) = (
            law[k].as_f64().unwrap_or_else(|| panic!("control_step_us {k}: {law}")),
            lp["compute_us"][k].as_f64().unwrap(),
        );
        assert!(step > 0.0 && step <= cycle, "law step {k} {step} µs, cycle compute {cycle} µs");
        let in_loop = lp["law_us"][k].as_f64().unwrap();
        assert!(in_loop <= cycle * 1.001, "loop's law {k} {in_loop} µs, cycle compute {cycle} µs");
    }
    // Deadline misses are a statistic on this shared VM, not pass/fail.
    assert!(lp["deadline_misses"].as_u64().is_some());
    // Frame published → its answer received, measured at the plant: at
    // least the two IPC hops, ordered, and a median within a period
    // (measured 2026-12-15: p50 1.0 ms, p99 4.0 ms at 250 Hz).
    let l = &s["sensor_to_command_us"];
    let p: Vec<f64> =
        ["p50", "p99", "p999", "max"].iter().map(|k| l[k].as_f64().unwrap_or_else(|| panic!("{k}: {l}"))).collect();
    assert!(p[0] > 1.0 && p[0] < 4000.0, "sensor to command p50 {} µs", p[0]);
    assert!(p.windows(2).all(|w| w[0] <= w[1]), "{p:?}");
    assert_eq!(s["diverged"], false);
    // Each process's real-time setup in effect: the CPU idle-latency
    // request (default 0 µs) held, or its refusal said — never silence.
    for who in ["flight", "plant"] {
        let r = &s["realtime_setup"][who];
        let held = r["cpu_dma_latency_us"] == 0;
        let refused = r["refused"]
            .as_array()
            .is_some_and(|v| v.iter().any(|w| w.as_str().is_some_and(|w| w.contains("cpu_dma_latency"))));
        assert!(held != refused, "{who}: {r}");
    }
}

#[test]
fn restart_after_sigkill_cleans_up_and_works() {
    let _cleanup = Cleanup;
    let inst = instance("kill");
    let dir = out_dir("kill");
    // A plant alone waits for commands forever; SIGKILL it.
    let mut p = spawn(&["plant", "run", "--instance", &inst]);
    std::thread::sleep(Duration::from_millis(800));
    let mut c = p.0.take().unwrap();
    c.kill().unwrap(); // SIGKILL
    c.wait().unwrap();
    // The next start of both finds the stale resources and still works.
    let l = spawn(&["launch", "--set", "mission.duration_s=1", "--instance", &inst, "--out", dir.to_str().unwrap()]);
    wait_ok(l, Duration::from_secs(60), "launch after SIGKILL");
    // Not just a file: the whole mission flew, the same as in one process.
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["diverged"], false);
    assert_eq!(s["loop"]["cycles"], 250, "{}", s["loop"]);
    let want = sim_summary(&["mission.duration_s=1"], "kill-sim");
    assert_eq!(s["cif"], want["cif"]);
    assert_eq!(s["energy_j"], want["energy_j"]);
}

#[test]
fn bad_mission_file_gives_one_error_and_exit_2_for_every_process() {
    for sub in [&["plant", "run"][..], &["flight", "run"], &["launch"], &["ground", "monitor", "--headless"]] {
        let out = cmd(sub).args(["--set", "flight.rate_hz=5000"]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{sub:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("flight.rate_hz: 5000 Hz is above plant.rate_hz"), "{sub:?}: {err}");
    }
}

#[test]
fn flight_against_the_hil_bridge_and_rig_emulator_equals_the_simulator() {
    let _cleanup = Cleanup;
    let inst = instance("hil");
    let dir = out_dir("hil");
    // A free loopback port for the rig.
    let url = free_udp_url();
    let rig =
        spawn(&["plant", "rig-emulator", "--listen", &url, "--set", "mission.duration_s=3", "--idle-timeout-s", "20"]);
    std::thread::sleep(Duration::from_millis(200));
    let hil = spawn(&[
        "plant",
        "hil",
        "--rig",
        &url,
        "--set",
        "mission.duration_s=3",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    let flight = spawn(&[
        "flight",
        "run",
        "--no-timing",
        "--set",
        "mission.duration_s=3",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    wait_ok(flight, Duration::from_secs(60), "flight on HIL");
    wait_ok(hil, Duration::from_secs(10), "plant hil");
    wait_ok(rig, Duration::from_secs(10), "rig emulator");
    let got = joined_summary(&dir, &["mission.duration_s=3"]);
    assert_same(&got, &as_a_rig_scores_it(sim_summary(&["mission.duration_s=3"], "hil-sim")), "summary");
}

/// The simulator's summary as a HIL run reports it: a rig's tracking is
/// scored on its sensor frames (the default sensors are noisy), so the
/// truth-scored figures are the sensed ones and the two maxima, which only
/// the truth side keeps, are left out.
fn as_a_rig_scores_it(mut sim: Value) -> Value {
    let o = sim.as_object_mut().unwrap();
    o["tracking_rms"] = o["sensed_tracking_rms"].clone();
    o["ee_error_final_m"] = o["sensed_ee_error_final_m"].clone();
    o.remove("tracking_max");
    o.remove("ee_error_max_after_settle_m");
    sim
}

#[test]
fn launch_with_the_hil_plant_from_the_mission_file() {
    let _cleanup = Cleanup;
    let inst = instance("lhil");
    let dir = out_dir("lhil");
    let url = free_udp_url();
    let rig =
        spawn(&["plant", "rig-emulator", "--listen", &url, "--set", "mission.duration_s=2", "--idle-timeout-s", "20"]);
    // A recorder on board: the bridge tells it the running mission.
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("hil.mcap");
    let (f, two) = (file.to_str().unwrap(), "mission.duration_s=2");
    let rec = spawn(&["ground", "record", "--instance", &inst, "--out", f, "--seconds", "60", "--set", two]);
    std::thread::sleep(Duration::from_millis(500));
    let l = launch_hil(&url, &inst, &dir, &["mission.duration_s=2"]);
    wait_ok(l, Duration::from_secs(60), "launch with the HIL plant");
    wait_ok(rig, Duration::from_secs(10), "rig emulator");
    wait_ok(rec, Duration::from_secs(20), "ground record");
    let got: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_same(&got, &as_a_rig_scores_it(sim_summary(&["mission.duration_s=2"], "lhil-sim")), "summary");
    let r = ground::Recording::open(&file).unwrap();
    let nominal: f64 = r.meta("mission", "nominal_energy_j").expect("the bridge's mission record").parse().unwrap();
    assert_eq!(nominal, got["nominal_energy_j"].as_f64().unwrap());
}

/// No rig at the mission's address: the launch fails within the bridge's
/// 30 s connect limit, naming the rig (it used to wait a minute for the
/// flight's first frame and blame "the plant").
#[test]
fn launch_without_a_rig_names_the_rig() {
    let _cleanup = Cleanup;
    let inst = instance("norig");
    let dir = out_dir("norig");
    let port = std::net::UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let rig_set = format!("runtime.rig=udp://127.0.0.1:{port}");
    let t = std::time::Instant::now();
    let l = spawn(&[
        "launch",
        "--set",
        "mission.duration_s=2",
        "--set",
        "runtime.plant=hil",
        "--set",
        &rig_set,
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    let out = wait_output(l, Duration::from_secs(50));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains(&format!("no answer from the rig at udp://127.0.0.1:{port} within 30 s")), "{err}");
    assert!(t.elapsed() < Duration::from_secs(45), "took {:?}", t.elapsed());
}

#[test]
fn a_schema_mismatch_is_a_clear_error_at_connect_time() {
    use iceoryx2::prelude::*;
    let _cleanup = Cleanup;
    let inst = instance("schema");
    // Another build's idea of the sensor topic: a different payload type.
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let name: ServiceName = format!("sffr/{inst}/sensor").as_str().try_into().unwrap();
    let _svc = node.service_builder(&name).publish_subscribe::<u64>().open_or_create().unwrap();
    let out = cmd(&["flight", "run", "--instance", &inst]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&format!("service 'sffr/{inst}/sensor'")) && err.contains("incompatible types"), "{err}");
}

/// The children of `pid` (from /proc: the fourth field of `stat`).
fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(p) = e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else { continue };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else { continue };
        // "pid (comm) state ppid …": comm may hold spaces, so split after ')'.
        let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else { continue };
        if rest.split_whitespace().nth(1).and_then(|x| x.parse::<u32>().ok()) == Some(pid) {
            out.push(p);
        }
    }
    out
}

/// Alive and not a zombie.
fn running(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| s.rsplit_once(')').map(|(_, r)| r.split_whitespace().next() != Some("Z")))
        .unwrap_or(false)
}

/// `kill <launcher>` (SIGTERM, not a terminal's Ctrl-C to the whole group)
/// during a realtime mission: the launcher forwards it, reaps plant,
/// flight and ground, says so and fails; nothing is left running.
#[test]
fn sigterm_to_launch_stops_and_reaps_every_child() {
    let _cleanup = Cleanup;
    let inst = instance("sigterm");
    let dir = out_dir("sigterm");
    let mut l = spawn(&[
        "launch",
        "--set",
        "mission.duration_s=60",
        "--set",
        "runtime.mode=realtime",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    let pid = l.0.as_ref().unwrap().id();
    let t = std::time::Instant::now();
    let kids = loop {
        let k = children_of(pid);
        if k.len() >= 3 {
            break k;
        }
        assert!(t.elapsed() < Duration::from_secs(30), "launch started {} children: {k:?}", k.len());
        std::thread::sleep(Duration::from_millis(50));
    };
    std::thread::sleep(Duration::from_millis(1500));
    assert!(kids.iter().all(|&k| running(k)), "children up: {kids:?}");
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(pid as i32, libc::SIGTERM) }, 0);
    let out = wait_output(Proc(l.0.take()), Duration::from_secs(15));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("interrupted by a signal"), "{:?}\n{err}", out.status);
    let t = std::time::Instant::now();
    while kids.iter().any(|&k| running(k)) && t.elapsed() < Duration::from_secs(3) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let left: Vec<u32> = kids.iter().copied().filter(|&k| running(k)).collect();
    for &k in &left {
        // SAFETY: kill(2); do not leave the orphan behind after a failure.
        unsafe { libc::kill(k as i32, libc::SIGKILL) };
    }
    assert!(left.is_empty(), "orphans left running after the launcher's exit: {left:?}");
}

/// A rig outside Rust, written from docs/interfaces/hil-protocol.md alone
/// (`examples/rig/rig.py`, Python standard library only, its own plant
/// model): its encoder reproduces the document's worked examples byte for
/// byte, and `launch` flies a mission against it through the real bridge
/// and flight — every command answers the rig's last frame, nothing is
/// refused or malformed, no SAFE, END reaches the rig.
#[test]
fn a_python_rig_built_from_the_document_flies_a_mission() {
    let _cleanup = Cleanup;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let rig_py = root.join("examples/rig/rig.py");
    let out = std::process::Command::new("python3")
        .arg(&rig_py)
        .arg("--self-test")
        .arg(root.join("docs/interfaces/hil-protocol.md"))
        .output()
        .expect("python3 (CI has it)");
    assert!(out.status.success(), "the rig's encoder vs the document: {}", String::from_utf8_lossy(&out.stderr));
    let inst = instance("pyrig");
    let dir = out_dir("pyrig");
    let url = free_udp_url();
    let rig = python_rig(&url, &[]);
    std::thread::sleep(Duration::from_millis(300));
    let l = launch_hil(&url, &inst, &dir, &["mission.duration_s=3"]);
    wait_ok(l, Duration::from_secs(120), "launch against the Python rig");
    let out = wait_output(rig, Duration::from_secs(20));
    assert!(out.status.success(), "rig: {}", String::from_utf8_lossy(&out.stderr));
    let counts: Value = serde_json::from_slice(&out.stdout).unwrap();
    // 3 s at 250 Hz: 750 commands applied, then END.
    assert_eq!(counts["end"], true, "{counts}");
    assert_eq!(counts["applied"], 750, "{counts}");
    for k in ["stale", "refused", "bad_datagrams"] {
        assert_eq!(counts[k], 0, "{k}: {counts}");
    }
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["diverged"], false);
    assert_eq!(s["tracking_source"], "sensors");
    assert_eq!(s["loop"]["cycles"], 750);
    assert_eq!(s["loop"]["safe_entries"], 0);
    assert!(s["energy_j"].as_f64().unwrap() > 0.0, "the rig's energy_per_actuator_j reached the summary");
}

/// The Python rig reads the mission's robot from its URDF: it flies arm13
/// (one 7-joint arm, 13 DOF) through the real bridge and flight with every
/// command applied; started on arm13 against a bridge flying sffr14, it
/// announces its own size and the bridge refuses it naming both.
#[test]
fn the_python_rig_flies_the_missions_robot_from_its_urdf_and_another_is_refused() {
    let _cleanup = Cleanup;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let arm13 = root.join("robots/arm13.toml");
    let arm13 = arm13.to_str().unwrap();
    let (inst, dir, url) = (instance("pyrig13"), out_dir("pyrig13"), free_udp_url());
    let rig = python_rig(&url, &["--mission", arm13]);
    std::thread::sleep(Duration::from_millis(300));
    let rig_set = format!("runtime.rig={url}");
    let args =
        ["launch", "--config", arm13, "--set", "runtime.plant=hil", "--set", &rig_set, "--set", "mission.duration_s=3"];
    let l = spawn(&[&args[..], &["--instance", &inst, "--out", dir.to_str().unwrap()]].concat());
    wait_ok(l, Duration::from_secs(120), "launch of arm13 against the Python rig");
    let out = wait_output(rig, Duration::from_secs(20));
    let counts: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((counts["end"].as_bool(), counts["applied"].as_u64()), (Some(true), Some(750)), "{counts}");
    for k in ["stale", "refused", "bad_datagrams"] {
        assert_eq!(counts[k], 0, "{k}: {counts}");
    }
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!((s["diverged"].as_bool(), s["loop"]["safe_entries"].as_u64()), (Some(false), Some(0)), "{s}");

    let (inst, dir, url) = (instance("pyrig13x"), out_dir("pyrig13x"), free_udp_url());
    let rig = python_rig(&url, &["--mission", arm13]);
    std::thread::sleep(Duration::from_millis(300));
    let hil = spawn(&["plant", "hil", "--rig", &url, "--instance", &inst, "--out", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&wait_output(hil, Duration::from_secs(20)).stderr).to_string();
    assert!(
        err.contains("(Header.robot) flies a 13-DOF robot (layout ") && err.contains("this mission a 14-DOF robot"),
        "{err}"
    );
    drop(rig);
}

/// A rig built to another schema version is refused on its first frame
/// with the versions named (before: the flight dropped every frame and,
/// after a minute, blamed a missing plant), and END stops the rig.
#[test]
fn a_rig_of_another_schema_is_refused_at_once_with_both_versions() {
    let _cleanup = Cleanup;
    let inst = instance("pyrig4");
    let dir = out_dir("pyrig4");
    let url = free_udp_url();
    let other = (msgs::messages::SCHEMA_VERSION + 1).to_string();
    let rig = python_rig(&url, &["--schema-version", &other]);
    std::thread::sleep(Duration::from_millis(300));
    let t0 = std::time::Instant::now();
    let out = wait_output(
        spawn(&["plant", "hil", "--rig", &url, "--instance", &inst, "--out", dir.to_str().unwrap()]),
        Duration::from_secs(20),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let (theirs, ours) = (
        format!("sends frames of schema {other}"),
        format!("this build reads schema {}", msgs::messages::SCHEMA_VERSION),
    );
    assert!(err.contains(&theirs) && err.contains(&ours), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(10), "refused only after {:?}", t0.elapsed());
    let out = wait_output(rig, Duration::from_secs(10));
    let counts: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(counts["end"], true, "{counts}");
}

/// A rig with its own clock: `plant rig-emulator` under runtime.mode =
/// realtime streams a frame every control period whatever the flight does,
/// holds the newest command, and measures the round trip; `launch` flies a
/// realtime HIL capture against it end to end, the bridge's share of the
/// latency in the summary.
#[test]
fn a_realtime_hil_capture_against_a_rig_with_its_own_clock() {
    let _cleanup = Cleanup;
    let inst = instance("rthil");
    let dir = out_dir("rthil");
    let url = free_udp_url();
    let rig =
        spawn(&["plant", "rig-emulator", "--listen", &url, "--set", "runtime.mode=realtime", "--idle-timeout-s", "30"]);
    std::thread::sleep(Duration::from_millis(200));
    let l = launch_hil(&url, &inst, &dir, &["mission.duration_s=3", "runtime.mode=realtime"]);
    wait_ok(l, Duration::from_secs(60), "realtime launch against the realtime rig");
    let out = wait_output(rig, Duration::from_secs(20));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "rig: {text}{}", String::from_utf8_lossy(&out.stderr));
    let rep: Value =
        serde_json::from_str(text.trim().strip_prefix("rig emulator (realtime): ").unwrap_or_else(|| panic!("{text}")))
            .unwrap();
    // 3 s at 250 Hz from the rig's own clock: ~750 periods, each a frame
    // streamed unless the rig slept through it (a loaded host: counted),
    // and commands answered them (round trip measured).
    let (frames, overruns) = (rep["frames_sent"].as_u64().unwrap(), rep["overrun_periods"].as_u64().unwrap());
    assert!(frames + overruns >= 700 && overruns < 150, "{rep}");
    assert!(rep["commands"].as_u64().unwrap() >= 600, "{rep}");
    assert_eq!(rep["refused"], 0, "{rep}");
    assert!(rep["round_trip_us"]["p50"].as_f64().unwrap() > 0.0, "{rep}");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["diverged"], false);
    // The round trip in the summary, from the rig's stamps: at least the
    // bridge's share, at most the rig's own round trip (which adds the
    // one datagram back to it) plus a scheduling margin.
    let share = s["sensor_to_command_us"]["p50"].as_f64().unwrap();
    let from_rig = s["rig_to_command_us"]["p50"].as_f64().unwrap_or_else(|| panic!("no rig_to_command_us: {s}"));
    let full = rep["round_trip_us"]["p50"].as_f64().unwrap();
    assert!(share > 0.0 && from_rig >= share, "bridge share {share} µs, from the rig's stamp {from_rig} µs");
    assert!(from_rig <= full + 1000.0, "from the rig's stamp {from_rig} µs, the rig's own round trip {full} µs");
}

/// The HIL link degraded both ways (the realtime rig emulator injects 10 %
/// loss, 2 ms + 2 ms jitter, 10 % duplicates, 10 % reordered): the mission
/// flies to its end without diverging, the faults were really injected,
/// and END still reaches the rig (sent three times) so it stops at once.
#[test]
fn a_lossy_jittery_hil_link_is_flown_through_and_end_still_stops_the_rig() {
    let _cleanup = Cleanup;
    let inst = instance("lossy");
    let dir = out_dir("lossy");
    let url = free_udp_url();
    let faults = ["--loss", "0.1", "--delay-ms", "2", "--jitter-ms", "2", "--duplicate", "0.1", "--reorder", "0.1"];
    let rig =
        spawn(
            &[
                &[
                    "plant",
                    "rig-emulator",
                    "--listen",
                    &url,
                    "--set",
                    "runtime.mode=realtime",
                    "--idle-timeout-s",
                    "30",
                ][..],
                &faults,
            ]
            .concat(),
        );
    std::thread::sleep(Duration::from_millis(200));
    let l = launch_hil(&url, &inst, &dir, &["mission.duration_s=3", "runtime.mode=realtime"]);
    wait_ok(l, Duration::from_secs(60), "realtime launch over a lossy link");
    // Well before its 30 s idle timeout: END arrived.
    let out = wait_output(rig, Duration::from_secs(10));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "rig: {text}");
    let rep: Value =
        serde_json::from_str(text.trim().strip_prefix("rig emulator (realtime): ").unwrap_or_else(|| panic!("{text}")))
            .unwrap();
    for (dir_, k) in [("downlink", "lost"), ("downlink", "duplicated"), ("downlink", "reordered"), ("uplink", "lost")] {
        assert!(rep[dir_][k].as_u64().unwrap() > 0, "{dir_}.{k}: {rep}");
    }
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["diverged"], false, "{s}");
    // Every period flown or skipped; the skips are this host's stalls (a
    // 2-core VM skips 2-15 % of the periods of a 3 s mission, with or
    // without this link's faults: `sffr bench loop` measures them), not the link's.
    let (cycles, skipped) = (s["loop"]["cycles"].as_u64().unwrap(), s["loop"]["skipped_cycles"].as_u64().unwrap());
    assert!((750..=760).contains(&(cycles + skipped)), "{}", s["loop"]);
    assert!(cycles >= 600, "{}", s["loop"]);
}

/// The Python reference rig listening on `url` for the repository's mission.
fn python_rig(url: &str, extra: &[&str]) -> Proc {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    Proc(Some(
        std::process::Command::new("python3")
            .arg(root.join("examples/rig/rig.py"))
            .args(["--listen", url, "--mission", root.join("launch.toml").to_str().unwrap(), "--idle-timeout-s", "30"])
            .args(extra)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
    ))
}

/// `sffr launch` with the HIL plant against the rig at `url`, plus `sets`.
fn launch_hil(url: &str, inst: &str, dir: &std::path::Path, sets: &[&str]) -> Proc {
    let rig = format!("runtime.rig={url}");
    let mut args =
        vec!["launch", "--set", "runtime.plant=hil", "--set", &rig, "--instance", inst, "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    spawn(&args)
}
