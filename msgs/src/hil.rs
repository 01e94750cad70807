//! The HIL wire protocol (`docs/interfaces/hil-protocol.md`): one UDP datagram per
//! message — magic, version, kind, sequence, payload length, postcard
//! payload, CRC-32. Pure codec, shared by the bridge, the rig emulator and
//! the fuzz targets; nothing here can panic on any input.

use serde::{de::DeserializeOwned, Serialize};

pub const MAGIC: [u8; 4] = *b"SFHI";
/// 3: the per-robot arrays carry their length (a robot of up to
/// `msgs::N_MAX` DOF), `RobotId` its end-effectors (2: HELLO carried the
/// mission's `RobotId`).
pub const VERSION: u8 = 3;
/// Largest datagram we send or accept: the UDP payload of one 1500-byte
/// Ethernet frame (1500 − 20 IPv4 − 8 UDP), so a datagram is never
/// fragmented. A robot whose frame may not fit is refused ([`fits`]).
pub const MAX_DATAGRAM: usize = 1472;
/// The bridge says HELLO this often until the rig's first frame arrives.
pub const HELLO_PERIOD: std::time::Duration = std::time::Duration::from_millis(100);
/// … and gives up after this long without one.
pub const CONNECT_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(30);
/// A forwarded command may stay unanswered by any frame this long before
/// the bridge declares the rig dead (lockstep rigs answer each command,
/// realtime rigs stream at the control rate).
pub const SILENCE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(5);
const HEADER: usize = 16;
/// Where the datagram's sequence number sits: after magic, version, kind.
const SEQUENCE: std::ops::Range<usize> = 6..14;

/// The largest SENSOR_FRAME datagram of a robot of `dims` (its numbers
/// postcard's worst case: no short varints), in bytes.
pub fn largest_frame(dims: crate::Dims) -> usize {
    let mut f = crate::messages::SensorFrame::zeroed(dims);
    f.header.sequence = u64::MAX;
    f.rejected_commands = u64::MAX;
    f.measurement.switches = [u64::MAX; 6];
    postcard::to_allocvec(&f).map_or(usize::MAX, |b| HEADER + b.len() + 4)
}

/// A robot of `dims` can be flown over HIL: its largest frame fits one
/// datagram; else a message naming its sizes and the bytes.
pub fn fits(dims: crate::Dims) -> Result<(), String> {
    let bytes = largest_frame(dims);
    if bytes <= MAX_DATAGRAM {
        return Ok(());
    }
    Err(format!(
        "a {}-DOF robot of {} end-effectors sends frames of up to {bytes} bytes, over HIL's {MAX_DATAGRAM}-byte datagram",
        dims.dof, dims.end_effectors
    ))
}

/// Datagram kinds.
pub mod kind {
    /// Bridge → rig: announce, with the mission's `RobotId` as payload;
    /// the rig answers with its current frame.
    pub const HELLO: u8 = 1;
    /// Rig → bridge: a `SensorFrame`.
    pub const SENSOR_FRAME: u8 = 2;
    /// Bridge → rig: an `ActuatorCommand`.
    pub const ACTUATOR_COMMAND: u8 = 3;
}

/// Why a datagram was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("datagram of {0} bytes is too short")]
    Truncated(usize),
    #[error("datagram of {0} bytes is over {MAX_DATAGRAM}")]
    Oversized(usize),
    #[error("bad magic")]
    Magic,
    #[error("protocol version {0}, expected {VERSION}")]
    Version(u8),
    #[error("unknown kind {0}")]
    Kind(u8),
    #[error("payload length {declared} does not match the datagram ({actual} bytes left)")]
    Length { declared: usize, actual: usize },
    #[error("CRC mismatch")]
    Crc,
    #[error("payload does not decode: {0}")]
    Payload(String),
}

/// A decoded datagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Datagram<'a> {
    pub kind: u8,
    pub sequence: u64,
    pub payload: &'a [u8],
}

