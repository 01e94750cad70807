//! The benchmarks run (tiny counts): a smoke test of every part of
//! `sffr bench all`, not of its speed (speed lives in docs/results/performance).

use crate::common::*;

#[test]
fn bench_all_quick_runs_every_part_and_writes_the_report() {
    let _c = Cleanup;
    let dir = out_dir("bench");
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("bench.json");
    let md = dir.join("performance.md");
    let out = sffr()
        .args([
            "bench",
            "all",
            "--quick",
            "--instance",
            &instance("bench"),
            "--out",
            json.to_str().unwrap(),
            "--markdown",
            md.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for k in ["machine", "dynamics", "control_step", "ipc", "loop", "sim_speed", "targets"] {
        assert!(!v[k].is_null(), "{k} missing");
    }
    assert!(v["dynamics"]["forward_dynamics_aba"]["p50_us"].as_f64().unwrap() > 0.0);
    let ipc: Vec<&str> =
        v["ipc"]["results"].as_array().unwrap().iter().map(|r| r["transport"].as_str().unwrap()).collect();
    assert_eq!(ipc, ["iceoryx2", "zenoh", "udp"]);
    assert!(v["ipc"]["results"][0]["samples"].as_u64().unwrap() >= 300);
    // Every target a ratio of the same run; one more where cyclictest ran.
    let n = v["targets"].as_array().unwrap().len();
    assert_eq!(n, if v["loop"]["cyclictest"].is_null() { 11 } else { 12 });
    let ck = &v["control_step"]["checkpoint"];
    assert!(ck["journal"]["p50_us"].as_f64().unwrap() > 0.0 && ck["snapshot_bytes"].as_u64().unwrap() > 0, "{ck}");
    let pt = &v["control_step"]["phase_timing"];
    assert!(pt["direct_us"].as_f64().unwrap() > 0.0 && pt["phases"] == 13, "the timing's own cost: {pt}");
    assert!(v["control_step"]["kernel_paced_over_unpaced_p50"].as_f64().unwrap() > 0.0, "the control kernel is timed");
    for p in ["ours_normal", "ours_realtime", "ours_realtime_spin", "bare_realtime"] {
        assert!(v["loop"][p]["stats"]["cycles"].as_u64().unwrap() > 0, "loop pass {p}");
    }
    assert!(v["control_step"]["paced_rpem_rsmc"]["p50_us"].as_f64().unwrap() > 0.0, "the paced control step is timed");
    assert!(v["sim_speed"]["three_processes_real_time_factor"].as_f64().unwrap() > 0.0);
    // The cost by robot: the default mission's and the five of robots/.
    let dofs: Vec<u64> = v["robots"]["robots"].as_array().unwrap().iter().map(|r| r["dof"].as_u64().unwrap()).collect();
    assert_eq!(dofs, [9, 12, 13, 13, 14, 20]);
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("| IPC one-way") && text.contains("| target |"));
    assert!(text.contains("## How the cost grows with the robot") && text.contains("| arm13 | 13 | 1 |"), "{text}");
}

/// The soak's short form: both legs (three processes, then HIL through
/// the rig emulator) half a minute each, the floor around each; a smoke test of
/// the experiment, not a soak (that is docs/results/soak).
#[test]
fn the_soaks_short_form_flies_both_legs_and_writes_its_page() {
    let _c = Cleanup;
    let dir = out_dir("soak");
    let out = sffr()
        .args(["bench", "soak", "--minutes", "0.5", "--floor-seconds", "2", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: sffr::bench::soak::SoakReport =
        serde_json::from_str(&std::fs::read_to_string(dir.join("soak.json")).unwrap()).unwrap();
    let names: Vec<&str> = r.legs.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["three processes", "hil"]);
    for l in &r.legs {
        // Half a minute ends before the capture's reach: a summary, not a success.
        assert!(l.exit_ok && l.panics == 0 && l.success.is_some(), "{}: {l:?}", l.name);
        let f = l.flight_loop.as_ref().expect("the flight's loop");
        assert!(f.cycles + f.skipped_cycles >= 7_000, "{}: half a minute at 250 Hz: {f:?}", l.name);
        assert_eq!(f.phases.len(), 13, "{}", l.name);
        let procs: Vec<&str> = l.memory.iter().map(|m| m.process.as_str()).collect();
        assert!(procs.contains(&"flight") && procs.contains(&"plant"), "{}: {procs:?}", l.name);
        assert!(l.floor_before.bare.stats.cycles > 0 && l.floor_after.bare.stats.cycles > 0);
        assert_eq!(l.misses_per_minute.len(), 1, "{}", l.name);
        // One block a second of mission time, each a response no shorter than its cycle's execution.
        let b = l.response_blocks.as_ref().expect("the response's block maxima");
        assert!((28..=30).contains(&b.response_max_us.len()) && b.block_periods == 250, "{}: {b:?}", l.name);
        assert!(b.response_max_us.iter().all(|&r| r as f64 >= f.compute_us.p50), "{}: {b:?}", l.name);
        assert!(!l.host_steal_s.is_empty(), "{}", l.name);
    }
    assert!(r.legs[0].plant_loop.is_some(), "the realtime plant's own loop");
    assert!(dir.join("misses-per-minute.png").is_file());
    let page = String::from_utf8_lossy(&out.stdout);
    assert!(page.contains("| estimator |") && page.contains("## hil (0.5 min)"), "{page}");
    assert!(
        page.contains("blocks of 250 periods (1 s each)") && page.contains("blocks, fewer than the 50 a fit needs"),
        "{page}"
    );
}
