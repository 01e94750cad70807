//! The ground segment across processes: MCAP recording of a lockstep
//! mission, reports from recordings, the Zenoh off-board link on loopback.

use crate::common::*;
use ground::link::LinkConfig;
use ground::Recording;
use msgs::messages::{EventKind, Mode};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::time::Duration;
use zenoh_free_port::free_port;

mod zenoh_free_port {
    /// A TCP port on 127.0.0.1 free right now.
    pub fn free_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
    }
}

fn contiguous(seqs: impl Iterator<Item = u64>, what: &str) -> usize {
    let mut n = 0;
    for (i, s) in seqs.enumerate() {
        assert_eq!(s, i as u64, "{what}: message {i} has sequence {s}: one was lost");
        n += 1;
    }
    n
}

fn non_decreasing(times: impl Iterator<Item = f64>, what: &str) {
    let mut last = f64::NEG_INFINITY;
    for t in times {
        assert!(t >= last, "{what}: time {t} after {last}");
        last = t;
    }
}

#[test]
fn a_launched_mission_is_recorded_to_mcap_without_loss() {
    let _c = Cleanup;
    let inst = instance("mcap");
    let dir = out_dir("mcap");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap");
    let p = spawn(&[
        "launch",
        "--set",
        "mission.duration_s=2",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
        "--record",
        file.to_str().unwrap(),
    ]);
    wait_ok(p, Duration::from_secs(120), "launch --record");
    let rec = Recording::open(&file).unwrap();
    // Every channel has its schema, JSON Schema with JSON messages: the
    // four flight topics, then the 3D scene in Foxglove's schemas.
    assert_eq!(rec.channels.len(), 8, "{:?}", rec.channels);
    let (flight, scene) = rec.channels.split_at(4);
    for c in flight {
        let (name, enc) = c.schema.clone().expect("a schema on every channel");
        let version = name.rsplit_once(".v").map(|(_, v)| v).unwrap_or("");
        assert!(
            name.starts_with("sffr.") && !version.is_empty() && version.bytes().all(|b| b.is_ascii_digit()),
            "{name}"
        );
        assert_eq!((enc.as_str(), c.message_encoding.as_str()), ("jsonschema", "json"));
    }
    for (c, (topic, name, _)) in scene.iter().zip(ground::scene::CHANNELS) {
        assert_eq!((c.topic.as_str(), c.schema.clone()), (topic, Some((name.to_string(), "jsonschema".to_string()))));
    }
    // Counts: every publisher numbers from 0, so contiguous sequences from
    // 0 ending in END / MISSION_END mean every published message is there.
    let n_sensor = contiguous(rec.sensor.iter().map(|m| m.header.sequence), "sensor");
    let n_cmd = contiguous(rec.command.iter().map(|m| m.header.sequence), "command");
    contiguous(rec.telemetry.iter().map(|m| m.header.sequence), "telemetry");
    contiguous(rec.events.iter().map(|m| m.header.sequence), "events");
    assert_eq!(rec.command.last().unwrap().mode, Mode::End.code());
    assert_eq!(rec.events.last().unwrap().kind(), Some(EventKind::MissionEnd));
    assert_eq!(rec.events.first().unwrap().kind(), Some(EventKind::MissionStart));
    // 2 s at 250 Hz: 500 control cycles, one frame each plus the first;
    // telemetry every 25th cycle plus the final one.
    assert_eq!(n_cmd, 501);
    assert_eq!(n_sensor, 501);
    assert_eq!(rec.telemetry.len(), 500 / 25 + 1);
    // The scene: transforms and entities for every frame, a log per event,
    // the robot once; the URDF beside the recording is the mission's robot.
    let counts: Vec<_> = scene.iter().map(|c| c.message_count).collect();
    assert_eq!(counts, [Some(n_sensor as u64), Some(n_sensor as u64), Some(rec.events.len() as u64), Some(1)]);
    assert_eq!(rec.unknown, 2 * n_sensor as u64 + rec.events.len() as u64 + 1);
    assert_eq!(std::fs::read_to_string(dir.join("run.urdf")).unwrap(), dynamics::SFFR14_URDF);
    stock_tools_validate_the_scene(&file);
    for c in flight {
        assert_eq!(
            c.message_count,
            Some(rec.count(match c.topic.as_str() {
                "sensor" => ground::Topic::Sensor,
                "command" => ground::Topic::Command,
                "telemetry" => ground::Topic::Telemetry,
                _ => ground::Topic::Events,
            }) as u64)
        );
    }
    non_decreasing(rec.sensor.iter().map(|m| m.header.sim_time_s), "sensor time");
    non_decreasing(rec.command.iter().map(|m| m.header.sim_time_s), "command time");
    non_decreasing(rec.telemetry.iter().map(|m| m.header.sim_time_s), "telemetry time");
    non_decreasing(rec.sensor.iter().map(|m| m.header.sender_mono_ns as f64), "sensor publish time");
    assert_eq!(rec.meta("sffr", "instance"), Some(inst.as_str()));
    // The running mission as the plant told it: its nominal, its outputs.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let nominal: f64 = rec.meta("mission", "nominal_energy_j").expect("a mission record").parse().unwrap();
    assert_eq!(nominal, s["nominal_energy_j"].as_f64().unwrap());
    let outputs: reference::layout::OutputLabels =
        serde_json::from_str(rec.meta("mission", "outputs").unwrap()).unwrap();
    assert_eq!((outputs.names.len(), outputs.names[0].as_str()), (14, "roll"));
}

