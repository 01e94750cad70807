//! The loops' timing as a reviewer checks it, on the real binaries: a
//! stall injected into one named phase of one cycle (`SFFR_FLIGHT_FAULT=
//! stall:PHASE:MS@T`) must come back as that phase's high-water mark at
//! that cycle, in `summary.json` and in the telemetry the ground recorded
//! alike; the phases add up to the execution time; the realtime plant
//! reports its own loop (docs/design/timing.md).

use crate::common::*;
use flight::app::FLIGHT_PHASES;
use ground::Recording;
use msgs::messages::LoopStats;
use msgs::timing::CyclePhase;
use std::time::Duration;

const STALL_AT_S: f64 = 1.0;
const STALL_MS: f64 = 30.0;

/// A 2 s realtime mission at 250 Hz, recorded, its estimator stalled 30 ms
/// once at 1 s: seven deadlines at least (30 ms over 4 ms periods). No other
/// phase may come near it, even on a loaded CI host.
fn stalled_mission(name: &str) -> (serde_json::Value, Recording) {
    let _c = Cleanup;
    let (inst, dir) = (instance(name), out_dir(name));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap");
    let mut c = cmd(&["launch", "--instance", &inst, "--out", dir.to_str().unwrap()]);
    c.args(["--set", "mission.duration_s=2", "--set", "runtime.mode=realtime", "--record", file.to_str().unwrap()]);
    c.env("SFFR_FLIGHT_FAULT", format!("stall:estimator:{STALL_MS}@{STALL_AT_S}"));
    let p = Proc(Some(c.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap()));
    wait_ok(p, Duration::from_secs(90), "stalled realtime launch");
    let s = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    (s, Recording::open(&file).unwrap())
}

#[test]
fn a_stalled_phase_is_named_with_its_cycle_in_the_summary_and_the_telemetry() {
    let (s, rec) = stalled_mission("tm-stall");
    let l: LoopStats = serde_json::from_value(s["loop"].clone()).expect("the flight's loop statistics");
    let e = l.phase(CyclePhase::Estimator).expect("the estimator is timed");
    // The stalled cycle: the first on a frame at or past 1 s.
    assert!(e.us.max >= STALL_MS * 1e3, "the stall is the estimator's worst: {e:?}");
    assert!((STALL_AT_S..STALL_AT_S + 0.05).contains(&e.worst.time_s), "{e:?}");
    let last = rec.telemetry.last().expect("telemetry recorded");
    // Its cycle is the telemetry's numbering: the next telemetry is as
    // many periods later in mission time (the stall's skipped ones aside).
    let next = rec.telemetry.iter().find(|t| t.cycle >= e.worst.cycle).expect("telemetry after the stall");
    let periods = (next.header.sim_time_s - e.worst.time_s) / 0.004;
    let cycles = (next.cycle - e.worst.cycle) as f64;
    assert!(
        (periods - cycles).abs() <= STALL_MS / 4.0 + 1.0,
        "cycle {} at {} s vs telemetry {next:?}",
        e.worst.cycle,
        e.worst.time_s
    );
    // The whole cycle and its response have their worst there too, and
    // nothing else of it ran as long: the stall is not someone else's.
    assert_eq!((l.compute_worst.cycle, l.response_worst.cycle), (e.worst.cycle, e.worst.cycle), "{l:?}");
    for p in l.phases.iter().filter(|p| p.phase != e.phase) {
        assert!(p.us.max < STALL_MS * 1e3 / 2.0, "{}: {:?}", p.name(), p.us);
    }
    // Phases back to back: the stalled cycle's execution is its phases'
    // sum, so at least the stall and at most every phase's worst together.
    let all_worst: f64 = l.phases.iter().map(|p| p.us.max).sum();
    assert!(l.compute_us.max >= e.us.max && l.compute_us.max <= all_worst * 1.01, "{l:?}");
    assert!(l.deadline_misses >= 7, "a 30 ms stall at 4 ms periods misses: {l:?}");
    // The telemetry the ground recorded carries the same worst case (its
    // last message: the end of the mission, after the stall).
    let t = &last.loop_stats;
    assert_eq!(t.phase(CyclePhase::Estimator).map(|p| p.worst), Some(e.worst));
    assert_eq!(t.phase(CyclePhase::Estimator).map(|p| p.us.max), Some(e.us.max));
    // Every phase of the flight's cycle ran and was timed, in order.
    let names: Vec<_> = l.phases.iter().map(|p| p.name()).collect();
    let want: Vec<_> = FLIGHT_PHASES.iter().map(|p| p.name()).collect();
    assert_eq!(names, want);
    // The plant's own clock: its steps and their phases, 2 s at 1 kHz.
    let pl: LoopStats = serde_json::from_value(s["plant_loop"].clone()).expect("the plant's loop statistics");
    let names: Vec<_> = pl.phases.iter().map(|p| p.name()).collect();
    assert_eq!(names, ["plant_commands", "integrate", "sense", "publish"]);
    assert!(pl.cycles + pl.skipped_cycles >= 1900, "{pl:?}");
    let integrate = pl.phase(CyclePhase::Integrate).unwrap();
    assert!(integrate.us.samples >= pl.cycles && integrate.us.p50 > 0.0, "{integrate:?}");
}
