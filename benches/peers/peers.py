#!/usr/bin/env python3
"""Peers side by side, in one run on one machine: our dynamics (`sffr bench
dynamics`), Pinocchio (C++ from the `pin` wheel's headers, built here) and
MuJoCo (the `mujoco` wheel: an RK4 and an Euler step at 1 ms, no contacts,
no gravity), on robots/sffr14.urdf, as medians and ratios to ours.

usage: python3 benches/peers/peers.py [--calls N] [--out docs/peers.json]
       python3 benches/peers/peers.py --robots robots/*.urdf --out docs/robots-agreement.json
Needs: target/release/sffr (cargo build --release), g++, and
`pip install pin cmeel-eigen cmeel-urdfdom-headers mujoco`. Each peer that
cannot be set up is skipped with the reason; exit 0 unless ours fails.
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
URDF = os.path.join(ROOT, "robots", "sffr14.urdf")
# The line `sffr bench all --markdown` keeps the rest of docs/performance.md from.
MARKER = "<!-- kept by sffr bench all:"


def ours(calls):
    out = subprocess.run([os.path.join(ROOT, "target", "release", "sffr"), "bench", "dynamics", "--calls", str(calls)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def pinocchio(calls):
    try:
        import cmeel  # noqa: F401  (the wheel's prefix)
        import pinocchio as pin
    except ImportError as e:
        return {"skipped": f"no pin wheel ({e.name}): pip install pin cmeel-eigen cmeel-urdfdom-headers"}
    prefix = os.path.join(os.path.dirname(os.path.dirname(cmeel.__file__)), "cmeel.prefix")
    for need in ["include/eigen3/Eigen/Core", "include/urdfdom_headers/urdf_model/model.h"]:
        if not os.path.exists(os.path.join(prefix, need)):
            return {"skipped": f"{need} missing in {prefix}: pip install cmeel-eigen cmeel-urdfdom-headers"}
    exe = os.path.join(tempfile.gettempdir(), "sffr_pinocchio_bench")
    src = os.path.join(ROOT, "benches", "peers", "pinocchio_bench.cpp")
    # Pinocchio's own build flags for its 25-alternative joint variant; -O3
    # for the x86-64 baseline, as our release build (no -march=native).
    cmd = ["g++", "-O3", "-DNDEBUG", "-std=c++17", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
           "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", f"-I{prefix}/include", f"-I{prefix}/include/eigen3", f"-I{prefix}/include/urdfdom_headers",
           src, f"-L{prefix}/lib", "-lpinocchio_parsers", "-lpinocchio_default", "-lurdfdom_model", "-lconsole_bridge", f"-Wl,-rpath,{prefix}/lib", "-o", exe]
    if not os.path.exists(exe) or os.path.getmtime(exe) < os.path.getmtime(src):
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            return {"skipped": "g++ failed: " + r.stderr[-500:]}
    r = subprocess.run([exe, URDF, str(calls)], capture_output=True, text=True, check=True)
    res = json.loads(r.stdout)
    res["version"] = pin.__version__
    return res


def mjcf_from_urdf(path):
    """The URDF as MJCF: a free base, hinge joints, explicit inertials, no
    geoms (so no contacts), no gravity."""
    u = ET.parse(path).getroot()
    links = {l.get("name"): l for l in u.findall("link")}
    joints = u.findall("joint")
    children = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
    root = next(n for n in links if all(j.find("child").get("link") != n for j in joints))

    def inertial(link):
        i = link.find("inertial")
        o = i.find("origin")
        m = i.find("mass").get("value")
        t = i.find("inertia")
        full = " ".join(t.get(k) for k in ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"])
        pos = o.get("xyz") if o is not None else "0 0 0"
        return f'<inertial pos="{pos}" mass="{m}" fullinertia="{full}"/>'

    def body(name, joint=None):
        link = links[name]
        if joint is None:
            head = f'<body name="{name}"><freejoint/>'
        else:
            o = joint.find("origin")
            if o is not None and o.get("rpy", "0 0 0").split() != ["0", "0", "0"]:
                raise ValueError("joint origins with rotation are not converted")
            head = f'<body name="{name}" pos="{o.get("xyz") if o is not None else "0 0 0"}"><joint name="{joint.get("name")}" type="hinge" axis="{joint.find("axis").get("xyz")}"/>'
        inner = "".join(body(j.find("child").get("link"), j) for j in children.get(name, []))
        return head + inertial(link) + inner + "</body>"

    return ('<mujoco model="sffr14"><option timestep="0.001" gravity="0 0 0"><flag contact="disable" constraint="disable"/></option>'
            f"<worldbody>{body(root)}</worldbody></mujoco>")


def mujoco_bench(calls):
    try:
        import mujoco
        import numpy as np
    except ImportError as e:
        return {"skipped": f"no mujoco wheel ({e.name}): pip install mujoco"}
    model = mujoco.MjModel.from_xml_string(mjcf_from_urdf(URDF))
    out = {"version": mujoco.__version__, "nq": int(model.nq), "nv": int(model.nv)}
    rng = np.random.default_rng(1)
    steps = max(calls // 4, 1000)
    for name, integ in [("rk4_step", mujoco.mjtIntegrator.mjINT_RK4), ("euler_step", mujoco.mjtIntegrator.mjINT_EULER)]:
        model.opt.integrator = integ
        data = mujoco.MjData(model)
        data.qvel[:] = 0.5 * rng.uniform(-1, 1, model.nv)
        data.qfrc_applied[:] = rng.uniform(-1, 1, model.nv)
        per = []
        # Steps in C (mj_step n times per call): the Python call is spread
        # over `batch` steps, as our batches spread the clock reads.
        batch = 100
        for _ in range(20):
            mujoco.mj_step(model, data, nstep=batch)
        for _ in range(max(steps // batch, 1)):
            t = time.perf_counter_ns()
            mujoco.mj_step(model, data, nstep=batch)
            per.append((time.perf_counter_ns() - t) / 1e3 / batch)
        per.sort()
        out[name] = {"p50_us": per[len(per) // 2], "min_us": per[0]}
    # mj_forward ≈ one forward-dynamics evaluation (kinematics, CRB, factor, solve).
    data = mujoco.MjData(model)
    per = []
    for _ in range(max(calls // 100, 10)):
        t = time.perf_counter_ns()
        for _ in range(100):
            mujoco.mj_forward(model, data)
        per.append((time.perf_counter_ns() - t) / 1e3 / 100)
    per.sort()
    out["forward_python_loop"] = {"p50_us": per[len(per) // 2], "min_us": per[0], "note": "one Python call each (binding overhead included)"}
    return out


def random_states(nq, nv, count=5, seed=7):
    """`count` random `plant dyn-eval` states of a robot of `nq` / `nv`."""
    import numpy as np
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(count):
        q = rng.uniform(-1, 1, nq)
        q[3:7] /= np.linalg.norm(q[3:7])
        states.append({"q": q.tolist(), "v": (0.5 * rng.uniform(-1, 1, nv)).tolist(), "tau": rng.uniform(-1, 1, nv).tolist()})
    return states


def dyn_eval(urdf, states):
    """`plant dyn-eval --urdf urdf` on `states`: its results."""
    exe = os.path.join(ROOT, "target", "release", "plant")
    r = subprocess.run([exe, "dyn-eval", "--urdf", urdf], input=json.dumps({"states": states}), capture_output=True, text=True, check=True)
    return json.loads(r.stdout)["results"]


def pinocchio_agreement(urdf, states, ours):
    """Max |difference| / max |value| of qdd (ABA) and H (CRBA), ours
    against Pinocchio's on the same URDF (free-flyer root, no gravity)."""
    import numpy as np
    import pinocchio as pin
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    model.gravity.setZero()
    data = model.createData()
    dq, dh = 0.0, 0.0
    for st, o in zip(states, ours):
        q, v, t = (np.array(st[k]) for k in ("q", "v", "tau"))
        qdd = pin.aba(model, data, q, v, t)
        h = pin.crba(model, data, q)
        h = np.triu(h) + np.triu(h, 1).T
        dq = max(dq, np.max(np.abs(qdd - np.array(o["qdd"]))) / np.max(np.abs(qdd)))
        dh = max(dh, np.max(np.abs(h - np.array(o["H"]))) / np.max(np.abs(h)))
    return {"qdd_rel": dq, "H_rel": dh, "dof": model.nv, "version": pin.__version__}


