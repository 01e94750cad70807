//! Hardware-in-the-loop: the wire protocol to a rig (`docs/hil-protocol.md`),
//! the bridge that stands in for the plant on the on-board services, and a
//! rig emulator that runs the simulated dynamics behind the protocol.

use super::clock::mono_ns;
use super::plant_proc::{RuntimeError, SimPlant};
use super::transport::{drain, send, wait, Bus};
use msgs::config::LaunchConfig;
use msgs::messages::{mode, topic, ActuatorCommand, SensorFrame};
use serde::{de::DeserializeOwned, Serialize};
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::time::{Duration, Instant};

pub const MAGIC: [u8; 4] = *b"SFHI";
pub const VERSION: u8 = 1;
/// Largest datagram we send or accept.
pub const MAX_DATAGRAM: usize = 1400;
const HEADER: usize = 16;

/// Datagram kinds.
pub mod kind {
    /// Bridge → rig: announce; the rig answers with its current frame.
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
    seq.copy_from_slice(&bytes[6..14]);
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

/// `udp://HOST:PORT` → socket address.
pub fn parse_udp(url: &str) -> Result<SocketAddr, RuntimeError> {
    let rest = url.strip_prefix("udp://").ok_or_else(|| RuntimeError::Protocol(format!("'{url}': expected udp://HOST:PORT")))?;
    rest.parse().map_err(|e| RuntimeError::Protocol(format!("'{url}': {e}")))
}

/// Link health of one end.
#[derive(Default, Debug, Clone, Copy)]
pub struct WireStats {
    pub received: u64,
    pub decode_errors: u64,
}

/// The HIL bridge: the plant's services on one side, the rig on the other.
/// Runs until the flight ends the mission.
pub fn bridge(cfg: &LaunchConfig, rig: SocketAddr) -> Result<WireStats, RuntimeError> {
    let bus = Bus::new(&cfg.mission.instance, "plant-hil")?;
    let frames = bus.publisher::<SensorFrame>(topic::SENSOR)?;
    let ready = bus.notifier(topic::SENSOR_READY)?;
    let commands = bus.subscriber::<ActuatorCommand>(topic::COMMAND)?;
    let command_ready = bus.listener(topic::COMMAND_READY)?;
    let sock = UdpSocket::bind("127.0.0.1:0")?;
    sock.connect(rig)?;
    sock.set_nonblocking(true)?;
    let mut stats = WireStats::default();
    let mut out = Vec::with_capacity(MAX_DATAGRAM);
    let mut buf = [0u8; 2048];
    let mut seq = 0u64;
    let mut last_hello = Instant::now() - Duration::from_secs(1);
    let mut connected = false;
    // A command went out and its frame has not come back yet (lockstep rig).
    let mut awaiting = false;
    loop {
        if bus.terminated() {
            return Ok(stats);
        }
        if !connected && last_hello.elapsed() > Duration::from_millis(100) {
            encode::<()>(kind::HELLO, seq, None, &mut out).map_err(|e| RuntimeError::Protocol(e.to_string()))?;
            seq += 1;
            let _ = sock.send(&out);
            last_hello = Instant::now();
        }
        // Commands from flight go to the rig as they come.
        let mut end = false;
        drain(&commands, |c| {
            if encode(kind::ACTUATOR_COMMAND, seq, Some(&c), &mut out).is_ok() {
                seq += 1;
                let _ = sock.send(&out);
                awaiting = true;
            }
            end |= c.mode == mode::END;
        })?;
        if end {
            return Ok(stats);
        }
        // Frames from the rig go on the bus: block on the socket while a
        // frame is due, on the command event otherwise.
        let due = awaiting || !connected;
        if !readable(&sock, if due { 20 } else { 0 }) {
            use iceoryx2::port::update_connections::UpdateConnections;
            let _ = frames.update_connections();
            if !due {
                wait(&command_ready, Duration::from_millis(5))?;
            }
            continue;
        }
        while let Ok(n) = sock.recv(&mut buf) {
            match decode(&buf[..n]).and_then(|d| if d.kind == kind::SENSOR_FRAME { payload::<SensorFrame>(&d) } else { Err(WireError::Kind(d.kind)) }) {
                Ok(f) => {
                    stats.received += 1;
                    connected = true;
                    awaiting = false;
                    send(&frames, f)?;
                    let _ = ready.notify();
                }
                Err(_) => stats.decode_errors += 1,
            }
        }
    }
}

/// Wait up to `timeout_ms` for the socket to have a datagram.
fn readable(sock: &UdpSocket, timeout_ms: i32) -> bool {
    use std::os::fd::AsRawFd;
    let mut p = libc::pollfd { fd: sock.as_raw_fd(), events: libc::POLLIN, revents: 0 };
    // SAFETY: one valid pollfd for the duration of the call.
    unsafe { libc::poll(&mut p, 1, timeout_ms) > 0 }
}

/// A rig that runs the simulated dynamics behind the protocol (lockstep:
/// one control period per command). Answers HELLO with its current frame.
pub fn rig_emulator(cfg: &LaunchConfig, base_dir: &Path, listen: SocketAddr, idle_timeout: Duration) -> Result<WireStats, RuntimeError> {
    let mut sim = SimPlant::new(cfg, base_dir)?;
    let sock = UdpSocket::bind(listen)?;
    sock.set_read_timeout(Some(Duration::from_millis(100)))?;
    let mut stats = WireStats::default();
    let mut out = Vec::with_capacity(MAX_DATAGRAM);
    let mut buf = [0u8; 2048];
    let mut current = sim.frame(&[0.0; 14]);
    let mut last_seen = Instant::now();
    let mut seq = 0u64;
    loop {
        let (n, peer) = match sock.recv_from(&mut buf) {
            Ok(x) => x,
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {
                if last_seen.elapsed() > idle_timeout {
                    return Ok(stats);
                }
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        last_seen = Instant::now();
        let d = match decode(&buf[..n]) {
            Ok(d) => d,
            Err(_) => {
                stats.decode_errors += 1;
                continue;
            }
        };
        stats.received += 1;
        match d.kind {
            kind::HELLO => {}
            kind::ACTUATOR_COMMAND => {
                let c: ActuatorCommand = match payload(&d) {
                    Ok(c) => c,
                    Err(_) => {
                        stats.decode_errors += 1;
                        continue;
                    }
                };
                if c.mode == mode::END {
                    return Ok(stats);
                }
                // Only the command for the frame we sent advances the rig.
                if c.sensor_sequence != current.header.sequence {
                    continue;
                }
                let u = sim.admit(&c);
                let applied = sim.advance_period(&u)?;
                current = sim.frame(&applied);
            }
            _ => {
                stats.decode_errors += 1;
                continue;
            }
        }
        current.header.sender_mono_ns = mono_ns();
        if encode(kind::SENSOR_FRAME, seq, Some(&current), &mut out).is_ok() {
            seq += 1;
            let _ = sock.send_to(&out, peer);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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

        /// Valid datagrams with random content survive a round trip, and a
        /// random prefix of one is rejected.
        #[test]
        fn command_round_trip(u in prop::array::uniform14(-1e3f64..1e3), seq in any::<u64>(), cut in 0usize..200) {
            let c = ActuatorCommand { command: u, sensor_sequence: seq, ..Default::default() };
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
