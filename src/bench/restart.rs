//! `sffr bench restart`: the warm restart measured as a user meets it —
//! `sffr launch` of the mission, undisturbed and with the flight process
//! killed (SIGKILL) or panicking at each phase (`SFFR_FLIGHT_FAULT`), in
//! realtime and in lockstep; each run's outage, lost frames, time at zero
//! and figures beside the undisturbed run's (docs/design/warm-restart.md).

use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// The faults flown: before release, during the reach, holding.
pub const FAULTS: [&str; 3] = ["kill@20", "panic@45", "kill@70"];

/// One launched mission.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RestartRun {
    /// `runtime.mode`.
    pub mode: String,
    /// `SFFR_FLIGHT_FAULT`, or "none".
    pub fault: String,
    pub success: bool,
    pub cif: f64,
    /// CIF over the undisturbed run's of the same mode.
    pub cif_ratio: f64,
    pub ee_error_final_m: Vec<f64>,
    /// Of the (first) warm restart; absent undisturbed.
    pub outage_ms: Option<f64>,
    pub frames_missed: Option<u64>,
    pub replayed_cycles: Option<u64>,
    /// The plant at zero for want of a command (s).
    pub zero_command_s: f64,
    /// Lockstep: summary.json equal to the undisturbed one but for the
    /// restart records and the figures of time.
    pub identical_to_undisturbed: Option<bool>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RestartReport {
    pub machine: super::all::Machine,
    /// The mission's own figures: its duration (s).
    pub mission_s: f64,
    pub runs: Vec<RestartRun>,
    /// The undisturbed realtime flight's checkpoint: size and cost.
    pub checkpoint: Option<msgs::summary::CheckpointStats>,
}

/// The summary's fields that differ between two flights of one mission
/// for reasons of time alone, and the restart records.
pub const NOT_THE_MISSION: [&str; 7] = [
    "supervision",
    "checkpoint",
    "control_step_us",
    "real_time_factor",
    "loop",
    "sensor_to_command_us",
    "realtime_setup",
];

/// `a` and `b` (summary.json) equal but for [`NOT_THE_MISSION`]: the
/// first field that differs, or None.
pub fn mission_difference(a: &Value, b: &Value) -> Option<String> {
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else { return Some("not a summary".into()) };
    let keys = a.keys().chain(b.keys()).filter(|k| !NOT_THE_MISSION.contains(&k.as_str()));
    keys.into_iter().find(|k| a.get(*k) != b.get(*k)).cloned()
}

/// `sffr launch` of `config` + `sets` in `mode` with `fault`: its summary.
fn launch(config: &Path, sets: &[String], mode: &str, fault: Option<&str>) -> Result<Value, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let tag = format!("rs{}{}", std::process::id(), fault.unwrap_or("none").replace(['@', '+'], "-"));
    let out = std::env::temp_dir().join(format!("sffr-bench-{tag}-{mode}"));
    let mut c = std::process::Command::new(exe);
    c.args(["launch", "--config"]).arg(config);
    c.args(sets.iter().flat_map(|s| ["--set", s.as_str()]));
    c.args(["--set", &format!("runtime.mode={mode}"), "--instance", &tag, "--out"]).arg(&out);
    match fault {
        Some(f) => c.env("SFFR_FLIGHT_FAULT", f),
        None => c.env_remove("SFFR_FLIGHT_FAULT"),
    };
    let st = c.stdout(std::process::Stdio::null()).status().map_err(|e| e.to_string())?;
    let summary = std::fs::read_to_string(out.join("summary.json"));
    let _ = std::fs::remove_dir_all(&out);
    if !st.success() {
        return Err(format!("sffr launch ({mode}, fault {fault:?}) exited with {st}"));
    }
    serde_json::from_str(&summary.map_err(|e| e.to_string())?).map_err(|e| e.to_string())
}

