#!/usr/bin/env python3
"""A reference HIL rig outside Rust, written from docs/interfaces/hil-protocol.md
alone (Python standard library only): its own datagram framing, CRC-32,
postcard encoder and decoder, and a simple lockstep plant.

    python3 examples/rig/rig.py --listen udp://127.0.0.1:47100 [--mission launch.toml]

The plant is deliberately not our simulator (a rig vendor's would not be):
the mission's robot read from its URDF (`robot.urdf`, sffr14's when
empty), flown as a rigid base (the whole robot's mass and its inertia about
the base origin at home, diagonal, force and moment in base axes) and each joint an
independent rotor (torque over its subtree's inertia about its axis at
home), no coupling between them, integrated with semi-implicit Euler at
`plant.rate_hz`; the end-effectors (`robot.end_effectors`) by forward
kinematics of the URDF's tree. It starts in the mission's initial state,
read from the mission file (`robot.home_rad`, `target.position_m` and
`velocity_mps`), as the document requires; its own size is what it
announces in its frames, so a bridge flying another robot refuses it.

Lockstep (document, "Exchange" 2): answers each HELLO with its current
frame (same Header.sequence; the robot HELLO names stamped in its header), applies each command that answers its last
frame for one control period and sends the next frame; ignores stale ones;
refuses (counts, applies zero) a command of another schema or robot, non-finite, or
beyond 10 x the actuator limit, or of an unknown mode; stops on END.
Prints one JSON line of counts when it stops. Exit 0 on END, 1 on idle
timeout.
"""
import argparse
import json
import math
import socket
import struct
import sys
import time
import os
import tomllib
import xml.etree.ElementTree as ET
import zlib

MAGIC = b"SFHI"
VERSION = 3
HELLO, SENSOR_FRAME, ACTUATOR_COMMAND = 1, 2, 3
SCHEMA_VERSION = 6
NORMAL, SAFE, END = 0, 1, 2
MAX_DATAGRAM = 1472


# --- postcard (docs: u32/u64 as LEB128 varints, u8 a byte, f64 as 8 bytes LE, fixed arrays without a
# length, the robot's arrays (seq) with a varint length first) ---

def put_varint(out, v):
    while True:
        b = v & 0x7F
        v >>= 7
        if v:
            out.append(b | 0x80)
        else:
            out.append(b)
            return


def put_f64(out, x):
    out += struct.pack("<d", x)


class Reader:
    def __init__(self, b):
        self.b, self.i = b, 0

    def varint(self):
        v, shift = 0, 0
        while True:
            if self.i >= len(self.b) or shift > 63:
                raise ValueError("truncated or overlong varint")
            c = self.b[self.i]
            self.i += 1
            v |= (c & 0x7F) << shift
            if not c & 0x80:
                return v
            shift += 7

    def byte(self):
        if self.i >= len(self.b):
            raise ValueError("truncated u8")
        self.i += 1
        return self.b[self.i - 1]

    def f64(self):
        if self.i + 8 > len(self.b):
            raise ValueError("truncated f64")
        (x,) = struct.unpack_from("<d", self.b, self.i)
        self.i += 8
        return x


# --- datagrams (docs: "Datagram layout") ---

def datagram(kind, seq, payload=b""):
    head = MAGIC + bytes([VERSION, kind]) + struct.pack("<QH", seq, len(payload)) + payload
    return head + struct.pack("<I", zlib.crc32(head) & 0xFFFFFFFF)


def parse_datagram(d):
    """(kind, datagram sequence, payload) or None for anything malformed."""
    if len(d) < 20 or d[:4] != MAGIC or d[4] != VERSION or d[5] not in (HELLO, SENSOR_FRAME, ACTUATOR_COMMAND):
        return None
    seq, n = struct.unpack_from("<QH", d, 6)
    if len(d) != 16 + n + 4 or struct.unpack_from("<I", d, 16 + n)[0] != zlib.crc32(d[: 16 + n]) & 0xFFFFFFFF:
        return None
    return d[5], seq, d[16 : 16 + n]