/// Foxglove's Python `mcap` reader finds the scene channels and every
/// message on them validates against Foxglove's published JSON Schemas
/// (made strict: `tests/foxglove/validate_scene.py`). Skipped with a
/// message where the Python packages are missing, unless
/// SFFR_REQUIRE_PYTHON_TOOLS=1 (CI installs them and sets it).
fn stock_tools_validate_the_scene(file: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new("python3")
        .arg(root.join("tests/foxglove/validate_scene.py"))
        .arg(file)
        .arg(root.join("ground/foxglove-schemas"))
        .output();
    let required = std::env::var("SFFR_REQUIRE_PYTHON_TOOLS").is_ok_and(|v| v == "1");
    let out = match out {
        Ok(o) => o,
        Err(e) if !required => return eprintln!("skipped the stock-tool scene check: no python3 ({e})"),
        Err(e) => panic!("python3: {e}"),
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) && !required {
        return eprintln!("skipped the stock-tool scene check: {stderr}");
    }
    assert!(out.status.success(), "the scene does not validate: {}{stderr}", String::from_utf8_lossy(&out.stdout));
    let counts: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(counts["foxglove.FrameTransforms"].as_u64().unwrap() > 0, "{counts}");
}

/// The frames of a GIF as palette-index buffers (all 480 × 360).
fn gif_frames(p: &Path) -> Vec<Vec<u8>> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts.read_info(std::fs::File::open(p).unwrap()).unwrap();
    assert_eq!((d.width(), d.height()), (480, 360));
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (480, 360), "every frame whole");
        out.push(f.buffer.to_vec());
    }
    out
}

/// Width and height from a PNG's IHDR.
fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert!(b.len() > 1000, "{} is nearly empty", p.display());
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", p.display());
    assert_eq!(&b[12..16], b"IHDR");
    (u32::from_be_bytes(b[16..20].try_into().unwrap()), u32::from_be_bytes(b[20..24].try_into().unwrap()))
}

/// Rows among the bottom `strip` px of an RGB PNG with a dark pixel.
fn ink_rows(p: &Path, strip: u32) -> usize {
    let d = png::Decoder::new(std::fs::File::open(p).unwrap());
    let mut r = d.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let row = info.line_size;
    (info.height - strip..info.height)
        .filter(|&y| {
            buf[y as usize * row..(y as usize + 1) * row].chunks(ch).any(|px| px[..3].iter().all(|&c| c < 100))
        })
        .count()
}

