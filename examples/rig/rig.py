#!/usr/bin/env python3
"""A reference HIL rig outside Rust, written from docs/interfaces/hil-protocol.md
alone (Python standard library only): its own datagram framing, CRC-32,
postcard encoder and decoder, and a simple lockstep plant.

    python3 examples/rig/rig.py --listen udp://127.0.0.1:47100 [--mission launch.toml]

The plant is deliberately not our simulator (a rig vendor's would not be):
a rigid base (mass and a diagonal inertia, force and moment in base axes)
and eight joints as independent rotors (torque / inertia), no coupling
between them, integrated with semi-implicit Euler at `plant.rate_hz`; the
end-effectors by forward kinematics of the sffr14 chain. It starts in the
mission's initial state, read from the mission file (`robot.home_rad`,
`target.position_m` and `velocity_mps`), as the document requires.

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
import tomllib
import zlib

MAGIC = b"SFHI"
VERSION = 3
HELLO, SENSOR_FRAME, ACTUATOR_COMMAND = 1, 2, 3
SCHEMA_VERSION = 5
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
    seqs = {"joint_angle_rad", "joint_rate_radps", "ee_position_m", "ee_velocity_mps", "applied"}
    for key in ["time_s", "base_position_m", "base_quat_xyzw", "base_twist", "joint_angle_rad", "joint_rate_radps",
                "ee_position_m", "ee_velocity_mps", "target_rel_position_m", "target_rel_velocity_mps", "applied",
                "energy_j", "thruster_impulse_ns"]:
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

def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]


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


class Plant:
    """Rigid base + independent joint rotors; the sffr14 arms' kinematics."""

    MASS_KG = 155.0
    INERTIA = [12.0, 12.0, 12.0]  # base, about C0, base axes (kg m²), arms folded in
    JOINT_INERTIA = [3.0, 2.0, 0.6, 3.0, 2.0, 0.6, 0.05, 0.02]  # kg m² per joint
    SHOULDERS = [[0.375, 0.25, 0.0], [0.375, -0.25, 0.0]]  # joint origins in base (URDF)

    def __init__(self, mission, rate_hz, flight_rate_hz):
        self.dt = 1.0 / rate_hz
        self.substeps = max(1, round(rate_hz / flight_rate_hz))
        self.t = 0.0
        self.p = [0.0, 0.0, 0.0]
        self.v = [0.0, 0.0, 0.0]  # inertial
        self.q = [0.0, 0.0, 0.0, 1.0]
        self.w = [0.0, 0.0, 0.0]  # base axes
        self.th = list(mission["robot"]["home_rad"])
        self.thd = [0.0] * 8
        self.target0 = list(mission["target"]["position_m"])
        self.target_v = list(mission["target"]["velocity_mps"])
        self.energy = [0.0] * 14
        self.applied = [0.0] * 14
        self.last_ee = self.end_effectors()
        # The mission's robot as HELLO names it; frames carry it back.
        self.robot = {"dof": 14, "joints": 8, "end_effectors": 2, "layout_crc": 0}

    def end_effectors(self):
        r = quat_to_mat(self.q)
        out = []
        for arm in range(2):
            t1, t2, t3 = self.th[3 * arm : 3 * arm + 3]
            # base → shoulder (yaw z) → upper (0.2 along x, pitch y) → fore (0.75, pitch y) → tip (0.75)
            rs = rot_z(t1)
            ru = mat_mul(rs, rot_y(t2))
            rf = mat_mul(ru, rot_y(t3))
            p = add(self.SHOULDERS[arm], add(mat_vec(rs, [0.2, 0, 0]), add(mat_vec(ru, [0.75, 0, 0]), mat_vec(rf, [0.75, 0, 0]))))
            out.append(add(self.p, mat_vec(r, p)))
        return out

    def step_period(self, u):
        """Apply u (actuator order) for one control period."""
        r = quat_to_mat(self.q)
        self.applied = list(u)
        for _ in range(self.substeps):
            a = [x / self.MASS_KG for x in mat_vec(r, u[0:3])]
            self.v = [vi + ai * self.dt for vi, ai in zip(self.v, a)]
            self.p = [pi + vi * self.dt for pi, vi in zip(self.p, self.v)]
            self.w = [wi + ni / ii * self.dt for wi, ni, ii in zip(self.w, u[3:6], self.INERTIA)]
            self.q = quat_step(self.q, self.w, self.dt)
            r = quat_to_mat(self.q)
            for j in range(8):
                self.thd[j] += u[6 + j] / self.JOINT_INERTIA[j] * self.dt
                self.th[j] += self.thd[j] * self.dt
            # Energy: ∫|power| per actuator (force · velocity in base axes, moment · ω, torque · rate).
            v_b = mat_vec([list(col) for col in zip(*r)], self.v)
            rates = v_b + self.w + self.thd
            for i in range(14):
                self.energy[i] += abs(u[i] * rates[i]) * self.dt
            self.t += self.dt
        ee = self.end_effectors()
        period = self.dt * self.substeps
        self.ee_v = [[(a - b) / period for a, b in zip(e, l)] for e, l in zip(ee, self.last_ee)]
        self.last_ee = ee

    def frame(self, seq, rejected):
        ee = self.last_ee
        ee_v = getattr(self, "ee_v", [[0.0] * 3, [0.0] * 3])
        r = quat_to_mat(self.q)
        v_b = mat_vec([list(col) for col in zip(*r)], self.v)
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
    with open(a.mission, "rb") as f:
        mission = tomllib.load(f)
    defaults = {"robot": {"home_rad": [0.0, 1.0, -2.0, 0.0, 1.0, -2.0, 0.0, 0.5]}, "target": {"position_m": [2.5, 0.3, -0.2], "velocity_mps": [0.01, 0.005, -0.003]}}
    for table, keys in defaults.items():
        for k, v in keys.items():
            mission.setdefault(table, {}).setdefault(k, v)
    limits = [mission.get("actuators", {}).get(n, {}).get("limit", d) for n, d in [("base_force", 10.0), ("base_moment", 5.0), ("joint", 10.0)]]
    limit = [limits[0]] * 3 + [limits[1]] * 3 + [limits[2]] * 8
    plant = Plant(mission, mission.get("plant", {}).get("rate_hz", 1000.0), mission.get("flight", {}).get("rate_hz", 250.0))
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
                plant.robot = decode_hello(payload)
            except ValueError:
                counts["bad_datagrams"] += 1
                continue
            counts["hellos"] += 1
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
            u = [0.0] * 14
        plant.step_period(u)
        counts["applied"] += 1
        frame_seq += 1
        current = plant.frame(frame_seq, rejected)
        send(peer, current)


if __name__ == "__main__":
    sys.exit(main())
