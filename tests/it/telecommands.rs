//! Telecommands across processes (docs/interfaces/telecommands.md): `sffr launch`
//! runs a realtime mission; `ground command` (the real binary) or this test
//! as a hostile local process sends commands on `sffr/<instance>/telecommand`;
//! the assertions read the bus (commands, acks, events) and the reports.

use crate::common::*;
use msgs::messages::{topic, ActuatorCommand, Event, EventKind, Header, Mode, Telemetry, SCHEMA_VERSION};
use msgs::telecommand::{check_sender, AckStatus, CommandAck, CommandKind, Telecommand};
use runtime::bus::{drain, send, Bus, Sub, RECORDER_BUFFER};
use serde_json::Value;
use std::time::{Duration, Instant};

/// One realtime mission at a time: three processes each on a 2-core
/// machine (and unoptimized in CI) already load it; in parallel, frames go
/// stale and SAFE enters for reasons that are not the test's.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// What the test sees of one mission on the bus.
struct Watch {
    bus: Bus,
    commands: Sub<ActuatorCommand>,
    acks: Sub<CommandAck>,
    events: Sub<Event>,
    telemetry: Sub<Telemetry>,
    seen_commands: Vec<ActuatorCommand>,
    seen_acks: Vec<CommandAck>,
    seen_events: Vec<Event>,
    now_s: f64,
}

impl Watch {
    /// Subscribed before the mission starts, so nothing is missed.
    fn new(inst: &str) -> Self {
        let bus = Bus::new(inst, "test-watch").unwrap();
        Self {
            commands: bus.subscriber_with_buffer(topic::COMMAND, RECORDER_BUFFER).unwrap(),
            acks: bus.subscriber_with_buffer(topic::COMMAND_ACK, RECORDER_BUFFER).unwrap(),
            events: bus.subscriber_with_buffer(topic::EVENTS, RECORDER_BUFFER).unwrap(),
            telemetry: bus.subscriber_with_buffer(topic::TELEMETRY, RECORDER_BUFFER).unwrap(),
            bus,
            seen_commands: Vec::new(),
            seen_acks: Vec::new(),
            seen_events: Vec::new(),
            now_s: -1.0,
        }
    }

    fn poll(&mut self) {
        drain(&self.commands, |c| self.seen_commands.push(c)).unwrap();
        drain(&self.acks, |a| self.seen_acks.push(a)).unwrap();
        drain(&self.events, |e| self.seen_events.push(e)).unwrap();
        let mut now = self.now_s;
        drain(&self.telemetry, |t| now = now.max(t.header.sim_time_s)).unwrap();
        self.now_s = now;
    }

    /// Poll until the mission time passes `t_s`.
    fn until(&mut self, t_s: f64, limit: Duration) {
        let t0 = Instant::now();
        while self.now_s < t_s {
            assert!(t0.elapsed() < limit, "mission time stuck at {} s (waiting for {t_s} s)", self.now_s);
            self.poll();
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// The first answer to (sender bytes, sequence) after the `from`-th ack, waiting for it.
    fn ack(&mut self, from: usize, s: [u8; 16], sequence: u64) -> CommandAck {
        let t0 = Instant::now();
        loop {
            self.poll();
            if let Some(a) = self.seen_acks[from..].iter().find(|a| a.sender == s && a.command_sequence == sequence) {
                return *a;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(5),
                "no ack for {s:?} #{sequence}; acks {:?}",
                self.seen_acks.iter().map(|a| a.describe()).collect::<Vec<_>>()
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn event_codes(&self, kind: EventKind) -> Vec<String> {
        self.seen_events.iter().filter(|e| e.kind() == Some(kind)).map(|e| e.code_str().to_string()).collect()
    }

    /// SAFE entries and exits a command caused (a loaded machine may add
    /// stale-sensor ones, which the fault tests cover).
    fn commanded_safe_codes(&self) -> (Vec<String>, Vec<String>) {
        let keep = |v: Vec<String>| v.into_iter().filter(|c| c != "stale_sensors" && c != "sensors_back").collect();
        (keep(self.event_codes(EventKind::SafeEntered)), keep(self.event_codes(EventKind::SafeLeft)))
    }

    /// SAFE entries because frames went stale (0 on a quiet machine).
    fn stale_entries(&self) -> usize {
        self.event_codes(EventKind::SafeEntered).iter().filter(|c| *c == "stale_sensors").count()
    }
}

/// `sffr launch` of a realtime sine mission of `seconds`.
fn launch(inst: &str, dir: &std::path::Path, seconds: &str) -> Proc {
    let d = format!("mission.duration_s={seconds}");
    spawn(&[
        "launch",
        "--instance",
        inst,
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "mission.scenario=sine",
        "--set",
        "runtime.mode=realtime",
        "--set",
        &d,
    ])
}

/// `ground command` as an operator runs it, on `inst`.
fn ground_command<S: AsRef<std::ffi::OsStr>>(inst: &str, args: &[S]) -> (Option<i32>, String) {
    let out = bin("ground").arg("command").args(args).args(["--instance", inst]).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr))
}

fn finish(p: Proc, limit: Duration) -> (Option<i32>, String) {
    let out = wait_output(p, limit);
    (out.status.code(), String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr))
}

fn json(dir: &std::path::Path, f: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))).unwrap()
}

