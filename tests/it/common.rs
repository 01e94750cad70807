//! Helpers shared by the cross-process tests.
#![allow(dead_code)]

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub fn sffr() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sffr"));
    // cargo test built every binary and holds the build lock: the
    // launcher must not rebuild its siblings under it.
    c.env_remove("CARGO");
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// A workspace binary (`plant`, `flight`, `ground`) beside `sffr`.
pub fn bin(name: &str) -> Command {
    let p = std::path::Path::new(env!("CARGO_BIN_EXE_sffr")).with_file_name(name);
    assert!(
        p.is_file(),
        "{} is not built (cargo test --workspace builds every binary: each package has integration tests)",
        p.display()
    );
    let mut c = Command::new(p);
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// `args[0]` names the binary (`plant`, `flight`, `ground`, else `sffr`
/// with all of `args`).
pub fn cmd(args: &[&str]) -> Command {
    match args.first().copied() {
        Some(b @ ("plant" | "flight" | "ground")) => {
            let mut c = bin(b);
            c.args(&args[1..]);
            c
        }
        _ => {
            let mut c = sffr();
            c.args(args);
            c
        }
    }
}

/// The mission of the repository's launch.toml with `sets`.
pub fn config(sets: &[&str]) -> msgs::LaunchConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    msgs::LaunchConfig::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("launch.toml"), &sets).unwrap()
}

/// `dir/summary.json` joined by `sffr summary` from the `flight.json` and
/// `plant.json` that separately started processes wrote there.
pub fn joined_summary(dir: &std::path::Path, sets: &[&str]) -> Value {
    let mut args = vec!["summary"];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.push(dir.to_str().unwrap());
    let out = sffr().args(&args).output().unwrap();
    assert!(out.status.success(), "sffr summary: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `udp://127.0.0.1:PORT` with a port free right now.
pub fn free_udp_url() -> String {
    let port = std::net::UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    format!("udp://127.0.0.1:{port}")
}

pub fn instance(name: &str) -> String {
    format!("t{}-{name}", std::process::id())
}

pub fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sffr-proc-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// On drop, removes what dead processes left in shared memory (iceoryx2
/// dead-node cleanup), so a failed or killed test leaves nothing behind.
pub struct Cleanup;

impl Drop for Cleanup {
    fn drop(&mut self) {
        let _ = runtime::Bus::new("cleanup", "test-cleanup");
    }
}

/// A child process that is killed if the test ends (or panics) first.
pub struct Proc(pub Option<Child>);

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

pub fn spawn(args: &[&str]) -> Proc {
    Proc(Some(cmd(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()))
}

pub fn wait_ok(mut p: Proc, limit: Duration, what: &str) {
    let t = Instant::now();
    let c = p.0.as_mut().unwrap();
    loop {
        if let Some(s) = c.try_wait().unwrap() {
            let out = p.0.take().unwrap().wait_with_output().unwrap();
            assert!(
                s.success(),
                "{what} failed: {}\n{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            return;
        }
        if t.elapsed() > limit {
            panic!("{what} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The process's output once it exits (killed after `limit`).
pub fn wait_output(mut p: Proc, limit: Duration) -> std::process::Output {
    let t = Instant::now();
    let mut c = p.0.take().unwrap();
    while t.elapsed() < limit {
        if c.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = c.kill();
    c.wait_with_output().unwrap()
}

pub fn sim_summary(sets: &[&str], name: &str) -> Value {
    let dir = out_dir(name);
    let mut args = vec!["sim", "--no-timing", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    let out = sffr().args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Same numbers to 1e-9, timing figures (`loop`, the checkpoint's cost) aside, and what only
/// one side can have: `gain_error` (the in-process run alone sees both the
/// estimator and the truth) and `tracking_source` (a HIL rig's tracking
/// comes from its sensor frames — equal numbers with noise-free sensors).
pub fn assert_same(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in y {
                if matches!(
                    k.as_str(),
                    "control_step_us"
                        | "real_time_factor"
                        | "loop"
                        | "gain_error"
                        | "tracking_source"
                        | "sensor_to_command_us"
                        | "rig_to_command_us"
                        | "checkpoint"
                ) {
                    continue;
                }
                assert_same(&x[k], v, &format!("{path}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                assert_same(u, v, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{path}: {x} vs {y}");
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}