/// Encode `kind`, `sequence` and a postcard payload into `out`.
pub fn encode<T: Serialize>(kind: u8, sequence: u64, payload: Option<&T>, out: &mut Vec<u8>) -> Result<(), WireError> {
    out.clear();
    out.extend_from_slice(&MAGIC);
    out.push(VERSION);
    out.push(kind);
    out.extend_from_slice(&sequence.to_le_bytes());
    let body = match payload {
        Some(p) => postcard::to_stdvec(p).map_err(|e| WireError::Payload(e.to_string()))?,
        None => Vec::new(),
    };
    if HEADER + body.len() + 4 > MAX_DATAGRAM {
        return Err(WireError::Oversized(HEADER + body.len() + 4));
    }
    out.extend_from_slice(&(body.len() as u16).to_le_bytes());
    out.extend_from_slice(&body);
    let crc = crc32fast::hash(out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(())
}

/// Check and split a datagram (never panics on any input).
pub fn decode(bytes: &[u8]) -> Result<Datagram<'_>, WireError> {
    if bytes.len() > MAX_DATAGRAM {
        return Err(WireError::Oversized(bytes.len()));
    }
    if bytes.len() < HEADER + 4 {
        return Err(WireError::Truncated(bytes.len()));
    }
    if bytes[0..4] != MAGIC {
        return Err(WireError::Magic);
    }
    if bytes[4] != VERSION {
        return Err(WireError::Version(bytes[4]));
    }
    let kind = bytes[5];
    if !(kind::HELLO..=kind::ACTUATOR_COMMAND).contains(&kind) {
        return Err(WireError::Kind(kind));
    }
    let mut seq = [0u8; 8];
    seq.copy_from_slice(&bytes[SEQUENCE]);
    let len = u16::from_le_bytes([bytes[14], bytes[15]]) as usize;
    let actual = bytes.len() - HEADER - 4;
    if len != actual {
        return Err(WireError::Length { declared: len, actual });
    }
    let body_end = HEADER + len;
    let mut crc = [0u8; 4];
    crc.copy_from_slice(&bytes[body_end..body_end + 4]);
    if crc32fast::hash(&bytes[..body_end]) != u32::from_le_bytes(crc) {
        return Err(WireError::Crc);
    }
    Ok(Datagram { kind, sequence: u64::from_le_bytes(seq), payload: &bytes[HEADER..body_end] })
}

/// Decode a datagram's payload.
pub fn payload<T: DeserializeOwned>(d: &Datagram<'_>) -> Result<T, WireError> {
    postcard::from_bytes(d.payload).map_err(|e| WireError::Payload(e.to_string()))
}

/// How far the rig's first frame may be from the mission's initial state
/// (`launch.toml`): base and target positions (m).
pub const START_TOLERANCE_M: f64 = 0.01;
/// … and base attitude and joint angles (rad).
pub const START_TOLERANCE_RAD: f64 = 0.01;

