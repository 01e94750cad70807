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
    assert_eq!(n, if v["loop"]["cyclictest"].is_null() { 10 } else { 11 });
    let ck = &v["control_step"]["checkpoint"];
    assert!(ck["journal"]["p50_us"].as_f64().unwrap() > 0.0 && ck["snapshot_bytes"].as_u64().unwrap() > 0, "{ck}");
    assert!(v["control_step"]["kernel_paced_over_unpaced_p50"].as_f64().unwrap() > 0.0, "the control kernel is timed");
    for p in ["ours_normal", "ours_realtime", "ours_realtime_spin", "bare_realtime"] {
        assert!(v["loop"][p]["stats"]["cycles"].as_u64().unwrap() > 0, "loop pass {p}");
    }
    assert!(v["control_step"]["paced_rpem_rsmc"]["p50_us"].as_f64().unwrap() > 0.0, "the paced control step is timed");
    assert!(v["sim_speed"]["three_processes_real_time_factor"].as_f64().unwrap() > 0.0);
    // The cost by robot: the default mission's and the four of robots/.
    let dofs: Vec<u64> = v["robots"]["robots"].as_array().unwrap().iter().map(|r| r["dof"].as_u64().unwrap()).collect();
    assert_eq!(dofs, [9, 12, 13, 14, 20]);
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("| IPC one-way") && text.contains("| target |"));
    assert!(text.contains("## How the cost grows with the robot") && text.contains("| arm13 | 13 | 1 |"), "{text}");
}
