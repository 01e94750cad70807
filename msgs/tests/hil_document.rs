//! `docs/hil-protocol.md` states the constants the code uses, so a rig
//! built from the document alone speaks the code's protocol (it said
//! `schema_version = 1` while the code sent and required 2).

use msgs::hil::{kind, MAGIC, VERSION};
use msgs::messages::SCHEMA_VERSION;

fn document() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/hil-protocol.md")).unwrap()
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
        format!("kind: {} HELLO, {} SENSOR_FRAME, {} ACTUATOR_COMMAND", kind::HELLO, kind::SENSOR_FRAME, kind::ACTUATOR_COMMAND),
        format!("schema_version u32 (= {SCHEMA_VERSION},"),
        format!("at most {} bytes", msgs::hil::MAX_DATAGRAM),
    ] {
        assert!(d.contains(&want), "docs/hil-protocol.md lacks {want:?}");
    }
}