def robots_agreement(urdfs):
    """Each URDF's dynamics against Pinocchio's, sized from the URDF."""
    import pinocchio as pin
    out = {}
    for urdf in urdfs:
        m = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
        states = random_states(m.nq, m.nv)
        out[os.path.relpath(urdf, ROOT)] = pinocchio_agreement(urdf, states, dyn_eval(urdf, states))
    return out


def cross_check():
    """The three solve the same problem: qdd and H of a few random states
    from `plant dyn-eval` against Pinocchio's ABA/CRBA and MuJoCo's forward
    pass (max |difference|, relative to max |value|)."""
    import numpy as np
    states = random_states(15, 14)
    ours = dyn_eval(URDF, states)
    out = {}
    try:
        out["pinocchio"] = {k: v for k, v in pinocchio_agreement(URDF, states, ours).items() if k.endswith("_rel")}
    except ImportError:
        pass
    try:
        import mujoco
        m = mujoco.MjModel.from_xml_string(mjcf_from_urdf(URDF))
        d = mujoco.MjData(m)
        dq = 0.0
        for st, o in zip(states, ours):
            # MuJoCo's free joint: world-frame linear velocity, body-frame angular; ours: both in base axes.
            q, v, t = (np.array(st[k]) for k in ("q", "v", "tau"))
            d.qpos[:3] = q[:3]
            d.qpos[3:7] = [q[6], q[3], q[4], q[5]]  # wxyz
            d.qpos[7:] = q[7:]
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, d.qpos[3:7])
            rot = rot.reshape(3, 3)
            d.qvel[:3] = rot @ v[:3]
            d.qvel[3:] = v[3:]
            d.qfrc_applied[:3] = rot @ t[:3]
            d.qfrc_applied[3:] = t[3:]
            mujoco.mj_forward(m, d)
            qdd = np.array(o["qdd"])
            # d/dt (R v_b) = R (v̇_b + ω × v_b): MuJoCo's linear acceleration in world axes.
            lin = rot @ (qdd[:3] + np.cross(v[3:6], v[:3]))
            want = np.concatenate([lin, qdd[3:]])
            dq = max(dq, np.max(np.abs(d.qacc - want)) / np.max(np.abs(want)))
        out["mujoco"] = {"qdd_rel": dq}
    except ImportError:
        pass
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "peers.json"))
    ap.add_argument("--markdown", help="also write the table into this file's peers section (e.g. docs/performance.md)")
    ap.add_argument("--robots", nargs="+", metavar="URDF", help="only check these robots' dynamics against Pinocchio (no timing); JSON to --out")
    a = ap.parse_args()
    if a.robots:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
        res = {"date_utc": time.strftime("%Y-%m-%d", time.gmtime()), "commit": commit, "command": "python3 benches/peers/peers.py --robots " + " ".join(a.robots),
               "robots": robots_agreement([os.path.abspath(u) for u in a.robots])}
        with open(a.out, "w") as f:
            json.dump(res, f, indent=2)
            f.write("\n")
        for name, g in res["robots"].items():
            print(f"{name}: {g['dof']} DOF, qdd {g['qdd_rel']:.1e}, H {g['H_rel']:.1e} (Pinocchio {g['version']})")
        return
    res = {
        "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(), "date_utc": time.strftime("%Y-%m-%d", time.gmtime())},
        "ours": ours(a.calls),
        "pinocchio_cpp": pinocchio(a.calls),
        "mujoco": mujoco_bench(a.calls),
        "agreement": cross_check(),
    }
    try:
        res["machine"]["cpu"] = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    with open(a.out, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    o, p, m = res["ours"], res["pinocchio_cpp"], res["mujoco"]
    lines = []
    lines.append("| algorithm | ours p50 (µs) | Pinocchio C++ p50 (µs) | ours / Pinocchio | MuJoCo p50 (µs) | ours / MuJoCo |")
    lines.append("|---|---|---|---|---|---|")
    for k, label in [("mass_matrix_crba", "CRBA (H)"), ("bias_rnea", "RNEA bias b"), ("forward_dynamics_aba", "ABA (forward dynamics)"), ("rk4_step", "RK4 step, 1 ms")]:
        ov = o[k]["p50_us"]
        pv = p.get(k, {}).get("p50_us")
        mv = m.get(k, {}).get("p50_us") if k == "rk4_step" else None
        f = lambda x: f"{x:.3f}" if x is not None else "—"
        r = lambda x: f"{ov / x:.2f}" if x else "—"
        lines.append(f"| {label} | {ov:.3f} | {f(pv)} | {r(pv)} | {f(mv)} | {r(mv)} |")
    if "euler_step" in m:
        lines.append(f"| Euler step, 1 ms (MuJoCo) | — | — | — | {m['euler_step']['p50_us']:.3f} | — |")
    g = res["agreement"]
    if g:
        parts = [f"{k}: qdd {v['qdd_rel']:.1e}" + (f", H {v['H_rel']:.1e}" if "H_rel" in v else "") for k, v in g.items()]
        lines.append("")
        lines.append("The same problem: on 5 random states, `plant dyn-eval`'s qdd and H against each peer's, max |difference| / max |value| — " + "; ".join(parts) + ".")
    table = "\n".join(lines)
    print(table)
    for name in ["pinocchio_cpp", "mujoco"]:
        if "skipped" in res[name]:
            print(f"{name}: skipped: {res[name]['skipped']}", file=sys.stderr)
    if a.markdown:
        section = (
            f"{MARKER} benches/peers/peers.py writes this section -->\n\n"
            f"## Peers side by side ({res['machine']['date_utc']}, {res['machine']['cpu']}, {res['machine']['cores']} cores)\n\n"
            "`python3 benches/peers/peers.py --markdown docs/performance.md` (one run: ours from `sffr bench dynamics`, "
            f"Pinocchio {p.get('version', '?')} in C++ from the `pin` wheel's headers, built -O3 for the x86-64 baseline as our release build, "
            f"MuJoCo {m.get('version', '?')} `mj_step` at 1 ms, 100 steps a call, no contacts, no gravity, free base; JSON: `docs/history/peers.json`). "
            "Same URDF, random states; per-call medians over batches of 100 calls. Ratio < 1: ours is faster. "
            "Pinocchio has no integrator: its RK4 is four ABAs and Lie-group integration written in `benches/peers/pinocchio_bench.cpp`. "
            "MuJoCo's step does more than an ABA (its forward pass builds and factors the mass matrix, computes the passive and actuation terms) "
            "and its RK4 is its own; MuJoCo has no separate CRBA/RNEA entry in this table.\n\n" + table + "\n"
        )
        text = open(a.markdown).read() if os.path.exists(a.markdown) else ""
        # This section runs from its marker to the next kept section (or the end).
        i = text.find(f"{MARKER} benches/peers/peers.py")
        j = text.find(MARKER, i + 1) if i >= 0 else -1
        rest = "\n" + text[j:] if j >= 0 else ""
        text = (text[:i].rstrip("\n") + "\n\n" if i >= 0 else text.rstrip("\n") + "\n\n") + section + rest
        with open(a.markdown, "w") as f:
            f.write(text)
        print(f"wrote the peers section of {a.markdown}", file=sys.stderr)
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