def read_robot(r):
    """RobotId: dof u16 (varint), joints u8, end_effectors u8, layout_crc u32 (varint)."""
    return {"dof": r.varint(), "joints": r.byte(), "end_effectors": r.byte(), "layout_crc": r.varint()}


def decode_hello(p):
    """HELLO's payload: the mission's RobotId."""
    r = Reader(p)
    robot = read_robot(r)
    if r.i != len(p):
        raise ValueError("trailing bytes")
    return robot


def decode_command(p):
    """ActuatorCommand: Header, command seq<f64> (dof long), mode u32, sensor_sequence u64."""
    r = Reader(p)
    h = {"schema_version": r.varint()}
    h["robot"] = read_robot(r)
    h.update({"sequence": r.varint(), "sim_time_s": r.f64(), "sender_mono_ns": r.varint()})
    n = r.varint()
    if n > 32:
        raise ValueError("command longer than its capacity")
    c = {"header": h, "command": [r.f64() for _ in range(n)], "mode": r.varint(), "sensor_sequence": r.varint()}
    if r.i != len(p):
        raise ValueError("trailing bytes")
    return c


def encode_frame(f):
    """SensorFrame: Header, Measurement (field table order), energy_per_actuator_j, rejected_commands."""
    out = bytearray()
    h = f["header"]
    put_varint(out, h["schema_version"])
    robot = h["robot"]
    put_varint(out, robot["dof"])
    out += bytes([robot["joints"], robot["end_effectors"]])
    put_varint(out, robot["layout_crc"])
    put_varint(out, h["sequence"])
    put_f64(out, h["sim_time_s"])
    put_varint(out, h["sender_mono_ns"])
    m = f["measurement"]
    seqs = {"joint_angle_rad", "joint_rate_radps", "ee_position_m", "ee_velocity_mps", "ee_quat_xyzw", "ee_rate_radps",
            "applied"}
    for key in ["time_s", "base_position_m", "base_quat_xyzw", "base_twist", "joint_angle_rad", "joint_rate_radps",
                "ee_position_m", "ee_velocity_mps", "ee_quat_xyzw", "ee_rate_radps", "target_rel_position_m",
                "target_rel_velocity_mps", "applied", "energy_j", "thruster_impulse_ns"]:
        v = m[key]
        if key in seqs:
            put_varint(out, len(v))
        for x in flatten(v):
            put_f64(out, x)
    for s in m["switches"]:
        put_varint(out, s)
    put_varint(out, len(f["energy_per_actuator_j"]))
    for x in f["energy_per_actuator_j"]:
        put_f64(out, x)
    put_varint(out, f["rejected_commands"])
    return bytes(out)


def flatten(v):
    if isinstance(v, (list, tuple)):
        for x in v:
            yield from flatten(x)
    else:
        yield float(v)


# --- small 3D helpers ---

def rot_axis(axis, a):
    """Rotation by angle a about the unit vector axis (Rodrigues)."""
    x, y, z = axis
    c, s, t = math.cos(a), math.sin(a), 1.0 - math.cos(a)
    return [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]


def rot_rpy(r, p, y):
    """URDF's fixed-axis roll, pitch, yaw: Rz(y) Ry(p) Rx(r)."""
    return mat_mul(rot_axis([0, 0, 1], y), mat_mul(rot_axis([0, 1, 0], p), rot_axis([1, 0, 0], r)))


def transpose(a):
    return [list(col) for col in zip(*a)]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def add(a, b):
    return [x + y for x, y in zip(a, b)]