#[test]
fn report_draws_every_figure_from_recordings() {
    let dir = out_dir("report");
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    for ctl in ["csmc", "rsmc"] {
        let f = dir.join(format!("{ctl}.mcap"));
        let out = sffr()
            .args(["sim", "--no-timing", "--out", dir.join(ctl).to_str().unwrap(), "--record", f.to_str().unwrap()])
            .args([
                "--set",
                "mission.duration_s=4",
                "--set",
                "mission.base_actuators=onoff",
                "--set",
                &format!("mission.controller={ctl}"),
            ])
            .args([
                "--set",
                "capture.approach_s=1",
                "--set",
                "capture.t_release_s=1.5",
                "--set",
                "capture.reach_s=1",
                "--set",
                "capture.settle_s=0.5",
            ])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        files.push(f);
    }
    let rep = dir.join("report");
    let out = cmd(&[
        "ground",
        "report",
        files[0].to_str().unwrap(),
        files[1].to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The animation of a short capture that reaches (the on-off runs above
    // end early): 10 s at 250 Hz = 2501 sensor frames, one frame per 125
    // (0, 125, …, 2500); the arms reached out between the first and the last.
    let reach = dir.join("reach.mcap");
    let out = sffr()
        .args([
            "sim",
            "--no-timing",
            "--out",
            dir.join("reach").to_str().unwrap(),
            "--record",
            reach.to_str().unwrap(),
            "--set",
            "mission.duration_s=10",
        ])
        .args([
            "--set",
            "capture.approach_s=4",
            "--set",
            "capture.t_release_s=5",
            "--set",
            "capture.reach_s=4",
            "--set",
            "capture.settle_s=1",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let anim = dir.join("animation");
    let out = cmd(&[
        "ground",
        "report",
        reach.to_str().unwrap(),
        "--out",
        anim.to_str().unwrap(),
        "--animate",
        "--every",
        "125",
    ])
    .output()
    .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rep_anim = anim;
    let frames = gif_frames(&rep_anim.join("animation.gif"));
    assert_eq!(frames.len(), 21);
    let changed = frames[0].iter().zip(&frames[20]).filter(|(a, b)| a != b).count();
    assert!(changed > frames[0].len() / 100, "first and last frames differ in only {changed} pixels");
    assert_eq!(png_size(&rep_anim.join("start.png")), (640, 480));
    assert_eq!(png_size(&rep_anim.join("end.png")), (640, 480));
    let want = [
        ("fig05_desired.png", (1600, 1000)),
        ("fig06_sliding.png", (1600, 1680)),
        ("fig07_base_moments.png", (1600, 600)),
        ("fig08_joint_torques.png", (1600, 600)),
        ("fig09_rpem_parameters.png", (1600, 1000)),
        ("fig10_ee_error.png", (1400, 700)),
        ("fig13_energy.png", (1400, 700)),
        ("fig16_onoff_base.png", (1600, 600)),
    ];
    for (f, size) in want {
        assert_eq!(png_size(&rep.join(f)), size, "{f}");
        // The caption: two lines of ink in the bottom strip, under the panels' axes.
        assert!(ink_rows(&rep.join(f), 46) >= 16, "{f}: no caption line under the panels");
    }
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(md.contains("| CSMC | capture | onoff |") && md.contains("| RSMC | capture | onoff |"), "{md}");
    assert!(md.contains("![") && md.contains("fig16_onoff_base.png"), "{md}");
    // A file that is not MCAP is a clear error, exit code 2.
    let bad = dir.join("bad.mcap");
    std::fs::write(&bad, b"not an mcap file").unwrap();
    let out = cmd(&["ground", "report", bad.to_str().unwrap(), "--out", rep.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a readable MCAP file"));
}

/// Wait for a process's first stdout line (its ready line).
fn first_line(p: &mut Proc) -> String {
    let out = p.0.as_mut().unwrap().stdout.take().unwrap();
    let mut r = BufReader::new(out);
    let mut l = String::new();
    r.read_line(&mut l).unwrap();
    // Keep draining so the child never blocks on a full pipe.
    std::thread::spawn(move || for _ in r.lines() {});
    l
}

#[test]
fn the_zenoh_link_carries_telemetry_to_a_remote_monitor_and_recorder() {
    let _c = Cleanup;
    let inst = instance("zenoh");
    let dir = out_dir("zenoh");
    std::fs::create_dir_all(&dir).unwrap();
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let common = ["--instance", inst.as_str(), "--set", "runtime.mode=realtime", "--set", "mission.duration_s=3"];
    let mut bridge =
        spawn(&[&["ground", "bridge", "--listen", &ep, "--linger-s", "2", "--seconds", "60"][..], &common].concat());
    assert!(first_line(&mut bridge).contains("listening"), "bridge did not start");
    // The remote monitor on the mission file without the launch's
    // duration: it learns the running mission from the plant, over the link.
    let mon =
        spawn(&[&["ground", "monitor", "--headless", "--zenoh", &ep, "--seconds", "60"][..], &common[..4]].concat());
    let file = dir.join("remote.mcap");
    let mut recorder = spawn(
        &[&["ground", "record", "--zenoh", &ep, "--out", file.to_str().unwrap(), "--seconds", "60"][..], &common]
            .concat(),
    );
    assert!(first_line(&mut recorder).contains("recording"));
    std::thread::sleep(Duration::from_millis(1500));
    let plant = spawn(&[&["plant", "run"][..], &common].concat());
    let flight = spawn(&[&["flight", "run", "--out", dir.join("flight").to_str().unwrap()][..], &common].concat());
    // During the mission (3 s, realtime), five bad payloads on the
    // telemetry key from another station: garbage, a good message cut
    // short, one with a trailing byte, one of a foreign schema, an empty
    // one. Each is counted, skipped, and the link stays up.
    std::thread::sleep(Duration::from_millis(1000));
    {
        use zenoh::Wait;
        let s = LinkConfig::station(&ep).open().unwrap();
        let key = ground::link::key(&inst, "telemetry");
        let mut t = msgs::messages::Telemetry::default();
        t.header.schema_version = msgs::messages::SCHEMA_VERSION;
        let mut good = Vec::new();
        ground::link::encode(&t, &mut good).unwrap();
        let mut trailing = good.clone();
        trailing.push(0);
        t.header.schema_version += 1;
        let mut foreign = Vec::new();
        ground::link::encode(&t, &mut foreign).unwrap();
        for p in [vec![0xde, 0xad, 0xbe, 0xef, 1, 2, 3], good[..good.len() / 2].to_vec(), trailing, foreign, vec![]] {
            s.put(&key, p).wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(300));
        s.close().wait().unwrap();
    }
    wait_ok(flight, Duration::from_secs(60), "flight");
    let out = wait_output(mon, Duration::from_secs(20));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "remote monitor: {text}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("MISSION_END"), "{text}");
    assert!(text.contains("decode_errors=5"), "the five bad payloads were not counted exactly: {text}");
    assert!(text.contains("NOMINAL"), "{text}");
    let last = text.lines().rfind(|l| l.starts_with("ground: ")).unwrap_or_default();
    assert!(last.contains("CIF the running mission's (from the plant) | t=") && !last.contains("CIF=—"), "{text}");
    wait_ok(recorder, Duration::from_secs(20), "remote recorder");
    wait_ok(bridge, Duration::from_secs(20), "bridge");
    drop(plant);
    let rec = Recording::open(&file).unwrap();
    // 3 s realtime, telemetry at 250 Hz / 25 = 10 Hz: ~30 messages (the
    // final one included), none lost on loopback.
    assert!(rec.telemetry.len() >= 28, "{} telemetry", rec.telemetry.len());
    assert!(rec.events.iter().any(|e| e.kind() == Some(EventKind::MissionEnd)));
    assert!(rec.sensor.is_empty() && rec.command.is_empty(), "only telemetry and events cross the link");
}

/// `ground foxglove` during a realtime mission: a WebSocket client (the
/// protocol as Foxglove speaks it) gets the subprotocol, the server info
/// and every channel advertised with its schema, and after subscribing at
/// least one message on each; a second client that subscribes and never
/// reads does not stop the mission or the first client.
#[test]
fn foxglove_websocket_serves_every_channel_live() {
    use tungstenite::client::IntoClientRequest;
    use tungstenite::Message;
    let _c = Cleanup;
    let inst = instance("foxglove");
    let dir = out_dir("foxglove");
    let mut server = spawn(&["ground", "foxglove", "--listen", "127.0.0.1:0", "--instance", &inst, "--seconds", "90"]);
    let line = first_line(&mut server);
    let addr =
        line.trim().strip_prefix("ground foxglove: serving ws://").unwrap_or_else(|| panic!("{line}")).to_string();
    let connect = || {
        let mut req = format!("ws://{addr}").into_client_request().unwrap();
        req.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.websocket.v1".parse().unwrap());
        let (mut ws, resp) = tungstenite::client(req, std::net::TcpStream::connect(&addr).unwrap()).unwrap();
        assert_eq!(resp.headers().get("Sec-WebSocket-Protocol").unwrap(), "foxglove.websocket.v1");
        let mut text = || match ws.read().unwrap() {
            Message::Text(t) => serde_json::from_str::<serde_json::Value>(t.as_str()).unwrap(),
            m => panic!("expected text, got {m:?}"),
        };
        let info = text();
        let adv = text();
        assert_eq!(info["op"], "serverInfo");
        assert_eq!(adv["op"], "advertise");
        let channels = adv["channels"].as_array().unwrap().clone();
        let subs: Vec<_> = channels
            .iter()
            .map(|c| serde_json::json!({ "id": c["id"].as_u64().unwrap() + 100, "channelId": c["id"] }))
            .collect();
        ws.send(Message::text(serde_json::json!({ "op": "subscribe", "subscriptions": subs }).to_string())).unwrap();
        (ws, channels)
    };
    let (mut ws, channels) = connect();
    let names: Vec<(&str, &str)> =
        channels.iter().map(|c| (c["topic"].as_str().unwrap(), c["schemaName"].as_str().unwrap())).collect();
    assert_eq!(
        names,
        [
            ("sensor", "sffr.SensorFrame.v4"),
            ("command", "sffr.ActuatorCommand.v4"),
            ("telemetry", "sffr.Telemetry.v8"),
            ("events", "sffr.Event.v4"),
            ("/tf", "foxglove.FrameTransforms"),
            ("/scene", "foxglove.SceneUpdate"),
            ("/log", "foxglove.Log"),
            ("/robot_description", "std_msgs/String"),
        ]
    );
    assert!(channels.iter().all(|c| c["encoding"] == "json"
        && c["schemaEncoding"] == "jsonschema"
        && c["schema"].as_str().unwrap().starts_with('{')));
    let (_slow, _) = connect(); // subscribes to everything, never reads
    let mission = spawn(&[
        "launch",
        "--instance",
        &inst,
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "mission.scenario=sine",
        "--set",
        "runtime.mode=realtime",
        "--set",
        "mission.duration_s=3",
    ]);
    ws.get_mut().set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut counts = std::collections::BTreeMap::<u32, u64>::new();
    let mut tf_links = 0;
    let mut urdf = false;
    loop {
        match ws.read() {
            Ok(Message::Binary(b)) => {
                assert_eq!(b[0], 1, "message data opcode");
                let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
                *counts.entry(sub).or_default() += 1;
                let payload: serde_json::Value = serde_json::from_slice(&b[13..]).unwrap();
                match sub - 100 {
                    5 => tf_links = payload["transforms"].as_array().unwrap().len(),
                    8 => urdf = payload["data"].as_str().unwrap().contains("<robot name=\"sffr14\">"),
                    _ => {}
                }
                // Mission end seen on the events channel: done.
                if sub == 104 && payload["kind"] == EventKind::MissionEnd.code() {
                    break;
                }
            }
            Ok(_) => {}
            Err(e) => panic!("no MISSION_END from ground foxglove: {e}; so far {counts:?}"),
        }
    }
    wait_ok(mission, Duration::from_secs(60), "launch with ground foxglove serving");
    for c in &channels {
        let id = c["id"].as_u64().unwrap() as u32 + 100;
        assert!(counts.get(&id).copied().unwrap_or(0) >= 1, "nothing on {}: {counts:?}", c["topic"]);
    }
    assert_eq!(tf_links, 9, "world → base and the 8 joints");
    assert!(urdf, "the robot description");
    // 3 s at 250 Hz: the sensor frames; the scene drawn at --scene-hz 50
    // (every 5th frame: ~150).
    assert!(counts[&101] >= 700 && (100..=160).contains(&counts[&105]) && counts[&106] == counts[&105], "{counts:?}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["diverged"], false);
    wait_ok(server, Duration::from_secs(20), "ground foxglove");
}

/// A monitor started on another mission file than the flight's (here the
/// flight's antenna outputs listed the other way round, then only its
/// duration) says so on its status line, and shows the running mission's
/// CIF — energy over the nominal the plant publishes on the bus — not one
/// from its own file's nominal.
#[test]
fn a_monitor_on_another_mission_file_shows_the_mismatch_and_the_running_missions_cif() {
    let _c = Cleanup;
    // The monitor on the default launch.toml; the launch with `sets`: the
    // monitor's last status line and the launch's nominal energy.
    let watch = |name: &str, sets: &[&str]| {
        let inst = instance(name);
        let dir = out_dir(name);
        let mon = spawn(&["ground", "monitor", "--headless", "--instance", &inst, "--seconds", "30"]);
        std::thread::sleep(Duration::from_millis(500));
        let mut args = vec!["launch", "--instance", &inst, "--out", dir.to_str().unwrap()];
        for s in ["runtime.mode=realtime", "mission.duration_s=3"].iter().chain(sets) {
            args.extend(["--set", s]);
        }
        wait_ok(spawn(&args), Duration::from_secs(60), "launch");
        let out = wait_output(mon, Duration::from_secs(20));
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        let last = text.lines().rfind(|l| l.starts_with("ground: ")).unwrap_or_default().to_string();
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        (last, text, s["nominal_energy_j"].as_f64().unwrap())
    };
    // The CIF on a status line is its energy over the running mission's
    // nominal (to the line's four decimals of energy: 1 %).
    let cif_is_the_running_missions = |last: &str, nominal: f64| {
        let field = |key: &str| last.split(key).nth(1).and_then(|r| r.split([' ', '|']).next()).unwrap_or_default();
        let (energy, cif): (f64, f64) = (field("energy=").parse().unwrap(), field("CIF=").parse().unwrap());
        assert!((cif - energy / nominal).abs() < 1e-2 * cif, "CIF {cif} is not {energy} J / {nominal} J: {last}");
    };
    let swapped = r#"robot.outputs.capture=["base.attitude", "base.target_offset", "arm.0", "arm.1", "joint.j8_dish_elevation", "joint.j7_mast_azimuth"]"#;
    let (last, text, nominal) = watch("monmismatch", &[swapped]);
    assert!(
        last.starts_with("ground: MISMATCH: the flight flies a 14-DOF robot (layout ")
            && last.contains("this station's mission file a 14-DOF robot (layout ")
            && last.contains("CIF and names the running mission's (from the plant) | t="),
        "{text}"
    );
    cif_is_the_running_missions(&last, nominal);
    // The same robot, the mission file different only in its duration (the
    // launch's 3 s, the monitor's default): its own nominal is not the flight's.
    let (last, text, nominal) = watch("monduration", &[]);
    assert!(
        last.starts_with("ground: MISMATCH: the flight flies mission file ")
            && last.contains("CIF the running mission's (from the plant) | t="),
        "{text}"
    );
    cif_is_the_running_missions(&last, nominal);
}
