//! `docs/interfaces/hil-protocol.md` states the constants the code uses, so a rig
//! built from the document alone speaks the code's protocol (it said
//! `schema_version = 1` while the code sent and required 2).

use msgs::hil::{kind, MAGIC, VERSION};
use msgs::messages::SCHEMA_VERSION;
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;

fn document() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/interfaces/hil-protocol.md")).unwrap()
}

#[test]
fn the_hil_document_states_the_codes_constants() {
    let d = document();
    let magic = std::str::from_utf8(&MAGIC).unwrap();
    let magic_hex = MAGIC.iter().map(|b| format!("0x{b:02X}")).collect::<Vec<_>>().join(" ");
    for want in [
        format!("# HIL wire protocol, version {VERSION}"),
        format!("| 4 | 1 | protocol version, {VERSION} |"),
        format!("magic, ASCII `{magic}` ({magic_hex})"),
        format!(
            "kind: {} HELLO, {} SENSOR_FRAME, {} ACTUATOR_COMMAND",
            kind::HELLO,
            kind::SENSOR_FRAME,
            kind::ACTUATOR_COMMAND
        ),
        format!("schema_version u32 (= {SCHEMA_VERSION},"),
        format!("at most {} bytes", msgs::hil::MAX_DATAGRAM),
        format!("base position and target relative position within {} m", msgs::hil::START_TOLERANCE_M),
        format!("base attitude and every joint angle within {} rad", msgs::hil::START_TOLERANCE_RAD),
        format!("The bridge sends HELLO every {} ms until a SENSOR_FRAME arrives", msgs::hil::HELLO_PERIOD.as_millis()),
        format!("the bridge says HELLO for {} s, then exits 1", msgs::hil::CONNECT_TIMEOUT.as_secs()),
        format!("{} s after the oldest unanswered command the", msgs::hil::SILENCE_TIMEOUT.as_secs()),
        format!(
            "after `runtime.stale_cycles` periods (default {}) without a new",
            msgs::LaunchConfig::default().runtime.stale_cycles
        ),
        format!(
            "`runtime.command_timeout_periods` periods, default {})",
            msgs::LaunchConfig::default().runtime.command_timeout_periods
        ),
        format!("(`runtime.frame_lead_us`, default {} µs:", msgs::LaunchConfig::default().runtime.frame_lead_us),
    ] {
        assert!(d.contains(&want), "docs/interfaces/hil-protocol.md lacks {want:?}");
    }
}

/// The worked examples: each message the document shows in hex is what
/// the code encodes, and the document's bytes decode to that message.
fn hex_dump(bytes: &[u8]) -> String {
    bytes
        .chunks(16)
        .enumerate()
        .map(|(i, c)| {
            format!("{:04x}  {}\n", i * 16, c.iter().map(|b| format!("{b:02x}")).collect::<Vec<_>>().join(" "))
        })
        .collect()
}

/// The robot the examples name (any value: the document shows the bytes).
const ROBOT: msgs::messages::RobotId =
    msgs::messages::RobotId { dof: 14, joints: 8, end_effectors: 2, layout_crc: 0x89ab_cdef };

fn example_command() -> msgs::messages::ActuatorCommand {
    let mut command = [0.0; N];
    command[0] = 0.5; // base force x, N
    command[6] = -0.02; // arm 1 joint 1, N·m
    msgs::messages::ActuatorCommand {
        header: msgs::messages::Header {
            schema_version: SCHEMA_VERSION,
            robot: ROBOT,
            sequence: 7,
            sim_time_s: 0.028,
            sender_mono_ns: 1_000_000_000,
        },
        command: command.into(),
        mode: msgs::messages::Mode::Normal.code(),
        sensor_sequence: 7,
    }
}

fn example_frame() -> msgs::messages::SensorFrame {
    let header = msgs::messages::Header {
        schema_version: SCHEMA_VERSION,
        robot: ROBOT,
        sequence: 8,
        sim_time_s: 0.032,
        sender_mono_ns: 1_004_000_000,
    };
    let dims = ROBOT.dims().unwrap();
    let mut f = msgs::messages::SensorFrame { header, ..msgs::messages::SensorFrame::zeroed(dims) };
    let m = &mut f.measurement;
    m.time_s = 0.032;
    m.base_quat_xyzw = [0.0, 0.0, 0.0, 1.0];
    m.base_twist = [0.001, 0.0, 0.0, 0.0, 0.0, 0.0];
    m.joint_angle_rad = [0.5, -1.0, 0.5, -0.5, 1.0, -0.5, 0.0, 0.25].into();
    m.ee_position_m = [[1.0, 0.5, 0.0], [1.0, -0.5, 0.0]].into();
    m.ee_quat_xyzw = [[0.0, 0.0, 0.0, 1.0]; 2].into();
    m.target_rel_position_m = [2.5, 0.0, 0.0];
    m.target_rel_velocity_mps = [-0.005, 0.0, 0.0];
    m.applied[0] = 0.5;
    m.energy_j = 0.25;
    m.switches = [0, 0, 0, 0, 0, 300];
    f.energy_per_actuator_j[0] = 0.25;
    f
}

fn unhex(block: &str) -> Vec<u8> {
    block.lines().flat_map(|l| l.split_whitespace().skip(1).map(|b| u8::from_str_radix(b, 16).unwrap())).collect()
}

#[test]
fn the_documents_example_datagrams_are_the_codes() {
    use msgs::hil::{decode, encode, payload};
    let d = document();
    let mut hello = Vec::new();
    encode(kind::HELLO, 0, Some(&ROBOT), &mut hello).unwrap();
    let mut cmd = Vec::new();
    encode(kind::ACTUATOR_COMMAND, 7, Some(&example_command()), &mut cmd).unwrap();
    let mut frame = Vec::new();
    encode(kind::SENSOR_FRAME, 8, Some(&example_frame()), &mut frame).unwrap();
    let mut missing = Vec::new();
    for (name, bytes) in [("HELLO", &hello), ("ACTUATOR_COMMAND", &cmd), ("SENSOR_FRAME", &frame)] {
        let block = format!("```text\n{}```", hex_dump(bytes));
        if !d.contains(&block) {
            missing.push(format!("{name} ({} bytes):\n{block}", bytes.len()));
        }
    }
    assert!(missing.is_empty(), "docs/interfaces/hil-protocol.md lacks these example blocks:\n{}", missing.join("\n"));
    // And the document's own bytes decode to the messages.
    let blocks: Vec<&str> = d.split("```text\n").skip(1).map(|b| b.split("```").next().unwrap()).collect();
    let find = |k: u8| blocks.iter().map(|b| unhex(b)).find(|b| b.len() > 5 && b[5] == k).unwrap();
    let c = find(kind::ACTUATOR_COMMAND);
    assert_eq!(payload::<msgs::messages::ActuatorCommand>(&decode(&c).unwrap()).unwrap(), example_command());
    let f = find(kind::SENSOR_FRAME);
    assert_eq!(payload::<msgs::messages::SensorFrame>(&decode(&f).unwrap()).unwrap(), example_frame());
    assert_eq!(payload::<msgs::messages::RobotId>(&decode(&find(kind::HELLO)).unwrap()).unwrap(), ROBOT);
}
