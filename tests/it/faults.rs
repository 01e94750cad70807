//! docs/design/reference.md §6, one test per fault: real processes, real signals, injected bad
//! values on the real services, garbage on the HIL port, bad mission files,
//! estimator divergence.

use crate::common::*;
use msgs::messages::{topic, ActuatorCommand, Event, EventKind, Header, Mode, SensorFrame, Telemetry, SCHEMA_VERSION};
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use runtime::bus::{drain, send, wait, Bus};
use runtime::clock::mono_ns;
use serde_json::Value;
use std::time::{Duration, Instant};

fn signal(p: &Proc, sig: i32) {
    let pid = p.0.as_ref().unwrap().id() as i32;
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0);
}

fn realtime_pair(name: &str, seconds: &str) -> (String, Proc, Proc, std::path::PathBuf) {
    let inst = instance(name);
    let dir = out_dir(name);
    let d = format!("mission.duration_s={seconds}");
    let plant = spawn(&[
        "plant",
        "run",
        "--set",
        "runtime.mode=realtime",
        "--set",
        &d,
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    let flight = spawn(&[
        "flight",
        "run",
        "--set",
        "runtime.mode=realtime",
        "--set",
        &d,
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    (inst, plant, flight, dir)
}

#[test]
fn plant_killed_flight_enters_safe_at_the_stale_limit_and_ends_cleanly() {
    let _c = Cleanup;
    let limit = u64::from(config(&[]).runtime.stale_cycles);
    let (inst, plant, flight, dir) = realtime_pair("pkill", "4");
    let bus = Bus::new(&inst, "test-observer").unwrap();
    let tel = bus.subscriber::<Telemetry>(topic::TELEMETRY).unwrap();
    let ev = bus.subscriber::<Event>(topic::EVENTS).unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let mut plant = plant;
    let mut c = plant.0.take().unwrap();
    let killed = mono_ns();
    c.kill().unwrap(); // SIGKILL mid-mission
    c.wait().unwrap();
    let t = Instant::now();
    let mut safe_tel = None;
    let mut safe_event = false;
    while t.elapsed() < Duration::from_secs(3) && (safe_tel.is_none() || !safe_event) {
        drain(&tel, |m| {
            if m.safe == 1 && safe_tel.is_none() {
                safe_tel = Some(m);
            }
        })
        .unwrap();
        drain(&ev, |e| safe_event |= e.kind() == Some(EventKind::SafeEntered)).unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    let m = safe_tel.expect("flight reported SAFE");
    assert!(safe_event, "SAFE_ENTERED event");
    let cycles = m.safe_entered_cycle - m.last_frame_cycle;
    assert_eq!(cycles, limit, "SAFE after {cycles} cycles without a frame, the limit is {limit}");
    // Wall clock, from the kill to the flight's SAFE telemetry (its own
    // send time on the same CLOCK_MONOTONIC): the stale periods of 4 ms
    // and the scheduling of a shared machine.
    let latency_ms = m.header.sender_mono_ns.saturating_sub(killed) as f64 / 1e6;
    eprintln!("plant SIGKILL -> flight SAFE: {latency_ms:.1} ms");
    assert!(latency_ms < 100.0, "SAFE {latency_ms:.1} ms after the plant died");
    // The telemetry shows the command really sent: zeros in SAFE.
    assert!(m.command.iter().all(|&u| u == 0.0), "SAFE telemetry shows a non-zero command {:?}", m.command);
    // The mission then ends cleanly with its summary.
    wait_ok(flight, Duration::from_secs(20), "flight after plant death");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("flight.json")).unwrap()).unwrap();
    assert!(s["loop"]["cycles"].as_u64().unwrap() > 0);
}

/// Frames after `after_ns` + timeout: every applied output exactly zero.
/// Returns the wall-clock latency (ms) from `after_ns` to the first frame
/// from which on the plant applied nothing.
fn assert_zero_actuation_after(sub: &runtime::bus::Sub<SensorFrame>, after_ns: u64, window: Duration) -> f64 {
    let grace_ns = 3 * 4_000_000 + 2 * 4_000_000 + 20_000_000; // 3 periods + 2 for the mean + slack
    let t = Instant::now();
    let mut checked = 0;
    let mut zero_since: Option<u64> = None;
    while t.elapsed() < window {
        drain(sub, |f| {
            let at = f.header.sender_mono_ns;
            let zero = f.measurement.applied.iter().all(|&u| u == 0.0);
            if at > after_ns {
                zero_since = if zero { zero_since.or(Some(at)) } else { None };
            }
            if at > after_ns + grace_ns {
                checked += 1;
                assert!(zero, "actuation left on at t = {}: {:?}", f.header.sim_time_s, f.measurement.applied);
            }
        })
        .unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(checked > 10, "only {checked} frames checked");
    zero_since.expect("zero actuation").saturating_sub(after_ns) as f64 / 1e6
}

fn wait_for_nonzero(sub: &runtime::bus::Sub<SensorFrame>, limit: Duration) -> bool {
    let t = Instant::now();
    let mut seen = false;
    while t.elapsed() < limit && !seen {
        drain(sub, |f| seen |= f.measurement.applied.iter().any(|&u| u != 0.0)).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    seen
}

#[test]
fn flight_killed_plant_zeroes_actuation_within_the_timeout() {
    let _c = Cleanup;
    let (inst, _plant, flight, _) = realtime_pair("fkill", "30");
    let bus = Bus::new(&inst, "test-observer").unwrap();
    let frames = bus.subscriber::<SensorFrame>(topic::SENSOR).unwrap();
    assert!(wait_for_nonzero(&frames, Duration::from_secs(10)), "flight never actuated");
    let mut flight = flight;
    let mut c = flight.0.take().unwrap();
    let killed = mono_ns();
    c.kill().unwrap();
    c.wait().unwrap();
    let ms = assert_zero_actuation_after(&frames, killed, Duration::from_millis(400));
    eprintln!("flight SIGKILL -> zero actuation at the plant: {ms:.1} ms");
}

#[test]
fn hung_flight_is_treated_as_dead_and_recovers_on_sigcont() {
    let _c = Cleanup;
    let (inst, _plant, flight, _) = realtime_pair("fstop", "30");
    let bus = Bus::new(&inst, "test-observer").unwrap();
    let frames = bus.subscriber::<SensorFrame>(topic::SENSOR).unwrap();
    assert!(wait_for_nonzero(&frames, Duration::from_secs(10)));
    signal(&flight, libc::SIGSTOP);
    let stopped = mono_ns();
    let ms = assert_zero_actuation_after(&frames, stopped, Duration::from_millis(400));
    eprintln!("flight SIGSTOP -> zero actuation at the plant: {ms:.1} ms");
    signal(&flight, libc::SIGCONT);
    assert!(wait_for_nonzero(&frames, Duration::from_secs(2)), "no actuation after SIGCONT");
}

#[test]
fn hung_plant_puts_flight_in_safe_and_sigcont_brings_it_back() {
    let _c = Cleanup;
    let (inst, plant, _flight, _) = realtime_pair("pstop", "30");
    let bus = Bus::new(&inst, "test-observer").unwrap();
    let ev = bus.subscriber::<Event>(topic::EVENTS).unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    signal(&plant, libc::SIGSTOP);
    let mut kinds = Vec::new();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(1) && !kinds.contains(&EventKind::SafeEntered) {
        drain(&ev, |e| kinds.extend(e.kind())).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(kinds.contains(&EventKind::SafeEntered), "{kinds:?}");
    signal(&plant, libc::SIGCONT);
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(2) && !kinds.contains(&EventKind::SafeLeft) {
        drain(&ev, |e| kinds.extend(e.kind())).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(kinds.contains(&EventKind::SafeLeft), "{kinds:?}");
}

fn header(seq: u64, robot: msgs::messages::RobotId) -> Header {
    Header { schema_version: SCHEMA_VERSION, robot, sequence: seq, sim_time_s: 0.0, sender_mono_ns: mono_ns() }
}

/// This test as the flight of a `plant run` (lockstep): the plant's
/// frames in, commands out.
struct TestFlight {
    plant: Proc,
    frames: runtime::bus::Sub<SensorFrame>,
    ready: runtime::bus::Listen,
    cmds: runtime::bus::Pub<ActuatorCommand>,
    cmd_ready: runtime::bus::Notify,
    _bus: Bus,
}

impl TestFlight {
    fn start(inst: &str) -> Self {
        let plant = spawn(&["plant", "run", "--instance", inst]);
        let bus = Bus::new(inst, "test-flight").unwrap();
        Self {
            plant,
            frames: bus.subscriber::<SensorFrame>(topic::SENSOR).unwrap(),
            ready: bus.listener(topic::SENSOR_READY).unwrap(),
            cmds: bus.publisher::<ActuatorCommand>(topic::COMMAND).unwrap(),
            cmd_ready: bus.notifier(topic::COMMAND_READY).unwrap(),
            _bus: bus,
        }
    }

    /// The plant's frame numbered `want` (any frame: None).
    fn frame(&self, want: Option<u64>) -> SensorFrame {
        let t = Instant::now();
        loop {
            let mut got = None;
            drain(&self.frames, |f| {
                if want.is_none_or(|w| f.header.sequence == w) {
                    got = Some(f);
                }
            })
            .unwrap();
            if let Some(f) = got {
                return f;
            }
            assert!(t.elapsed() < Duration::from_secs(20), "no frame {want:?} from the plant");
            wait(&self.ready, Duration::from_millis(20)).unwrap();
        }
    }

    /// `u` in `mode`, answering frame `seq`, naming `robot`.
    fn command(&self, seq: u64, robot: msgs::messages::RobotId, u: &[f64], mode: Mode) {
        let command = msgs::Bounded::from_slice(u).unwrap();
        let c = ActuatorCommand { header: header(seq, robot), command, mode: mode.code(), sensor_sequence: seq };
        send(&self.cmds, c).unwrap();
        self.cmd_ready.notify().unwrap();
    }
}

#[test]
fn bad_commands_are_rejected_counted_and_never_applied() {
    let _c = Cleanup;
    let inst = instance("badcmd");
    // This test is the flight: lockstep, one command per frame.
    let tf = TestFlight::start(&inst);
    let next = |want: u64| tf.frame(Some(want));
    let f0 = next(0);
    let mut nan = [0.0; N];
    nan[3] = f64::NAN;
    let mut huge = [0.0; N];
    huge[0] = 1e6; // 10^5 × the force limit: corrupt, not a saturating command
    let mut inf = [0.0; N];
    inf[9] = f64::INFINITY;
    let mut ok = [0.0; N];
    ok[0] = 1.0;
    // Of the robot's name but one actuator short (a flight built for
    // another size that names this robot).
    let short = &ok[..N - 1];
    let mut seq = f0.header.sequence;
    // This test flies the plant's robot: its commands name it.
    let robot = f0.header.robot;
    for (u, rejected, applied_x) in
        [(&nan[..], 1, 0.0), (&huge, 2, 0.0), (&inf, 3, 0.0), (short, 4, 0.0), (&ok, 4, 1.0)]
    {
        tf.command(seq, robot, u, Mode::Normal);
        let f = next(seq + 1);
        assert_eq!(f.rejected_commands, rejected);
        assert!(f.measurement.applied.iter().all(|x| x.is_finite()));
        assert_eq!(f.measurement.applied[0], applied_x);
        assert!(f.measurement.applied[1..].iter().all(|&x| x == 0.0));
        seq = f.header.sequence;
    }
    tf.command(seq, robot, &[0.0; N], Mode::End);
    wait_ok(tf.plant, Duration::from_secs(10), "plant");
}

/// What the flight saw and wrote when this test was its plant.
struct PlantSide {
    cfg: msgs::LaunchConfig,
    sim: plant::SimPlant,
    last_tel: Telemetry,
    dir: std::path::PathBuf,
}

/// Flies a `duration` s lockstep mission with this test as the plant: on
/// cycle k, `inject(k, good, prev)` gives the frames to send (oldest
/// first) around the good frame `good` (`prev`: the last cycle's). Returns
/// the plant side once the flight has ended the mission.
fn fly_as_plant(
    name: &str,
    duration: &str,
    mut inject: impl FnMut(u64, SensorFrame, Option<SensorFrame>) -> Vec<SensorFrame>,
) -> PlantSide {
    let inst = instance(name);
    let dir = out_dir(name);
    let d = format!("mission.duration_s={duration}");
    // Telemetry every cycle: the last one carries every counter.
    let flight = spawn(&[
        "flight",
        "run",
        "--no-timing",
        "--set",
        &d,
        "--set",
        "runtime.telemetry_every=1",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    // The mission file the flight reads (launch.toml), not the defaults:
    // the truth side scores tracking against the plan of that file.
    let cfg = config(&[d.as_str()]);
    let mut sim = plant::SimPlant::new(&cfg, std::path::Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap();
    let bus = Bus::new(&inst, "test-plant").unwrap();
    let frames = bus.publisher::<SensorFrame>(topic::SENSOR).unwrap();
    let ready = bus.notifier(topic::SENSOR_READY).unwrap();
    let cmds = bus.subscriber::<ActuatorCommand>(topic::COMMAND).unwrap();
    let cmd_ready = bus.listener(topic::COMMAND_READY).unwrap();
    let tel = bus.subscriber::<Telemetry>(topic::TELEMETRY).unwrap();
    let mut good = sim.frame(&[0.0; N]);
    let mut prev: Option<SensorFrame> = None;
    let mut last_tel = None;
    let t = Instant::now();
    let mut k = 0;
    'mission: loop {
        let batch = inject(k, good, prev);
        for f in &batch {
            send(&frames, *f).unwrap();
        }
        ready.notify().unwrap();
        // The answer to the good frame this cycle (its sequence number as sent).
        let want = batch
            .iter()
            .filter(|f| f.measurement.time_s == good.measurement.time_s)
            .map(|f| f.header.sequence)
            .max()
            .unwrap_or(good.header.sequence);
        loop {
            assert!(t.elapsed() < Duration::from_secs(60), "mission stalled at cycle {k}");
            let mut answer = None;
            drain(&cmds, |c| {
                if c.sensor_sequence == want {
                    answer = Some(c);
                }
            })
            .unwrap();
            drain(&tel, |m| last_tel = Some(m)).unwrap();
            if let Some(c) = answer {
                if c.mode == Mode::End.code() {
                    break 'mission;
                }
                let u = sim.admit(&c);
                let applied = sim.advance_period(&u).unwrap();
                prev = Some(good);
                good = sim.frame(&applied);
                k += 1;
                break;
            }
            if !wait(&cmd_ready, Duration::from_millis(20)).unwrap() {
                // The flight may have subscribed after our send: hand it the
                // history, as the plant process does.
                use iceoryx2::port::update_connections::UpdateConnections;
                let _ = frames.update_connections();
                let _ = ready.notify();
            }
        }
    }
    wait_ok(flight, Duration::from_secs(20), "flight");
    drain(&tel, |m| last_tel = Some(m)).unwrap();
    PlantSide { cfg, sim, last_tel: last_tel.expect("telemetry"), dir }
}

/// The mission's figures, joined from the flight's half and this test's
/// plant half, equal a clean `sffr sim` of the same mission.
fn assert_mission_unchanged(p: PlantSide, duration: &str, name: &str) {
    // This test was the plant: its truth half joins the flight's.
    let flight_half: msgs::summary::FlightReport =
        serde_json::from_str(&std::fs::read_to_string(p.dir.join("flight.json")).unwrap()).unwrap();
    let got = serde_json::to_value(msgs::summary::Summary::assemble(&p.cfg, flight_half, p.sim.report())).unwrap();
    let want = sim_summary(&[format!("mission.duration_s={duration}").as_str()], name);
    for k in ["energy_j", "cif", "sensed_tracking_rms", "total_variation"] {
        assert_eq!(got[k], want[k], "{k}");
    }
    // The truth's tracking was scored here, in this test binary (built at
    // another optimisation level than the sffr binary); it agrees to the
    // last bit or two (measured: 1 ulp on 3 of 14 outputs), not exactly.
    let (g, w) = (got["tracking_rms"].as_array().unwrap(), want["tracking_rms"].as_array().unwrap());
    for (a, b) in g.iter().zip(w) {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!((a - b).abs() <= 1e-12 * b.abs(), "truth tracking {a} vs {b}");
    }
}

#[test]
fn bad_and_duplicate_frames_are_rejected_and_the_mission_is_unchanged() {
    let _c = Cleanup;
    // A NaN frame and a duplicate of the last one before every good frame
    // but the first (which the flight may take from the history when it
    // subscribes after our send: only the newest sample is kept).
    let p = fly_as_plant("badframe", "1", |k, good, prev| {
        let mut bad = good;
        bad.measurement.base_twist[2] = f64::NAN;
        if k == 0 {
            return vec![good];
        }
        [Some(bad), prev, Some(good)].into_iter().flatten().collect()
    });
    assert_eq!(p.last_tel.sensor_rejected, 250, "one NaN frame on each of cycles 1..=250");
    assert_eq!(p.last_tel.sensor_duplicates, 250);
    assert_eq!(p.last_tel.sensor_gaps, 0);
    assert_mission_unchanged(p, "1", "badframe-sim");
}

/// Frames whose arrays are not their robot's sizes (one joint short, an
/// end-effector more, a header naming one joint more than its arrays
/// hold), sent before the good frame on every tenth cycle: each is counted
/// and none is used.
#[test]
fn frames_not_of_their_robots_size_are_counted_and_never_used() {
    let _c = Cleanup;
    let mut bad = 0u64;
    let p = fly_as_plant("shapefaults", "1", |k, good, _| {
        if k == 0 || k >= 240 || k % 10 != 0 {
            return vec![good];
        }
        let mut f = good;
        let m = &mut f.measurement;
        match (k / 10) % 3 {
            0 => m.joint_angle_rad = msgs::Bounded::from_slice(&m.joint_angle_rad[1..]).unwrap(),
            1 => m.ee_position_m = msgs::Bounded::zeroed(m.ee_position_m.len() + 1).unwrap(),
            _ => f.header.robot.joints += 1,
        }
        bad += 1;
        vec![f, good]
    });
    assert_eq!((p.last_tel.sensor_rejected, bad), (23, 23));
    assert_mission_unchanged(p, "1", "shapefaults-sim");
}

/// Each frame fault of docs/design/reference.md §6 on its own cycles, during the
/// mission, counted exactly: Inf, a position beyond 1 km, a rate beyond
/// 100, a non-unit quaternion, a reordered (older) frame after the new
/// one, and a jump of the sequence numbers (3 frames lost). None of them
/// is used: the mission's figures are a clean run's.
#[test]
fn inf_range_quaternion_reorder_and_gap_frames_are_counted_exactly_and_never_used() {
    let _c = Cleanup;
    let (mut bad, mut reordered) = (0u64, 0u64);
    // Sequence numbers jump by 3 from cycle 100 on (frames the link lost).
    const GAP_AT: u64 = 100;
    let p = fly_as_plant("framefaults", "1", |k, good, prev| {
        let mut good = good;
        if k >= GAP_AT {
            good.header.sequence += 3;
        }
        // The END cycle (k = 250) and the ones before it stay clean, so
        // the last telemetry has every count.
        if k == 0 || k >= 240 {
            return vec![good];
        }
        let mut f = good;
        match k % 5 {
            0 => f.measurement.base_twist[4] = f64::INFINITY,
            1 => f.measurement.base_position_m[1] = 1.5e3,
            2 => f.measurement.joint_rate_radps[7] = -250.0,
            3 => f.measurement.base_quat_xyzw[3] *= 1.01,
            _ => {
                // The previous cycle's frame arrives after this one.
                let mut old = prev.unwrap();
                if k > GAP_AT {
                    old.header.sequence += 3;
                }
                reordered += 1;
                return vec![good, old];
            }
        }
        bad += 1;
        vec![f, good]
    });
    let t = p.last_tel;
    assert_eq!(
        (t.sensor_rejected, t.sensor_duplicates, t.sensor_gaps),
        (bad, reordered, 3),
        "rejected / reordered / lost"
    );
    assert_eq!((bad, reordered), (191, 48));
    assert_mission_unchanged(p, "1", "framefaults-sim");
}

/// This test as a lockstep HIL rig (the protocol of docs/interfaces/hil-protocol.md
/// over UDP, the dynamics of `SimPlant`), with the real bridge and flight
/// started against its socket.
struct TestRig {
    sock: std::net::UdpSocket,
    url: String,
    dir: std::path::PathBuf,
    hil: Proc,
    flight: Proc,
    cfg: msgs::LaunchConfig,
    sim: plant::SimPlant,
    /// The frame the rig last computed (sent on the next `send_frame`).
    current: SensorFrame,
    seq: u64,
    out: Vec<u8>,
}

impl TestRig {
    fn start(name: &str, duration: &str, read_timeout: Duration) -> (String, TestRig) {
        let inst = instance(name);
        let dir = out_dir(name);
        let sock = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(read_timeout)).unwrap();
        let url = format!("udp://127.0.0.1:{}", sock.local_addr().unwrap().port());
        let d = format!("mission.duration_s={duration}");
        let hil =
            spawn(&["plant", "hil", "--rig", &url, "--set", &d, "--instance", &inst, "--out", dir.to_str().unwrap()]);
        let flight =
            spawn(&["flight", "run", "--no-timing", "--set", &d, "--instance", &inst, "--out", dir.to_str().unwrap()]);
        let cfg = config(&[d.as_str()]);
        let mut sim = plant::SimPlant::new(&cfg, std::path::Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap();
        let current = sim.frame(&[0.0; N]);
        (inst, TestRig { sock, url, dir, hil, flight, cfg, sim, current, seq: 0, out: Vec::new() })
    }

    /// Apply a command for one control period: the next frame.
    fn step(&mut self, c: &ActuatorCommand) {
        let u = self.sim.admit(c);
        let applied = self.sim.advance_period(&u).unwrap();
        self.current = self.sim.frame(&applied);
    }

    /// Send the current frame to the bridge at `peer`.
    fn send_frame(&mut self, peer: std::net::SocketAddr) {
        use msgs::hil::{encode, kind};
        self.current.header.sender_mono_ns = mono_ns();
        encode(kind::SENSOR_FRAME, self.seq, Some(&self.current), &mut self.out).unwrap();
        self.seq += 1;
        self.sock.send_to(&self.out, peer).unwrap();
    }
}

/// The HIL bridge's own port, during the mission: this test is the rig
/// (the protocol of docs/interfaces/hil-protocol.md over UDP, the dynamics of
/// `SimPlant`), and on each of cycles 1..=100 it sends five bad datagrams
/// before the good frame — short, truncated, CRC-broken, a wrong kind and
/// a well-framed frame whose payload does not decode. The bridge counts
/// exactly those 500, forwards every good frame, and the mission is a
/// clean run's.
#[test]
fn garbage_from_the_rig_during_the_mission_is_counted_exactly_by_the_bridge() {
    use msgs::hil::{decode, encode, kind, payload};
    let _c = Cleanup;
    let (_, mut rig) = TestRig::start("riggarbage", "1", Duration::from_millis(100));
    let mut buf = [0u8; 2048];
    let (mut k, mut sent_frames, mut sent_bad) = (0u64, 0u64, 0u64);
    let garbage = |seq: u64, good: &SensorFrame| -> Vec<Vec<u8>> {
        let mut frame = Vec::new();
        encode(kind::SENSOR_FRAME, seq, Some(good), &mut frame).unwrap();
        let mut crc = frame.clone();
        *crc.last_mut().unwrap() ^= 0x01;
        let mut wrong_kind = Vec::new();
        encode(kind::ACTUATOR_COMMAND, seq, Some(&ActuatorCommand::default()), &mut wrong_kind).unwrap();
        let mut bad_payload = Vec::new();
        encode(kind::SENSOR_FRAME, seq, Some(&[0xFFu8; 24]), &mut bad_payload).unwrap();
        vec![b"hello".to_vec(), frame[..30].to_vec(), crc, wrong_kind, bad_payload]
    };
    let t = Instant::now();
    loop {
        assert!(t.elapsed() < Duration::from_secs(60), "mission stalled at cycle {k}");
        let Ok((n, peer)) = rig.sock.recv_from(&mut buf) else { continue };
        let d = decode(&buf[..n]).expect("the bridge sends good datagrams");
        match d.kind {
            kind::HELLO => {}
            kind::ACTUATOR_COMMAND => {
                let c: ActuatorCommand = payload(&d).unwrap();
                if c.mode == Mode::End.code() {
                    break;
                }
                if c.sensor_sequence != rig.current.header.sequence {
                    continue;
                }
                rig.step(&c);
                k += 1;
                if (1..=100).contains(&k) {
                    for g in garbage(rig.seq, &rig.current) {
                        rig.sock.send_to(&g, peer).unwrap();
                        sent_bad += 1;
                    }
                }
            }
            other => panic!("kind {other} from the bridge"),
        }
        rig.send_frame(peer);
        sent_frames += 1;
    }
    let TestRig { cfg, sim, dir, mut hil, flight, .. } = rig;
    wait_ok(flight, Duration::from_secs(20), "flight");
    let out = hil.0.take().unwrap().wait_with_output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(sent_bad, 500);
    assert!(
        text.contains(&format!("{sent_frames} frames from the rig, 500 rejected datagrams")),
        "bridge: {text} (sent {sent_frames} frames)"
    );
    let p = PlantSide { cfg, sim, last_tel: Telemetry::default(), dir };
    assert_mission_unchanged(p, "1", "riggarbage-sim");
}

#[test]
fn garbage_on_the_hil_port_is_counted_and_the_link_stays_up() {
    let _c = Cleanup;
    let inst = instance("garbage");
    let dir = out_dir("garbage");
    let url = free_udp_url();
    let rig =
        spawn(&["plant", "rig-emulator", "--listen", &url, "--set", "mission.duration_s=2", "--idle-timeout-s", "20"]);
    std::thread::sleep(Duration::from_millis(200));
    let hil = spawn(&[
        "plant",
        "hil",
        "--rig",
        &url,
        "--set",
        "mission.duration_s=2",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    // Garbage, truncated, oversized and CRC-broken datagrams at the rig,
    // all before the flight starts (a lockstep mission can be over in a
    // fraction of a second), so every one of them is in the count.
    let g = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut valid = Vec::new();
    msgs::hil::encode(msgs::hil::kind::ACTUATOR_COMMAND, 1, Some(&ActuatorCommand::default()), &mut valid).unwrap();
    let mut crc_bad = valid.clone();
    let last = crc_bad.len() - 1;
    crc_bad[last] ^= 0xFF;
    let cases: Vec<Vec<u8>> = vec![b"hello rig".to_vec(), valid[..10].to_vec(), vec![0xAB; 2000], crc_bad, vec![]];
    for _ in 0..20 {
        for c in &cases {
            let _ = g.send_to(c, url.trim_start_matches("udp://"));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let flight = spawn(&[
        "flight",
        "run",
        "--no-timing",
        "--set",
        "mission.duration_s=2",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
    ]);
    wait_ok(flight, Duration::from_secs(60), "flight");
    wait_ok(hil, Duration::from_secs(10), "hil");
    let mut rig = rig;
    let c = rig.0.take().unwrap();
    let out = c.wait_with_output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let rejected: u64 = text.split_whitespace().rev().nth(1).and_then(|n| n.parse().ok()).unwrap_or(0);
    assert!(rejected >= 100, "rig output: {text}");
    assert!(dir.join("flight.json").exists() && dir.join("plant.json").exists());
}

#[test]
fn estimator_divergence_is_detected_reset_and_control_stays_bounded() {
    let cfg = msgs::LaunchConfig::from_toml("", "test", &["mission.duration_s=6".into()]).unwrap();
    let mut ls = sffr::sim::Lockstep::new(&cfg, std::path::Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap();
    let limits = flight::controller::actuator_limits(&cfg);
    for k in 0..1500 {
        if k == 500 || k == 900 {
            let flight::Estimator::Rpem { model, .. } = ls.controller.estimator_mut() else { panic!("rpem mode") };
            if k == 500 {
                model.models[3].corrupt_theta(0, f64::NAN); // forced NaN
            } else {
                model.models[5].set_covariance(0, 0, 1e30); // covariance blow-up
            }
        }
        let u = ls.control();
        assert!(u.iter().zip(limits.iter()).all(|(x, l)| x.is_finite() && x.abs() <= *l), "cycle {k}: {u:?}");
        ls.advance(&u).unwrap();
    }
    let flight::Estimator::Rpem { model, .. } = &ls.controller.estimator() else { unreachable!() };
    assert!(model.resets() >= 2, "resets {}", model.resets());
    assert!(ls.controller.last().e.amax() < 1e-3, "tracking after the resets: {}", ls.controller.last().e.amax());
}

/// A control-step fallback during a running mission is counted by cause
/// and raised as CONTROL_FALLBACK events (1st, 10th, 100th, …), seen in
/// the recording — not silently zero. Off-diagonal D = 0.2 leaves the MIMO
/// sliding condition (Eq. 29) without a positive K on every cycle.
#[test]
fn control_fallbacks_are_counted_and_raised_as_events() {
    let dir = out_dir("fallback");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap");
    let out = sffr()
        .args([
            "sim",
            "--no-timing",
            "--set",
            "mission.duration_s=3",
            "--set",
            "control.d_offdiag=0.2",
            "--out",
            dir.to_str().unwrap(),
            "--record",
            file.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["fallbacks"]["k_no_positive"], 750, "{}", s["fallbacks"]);
    assert_eq!(s["fallbacks"]["u_non_finite"], 0);
    let rec = ground::Recording::open(&file).unwrap();
    let fb: Vec<&Event> = rec.events.iter().filter(|e| e.kind() == Some(EventKind::ControlFallback)).collect();
    assert_eq!(fb.len(), 3, "events at the 1st, 10th and 100th fallback");
    assert!(fb.iter().all(|e| e.code_str() == "k_no_positive"
        && e.kind().map(EventKind::severity) == Some(msgs::messages::Severity::Warning)));
    // Nominal gains: no fallback, no event.
    let dir = out_dir("no-fallback");
    let out = sffr()
        .args(["sim", "--no-timing", "--set", "mission.duration_s=3", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let s: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["fallbacks"]["k_no_positive"], 0);
}

/// The rig dies mid-mission (lockstep HIL: this test is the rig and stops
/// answering after cycle 100). The bridge gives up after its 5 s silence
/// limit with a message naming the rig; the flight, without frames, enters
/// SAFE (zero commands seen on the bus), sends END, writes `flight.json`
/// with the cause and exits with code 3 — instead of exiting 1 with no
/// report while the bridge hung forever.
#[test]
fn rig_death_in_lockstep_fails_safe_with_a_report_and_the_bridge_times_out() {
    use msgs::hil::{decode, kind, payload};
    let _c = Cleanup;
    let (inst, mut rig) = TestRig::start("rigdeath", "20", Duration::from_millis(20));
    let bus = Bus::new(&inst, "test-observer").unwrap();
    let cmds = bus.subscriber::<ActuatorCommand>(topic::COMMAND).unwrap();
    let mut buf = [0u8; 2048];
    let mut k = 0u64;
    let mut seen: Vec<ActuatorCommand> = Vec::new();
    let t = Instant::now();
    // Fly 100 cycles as the rig.
    while k < 100 {
        assert!(t.elapsed() < Duration::from_secs(60), "mission stalled at cycle {k}");
        drain(&cmds, |c| seen.push(c)).unwrap();
        let Ok((n, peer)) = rig.sock.recv_from(&mut buf) else { continue };
        let dg = decode(&buf[..n]).unwrap();
        if dg.kind == kind::ACTUATOR_COMMAND {
            let c: ActuatorCommand = payload(&dg).unwrap();
            if c.sensor_sequence != rig.current.header.sequence {
                continue;
            }
            rig.step(&c);
            k += 1;
        }
        rig.send_frame(peer);
    }
    // The rig is dead from here: read, never answer.
    let died = Instant::now();
    let (url, dir, sock) = (rig.url.clone(), rig.dir.clone(), &rig.sock);
    let mut bridge = rig.hil.0.take().unwrap();
    let mut fl = rig.flight.0.take().unwrap();
    let (mut bridge_done, mut flight_done) = (None, None);
    while (bridge_done.is_none() || flight_done.is_none()) && died.elapsed() < Duration::from_secs(30) {
        let _ = sock.recv_from(&mut buf);
        drain(&cmds, |c| seen.push(c)).unwrap();
        if bridge_done.is_none() && bridge.try_wait().unwrap().is_some() {
            bridge_done = Some(died.elapsed());
        }
        if flight_done.is_none() && fl.try_wait().unwrap().is_some() {
            flight_done = Some(died.elapsed());
        }
    }
    drain(&cmds, |c| seen.push(c)).unwrap();
    let b = bridge.wait_with_output().unwrap();
    let f = fl.wait_with_output().unwrap();
    let (berr, ferr) = (String::from_utf8_lossy(&b.stderr), String::from_utf8_lossy(&f.stderr));
    let bt = bridge_done.expect("the bridge exits by itself");
    let ft = flight_done.expect("the flight exits by itself");
    eprintln!("rig dead -> bridge exit {:.1} s, flight exit {:.1} s", bt.as_secs_f64(), ft.as_secs_f64());
    assert!(
        !b.status.success() && berr.contains(&format!("the rig at {url} stopped answering")),
        "bridge {:?}: {berr}",
        b.status
    );
    assert!(bt >= Duration::from_secs(5) && bt < Duration::from_secs(9), "bridge gave up after {bt:?}");
    assert_eq!(f.status.code(), Some(3), "flight: {ferr}");
    assert!(ferr.contains("mission aborted") && ferr.contains("no frame"), "{ferr}");
    assert!(ft < Duration::from_secs(15), "flight ended {ft:?} after the rig died");
    // What the flight sent after the last answered cycle: SAFE zeros, then END.
    let after: Vec<&ActuatorCommand> = seen.iter().filter(|c| c.header.sequence >= 100).collect();
    let safe: Vec<_> = after.iter().filter(|c| c.mode == Mode::Safe.code()).collect();
    assert!(!safe.is_empty() && safe.iter().all(|c| c.command.iter().all(|&u| u == 0.0)), "SAFE commands {safe:?}");
    let last = after.last().expect("commands after the rig died");
    assert_eq!(last.mode, Mode::End.code(), "the last command is END: {last:?}");
    assert!(last.command.iter().all(|&u| u == 0.0));
    let r: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("flight.json")).unwrap()).unwrap();
    assert!(r["aborted"].as_str().unwrap().contains("no frame"), "{}", r["aborted"]);
    assert_eq!(r["loop"]["safe_entries"], 1, "{}", r["loop"]);
}

/// A rig that does not start in the mission's initial state (here arm 1's
/// joint 2 at 1.2 rad where launch.toml says 1.0) is refused at its first
/// frame: the bridge names what is off, sends the rig END (it stops at
/// once instead of idling out) and exits 1, and no frame reaches the bus.
#[test]
fn a_rig_that_starts_elsewhere_is_refused_with_what_is_off() {
    let _c = Cleanup;
    let inst = instance("startcheck");
    let dir = out_dir("startcheck");
    let url = free_udp_url();
    let rig = spawn(&[
        "plant",
        "rig-emulator",
        "--listen",
        &url,
        "--set",
        "robot.home_rad=[0.0,1.2,-2.0,0.0,1.0,-2.0,0.0,0.5]",
        "--idle-timeout-s",
        "60",
    ]);
    std::thread::sleep(Duration::from_millis(200));
    let bus = runtime::bus::Bus::new(&inst, "startcheck-test").unwrap();
    let frames = bus.subscriber::<SensorFrame>(msgs::messages::topic::SENSOR).unwrap();
    let t0 = std::time::Instant::now();
    let hil = spawn(&["plant", "hil", "--rig", &url, "--instance", &inst, "--out", dir.to_str().unwrap()]);
    let out = wait_output(hil, Duration::from_secs(20));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("did not start in the mission's initial state")
            && err.contains("joint 2 at 1.2000 rad, the mission's 1.0000 rad"),
        "{err}"
    );
    assert!(t0.elapsed() < Duration::from_secs(10), "refused only after {:?}", t0.elapsed());
    let mut seen = 0;
    let _ = runtime::bus::drain(&frames, |_| seen += 1);
    assert_eq!(seen, 0, "a refused rig's frame reached the bus");
    // END stopped the emulator well before its 60 s idle timeout.
    let rig_out = wait_output(rig, Duration::from_secs(10));
    assert!(rig_out.status.success(), "rig: {}", String::from_utf8_lossy(&rig_out.stderr));
}

/// sffr14 with the antenna's two outputs listed the other way round: the
/// same size, another output layout (and so another `RobotId`).
const SWAPPED_OUTPUTS: &str = r#"robot.outputs.capture=["base.attitude", "base.target_offset", "arm.0", "arm.1", "joint.j8_dish_elevation", "joint.j7_mast_azimuth"]"#;

/// A plant and a flight started on other output layouts refuse each other
/// at connect: the flight exits 2 naming both robots, before it flies a
/// cycle on frames whose arrays mean something else.
#[test]
fn a_flight_and_a_plant_of_other_robots_refuse_each_other_by_name() {
    let _c = Cleanup;
    let inst = instance("robotid");
    let plant = spawn(&["plant", "run", "--instance", &inst, "--set", SWAPPED_OUTPUTS]);
    let flight = spawn(&["flight", "run", "--instance", &inst]);
    let out = wait_output(flight, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let line = err.lines().find(|l| l.contains("flies a 14-DOF robot")).unwrap_or_else(|| panic!("{err}"));
    assert!(line.contains(&format!("the plant on sffr/{inst}/sensor flies a 14-DOF robot (layout ")), "{line}");
    assert!(line.contains("this flight a 14-DOF robot (layout "), "{line}");
    let layouts: Vec<&str> = line.split("(layout ").skip(1).map(|s| &s[..8]).collect();
    assert!(layouts.len() == 2 && layouts[0] != layouts[1], "both layouts named, and they differ: {line}");
    drop(plant);
}

/// A rig of another robot is refused by the bridge at its first frame,
/// naming both, and nothing reaches the bus.
#[test]
fn a_rig_of_another_robot_is_refused_by_the_bridge_naming_both() {
    let _c = Cleanup;
    let inst = instance("rigrobot");
    let dir = out_dir("rigrobot");
    let url = free_udp_url();
    let rig = spawn(&["plant", "rig-emulator", "--listen", &url, "--set", SWAPPED_OUTPUTS, "--idle-timeout-s", "60"]);
    std::thread::sleep(Duration::from_millis(200));
    let bus = runtime::bus::Bus::new(&inst, "rigrobot-test").unwrap();
    let frames = bus.subscriber::<SensorFrame>(msgs::messages::topic::SENSOR).unwrap();
    let hil = spawn(&["plant", "hil", "--rig", &url, "--instance", &inst, "--out", dir.to_str().unwrap()]);
    let out = wait_output(hil, Duration::from_secs(20));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("(Header.robot) flies a 14-DOF robot (layout ")
            && err.contains("this mission a 14-DOF robot (layout "),
        "{err}"
    );
    let mut seen = 0;
    let _ = runtime::bus::drain(&frames, |_| seen += 1);
    assert_eq!(seen, 0, "a refused rig's frame reached the bus");
    let rig_out = wait_output(rig, Duration::from_secs(10));
    assert!(rig_out.status.success(), "END stopped the rig: {}", String::from_utf8_lossy(&rig_out.stderr));
}

/// A rig that answers in another version of the HIL protocol is refused
/// at its first datagram, both versions named (it is not a garbled
/// datagram to count and wait out for 30 s).
#[test]
fn a_rig_of_another_protocol_version_is_refused_naming_both() {
    let _c = Cleanup;
    let inst = instance("rigv1");
    let dir = out_dir("rigv1");
    let rig = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    rig.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let url = format!("udp://{}", rig.local_addr().unwrap());
    let hil = spawn(&["plant", "hil", "--rig", &url, "--instance", &inst, "--out", dir.to_str().unwrap()]);
    let mut buf = [0u8; 2048];
    let (n, bridge) = rig.recv_from(&mut buf).expect("a HELLO from the bridge");
    let hello = msgs::hil::decode(&buf[..n]).unwrap();
    assert_eq!(hello.kind, msgs::hil::kind::HELLO);
    // The rig's frame, in version 1 of the protocol.
    let mut old = Vec::new();
    msgs::hil::encode(msgs::hil::kind::SENSOR_FRAME, 0, Some(&SensorFrame::default()), &mut old).unwrap();
    old[4] = 1;
    rig.send_to(&old, bridge).unwrap();
    let out = wait_output(hil, Duration::from_secs(10));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("speaks HIL v1; this bridge v{}", msgs::hil::VERSION)), "{err}");
}

/// The plant's side of the connect check: the first command of another
/// robot (this test is that flight) stops the plant with exit 2, both
/// robots named, before it applies anything.
#[test]
fn a_plant_refuses_the_first_command_of_another_robot_naming_both() {
    let _c = Cleanup;
    let inst = instance("plantrobot");
    let tf = TestFlight::start(&inst);
    let f0 = tf.frame(None);
    let mut other = f0.header.robot;
    other.layout_crc ^= 1;
    tf.command(f0.header.sequence, other, &[0.0; N], Mode::Normal);
    let out = wait_output(tf.plant, Duration::from_secs(10));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("the flight on sffr/{inst}/command flies {other}, this plant {}", f0.header.robot)),
        "{err}"
    );
}
