#!/usr/bin/env python3
"""The on-off thrusters' amplitude and minimum on-time, swept for every law.

For each amplitude scale (A = scale x the plan's mean |u_nom| per base
axis) and minimum on-time, one seeded `sffr sweep` campaign on
capture/onoff (mass, target, sensor, actuator and rate draws as
`sffr sweep` makes them; the same seeds in every cell), then one table of
success, CIF, impulse CIF, end-effector error and valve events per law.

    cargo build --release
    python3 benches/onoff_sweep.py --runs 10 --out docs/history/onoff-sweep

With `--cluster-thrusts 0.5,1,2,4` the first axis is the rated thrust of
each thruster of a twelve-thruster cluster (`actuators.onoff.cluster`,
lever arm `actuators.onoff.cluster.arm_m`) instead of the amplitude scale;
the impulse CIF is then the cluster's propellant over the least thrust
that flies the plan.

Writes OUT/<cell>/ (each campaign's sweep.json and sweep.md),
OUT/onoff-sweep.json and OUT/onoff-sweep.md. Extra `--set`s pass through
(e.g. `--set profile=noise-free`).
"""
import argparse
import json
import pathlib
import subprocess
import sys
import time

SCALES = [1, 2, 5, 10, 20]
MIN_ON_S = [0.01, 0.02, 0.05]
LAWS = "rsmc,csmc,bl-smc,st-smc,ctc-pd"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--out", default="out/onoff-sweep")
    ap.add_argument("--sffr", default="target/release/sffr")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--scales", default=",".join(map(str, SCALES)), help="amplitude scales, comma-separated")
    ap.add_argument("--cluster-thrusts", default=None, help="thrust per thruster of a cluster (N), comma-separated: sweep these instead of the scales")
    ap.add_argument("--min-on-ms", default=",".join(str(int(m * 1000)) for m in MIN_ON_S), help="minimum on-times (ms), comma-separated")
    a = ap.parse_args()
    cluster = a.cluster_thrusts is not None
    scales = [float(x) if "." in x else int(x) for x in (a.cluster_thrusts if cluster else a.scales).split(",")]
    key = "actuators.onoff.cluster.thrust_n" if cluster else "actuators.onoff.amplitude_scale"
    label = (lambda x: f"{x} N") if cluster else (lambda x: f"× {x}")
    min_ons = [int(x) / 1000 for x in a.min_on_ms.split(",")]
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cells = []
    t0 = time.monotonic()
    for scale in scales:
        for min_on in min_ons:
            name = f"{'t' if cluster else 'a'}{scale}-on{int(min_on * 1000)}ms"
            sets = ["mission.base_actuators=onoff", f"{key}={scale}", f"actuators.onoff.min_on_s={min_on}"] + a.sets
            cmd = [a.sffr, "sweep", "--runs", str(a.runs), "--controllers", LAWS, "--out", str(out / name)]
            for s in sets:
                cmd += ["--set", s]
            t = time.monotonic()
            r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if r.returncode != 0:
                sys.exit(f"{' '.join(cmd)}: exit {r.returncode}\n{r.stderr}")
            for png in (out / name).glob("sweep_*.png"):
                png.unlink()  # the cells' tables are the result; 15 sets of plots are 7 MB
            sweep = json.loads((out / name / "sweep.json").read_text())
            cells.append({"scale": scale, "min_on_s": min_on, "dir": name, "wall_s": round(time.monotonic() - t, 1), "aggregates": sweep["aggregates"]})
            print(f"{name}: {cells[-1]['wall_s']} s", file=sys.stderr)
    (out / "onoff-sweep.json").write_text(json.dumps({"runs_per_cell": a.runs, "axis": key, "sets": a.sets, "cells": cells}, indent=1) + "\n")
    laws = [g["controller"] for g in cells[0]["aggregates"]]
    lines = [
        "# On-off thrusters: " + ("a twelve-thruster cluster, thrust per thruster" if cluster else "amplitude") + " x minimum on-time, every law",
        "",
        f"`python3 benches/onoff_sweep.py --runs {a.runs} " + (f"--cluster-thrusts {a.cluster_thrusts}" if cluster else f"--scales {a.scales}") + f" --min-on-ms {a.min_on_ms}" + "".join(f" --set {s}" for s in a.sets) + f"` ({len(cells)} cells x {a.runs} seeded draws x {len(laws)} laws, {time.monotonic() - t0:.0f} s).",
        "Each cell is one `sffr sweep` campaign on capture/onoff (its draws: flight-model mass ±20 %, target offset and velocity, sensor noise, servo thresholds, control rate); " + ("twelve thrusters of the rated thrust in the decoupled layout, the base wrench allocated to them at the least thrust; impulse CIF = propellant (Σ thrust × open time) over the least thrust along the plan." if cluster else "amplitude A = scale × the plan's mean |u_nom| per base axis (at least `amplitude_min`)."),
        "Cells: success % / CIF median / impulse CIF median / valve events median (CIF and impulse over the runs that did not diverge).",
        "",
    ]
    for law in laws:
        lines += [f"## {law.upper()}", "", ("| thrust \\ min on-time | " if cluster else "| scale \\ min on-time | ") + " | ".join(f"{int(m * 1000)} ms" for m in min_ons) + " |", "|---|" + "---|" * len(min_ons)]
        for scale in scales:
            row = []
            for min_on in min_ons:
                c = next(c for c in cells if c["scale"] == scale and c["min_on_s"] == min_on)
                g = next(g for g in c["aggregates"] if g["controller"] == law)
                fmt = lambda x: "—" if x is None or x != x else f"{x:.2f}"
                row.append(f"{100 * g['success_rate']:.0f} % / {fmt(g['cif_median'])} / {fmt(g['impulse_cif_median'])} / {fmt(g['valve_switches_median']).split('.')[0]}")
            lines.append(f"| {label(scale)} | " + " | ".join(row) + " |")
        lines.append("")
    lines += ["## All laws", "", ("| thrust" if cluster else "| scale") + " | min on-time | laws at 100 % | worst success | median of the laws' CIF medians | median of the laws' impulse CIF medians |", "|---|---|---|---|---|---|"]
    for c in cells:
        ag = c["aggregates"]
        full = sum(1 for g in ag if g["success_rate"] == 1.0)
        worst = min(g["success_rate"] for g in ag)
        med = lambda v: sorted(v)[len(v) // 2]
        cifs = [g["cif_median"] for g in ag if isinstance(g["cif_median"], (int, float))]
        imps = [g["impulse_cif_median"] for g in ag if isinstance(g["impulse_cif_median"], (int, float))]
        lines.append(f"| {label(c['scale'])} | {int(c['min_on_s'] * 1000)} ms | {full}/{len(ag)} | {100 * worst:.0f} % | {med(cifs) if cifs else float('nan'):.2f} | {med(imps) if imps else float('nan'):.2f} |")
    (out / "onoff-sweep.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
