//! The processes' logs as an operator reads them: structured `tracing`
//! lines on stderr, filtered by RUST_LOG, as JSON with --log-format json.

use crate::common::*;
use std::time::Duration;

#[test]
fn flight_events_are_structured_log_lines_and_json_lines_parse() {
    let _c = Cleanup;
    let inst = instance("log");
    let dir = out_dir("log");
    let d = dir.to_str().unwrap();
    // A realtime flight without a plant for the first 0.6 s of its mission:
    // the plant's frames stop (SIGSTOP) so SAFE is entered and left.
    let common = ["--set", "mission.duration_s=2", "--set", "runtime.mode=realtime", "--instance", inst.as_str()];
    let plant = spawn(&[&["plant", "run", "--out", d][..], &common].concat());
    let mut flight = cmd(&[&["flight", "--log-format", "json", "run", "--out", d][..], &common].concat());
    // iceoryx2's own debug lines, routed into tracing, sometimes came out
    // cut (not valid JSON) or crowded the flight's lines out: 4 of 10 runs
    // failed with them, 0 of 12 without (2026-12-16). Our debug lines stay.
    flight.env("RUST_LOG", "debug,iceoryx2=info");
    let flight =
        Proc(Some(flight.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap()));
    std::thread::sleep(Duration::from_millis(800));
    let pid = plant.0.as_ref().unwrap().id() as i32;
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(pid, libc::SIGSTOP) };
    std::thread::sleep(Duration::from_millis(200));
    unsafe { libc::kill(pid, libc::SIGCONT) };
    let out = wait_output(flight, Duration::from_secs(30));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    let mut lines = Vec::new();
    for l in err.lines().filter(|l| !l.trim().is_empty()) {
        let v: serde_json::Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("not a JSON line ({e}): {l}"));
        lines.push(v);
    }
    let safe: Vec<_> =
        lines.iter().filter(|v| v["message"].as_str().is_some_and(|m| m.starts_with("SAFE entered"))).collect();
    assert!(!safe.is_empty(), "no SAFE entry logged: {err}");
    assert_eq!(safe[0]["level"], "WARN");
    assert!(
        safe[0]["cycle"].as_u64().is_some() && safe[0]["last_frame_cycle"].as_u64().is_some(),
        "structured fields: {}",
        safe[0]
    );
    assert!(lines.iter().any(|v| v["message"].as_str().is_some_and(|m| m.starts_with("SAFE left"))), "{err}");
    assert!(
        lines.iter().any(|v| v["level"] == "DEBUG" || v["level"] == "INFO"),
        "RUST_LOG=debug lets lower levels through"
    );
    // Command results stay on stdout.
    assert!(String::from_utf8_lossy(&out.stdout).contains("wrote "));
}

#[test]
fn the_default_filter_keeps_debug_lines_out() {
    let out =
        cmd(&["sim", "--no-timing", "--set", "mission.duration_s=0.2", "--out", out_dir("logq").to_str().unwrap()])
            .env_remove("RUST_LOG")
            .output()
            .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("DEBUG") && !err.contains("TRACE"), "{err}");
}