/// Where the rig's first frame `got` differs from the mission's initial
/// state `expected` beyond [`START_TOLERANCE_M`] / [`START_TOLERANCE_RAD`]:
/// one line per quantity, empty when it matches. The bridge refuses to
/// start on a mismatch, because the flight's plan and CIF's nominal are
/// the mission's, not the rig's.
pub fn start_mismatch(expected: &crate::Measurement, got: &crate::Measurement) -> Vec<String> {
    let mut out = Vec::new();
    let dist = |a: &[f64; 3], b: &[f64; 3]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
    let v3 = |a: &[f64; 3]| format!("({:.4}, {:.4}, {:.4})", a[0], a[1], a[2]);
    for (name, e, g) in [
        ("base position", &expected.base_position_m, &got.base_position_m),
        ("target relative position", &expected.target_rel_position_m, &got.target_rel_position_m),
    ] {
        let d = dist(e, g);
        if !(d <= START_TOLERANCE_M) {
            out.push(format!(
                "{name} {} m, the mission's {} m ({d:.4} m off, tolerance {START_TOLERANCE_M} m)",
                v3(g),
                v3(e)
            ));
        }
    }
    let (qe, qg) = (&expected.base_quat_xyzw, &got.base_quat_xyzw);
    let dot: f64 = qe.iter().zip(qg).map(|(a, b)| a * b).sum();
    let norms = (qe.iter().map(|x| x * x).sum::<f64>() * qg.iter().map(|x| x * x).sum::<f64>()).sqrt();
    let angle = 2.0 * (dot.abs() / norms).min(1.0).acos();
    if !(angle <= START_TOLERANCE_RAD) {
        out.push(format!("base attitude {angle:.4} rad from the mission's (tolerance {START_TOLERANCE_RAD} rad)"));
    }
    for (j, (e, g)) in expected.joint_angle_rad.iter().zip(&got.joint_angle_rad).enumerate() {
        if !((e - g).abs() <= START_TOLERANCE_RAD) {
            out.push(format!(
                "joint {} at {g:.4} rad, the mission's {e:.4} rad (tolerance {START_TOLERANCE_RAD} rad)",
                j + 1
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::{ActuatorCommand, SensorFrame};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The bounded, in-CI version of the fuzz target: no input panics
        /// the decoder, and whatever it accepts decodes or errors cleanly.
        #[test]
        fn decoder_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..1600)) {
            if let Ok(d) = decode(&bytes) {
                let _ = payload::<SensorFrame>(&d);
                let _ = payload::<ActuatorCommand>(&d);
            }
        }

        /// Framing, length and CRC right, payload random: every input
        /// reaches the payload decoder (random bytes alone fail the magic
        /// check with probability 1 − 2⁻³² and never get that far), which
        /// must accept or refuse it without panicking.
        #[test]
        fn payload_decoder_never_panics(k in kind::HELLO..=kind::ACTUATOR_COMMAND, seq in any::<u64>(), body in prop::collection::vec(any::<u8>(), 0..(MAX_DATAGRAM - HEADER - 4))) {
            let mut out = Vec::with_capacity(HEADER + body.len() + 4);
            out.extend_from_slice(&MAGIC);
            out.push(VERSION);
            out.push(k);
            out.extend_from_slice(&seq.to_le_bytes());
            out.extend_from_slice(&(body.len() as u16).to_le_bytes());
            out.extend_from_slice(&body);
            let crc = crc32fast::hash(&out);
            out.extend_from_slice(&crc.to_le_bytes());
            let d = decode(&out).expect("well-framed datagram");
            prop_assert_eq!((d.kind, d.sequence, d.payload.len()), (k, seq, body.len()));
            let _ = payload::<SensorFrame>(&d);
            let _ = payload::<ActuatorCommand>(&d);
        }

        /// Valid datagrams with random content survive a round trip, and a
        /// random prefix of one is rejected.
        #[test]
        fn command_round_trip(u in prop::collection::vec(-1e3f64..1e3, 0..=crate::N_MAX), seq in any::<u64>(), cut in 0usize..200) {
            let c = ActuatorCommand { command: crate::Bounded::from_slice(&u).unwrap(), sensor_sequence: seq, ..Default::default() };
            let mut out = Vec::new();
            encode(kind::ACTUATOR_COMMAND, seq, Some(&c), &mut out).unwrap();
            let d = decode(&out).unwrap();
            prop_assert_eq!(d.sequence, seq);
            prop_assert_eq!(payload::<ActuatorCommand>(&d).unwrap(), c);
            if cut < out.len() {
                prop_assert!(decode(&out[..cut]).is_err());
            }
        }
    }

    /// The size limit at its edge, both ways: a datagram of exactly
    /// MAX_DATAGRAM bytes is sent and accepted, one byte more is refused
    /// with its true size.
    #[test]
    fn the_size_limit_holds_at_the_edge() {
        // postcard: a Vec<u8> of n ≥ 128 bytes is a 2-byte length and the bytes.
        let fits = vec![7u8; MAX_DATAGRAM - HEADER - 4 - 2];
        let mut out = Vec::new();
        encode(kind::SENSOR_FRAME, 1, Some(&fits), &mut out).unwrap();
        assert_eq!(out.len(), MAX_DATAGRAM);
        let d = decode(&out).unwrap();
        assert_eq!(payload::<Vec<u8>>(&d).unwrap(), fits);
        let mut long = out.clone();
        long.push(0);
        let over = vec![7u8; fits.len() + 1];
        assert_eq!(encode(kind::SENSOR_FRAME, 1, Some(&over), &mut out), Err(WireError::Oversized(MAX_DATAGRAM + 1)));
        assert_eq!(decode(&long), Err(WireError::Oversized(MAX_DATAGRAM + 1)));
        // The smallest datagram (no payload) and one byte less.
        encode::<()>(kind::HELLO, 2, None, &mut out).unwrap();
        assert_eq!(out.len(), HEADER + 4);
        assert!(decode(&out).is_ok());
        assert_eq!(decode(&out[..HEADER + 3]), Err(WireError::Truncated(HEADER + 3)));
    }

    /// The largest robot of two end-effectors the messages carry fits one
    /// datagram, its numbers the worst case for postcard (no short
    /// varints); with four it does not, and is refused naming its sizes.
    #[test]
    fn a_frame_of_the_largest_two_arm_robot_fits_a_datagram_and_a_bigger_one_is_refused() {
        let big = crate::Dims::new(crate::J_MAX, crate::EE_MAX).unwrap();
        let e = fits(big).unwrap_err();
        assert!(e.starts_with("a 32-DOF robot of 4 end-effectors sends frames of up to 1"), "{e}");
        assert_eq!(fits(crate::Dims::new(crate::J_MAX - 6, crate::EE_MAX).unwrap()), Ok(()));
        let dims = crate::Dims::new(crate::J_MAX, 2).unwrap();
        assert_eq!(fits(dims), Ok(()));
        let mut f = SensorFrame::zeroed(dims);
        f.header.sequence = u64::MAX;
        f.rejected_commands = u64::MAX;
        f.measurement.switches = [u64::MAX; 6];
        let mut out = Vec::new();
        encode(kind::SENSOR_FRAME, u64::MAX, Some(&f), &mut out).unwrap();
        assert!(out.len() <= MAX_DATAGRAM, "{} bytes", out.len());
        assert_eq!(out.len(), largest_frame(dims));
        assert_eq!(payload::<SensorFrame>(&decode(&out).unwrap()).unwrap(), f);
    }

    #[test]
    fn the_start_check_names_what_is_off_and_passes_within_tolerance() {
        let dims = crate::Dims::new(8, 2).unwrap();
        let mut e = crate::Measurement { base_quat_xyzw: [0.0, 0.0, 0.0, 1.0], ..crate::Measurement::zeroed(dims) };
        e.joint_angle_rad[1] = 1.0;
        e.target_rel_position_m = [2.5, 0.0, 0.0];
        let mut g = e;
        g.base_position_m[0] = 0.009;
        g.joint_angle_rad[1] = 1.009;
        assert!(start_mismatch(&e, &g).is_empty());
        g.joint_angle_rad[1] = 1.2;
        g.target_rel_position_m[2] = 0.02;
        let h = (0.01f64 / 2.0).sin();
        g.base_quat_xyzw = [0.0, 0.0, h * 1.5, (1.0 - 2.25 * h * h).sqrt()];
        let m = start_mismatch(&e, &g);
        assert_eq!(m.len(), 3, "{m:?}");
        assert!(
            m[0].starts_with("target relative position")
                && m[1].starts_with("base attitude 0.0150 rad")
                && m[2].starts_with("joint 2 at 1.2000 rad"),
            "{m:?}"
        );
        g.joint_angle_rad[0] = f64::NAN;
        assert!(start_mismatch(&e, &g).iter().any(|l| l.starts_with("joint 1")));
    }

    #[test]
    fn round_trip_and_every_corruption_is_rejected() {
        let f = SensorFrame::default();
        let mut out = Vec::new();
        encode(kind::SENSOR_FRAME, 42, Some(&f), &mut out).unwrap();
        let d = decode(&out).unwrap();
        assert_eq!((d.kind, d.sequence), (kind::SENSOR_FRAME, 42));
        assert_eq!(payload::<SensorFrame>(&d).unwrap(), f);
        // Flip each byte in turn: always an error, never a panic.
        for i in 0..out.len() {
            let mut bad = out.clone();
            bad[i] ^= 0x5A;
            assert!(decode(&bad).is_err() || payload::<SensorFrame>(&decode(&bad).unwrap()).is_err(), "byte {i}");
        }
        assert_eq!(decode(&out[..10]), Err(WireError::Truncated(10)));
        assert!(matches!(decode(&vec![0u8; 4000]), Err(WireError::Oversized(4000))));
        let mut short = out.clone();
        short.truncate(out.len() - 1);
        assert!(decode(&short).is_err());
    }
}