def quat_to_mat(q):
    x, y, z, w = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def mat_to_quat(r):
    """Unit quaternion [x, y, z, w] of a rotation matrix (Shepperd: the largest of 1 + trace and the diagonal)."""
    t = r[0][0] + r[1][1] + r[2][2]
    if t >= max(r[0][0], r[1][1], r[2][2]):
        w = math.sqrt(1.0 + t) / 2
        q = [(r[2][1] - r[1][2]) / (4 * w), (r[0][2] - r[2][0]) / (4 * w), (r[1][0] - r[0][1]) / (4 * w), w]
    else:
        i = max(range(3), key=lambda k: r[k][k])
        j, k = (i + 1) % 3, (i + 2) % 3
        v = [0.0] * 3
        v[i] = math.sqrt(1.0 + r[i][i] - r[j][j] - r[k][k]) / 2
        v[j] = (r[j][i] + r[i][j]) / (4 * v[i])
        v[k] = (r[k][i] + r[i][k]) / (4 * v[i])
        q = v + [(r[k][j] - r[j][k]) / (4 * v[i])]
    n = math.sqrt(sum(x * x for x in q))
    return [x / n for x in q]


def rotation_rate(r_from, r_to, dt):
    """The constant inertial angular velocity that turns r_from into r_to in dt: the rotation vector of r_to r_fromᵀ over dt."""
    d = mat_mul(r_to, transpose(r_from))
    v = [(d[2][1] - d[1][2]) / 2, (d[0][2] - d[2][0]) / 2, (d[1][0] - d[0][1]) / 2]
    s = math.sqrt(dot(v, v))
    angle = math.atan2(s, (d[0][0] + d[1][1] + d[2][2] - 1) / 2)
    k = angle / s if s > 1e-12 else 1.0
    return [x * k / dt for x in v]


def quat_step(q, w_body, dt):
    """q ⊗ exp(ω dt / 2) for ω in base axes (the body rotates about its own axes)."""
    x1, y1, z1, w1 = q
    n = math.sqrt(sum(w * w for w in w_body))
    if n * dt < 1e-12:
        return list(q)
    s = math.sin(n * dt / 2) / n
    x2, y2, z2, w2 = w_body[0] * s, w_body[1] * s, w_body[2] * s, math.cos(n * dt / 2)
    r = [w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
         w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
         w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2]
    norm = math.sqrt(sum(v * v for v in r))
    return [v / norm for v in r]


def floats(text, default):
    return [float(x) for x in text.split()] if text else list(default)


