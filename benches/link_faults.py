#!/usr/bin/env python3
"""What the flight does as the HIL link degrades: realtime captures against
the realtime rig emulator with injected loss, delay/jitter, duplication and
reordering (both directions), one run per level; a markdown table on stdout.

usage: python3 benches/link_faults.py [--seconds 10]   (after cargo build --release)
"""
import argparse
import json
import os
import socket
import subprocess
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
BIN = os.path.join(ROOT, "target", "release")

LEVELS = [
    ("perfect", {}),
    ("loss 10 %", {"loss": 0.1}),
    ("loss 30 %", {"loss": 0.3}),
    ("loss 50 %", {"loss": 0.5}),
    ("loss 80 %", {"loss": 0.8}),
    ("delay 4 ms + jitter 4 ms", {"delay-ms": 4, "jitter-ms": 4}),
    ("delay 20 ms + jitter 20 ms", {"delay-ms": 20, "jitter-ms": 20}),
    ("duplicate 30 %", {"duplicate": 0.3}),
    ("reorder 30 %", {"reorder": 0.3}),
    ("all: loss 10 %, 4+4 ms, dup 10 %, reorder 10 %", {"loss": 0.1, "delay-ms": 4, "jitter-ms": 4, "duplicate": 0.1, "reorder": 0.1}),
]


def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def run(name, faults, seconds, i):
    port = free_port()
    url = f"udp://127.0.0.1:{port}"
    args = [os.path.join(BIN, "plant"), "rig-emulator", "--listen", url, "--set", "runtime.mode=realtime", "--idle-timeout-s", "20"]
    for k, v in faults.items():
        args += [f"--{k}", str(v)]
    rig = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    out = tempfile.mkdtemp(prefix="sffr-linkfaults-")
    launch = subprocess.run([os.path.join(BIN, "sffr"), "launch", "--set", "runtime.plant=hil", "--set", "runtime.mode=realtime", "--set", f"runtime.rig={url}",
                             "--set", f"mission.duration_s={seconds}", "--instance", f"lf{os.getpid()}-{i}", "--out", out], capture_output=True, text=True, timeout=seconds + 120)
    try:
        rig_out, _ = rig.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        rig.kill()
        rig_out = ""
    rep = {}
    for line in rig_out.splitlines():
        if line.startswith("rig emulator (realtime): "):
            rep = json.loads(line.split(": ", 1)[1])
    try:
        s = json.load(open(os.path.join(out, "summary.json")))
    except OSError:
        s = {}
    lp = s.get("loop", {})
    return {
        "level": name,
        "exit": launch.returncode,
        "diverged": s.get("diverged"),
        "duration_s": s.get("duration_s"),
        "safe_entries": lp.get("safe_entries"),
        "misses": lp.get("deadline_misses"),
        "cycles": lp.get("cycles"),
        "tracking_rms_max": max(s.get("tracking_rms", [float("nan")])) if s else None,
        "sensor_age_p99_us": lp.get("sensor_age_us", {}).get("p99"),
        "round_trip_p50_us": (rep.get("round_trip_us") or {}).get("p50"),
        "frames_lost": rep.get("downlink", {}).get("lost"),
        "commands_lost": rep.get("uplink", {}).get("lost"),
        "timeout_periods": rep.get("timeout_periods"),
        "error": launch.stderr.strip().splitlines()[-1] if launch.returncode else "",
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    a = ap.parse_args()
    rows = [run(n, f, a.seconds, i) for i, (n, f) in enumerate(LEVELS)]
    print("| link | exit | diverged | SAFE entries | misses / cycles | worst tracking RMS | sensor age p99 | round trip p50 | frames lost / commands lost | rig zero-actuation periods |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    f = lambda x, fmt: (fmt.format(x) if isinstance(x, (int, float)) else "—")
    for r in rows:
        print(f"| {r['level']} | {r['exit']} | {r['diverged']} | {r['safe_entries']} | {r['misses']} / {r['cycles']} | {f(r['tracking_rms_max'], '{:.2e}')} | {f(r['sensor_age_p99_us'], '{:.0f} µs')} | {f(r['round_trip_p50_us'], '{:.0f} µs')} | {r['frames_lost']} / {r['commands_lost']} | {r['timeout_periods']} |")
    print()
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