fn run_of(mode: &str, fault: &str, s: &Value, undisturbed: &Value) -> RestartRun {
    let restart = &s["supervision"]["restarts"][0];
    let f64s = |v: &Value| v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default();
    let cif = s["cif"].as_f64().unwrap_or(f64::NAN);
    RestartRun {
        mode: mode.into(),
        fault: fault.into(),
        success: s["success"].as_bool().unwrap_or(false),
        cif,
        cif_ratio: cif / undisturbed["cif"].as_f64().unwrap_or(f64::NAN),
        ee_error_final_m: f64s(&s["ee_error_final_m"]),
        outage_ms: restart["outage_ms"].as_f64(),
        frames_missed: restart["frames_missed"].as_u64(),
        replayed_cycles: restart["replayed_cycles"].as_u64(),
        zero_command_s: s["zero_command_s"].as_f64().unwrap_or(0.0),
        identical_to_undisturbed: (mode == "lockstep").then(|| mission_difference(s, undisturbed).is_none()),
    }
}

/// Every fault of [`FAULTS`] in realtime and in lockstep, each mode's
/// undisturbed mission first. `log` hears each run starting.
pub fn restart(config: &Path, sets: &[String], mut log: impl FnMut(&str)) -> Result<RestartReport, String> {
    let mut runs = Vec::new();
    let mut checkpoint = None;
    let mut mission_s = f64::NAN;
    for mode in ["realtime", "lockstep"] {
        log(&format!("{mode}: undisturbed"));
        let plain = launch(config, sets, mode, None)?;
        mission_s = plain["duration_s"].as_f64().unwrap_or(f64::NAN);
        if mode == "realtime" {
            checkpoint = serde_json::from_value(plain["checkpoint"].clone()).ok();
        }
        runs.push(run_of(mode, "none", &plain, &plain));
        for fault in FAULTS {
            log(&format!("{mode}: {fault}"));
            let s = launch(config, sets, mode, Some(fault))?;
            runs.push(run_of(mode, fault, &s, &plain));
        }
    }
    Ok(RestartReport { machine: super::all::machine(), mission_s, runs, checkpoint })
}

fn opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map_or("—".into(), |v| v.to_string())
}

/// The report's page.
pub fn markdown(r: &RestartReport) -> String {
    let mut m = String::from("# Warm restart\n\n");
    let _ = writeln!(
        m,
        "`sffr launch` of the {:.0} s mission on {} ({} cores): undisturbed, then the flight process killed \
         (SIGKILL) or panicking at the mission time named, restarted by the launcher and warm-started from \
         its checkpoint. Outage: the last command before the crash to the first after it.\n",
        r.mission_s, r.machine.cpu, r.machine.cores
    );
    m.push_str(
        "| mode | fault | success | CIF | CIF / undisturbed | worst end-effector error (m) | outage (ms) | frames missed | cycles replayed | plant at zero (s) | identical summary |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for x in &r.runs {
        let worst = x.ee_error_final_m.iter().fold(0.0f64, |a, v| a.max(*v));
        let _ = writeln!(
            m,
            "| {} | {} | {} | {:.3} | {:.4} | {:.1e} | {} | {} | {} | {:.3} | {} |",
            x.mode,
            x.fault,
            if x.success { "yes" } else { "no" },
            x.cif,
            x.cif_ratio,
            worst,
            x.outage_ms.map_or("—".into(), |o| format!("{o:.1}")),
            opt(x.frames_missed),
            opt(x.replayed_cycles),
            x.zero_command_s,
            x.identical_to_undisturbed.map_or("—", |i| if i { "yes" } else { "no" }),
        );
    }
    if let Some(c) = &r.checkpoint {
        let _ = writeln!(
            m,
            "\nThe checkpoint of the undisturbed realtime flight: a {} byte region, snapshots of {} bytes every {} \
             cycles, journal entries of at most {} bytes; written per cycle p50 {:.2} µs, p99 {:.2} µs; a snapshot \
             p50 {:.1} µs. Its cost beside the control step in one run: `sffr bench control-step` and the \
             performance page.",
            c.region_bytes,
            c.snapshot_bytes,
            c.snapshot_every,
            c.entry_bytes,
            c.write_us.p50,
            c.write_us.p99,
            c.snapshot_us.p50
        );
    }
    m
}