/// A command as a local process may write it into shared memory.
fn raw(sender: &str, sequence: u64, kind: CommandKind, from: f64, until: f64) -> Telecommand {
    Telecommand {
        header: Header { schema_version: SCHEMA_VERSION, sequence, ..Default::default() },
        sender: check_sender(sender).unwrap(),
        kind: kind.code(),
        argument: 0,
        valid_from_s: from,
        valid_until_s: until,
    }
}

/// SAFE then RESUME from `ground command` during a realtime mission: every
/// command after the cycle boundary where SAFE was judged is a zero SAFE
/// command (the first one at the next cycle) until the RESUME's boundary,
/// NORMAL again after it; both are acknowledged and the mission succeeds.
#[test]
fn safe_and_resume_from_ground_command_during_a_realtime_mission() {
    let _s = serial();
    let _c = Cleanup;
    let inst = instance("tc-safe");
    let dir = out_dir("tc-safe");
    let mut w = Watch::new(&inst);
    let p = launch(&inst, &dir, "6");
    w.until(1.5, Duration::from_secs(30));
    let (code, out) = ground_command(&inst, &["safe", "--sender", "ops"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("SAFE #") && out.contains("from ops: ACCEPTED"), "{out}");
    while w.seen_acks.is_empty() {
        w.poll();
    }
    let t_safe = w.seen_acks[0].header.sim_time_s;
    w.until(t_safe + 0.3, Duration::from_secs(10));
    let (code, out) = ground_command(&inst, &["resume", "--sender", "ops"]);
    assert_eq!(code, Some(0), "{out}");
    let (code, out) = finish(p, Duration::from_secs(30));
    assert_eq!(code, Some(0), "{out}");
    w.poll();
    let acks: Vec<_> = w
        .seen_acks
        .iter()
        .map(|a| (CommandKind::try_from(a.kind).unwrap(), a.status().unwrap(), a.header.sim_time_s))
        .collect();
    assert_eq!(acks.len(), 2, "{acks:?}");
    assert_eq!(
        (acks[0].0, acks[0].1, acks[1].0, acks[1].1),
        (CommandKind::Safe, AckStatus::Accepted, CommandKind::Resume, AckStatus::Accepted)
    );
    let (t_safe, t_resume) = (acks[0].2, acks[1].2);
    let cmds: Vec<_> = w.seen_commands.iter().filter(|c| c.mode != Mode::End.code()).collect();
    let first_after = cmds.iter().find(|c| c.header.sim_time_s > t_safe).unwrap();
    assert_eq!(first_after.mode, Mode::Safe.code(), "SAFE at the next cycle");
    // Outside the commanded SAFE every command is NORMAL — unless frames
    // went stale on a loaded machine (then SAFE commands there are the
    // stale-sensor SAFE's, which tests/it/faults.rs covers).
    let quiet = w.stale_entries() == 0;
    eprintln!("stale-sensor SAFE entries during the mission: {}", w.stale_entries());
    for c in &cmds {
        let t = c.header.sim_time_s;
        let commanded = t > t_safe && t <= t_resume;
        if commanded {
            assert_eq!(
                c.mode,
                Mode::Safe.code(),
                "command at {t} s (SAFE judged at {t_safe} s, RESUME at {t_resume} s)"
            );
            assert!(c.command.iter().all(|&u| u == 0.0), "SAFE commands zero: {:?}", c.command);
        } else if quiet {
            assert_eq!(c.mode, Mode::Normal.code(), "command at {t} s outside SAFE ({t_safe} s, {t_resume} s]");
        }
    }
    assert!(
        cmds.iter().any(|c| c.header.sim_time_s > t_resume + 0.1 && c.mode == Mode::Normal.code()),
        "control back after RESUME"
    );
    assert!(cmds.iter().filter(|c| c.mode == Mode::Safe.code()).count() >= 50, "~0.3 s of SAFE at 250 Hz");
    let (entered, left) = w.commanded_safe_codes();
    assert_eq!((entered, left), (vec!["commanded".to_string()], vec!["resumed".to_string()]));
    assert_eq!(w.event_codes(EventKind::CommandAccepted), ["SAFE by ops", "RESUME by ops"]);
    let s = json(&dir, "summary.json");
    assert_eq!(s["success"], true, "{s}");
    assert_eq!(
        json(&dir, "flight.json")["commands"],
        serde_json::json!({"received": 2, "accepted": 2, "rejected": 0, "dropped": 0})
    );
}

/// ABORT ends the mission cleanly: zero SAFE commands, then END as the last
/// command; `sffr launch` exits 3 and summary.json names who aborted.
#[test]
fn abort_from_ground_command_ends_the_mission_with_its_cause() {
    let _s = serial();
    let _c = Cleanup;
    let inst = instance("tc-abort");
    let dir = out_dir("tc-abort");
    let mut w = Watch::new(&inst);
    let p = launch(&inst, &dir, "30");
    w.until(1.0, Duration::from_secs(30));
    let t_sent = Instant::now();
    let (code, out) = ground_command(&inst, &["abort", "--sender", "ops"]);
    assert_eq!(code, Some(0), "{out}");
    let (code, out) = finish(p, Duration::from_secs(20));
    assert!(t_sent.elapsed() < Duration::from_secs(10), "the mission ended {:?} after ABORT", t_sent.elapsed());
    assert_eq!(code, Some(3), "{out}");
    assert!(out.contains("mission aborted: ABORT commanded by ops"), "{out}");
    w.poll();
    let last = w.seen_commands.last().unwrap();
    assert_eq!(last.mode, Mode::End.code());
    let before = &w.seen_commands[w.seen_commands.len() - 2];
    assert_eq!(before.mode, Mode::Safe.code(), "{before:?}");
    assert!(before.command.iter().all(|&u| u == 0.0));
    assert_eq!(w.commanded_safe_codes().0, ["abort"]);
    let s = json(&dir, "summary.json");
    assert!(s["aborted"].as_str().unwrap().starts_with("ABORT commanded by ops (sequence "), "{s}");
    assert_eq!(s["success"], false);
    assert!(s["duration_s"].as_f64().unwrap() < 10.0, "{}", s["duration_s"]);
}

/// Hostile or mistaken commands from a local process, each answered with
/// its reason and none changing the mission: a replay, a window in the
/// past, another schema, an unknown kind, garbage in every field, a bad
/// sender, RESUME outside SAFE. The valid ones around them work.
#[test]
fn hostile_commands_are_rejected_with_their_reason_and_change_nothing() {
    let _s = serial();
    let _c = Cleanup;
    let inst = instance("tc-hostile");
    let dir = out_dir("tc-hostile");
    let mut w = Watch::new(&inst);
    let uplink = w.bus.publisher::<Telecommand>(topic::TELECOMMAND).unwrap();
    let p = launch(&inst, &dir, "6");
    w.until(1.0, Duration::from_secs(30));
    while w.bus.subscribers::<Telecommand>(topic::TELECOMMAND).unwrap() == 0 {
        std::thread::sleep(Duration::from_millis(5));
    }
    let t = w.now_s;
    let mut cases: Vec<(&str, Telecommand, AckStatus)> = vec![
        ("RESUME outside SAFE", raw("ops", 1, CommandKind::Resume, t, t + 10.0), AckStatus::NotInMode),
        ("a valid SAFE", raw("ops", 10, CommandKind::Safe, t, t + 10.0), AckStatus::Accepted),
        ("its replay (as a RESUME)", raw("ops", 10, CommandKind::Resume, t, t + 10.0), AckStatus::Replayed),
        ("a window in the past", raw("ops", 11, CommandKind::Resume, 0.0, 0.5), AckStatus::OutOfWindow),
    ];
    let mut c = raw("ops", 12, CommandKind::Resume, t, t + 10.0);
    c.header.schema_version = 1;
    cases.push(("schema 1", c, AckStatus::WrongSchema));
    let mut c = raw("ops", 13, CommandKind::Resume, t, t + 10.0);
    c.kind = 0xdead_beef;
    cases.push(("an unknown kind", c, AckStatus::UnknownKind));
    let garbage = Telecommand {
        header: Header {
            schema_version: SCHEMA_VERSION,
            robot: Default::default(),
            sequence: u64::MAX,
            sim_time_s: f64::NAN,
            sender_mono_ns: u64::MAX,
        },
        sender: [0xff; 16],
        kind: CommandKind::Abort.code(),
        argument: u64::MAX,
        valid_from_s: f64::NEG_INFINITY,
        valid_until_s: f64::NAN,
    };
    cases.push(("garbage in every field", garbage, AckStatus::BadSender));
    let mut c = raw("ops", 14, CommandKind::Resume, t, t + 10.0);
    c.sender[2] = b'/';
    cases.push(("a sender with '/'", c, AckStatus::BadSender));
    let mut c = raw("ops", 15, CommandKind::Abort, t, t + 10.0);
    c.argument = 7;
    cases.push(("ABORT with an argument", c, AckStatus::BadArgument));
    cases.push(("a valid RESUME", raw("ops", 16, CommandKind::Resume, t, t + 10.0), AckStatus::Accepted));
    for (what, c, want) in &cases {
        let from = w.seen_acks.len();
        send(&uplink, *c).unwrap();
        let a = w.ack(from, c.sender, c.header.sequence);
        assert_eq!(a.status(), Some(*want), "{what}: {}", a.describe());
        eprintln!("{what:<28} -> {}", a.describe());
        // Past the rate limit's burst only if this runs far faster than 10 a second.
        std::thread::sleep(Duration::from_millis(110));
    }
    let (code, out) = finish(p, Duration::from_secs(30));
    assert_eq!(code, Some(0), "{out}");
    w.poll();
    assert_eq!(w.commanded_safe_codes().0, ["commanded"], "only the valid SAFE acted");
    assert_eq!(w.event_codes(EventKind::CommandRejected).len(), 8);
    assert!(w.event_codes(EventKind::CommandRejected).contains(&"RESUME REPLAYED".to_string()));
    let s = json(&dir, "summary.json");
    assert_eq!(s["success"], true, "{s}");
    assert_eq!(
        json(&dir, "flight.json")["commands"],
        serde_json::json!({"received": 10, "accepted": 2, "rejected": 8, "dropped": 0})
    );
}

/// A command accepted before the flight process dies is not accepted
/// again after its warm restart: the senders' last sequences come back
/// from the checkpoint, so the same command is REPLAYED; the next one of
/// that sender is accepted.
#[test]
fn a_command_accepted_before_a_flight_crash_is_a_replay_after_it() {
    let _s = serial();
    let _c = Cleanup;
    let inst = instance("tc-crash");
    let dir = out_dir("tc-crash");
    let mut w = Watch::new(&inst);
    let uplink = w.bus.publisher::<Telecommand>(topic::TELECOMMAND).unwrap();
    let mut c = cmd(&["launch", "--instance", &inst, "--out", dir.to_str().unwrap()]);
    c.args(["--set", "mission.scenario=sine", "--set", "runtime.mode=realtime", "--set", "mission.duration_s=8"]);
    let p = Proc(Some(
        c.env("SFFR_FLIGHT_FAULT", "kill@3")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
    ));
    w.until(1.0, Duration::from_secs(30));
    let t = w.now_s;
    let mut decimate = raw("ops", 40, CommandKind::SetTelemetryDecimation, t, t + 30.0);
    decimate.argument = 5;
    let from = w.seen_acks.len();
    send(&uplink, decimate).unwrap();
    assert_eq!(w.ack(from, decimate.sender, 40).status(), Some(AckStatus::Accepted));
    let t0 = Instant::now();
    while w.event_codes(EventKind::WarmRestart).is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(30), "no WARM_RESTART");
        w.poll();
        std::thread::sleep(Duration::from_millis(5));
    }
    eprintln!("WARM_RESTART {:?}", w.event_codes(EventKind::WarmRestart));
    w.until(w.now_s + 0.5, Duration::from_secs(10));
    let from = w.seen_acks.len();
    send(&uplink, decimate).unwrap();
    assert_eq!(w.ack(from, decimate.sender, 40).status(), Some(AckStatus::Replayed), "the same command again");
    std::thread::sleep(Duration::from_millis(110));
    let mut next = decimate;
    next.header.sequence = 41;
    let from = w.seen_acks.len();
    send(&uplink, next).unwrap();
    assert_eq!(w.ack(from, next.sender, 41).status(), Some(AckStatus::Accepted));
    let (code, out) = finish(p, Duration::from_secs(40));
    assert_eq!(code, Some(0), "{out}");
    let f = json(&dir, "flight.json");
    assert_eq!(f["commands"]["accepted"], 2, "{}", f["commands"]);
    assert_eq!(f["restarts"].as_array().unwrap().len(), 1, "{}", f["restarts"]);
}

