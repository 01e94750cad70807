//! A flight process that dies mid-mission, as a user's `sffr launch` sees
//! it: started again under the restart policy, warm from its checkpoint
//! (docs/design/warm-restart.md). The faults are injected into the real
//! binary (`SFFR_FLIGHT_FAULT`: SIGKILL to itself or a panic, after the
//! cycle's inputs are journaled) and everything is asserted from outside:
//! exit codes, summary.json, flight.json.

use crate::common::*;
use serde_json::Value;
use std::process::Stdio;
use std::time::Duration;

/// `sffr launch` of `inst` into `dir` with `sets`, the fault `fault` armed; (exit code, output).
fn launch(inst: &str, dir: &std::path::Path, fault: Option<&str>, sets: &[&str]) -> (Option<i32>, String) {
    let mut c = sffr();
    c.args(["launch", "--instance", inst, "--out", dir.to_str().unwrap()]);
    for s in sets {
        c.args(["--set", s]);
    }
    if let Some(f) = fault {
        c.env("SFFR_FLIGHT_FAULT", f);
    }
    let out = wait_output(
        Proc(Some(c.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap())),
        Duration::from_secs(240),
    );
    (out.status.code(), String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr))
}

fn json(dir: &std::path::Path, f: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))).unwrap()
}

/// `a` and `b` equal in every field but the restart records and the
/// figures of time (wall clock, loop, checkpoint cost).
fn assert_identical(a: &Value, b: &Value, what: &str) {
    if let Some(k) = sffr::bench::restart::mission_difference(a, b) {
        panic!("{what}: summary.{k} differs: {} vs {}", a[&k], b[&k]);
    }
}

/// SIGKILL before release, a panic during the reach, SIGKILL while
/// holding: each mission ends with the summary of the undisturbed one,
/// restart fields aside, and each restart is recorded with its outage.
#[test]
fn a_flight_killed_or_panicking_at_any_phase_in_lockstep_leaves_the_mission_identical() {
    let _c = Cleanup;
    let plain_dir = out_dir("rs-plain");
    let (code, out) = launch(&instance("rs-plain"), &plain_dir, None, &[]);
    assert_eq!(code, Some(0), "{out}");
    let plain = json(&plain_dir, "summary.json");
    assert!(plain.get("supervision").is_none(), "no restart, no supervision record");
    for (name, fault, status) in [
        ("rs-kill20", "kill@20", "killed by SIGKILL"),
        ("rs-panic45", "panic@45", "killed by SIGABRT (a panic, or abort)"),
        ("rs-kill70", "kill@70", "killed by SIGKILL"),
    ] {
        let dir = out_dir(name);
        let (code, out) = launch(&instance(name), &dir, Some(fault), &[]);
        assert_eq!(code, Some(0), "{fault}: {out}");
        let s = json(&dir, "summary.json");
        let sup = &s["supervision"];
        assert_eq!(sup["flight_exits"].as_array().unwrap().len(), 1, "{fault}: {sup}");
        assert!(sup["flight_exits"][0].as_str().unwrap().ends_with(status), "{fault}: {sup}");
        let r = &sup["restarts"][0];
        let at: f64 = fault[fault.find('@').unwrap() + 1..].parse().unwrap();
        assert!((r["sim_time_s"].as_f64().unwrap() - at).abs() < 0.01, "{fault}: {r}");
        assert!(r["outage_ms"].as_f64().unwrap() > 0.0, "{fault}: {r}");
        assert_eq!(r["frames_missed"], 0, "lockstep loses no frame: {r}");
        assert_identical(&plain, &s, fault);
    }
}

/// Realtime: the plant flies the truth on (zero after its command
/// timeout) while the flight is restarted; the flight comes back on the
/// frames of its outage's end, and the summary says how long it was out.
#[test]
fn a_realtime_flight_killed_mid_mission_comes_back_after_a_short_outage() {
    let _c = Cleanup;
    let dir = out_dir("rs-rt");
    let (code, out) = launch(
        &instance("rs-rt"),
        &dir,
        Some("kill@4"),
        &["runtime.mode=realtime", "mission.scenario=sine", "mission.duration_s=10"],
    );
    assert_eq!(code, Some(0), "{out}");
    let s = json(&dir, "summary.json");
    let r = &s["supervision"]["restarts"][0];
    let outage = r["outage_ms"].as_f64().unwrap();
    eprintln!(
        "realtime outage {outage:.1} ms, {} frames missed, zero held {} s",
        r["frames_missed"], s["zero_command_s"]
    );
    assert!(outage > 0.0 && outage < 2000.0, "{r}");
    assert!(r["frames_missed"].as_u64().unwrap() >= 1, "the plant flew on meanwhile: {r}");
    assert!(s["aborted"].is_null() && s["diverged"] == false, "{s}");
    assert!((s["duration_s"].as_f64().unwrap() - 10.0).abs() < 0.5, "the mission ran to its end: {}", s["duration_s"]);
    assert_eq!(s["success"], true, "the sine is tracked after the restart: {s}");
}

/// A flight that dies again at once in every process: three restarts
/// within the window, the fourth death ends the mission (exit 3) from the
/// checkpoint, with the summary saying why.
#[test]
fn a_restart_storm_aborts_the_mission_under_the_policy() {
    let _c = Cleanup;
    let dir = out_dir("rs-storm");
    let (code, out) = launch(&instance("rs-storm"), &dir, Some("kill@5+every"), &[]);
    assert_eq!(code, Some(3), "{out}");
    let s = json(&dir, "summary.json");
    let sup = &s["supervision"];
    assert_eq!(sup["flight_exits"].as_array().unwrap().len(), 4, "{sup}");
    let why = sup["gave_up"].as_str().unwrap();
    assert!(why.starts_with("flight restart policy spent: 3 restarts within 60 s"), "{why}");
    assert_eq!(s["aborted"].as_str(), Some(why), "{s}");
    assert_eq!(s["success"], false);
    assert!((s["duration_s"].as_f64().unwrap() - 5.0).abs() < 0.1, "ended where it died: {}", s["duration_s"]);
}

/// The checkpoint a killed flight left, its bytes flipped: the next flight
/// process starts cold, says why (COLD_START, flight.json) and ends the
/// mission cleanly.
#[test]
fn a_corrupted_checkpoint_gives_a_cold_start_that_says_why() {
    let _c = Cleanup;
    let inst = instance("rs-cold");
    let dir = out_dir("rs-cold");
    let d = dir.to_str().unwrap();
    let path = format!("/dev/shm/sffr-{inst}.flight-checkpoint");
    let plant = spawn(&["plant", "run", "--instance", &inst, "--out", d]);
    let mut flight = cmd(&["flight", "run", "--instance", &inst, "--out", d]);
    let out = flight.env("SFFR_FLIGHT_FAULT", "kill@20").output().unwrap();
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(out.status.signal(), Some(9), "{}", String::from_utf8_lossy(&out.stderr));
    let mut bytes = std::fs::read(&path).unwrap();
    for b in bytes.iter_mut().skip(64).step_by(61) {
        *b ^= 0xa5;
    }
    std::fs::write(&path, &bytes).unwrap();
    let out = cmd(&["flight", "run", "--instance", &inst, "--out", d, "--restarted"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("cold start: the checkpoint was refused"), "{err}");
    let f = json(&dir, "flight.json");
    assert_eq!(f["cold_start"], "checkpoint's first frame fails its CRC", "{}", f["cold_start"]);
    wait_ok(plant, Duration::from_secs(30), "plant");
    assert!(!std::path::Path::new(&path).exists(), "the mission's end removes its checkpoint");
}