class Robot:
    """A URDF's tree: links (mass, centre of mass, inertia), joints in the
    stack's coordinate order (file order, each once its parent is placed),
    fixed joints folded in; revolute and continuous joints only."""

    def __init__(self, path, end_effectors):
        root = ET.parse(path).getroot()
        self.links = {}
        for l in root.findall("link"):
            i = l.find("inertial")
            mass, com, inertia = 0.0, [0.0] * 3, [[0.0] * 3 for _ in range(3)]
            if i is not None:
                mass = float(i.find("mass").get("value"))
                o = i.find("origin")
                com = floats(o.get("xyz") if o is not None else "", [0, 0, 0])
                r = rot_rpy(*floats(o.get("rpy") if o is not None else "", [0, 0, 0]))
                t = i.find("inertia")
                ixx, ixy, ixz, iyy, iyz, izz = (float(t.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
                inertia = mat_mul(r, mat_mul([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], transpose(r)))
            self.links[l.get("name")] = (mass, com, inertia)
        joints = []
        for j in root.findall("joint"):
            kind = j.get("type")
            if kind not in ("revolute", "continuous", "fixed"):
                raise ValueError(f"{path}: joint {j.get('name')!r} is {kind}: this rig flies revolute, continuous and fixed joints")
            o, a = j.find("origin"), j.find("axis")
            axis = floats(a.get("xyz") if a is not None else "", [1, 0, 0])
            n = math.sqrt(dot(axis, axis))
            joints.append({"name": j.get("name"), "kind": kind, "parent": j.find("parent").get("link"),
                           "child": j.find("child").get("link"), "xyz": floats(o.get("xyz") if o is not None else "", [0, 0, 0]),
                           "rot": rot_rpy(*floats(o.get("rpy") if o is not None else "", [0, 0, 0])), "axis": [x / n for x in axis]})
        children = {j["child"] for j in joints}
        roots = [name for name in self.links if name not in children]
        if len(roots) != 1:
            raise ValueError(f"{path}: {len(roots)} root links, a tree has one")
        self.base = roots[0]
        placed, self.joints = {self.base}, []
        while len(self.joints) < len(joints):
            before = len(self.joints)
            for j in joints:
                if j["parent"] in placed and j["child"] not in placed:
                    self.joints.append(j)
                    placed.add(j["child"])
            if len(self.joints) == before:
                raise ValueError(f"{path}: links not reached from {self.base!r}")
        self.movable = [j for j in self.joints if j["kind"] != "fixed"]
        self.end_effectors = [(e["link"], list(e["point_m"])) for e in end_effectors]
        missing = [link for link, _ in self.end_effectors if link not in self.links]
        if missing:
            raise ValueError(f"{path}: no link {missing[0]!r} (robot.end_effectors)")

    def poses(self, th):
        """Each link's (rotation, origin) in base axes at joint angles th."""
        out = {self.base: ([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], [0.0, 0.0, 0.0])}
        k = 0
        for j in self.joints:
            r_p, p_p = out[j["parent"]]
            r = mat_mul(r_p, j["rot"])
            if j["kind"] != "fixed":
                r = mat_mul(r, rot_axis(j["axis"], th[k]))
                k += 1
            out[j["child"]] = (r, add(p_p, mat_vec(r_p, j["xyz"])))
        return out

    def subtree(self, link):
        below = [link]
        for j in self.joints:
            if j["parent"] in below:
                below.append(j["child"])
        return below

    def inertia_about(self, poses, links, point, axis=None):
        """The links' inertia (base axes) about `point`, or about the line through it along `axis`."""
        total = [[0.0] * 3 for _ in range(3)]
        for name in links:
            m, com, i = self.links[name]
            r, p = poses[name]
            c = [x - y for x, y in zip(add(p, mat_vec(r, com)), point)]
            i_b = mat_mul(r, mat_mul(i, transpose(r)))
            for a in range(3):
                for b in range(3):
                    total[a][b] += i_b[a][b] + m * ((dot(c, c) if a == b else 0.0) - c[a] * c[b])
        return total if axis is None else dot(axis, mat_vec(total, axis))


class Plant:
    """Rigid base + independent joint rotors; the URDF's kinematics."""

    def __init__(self, mission, robot, rate_hz, flight_rate_hz):
        self.model = robot
        n = len(robot.movable)
        self.dt = 1.0 / rate_hz
        self.substeps = max(1, round(rate_hz / flight_rate_hz))
        self.t = 0.0
        self.p = [0.0, 0.0, 0.0]
        self.v = [0.0, 0.0, 0.0]  # inertial
        self.q = [0.0, 0.0, 0.0, 1.0]
        self.w = [0.0, 0.0, 0.0]  # base axes
        self.th = list(mission["robot"]["home_rad"])
        if len(self.th) != n:
            raise ValueError(f"robot.home_rad has {len(self.th)} angles, the URDF {n} joints")
        self.thd = [0.0] * n
        home = robot.poses(self.th)
        links = list(robot.links)
        self.mass_kg = sum(robot.links[name][0] for name in links)
        total = robot.inertia_about(home, links, [0.0, 0.0, 0.0])
        self.inertia = [total[k][k] for k in range(3)]  # about C0, base axes, the arms at home
        self.joint_inertia = []
        for j in robot.movable:
            r_p, p_p = home[j["parent"]]
            axis = mat_vec(mat_mul(r_p, j["rot"]), j["axis"])
            origin = add(p_p, mat_vec(r_p, j["xyz"]))
            self.joint_inertia.append(max(1e-6, robot.inertia_about(home, robot.subtree(j["child"]), origin, axis)))
        self.target0 = list(mission["target"]["position_m"])
        self.target_v = list(mission["target"]["velocity_mps"])
        self.dof = 6 + n
        self.energy = [0.0] * self.dof
        self.applied = [0.0] * self.dof
        self.last_ee = self.end_effectors()
        self.ee_v = [[0.0] * 3 for _ in self.last_ee]
        self.ee_w = [[0.0] * 3 for _ in self.last_ee]
        # This rig's robot: its own sizes, the layout CRC the bridge's HELLO names.
        self.robot = {"dof": self.dof, "joints": n, "end_effectors": len(self.last_ee), "layout_crc": 0}

    def end_effectors(self):
        """Each end-effector's point and its link's rotation, inertial."""
        r = quat_to_mat(self.q)
        poses = self.model.poses(self.th)
        out = []
        for link, point in self.model.end_effectors:
            r_l, p_l = poses[link]
            out.append((add(self.p, mat_vec(r, add(p_l, mat_vec(r_l, point)))), mat_mul(r, r_l)))
        return out

    def step_period(self, u):
        """Apply u (actuator order) for one control period."""
        r = quat_to_mat(self.q)
        self.applied = list(u)
        for _ in range(self.substeps):
            a = [x / self.mass_kg for x in mat_vec(r, u[0:3])]
            self.v = [vi + ai * self.dt for vi, ai in zip(self.v, a)]
            self.p = [pi + vi * self.dt for pi, vi in zip(self.p, self.v)]
            self.w = [wi + ni / ii * self.dt for wi, ni, ii in zip(self.w, u[3:6], self.inertia)]
            self.q = quat_step(self.q, self.w, self.dt)
            r = quat_to_mat(self.q)
            for j in range(len(self.thd)):
                self.thd[j] += u[6 + j] / self.joint_inertia[j] * self.dt
                self.th[j] += self.thd[j] * self.dt
            # Energy: ∫|power| per actuator (force · velocity in base axes, moment · ω, torque · rate).
            v_b = mat_vec(transpose(r), self.v)
            rates = v_b + self.w + self.thd
            for i in range(self.dof):
                self.energy[i] += abs(u[i] * rates[i]) * self.dt
            self.t += self.dt
        ee = self.end_effectors()
        period = self.dt * self.substeps
        # Rates over the period, as a camera differencing its fixes would give them.
        self.ee_v = [[(a - b) / period for a, b in zip(e[0], l[0])] for e, l in zip(ee, self.last_ee)]
        self.ee_w = [rotation_rate(l[1], e[1], period) for e, l in zip(ee, self.last_ee)]
        self.last_ee = ee

    def frame(self, seq, rejected):
        ee, ee_v = [p for p, _ in self.last_ee], self.ee_v
        ee_q = [mat_to_quat(rot) for _, rot in self.last_ee]
        r = quat_to_mat(self.q)
        v_b = mat_vec(transpose(r), self.v)
        target = [p0 + v * self.t for p0, v in zip(self.target0, self.target_v)]
        return {
            "header": {"schema_version": self.schema_version, "robot": self.robot, "sequence": seq, "sim_time_s": self.t, "sender_mono_ns": time.monotonic_ns()},
            "measurement": {
                "time_s": self.t,
                "base_position_m": self.p,
                "base_quat_xyzw": self.q,
                "base_twist": v_b + self.w,
                "joint_angle_rad": self.th,
                "joint_rate_radps": self.thd,
                "ee_position_m": ee,
                "ee_velocity_mps": ee_v,
                "ee_quat_xyzw": ee_q,
                "ee_rate_radps": self.ee_w,
                "target_rel_position_m": [a - b for a, b in zip(target, self.p)],
                "target_rel_velocity_mps": [a - b for a, b in zip(self.target_v, self.v)],
                "applied": self.applied,
                "energy_j": sum(self.energy),
                "thruster_impulse_ns": 0.0,
                "switches": [0] * 6,
            },
            "energy_per_actuator_j": self.energy,
            "rejected_commands": rejected,
        }


def self_test(doc_path):
    """Encode the document's worked examples and compare byte for byte."""
    text = open(doc_path, encoding="utf-8").read()
    blocks = []
    for part in text.split("```text")[1:]:
        hexes = []
        for line in part.split("```")[0].strip().splitlines():
            hexes += line.split()[1:]
        blocks.append(bytes(int(h, 16) for h in hexes))
    hello, command, frame = blocks[:3]
    robot = {"dof": 14, "joints": 8, "end_effectors": 2, "layout_crc": 0x89ABCDEF}
    kind, _, payload = parse_datagram(hello)
    assert (kind, decode_hello(payload)) == (HELLO, robot), "HELLO"
    out = bytearray()
    put_varint(out, robot["dof"])
    out += bytes([robot["joints"], robot["end_effectors"]])
    put_varint(out, robot["layout_crc"])
    assert datagram(HELLO, 0, bytes(out)) == hello, "HELLO bytes"
    kind, seq, payload = parse_datagram(command)
    c = decode_command(payload)
    want = [0.0] * 14
    want[0], want[6] = 0.5, -0.02
    assert (kind, seq, c["header"], c["command"], c["mode"], c["sensor_sequence"]) == (
        ACTUATOR_COMMAND, 7, {"schema_version": SCHEMA_VERSION, "robot": robot, "sequence": 7, "sim_time_s": 0.028, "sender_mono_ns": 1_000_000_000}, want, NORMAL, 7), c
    m = {
        "time_s": 0.032, "base_position_m": [0, 0, 0], "base_quat_xyzw": [0, 0, 0, 1], "base_twist": [0.001, 0, 0, 0, 0, 0],
        "joint_angle_rad": [0.5, -1, 0.5, -0.5, 1, -0.5, 0, 0.25], "joint_rate_radps": [0] * 8,
        "ee_position_m": [[1, 0.5, 0], [1, -0.5, 0]], "ee_velocity_mps": [[0] * 3, [0] * 3],
        "ee_quat_xyzw": [[0, 0, 0, 1], [0, 0, 0, 1]], "ee_rate_radps": [[0] * 3, [0] * 3],
        "target_rel_position_m": [2.5, 0, 0], "target_rel_velocity_mps": [-0.005, 0, 0],
        "applied": [0.5] + [0] * 13, "energy_j": 0.25, "thruster_impulse_ns": 0.0, "switches": [0, 0, 0, 0, 0, 300],
    }
    f = {"header": {"schema_version": SCHEMA_VERSION, "robot": robot, "sequence": 8, "sim_time_s": 0.032, "sender_mono_ns": 1_004_000_000},
         "measurement": m, "energy_per_actuator_j": [0.25] + [0] * 13, "rejected_commands": 0}
    mine = datagram(SENSOR_FRAME, 8, encode_frame(f))
    assert mine == frame, f"SENSOR_FRAME differs from the document at byte {next(i for i, (x, y) in enumerate(zip(mine, frame)) if x != y)}"
    print(json.dumps({"self_test": "ok", "examples": 3}))
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--listen", help="udp://HOST:PORT")
    ap.add_argument("--self-test", metavar="DOC", help="check the encoder against the document's worked examples and exit")
    ap.add_argument("--mission", default="launch.toml")
    ap.add_argument("--idle-timeout-s", type=float, default=60.0)
    ap.add_argument("--schema-version", type=int, default=SCHEMA_VERSION, help="send frames of this schema (tests: a rig built to another version)")
    a = ap.parse_args()
    if a.self_test:
        return self_test(a.self_test)
    if not a.listen or not a.listen.startswith("udp://"):
        sys.exit(f"rig: --listen {a.listen}: expected udp://HOST:PORT")
    host, port = a.listen[6:].rsplit(":", 1)
    try:
        with open(a.mission, "rb") as f:
            mission = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"rig: --mission {a.mission}: {e}")
    # The stack's defaults for what a mission file leaves out (sffr14's).
    defaults = {"robot": {"urdf": "", "home_rad": [0.0, 1.0, -2.0, 0.0, 1.0, -2.0, 0.0, 0.5],
                          "end_effectors": [{"link": "fore_1", "point_m": [0.75, 0.0, 0.0]}, {"link": "fore_2", "point_m": [0.75, 0.0, 0.0]}]},
                "target": {"position_m": [2.5, 0.3, -0.2], "velocity_mps": [0.01, 0.005, -0.003]}}
    for table, keys in defaults.items():
        for k, v in keys.items():
            mission.setdefault(table, {}).setdefault(k, v)
    here = os.path.dirname(os.path.abspath(a.mission))
    urdf = mission["robot"]["urdf"]
    urdf = os.path.join(here, urdf) if urdf else os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../robots/sffr14.urdf")
    try:
        robot = Robot(urdf, mission["robot"]["end_effectors"])
        plant = Plant(mission, robot, mission.get("plant", {}).get("rate_hz", 1000.0), mission.get("flight", {}).get("rate_hz", 250.0))
    except (OSError, ValueError, ET.ParseError) as e:
        sys.exit(f"rig: {e}")
    limits = [mission.get("actuators", {}).get(n, {}).get("limit", d) for n, d in [("base_force", 10.0), ("base_moment", 5.0), ("joint", 10.0)]]
    limit = [limits[0]] * 3 + [limits[1]] * 3 + [limits[2]] * len(robot.movable)
    plant.schema_version = a.schema_version

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, int(port)))
    sock.settimeout(0.5)
    counts = {"hellos": 0, "commands": 0, "applied": 0, "stale": 0, "refused": 0, "bad_datagrams": 0, "frames_sent": 0, "end": False}
    frame_seq = 0  # Header.sequence of the last frame sent
    dgram_seq = 0
    rejected = 0
    last_heard = time.monotonic()

    def send(peer, frame):
        nonlocal dgram_seq
        d = datagram(SENSOR_FRAME, dgram_seq, encode_frame(frame))
        assert len(d) <= MAX_DATAGRAM
        sock.sendto(d, peer)
        dgram_seq += 1
        counts["frames_sent"] += 1

    current = plant.frame(frame_seq, rejected)
    while True:
        try:
            d, peer = sock.recvfrom(2048)
        except socket.timeout:
            if time.monotonic() - last_heard > a.idle_timeout_s:
                print(json.dumps(counts))
                print(f"rig: nothing from the bridge for {a.idle_timeout_s} s", file=sys.stderr)
                return 1
            continue
        last_heard = time.monotonic()
        parsed = parse_datagram(d)
        if parsed is None:
            counts["bad_datagrams"] += 1
            continue
        kind, _, payload = parsed
        if kind == HELLO:
            try:
                hello = decode_hello(payload)
            except ValueError:
                counts["bad_datagrams"] += 1
                continue
            counts["hellos"] += 1
            # Our own sizes with the layout the bridge names: a bridge of another robot refuses us.
            plant.robot = dict(plant.robot, layout_crc=hello["layout_crc"])
            current["header"]["robot"] = plant.robot
            send(peer, current)  # the same frame, the same Header.sequence
            continue
        if kind != ACTUATOR_COMMAND:
            counts["bad_datagrams"] += 1
            continue
        try:
            c = decode_command(payload)
        except ValueError:
            counts["bad_datagrams"] += 1
            continue
        counts["commands"] += 1
        if c["mode"] == END:
            counts["end"] = True
            print(json.dumps(counts))
            return 0
        if c["sensor_sequence"] != frame_seq:
            counts["stale"] += 1
            continue
        u = c["command"]
        bad = (c["header"]["schema_version"] != SCHEMA_VERSION or c["header"]["robot"] != plant.robot
               or len(u) != plant.robot["dof"] or c["mode"] not in (NORMAL, SAFE)
               or any(not math.isfinite(x) or abs(x) > 10 * l for x, l in zip(u, limit)))
        if bad:
            rejected += 1
            counts["refused"] += 1
        if bad or c["mode"] == SAFE:
            u = [0.0] * plant.dof
        plant.step_period(u)
        counts["applied"] += 1
        frame_seq += 1
        current = plant.frame(frame_seq, rejected)
        send(peer, current)


if __name__ == "__main__":
    sys.exit(main())