/// The loop figures of one flight report: (deadline misses, wake-up p99 µs, compute p99 µs).
fn loop_figures(f: &Value) -> (u64, f64, f64) {
    let l = &f["loop"];
    (
        l["deadline_misses"].as_u64().unwrap(),
        l["wakeup_us"]["p99"].as_f64().unwrap(),
        l["compute_us"]["p99"].as_f64().unwrap(),
    )
}

/// 10 000 commands a second for 2 s from a local process during a realtime
/// mission: the flight looks at no more than its uplink buffer a cycle,
/// judges at most its rate limit (10/s, burst 10) and counts the rest as
/// dropped; the mission succeeds. The loop's figures with and without the
/// flood are printed (docs/interfaces/telecommands.md quotes them; timing is not
/// asserted on a shared machine).
#[test]
fn a_flood_of_commands_is_counted_and_dropped_and_the_mission_flies_on() {
    let _s = serial();
    let _c = Cleanup;
    let mut figures = Vec::new();
    for flood in [false, true] {
        let name = if flood { "tc-flood" } else { "tc-quiet" };
        let inst = instance(name);
        let dir = out_dir(name);
        let mut w = Watch::new(&inst);
        let uplink = w.bus.publisher::<Telecommand>(topic::TELECOMMAND).unwrap();
        let p = launch(&inst, &dir, "6");
        w.until(1.5, Duration::from_secs(30));
        let mut sent = 0u64;
        if flood {
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(2) {
                // 10 every millisecond.
                let due = (t0.elapsed().as_secs_f64() * 10_000.0) as u64;
                while sent < due {
                    sent += 1;
                    let mut c = raw("flood", sent, CommandKind::SetTelemetryDecimation, 0.0, 100.0);
                    c.argument = 25;
                    send(&uplink, c).unwrap();
                }
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        let (code, out) = finish(p, Duration::from_secs(30));
        assert_eq!(code, Some(0), "{out}");
        let f = json(&dir, "flight.json");
        let s = json(&dir, "summary.json");
        assert_eq!(s["success"], true, "flood {flood}: {s}");
        figures.push((flood, sent, loop_figures(&f), f["commands"].clone()));
        if flood {
            w.poll();
            let k = &f["commands"];
            let (rx, acc, rej, drop) = (
                k["received"].as_u64().unwrap(),
                k["accepted"].as_u64().unwrap(),
                k["rejected"].as_u64().unwrap(),
                k["dropped"].as_u64().unwrap(),
            );
            assert_eq!(rx, acc + rej + drop);
            // 2 s at 10/s after a burst of 10 (one sender, fresh sequences: all valid).
            assert!(acc + rej <= 10 + 10 * 3, "judged {acc} + {rej}");
            assert!(acc >= 20, "accepted {acc}");
            // ≤ 16 a cycle reach the gate: 2 s at 250 Hz, a cycle's slack either side.
            assert!((1000..=16 * 502).contains(&rx), "received {rx} of {sent}");
            assert!(drop >= rx - 40);
            assert_eq!(
                w.event_codes(EventKind::CommandsDropped).len(),
                (drop as f64).log10().floor() as usize + 1,
                "a COMMANDS_DROPPED event at each power of ten"
            );
        }
    }
    for (flood, sent, (misses, wake, compute), k) in &figures {
        eprintln!("flood {flood}: sent {sent}; deadline misses {misses}, wake-up p99 {wake:.0} µs, compute p99 {compute:.0} µs; commands {k}");
    }
}

/// A throw-away public key infrastructure in `dir`, made at run time: our
/// CA with a bridge and a station certificate (both for 127.0.0.1 and
/// localhost), an expired station certificate from our CA, and a station
/// certificate from another CA. Nothing of it is committed.
struct Pki {
    dir: std::path::PathBuf,
}

impl Pki {
    fn new(dir: &std::path::Path) -> Self {
        use rcgen::{date_time_ymd, BasicConstraints, CertificateParams, DnType, IsCa, KeyPair};
        std::fs::create_dir_all(dir).unwrap();
        let ca = |name: &str| {
            let mut p = CertificateParams::new(Vec::<String>::new()).unwrap();
            p.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
            p.distinguished_name.push(DnType::CommonName, name);
            let k = KeyPair::generate().unwrap();
            let c = p.self_signed(&k).unwrap();
            (c, k)
        };
        let (ours, ours_key) = ca("sffr test CA");
        let (rogue, rogue_key) = ca("another CA");
        std::fs::write(dir.join("ca.pem"), ours.pem()).unwrap();
        let leaf = |name: &str, issuer: &rcgen::Certificate, issuer_key: &KeyPair, expired: bool| {
            let mut p = CertificateParams::new(vec!["127.0.0.1".to_string(), "localhost".to_string()]).unwrap();
            p.distinguished_name.push(DnType::CommonName, name);
            if expired {
                p.not_before = date_time_ymd(2020, 1, 1);
                p.not_after = date_time_ymd(2021, 1, 1);
            }
            let k = KeyPair::generate().unwrap();
            let c = p.signed_by(&k, issuer, issuer_key).unwrap();
            std::fs::write(dir.join(format!("{name}.pem")), c.pem()).unwrap();
            std::fs::write(dir.join(format!("{name}.key")), k.serialize_pem()).unwrap();
        };
        leaf("bridge", &ours, &ours_key, false);
        leaf("station", &ours, &ours_key, false);
        leaf("expired", &ours, &ours_key, true);
        leaf("rogue", &rogue, &rogue_key, false);
        Self { dir: dir.to_path_buf() }
    }

    /// `--set` arguments naming `who`'s certificate and key and our CA.
    fn sets(&self, who: &str) -> Vec<String> {
        let p = |f: String| self.dir.join(f).to_string_lossy().to_string();
        vec![
            "--set".into(),
            format!("link.ca_cert={}", p("ca.pem".into())),
            "--set".into(),
            format!("link.cert={}", p(format!("{who}.pem"))),
            "--set".into(),
            format!("link.key={}", p(format!("{who}.key"))),
        ]
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// `ground command` from another machine over the bridge's mutual-TLS link.
fn station_command(inst: &str, endpoint: &str, pki: &Pki, who: &str, args: &[&str]) -> (Option<i32>, String) {
    let mut a: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    a.extend(["--zenoh".into(), endpoint.into(), "--timeout".into(), "4".into()]);
    a.extend(pki.sets(who));
    ground_command(inst, &a)
}

/// SAFE, a replay and RESUME from a ground station over Zenoh with mutual
/// TLS through `ground bridge`; stations with a certificate from another CA
/// or an expired one, or without TLS, cannot command (nor read telemetry),
/// and nothing they try reaches the flight.
#[test]
fn commands_over_mutual_tls_from_an_authenticated_station_only() {
    let _s = serial();
    let _c = Cleanup;
    let inst = instance("tc-tls");
    let dir = out_dir("tc-tls");
    let pki = Pki::new(&dir.join("pki"));
    let mut w = Watch::new(&inst);
    let p = launch(&inst, &dir, "16");
    let endpoint = format!("tls/127.0.0.1:{}", free_port());
    let mut bridge_args: Vec<String> = ["bridge", "--instance", &inst, "--listen", &endpoint, "--seconds", "40"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    bridge_args.extend(pki.sets("bridge"));
    let bridge = Proc(Some(
        bin("ground")
            .args(&bridge_args)
            .env_remove("RUST_LOG")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
    ));
    w.until(1.5, Duration::from_secs(30));
    // Outsiders first: another CA, an expired certificate, no TLS at all.
    for who in ["rogue", "expired"] {
        let (code, out) = station_command(&inst, &endpoint, &pki, who, &["safe", "--sender", "intruder"]);
        assert_eq!(code, Some(1), "{who}: {out}");
        // The error names the peer it could not reach.
        assert!(out.contains(&format!("link {endpoint}: cannot reach the bridge")), "{who}: {out}");
    }
    let plain = endpoint.replace("tls/", "tcp/");
    let out = bin("ground").args(["command", "safe", "--instance", &inst, "--zenoh", &plain]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("telecommands cross only a mutual-TLS link"));
    w.poll();
    assert!(
        w.seen_acks.is_empty(),
        "nothing from an outsider reached the flight: {:?}",
        w.seen_acks.iter().map(|a| a.describe()).collect::<Vec<_>>()
    );
    // The authenticated station.
    let (code, out) = station_command(&inst, &endpoint, &pki, "station", &["safe", "--sender", "ops"]);
    assert_eq!(code, Some(0), "{out}");
    let seq: String = out.split("SAFE #").nth(1).unwrap().chars().take_while(|c| c.is_ascii_digit()).collect();
    let (code, out) =
        station_command(&inst, &endpoint, &pki, "station", &["resume", "--sender", "ops", "--sequence", &seq]);
    assert_eq!(code, Some(4), "{out}");
    assert!(out.contains("REPLAYED"), "{out}");
    let (code, out) = station_command(&inst, &endpoint, &pki, "station", &["resume", "--sender", "ops"]);
    assert_eq!(code, Some(0), "{out}");
    // An authenticated peer sending malformed payloads: garbage, a truncated
    // command, one of another schema, an empty one — counted by the bridge, none on board.
    {
        use zenoh::Wait;
        let f = |n: &str| pki.dir.join(n).to_string_lossy().to_string();
        let link = msgs::config::Link {
            ca_cert: f("ca.pem"),
            cert: f("station.pem"),
            key: f("station.key"),
            allow_insecure: false,
        };
        let session = ground::link::secured(ground::link::Mode::Client, &endpoint, &link, std::path::Path::new(""))
            .unwrap()
            .open()
            .unwrap();
        let key = format!("sffr/{inst}/telecommand");
        let mut good = Vec::new();
        let mut c = raw("ops", u64::MAX, CommandKind::Abort, 0.0, 100.0);
        ground::link::encode(&c, &mut good).unwrap();
        c.header.schema_version = 1;
        let mut other = Vec::new();
        ground::link::encode(&c, &mut other).unwrap();
        for payload in [b"\xff\xfe garbage".to_vec(), good[..good.len() / 2].to_vec(), other, Vec::new()] {
            session.put(key.as_str(), payload).wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(300));
        session.close().wait().unwrap();
    }
    let (code, out) = finish(p, Duration::from_secs(40));
    assert_eq!(code, Some(0), "{out}");
    let b = wait_output(bridge, Duration::from_secs(10));
    let (bout, berr) = (String::from_utf8_lossy(&b.stdout), String::from_utf8_lossy(&b.stderr));
    eprintln!("bridge: {bout}");
    assert!(bout.contains("telecommands 3 (accepted from the link), 3 acks, 4 undecodable"), "{bout}\n{berr}");
    // The refused peers are in the bridge's log at its default level.
    let refused: Vec<&str> = berr.lines().filter(|l| l.contains("invalid peer certificate")).collect();
    for l in refused.iter().take(4) {
        eprintln!("  {}", &l[..l.len().min(160)]);
    }
    assert!(refused.iter().any(|l| l.contains("UnknownIssuer")), "another CA's station is logged: {berr}");
    assert!(refused.iter().any(|l| l.contains("certificate expired")), "the expired certificate is logged: {berr}");
    assert_eq!(
        json(&dir, "flight.json")["commands"],
        serde_json::json!({"received": 3, "accepted": 2, "rejected": 1, "dropped": 0})
    );
    assert_eq!(json(&dir, "summary.json")["success"], true);
}
