#!/usr/bin/env python3
"""Simulation speed of two builds, interleaved (the machine's load drifts;
pairs see the same load): the default mission in one process (`sffr sim`)
and as three processes in lockstep (`sffr launch`), N pairs, medians.

    python3 benches/sim_ab.py --before OLD/target/release/sffr --before-config OLD/launch.toml \
        [--after target/release/sffr] [--after-config launch.toml] [--pairs 6] [--out ab.json]

Wall time of each whole command (setup, the mission, the reports), as a
user sees it; `sffr sim` also writes its timeseries CSV.
"""
import argparse, json, statistics, subprocess, tempfile, time, os

ap = argparse.ArgumentParser()
ap.add_argument("--before", required=True)
ap.add_argument("--before-config", required=True)
ap.add_argument("--after", default="target/release/sffr")
ap.add_argument("--after-config", default="launch.toml")
ap.add_argument("--pairs", type=int, default=6)
ap.add_argument("--out")
a = ap.parse_args()
builds = {"before": (a.before, a.before_config), "after": (a.after, a.after_config)}
res = {k: {"sim_s": [], "launch_s": []} for k in builds}
tmp = tempfile.mkdtemp(prefix="sffr-ab-")
for i in range(a.pairs):
    for k, (exe, cfg) in builds.items():
        t = time.monotonic()
        subprocess.run([exe, "sim", "--no-timing", "--config", cfg, "--out", os.path.join(tmp, "sim-" + k)], check=True, capture_output=True)
        res[k]["sim_s"].append(time.monotonic() - t)
        t = time.monotonic()
        subprocess.run([exe, "launch", "--config", cfg, "--set", "runtime.mode=lockstep", "--instance", f"ab{os.getpid()}{k}{i}",
                        "--out", os.path.join(tmp, "launch-" + k)], check=True, capture_output=True)
        res[k]["launch_s"].append(time.monotonic() - t)
for k in builds:
    for w in ("sim_s", "launch_s"):
        m = statistics.median(res[k][w])
        res[k][w + "_median"] = m
        print(f"{k:6} {w[:-2]:6} median {m:.3f} s  runs " + " ".join(f"{x:.3f}" for x in res[k][w]))
if a.out:
    with open(a.out, "w") as f:
        json.dump(res, f, indent=2)
