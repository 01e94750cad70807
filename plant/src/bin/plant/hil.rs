//! Hardware-in-the-loop: the bridge that stands in for the plant on the
//! on-board services and forwards over UDP to a rig (the codec is
//! `msgs::hil`, the protocol `docs/interfaces/hil-protocol.md`). The rig emulators
//! (test equipment) are in [`crate::rig`].
//!
//! The link's state ([`LinkState`]):
//!
//! | state | on | next state |
//! |---|---|---|
//! | CONNECTING (HELLO every `HELLO_PERIOD`) | first frame of the right schema from the mission's initial state | WAITING |
//! | CONNECTING | first frame refused (schema, robot, start) | END to the rig, fail |
//! | CONNECTING | a datagram of another protocol version | fail, naming both |
//! | CONNECTING | `CONNECT_TIMEOUT` | fail |
//! | WAITING (no command unanswered) | a command forwarded | AWAITING(since now) |
//! | AWAITING(since) | a frame | WAITING |
//! | AWAITING(since) | `SILENCE_TIMEOUT` after `since` | fail |
//! | any | END from the flight | END to the rig (`END_COPIES` times), done |

use msgs::config::LaunchConfig;
use msgs::hil::{
    decode, encode, kind, payload, start_mismatch, WireError, CONNECT_TIMEOUT, HELLO_PERIOD, MAX_DATAGRAM,
    SILENCE_TIMEOUT,
};
use msgs::messages::{
    robot_mismatch, topic, ActuatorCommand, Header, Mode, Percentiles, RobotId, SensorFrame, SCHEMA_VERSION,
};
use msgs::Measurement;
use runtime::bus::{discard_notifications, drain, send, wait_fd_or_notification, Bus, Listen, Notify, Pub, Sub};
use runtime::clock::mono_ns;
use runtime::stats::AnswerLatency;
use runtime::RuntimeError;
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;
use std::time::{Duration, Instant};

/// How many times the bridge sends END (each its own datagram sequence).
pub const END_COPIES: usize = 3;

/// `udp://HOST:PORT` → socket address.
pub fn parse_udp(url: &str) -> Result<SocketAddr, RuntimeError> {
    let rest =
        url.strip_prefix("udp://").ok_or_else(|| RuntimeError::Config(format!("'{url}': expected udp://HOST:PORT")))?;
    rest.parse().map_err(|e| RuntimeError::Config(format!("'{url}': {e}")))
}

/// What the bridge saw of the link.
#[derive(Default, Debug, Clone, Copy)]
pub struct BridgeStats {
    pub received: u64,
    pub decode_errors: u64,
    /// The newest frame from the rig.
    pub last_frame: Option<SensorFrame>,
    /// A frame's arrival from the rig → the command that answers it
    /// leaving for the rig (µs: the bus, the flight's wait and compute;
    /// not the wire).
    pub frame_to_command_us: Option<Percentiles>,
    /// A frame stamped at the rig (`Header.sender_mono_ns`, read as this
    /// host's CLOCK_MONOTONIC) → its answer leaving for the rig (µs): the
    /// full round trip but for one datagram back to the rig. Frames whose
    /// stamp is not on this host's clock (`runtime::clock::stamp_on_this_clock`)
    /// are left out and counted in `rig_clock_unusable`.
    pub rig_to_command_us: Option<Percentiles>,
    pub rig_clock_unusable: u64,
}

/// The link to the rig, as the bridge sees it (the module's table).
#[derive(Clone, Copy, Debug, PartialEq)]
enum LinkState {
    /// No frame from the rig yet; HELLO last sent at this instant.
    Connecting { last_hello: Instant },
    /// Every command forwarded has been answered by a frame.
    Waiting,
    /// A command went out at `since` and no frame has come back since.
    Awaiting { since: Instant },
}

/// The bridge's two sides and its bookkeeping.
struct Bridge {
    rig: SocketAddr,
    sock: UdpSocket,
    frames: Pub<SensorFrame>,
    /// The mission told to the ground with the rig's first frame and one
    /// a second after (the rig is the truth; the nominal is this mission's).
    mission: (Pub<msgs::MissionInfo>, msgs::MissionInfo, u64),
    ready: Notify,
    command_ready: Listen,
    /// The mission's initial state, which the rig's first frame must show.
    start: Measurement,
    /// The mission's robot: HELLO names it, the rig's frames must carry it.
    robot: RobotId,
    /// A zero command of its size (what END to a refused rig carries).
    zero: ActuatorCommand,
    state: LinkState,
    started: Instant,
    stats: BridgeStats,
    out: Vec<u8>,
    seq: u64,
    /// A frame's arrival → its answer leaving for the rig.
    latency: AnswerLatency,
    /// A frame's stamp at the rig → its answer leaving for the rig.
    from_rig: AnswerLatency,
}

/// The HIL bridge: the plant's services on one side, the rig on the other.
/// Runs until the flight ends the mission; fails with a message naming the
/// rig when it never answers or stops answering (the flight then sees no
/// frames and fails safe on its own), or when its first frame is not the
/// mission's initial state `start` (noise-free): then nothing reaches the
/// flight and the rig gets END.
pub fn serve(
    cfg: &LaunchConfig,
    rig: SocketAddr,
    start: &Measurement,
    robot: RobotId,
    info: msgs::MissionInfo,
) -> Result<BridgeStats, RuntimeError> {
    let dims =
        robot.dims().ok_or_else(|| RuntimeError::Config(format!("the mission's robot id {robot:?} names no sizes")))?;
    msgs::hil::fits(dims).map_err(RuntimeError::Config)?;
    let bus = Bus::new(&cfg.mission.instance, "plant-hil")?;
    let sock = UdpSocket::bind("127.0.0.1:0").map_err(runtime::error::io("binding the UDP socket"))?;
    sock.connect(rig).map_err(runtime::error::io("connecting the UDP socket to the rig"))?;
    sock.set_nonblocking(true).map_err(runtime::error::io("making the UDP socket non-blocking"))?;
    let commands: Sub<ActuatorCommand> = bus.subscriber(topic::COMMAND)?;
    let started = Instant::now();
    let mut b = Bridge {
        rig,
        sock,
        frames: bus.publisher::<SensorFrame>(topic::SENSOR)?,
        mission: (bus.publisher(topic::MISSION)?, info, (1.0 / cfg.control_period()).round().max(1.0) as u64),
        ready: bus.notifier(topic::SENSOR_READY)?,
        command_ready: bus.listener(topic::COMMAND_READY)?,
        start: *start,
        robot,
        zero: ActuatorCommand::zeroed(dims),
        state: LinkState::Connecting { last_hello: started - Duration::from_secs(1) },
        started,
        stats: BridgeStats::default(),
        out: Vec::with_capacity(MAX_DATAGRAM),
        seq: 0,
        latency: AnswerLatency::default(),
        from_rig: AnswerLatency::default(),
    };
    let mut buf = [0u8; 2048];
    loop {
        if bus.terminated() {
            return Ok(b.finish());
        }
        b.check_timeouts()?;
        // Commands from the flight go to the rig as they come.
        let mut end = false;
        drain(&commands, |c| end |= b.forward(&c))?;
        if end {
            return Ok(b.finish());
        }
        // Frames from the rig go on the bus: block on the socket and the
        // command event at once (a rig with its own clock sends frames
        // whether a command is due or not; waiting on one alone would hold
        // a frame back until the other came).
        let (datagram, command) =
            wait_fd_or_notification(b.sock.as_raw_fd(), &b.command_ready, Duration::from_millis(20));
        if command {
            discard_notifications(&b.command_ready);
        }
        if !datagram {
            use iceoryx2::port::update_connections::UpdateConnections;
            let _ = b.frames.update_connections();
            continue;
        }
        while let Ok(n) = b.sock.recv(&mut buf) {
            match decode(&buf[..n]).and_then(|d| match d.kind {
                kind::SENSOR_FRAME => payload::<SensorFrame>(&d),
                k => Err(WireError::Kind(k)),
            }) {
                Ok(f) => b.on_frame(f)?,
                Err(WireError::Version(v)) if matches!(b.state, LinkState::Connecting { .. }) => {
                    return Err(RuntimeError::Protocol(format!(
                        "the rig at udp://{rig} speaks HIL v{v}; this bridge v{} (docs/interfaces/hil-protocol.md)",
                        msgs::hil::VERSION
                    )));
                }
                Err(_) => b.stats.decode_errors += 1,
            }
        }
    }
}

impl Bridge {
    fn finish(mut self) -> BridgeStats {
        self.stats.frame_to_command_us = self.latency.percentiles();
        self.stats.rig_to_command_us = self.from_rig.percentiles();
        self.stats
    }

    /// Fail on the table's timeouts; HELLO while connecting.
    fn check_timeouts(&mut self) -> Result<(), RuntimeError> {
        let rig = self.rig;
        match self.state {
            LinkState::Connecting { .. } if self.started.elapsed() > CONNECT_TIMEOUT => {
                Err(RuntimeError::Protocol(format!(
                    "no answer from the rig at udp://{rig} within {} s: is it running and listening there? (HELLO sent every 100 ms, {} datagrams rejected)",
                    CONNECT_TIMEOUT.as_secs(),
                    self.stats.decode_errors
                )))
            }
            LinkState::Connecting { last_hello } if last_hello.elapsed() > HELLO_PERIOD => {
                encode(kind::HELLO, self.seq, Some(&self.robot), &mut self.out)
                    .map_err(|e| RuntimeError::Protocol(e.to_string()))?;
                self.seq += 1;
                let _ = self.sock.send(&self.out);
                self.state = LinkState::Connecting { last_hello: Instant::now() };
                Ok(())
            }
            LinkState::Awaiting { since } if since.elapsed() > SILENCE_TIMEOUT => Err(RuntimeError::Protocol(format!(
                "the rig at udp://{rig} stopped answering: no sensor frame for {} s after a command ({} frames received before)",
                SILENCE_TIMEOUT.as_secs(),
                self.stats.received
            ))),
            _ => Ok(()),
        }
    }

    /// One command to the rig as its own datagram.
    fn send_command(&mut self, c: &ActuatorCommand) -> bool {
        let ok = encode(kind::ACTUATOR_COMMAND, self.seq, Some(c), &mut self.out).is_ok();
        if ok {
            self.seq += 1;
            let _ = self.sock.send(&self.out);
        }
        ok
    }

    /// Forward one command; true if it was END.
    fn forward(&mut self, c: &ActuatorCommand) -> bool {
        let is_end = c.mode == Mode::End.code();
        if !self.send_command(c) {
            return is_end;
        }
        // END is the rig's only stop signal: on a lossy link send it more
        // than once (a rig stops at the first; the copies are ignored).
        if is_end {
            for _ in 1..END_COPIES {
                self.send_command(c);
            }
        }
        let now = mono_ns();
        self.latency.answered(c.sensor_sequence, now);
        self.from_rig.answered(c.sensor_sequence, now);
        if !matches!(self.state, LinkState::Awaiting { .. } | LinkState::Connecting { .. }) {
            self.state = LinkState::Awaiting { since: Instant::now() };
        }
        is_end
    }

    /// A frame from the rig: the first is checked, then every one goes on the bus.
    fn on_frame(&mut self, f: SensorFrame) -> Result<(), RuntimeError> {
        if matches!(self.state, LinkState::Connecting { .. }) {
            if let Some(why) = self.refusal(&f) {
                let end = ActuatorCommand {
                    header: Header {
                        schema_version: SCHEMA_VERSION,
                        robot: self.robot,
                        sequence: 0,
                        sim_time_s: f.header.sim_time_s,
                        sender_mono_ns: mono_ns(),
                    },
                    mode: Mode::End.code(),
                    sensor_sequence: f.header.sequence,
                    ..self.zero
                };
                self.send_command(&end);
                return Err(RuntimeError::Protocol(why));
            }
        }
        self.stats.received += 1;
        let now = mono_ns();
        self.latency.sent(f.header.sequence, now);
        match runtime::clock::stamp_on_this_clock(f.header.sender_mono_ns, now) {
            Some(stamp) => self.from_rig.sent(f.header.sequence, stamp),
            None => self.stats.rig_clock_unusable += 1,
        }
        self.stats.last_frame = Some(f);
        self.state = LinkState::Waiting;
        send(&self.frames, f)?;
        let _ = self.ready.notify();
        let (publisher, info, every) = &mut self.mission;
        if (self.stats.received - 1).is_multiple_of(*every) {
            send(publisher, info.stamped(Header { sender_mono_ns: now, ..f.header }))?;
        }
        Ok(())
    }

    /// Why the rig's first frame cannot fly the mission, if it cannot.
    fn refusal(&self, f: &SensorFrame) -> Option<String> {
        let rig = self.rig;
        if f.header.schema_version != SCHEMA_VERSION {
            return Some(format!(
                "the rig at udp://{rig} sends frames of schema {} (Header.schema_version); this build reads schema {SCHEMA_VERSION} (docs/interfaces/hil-protocol.md), so the flight would drop every frame",
                f.header.schema_version
            ));
        }
        if f.header.robot != self.robot {
            return Some(robot_mismatch(
                &format!("the rig at udp://{rig} (Header.robot)"),
                f.header.robot,
                "this mission",
                self.robot,
            ));
        }
        if !f.has_shape() {
            let m = &f.measurement;
            return Some(format!(
                "the rig at udp://{rig} sends frames whose arrays are not its robot's sizes ({}): joints {}, end-effectors {}, applied {}, energy {} (docs/interfaces/hil-protocol.md)",
                f.header.robot, m.joint_angle_rad.len(), m.ee_position_m.len(), m.applied.len(), f.energy_per_actuator_j.len()
            ));
        }
        let off = start_mismatch(&self.start, &f.measurement);
        (!off.is_empty()).then(|| format!(
            "the rig at udp://{rig} did not start in the mission's initial state (launch.toml), so the flight's plan and CIF's nominal would not be its motion: {}; start the rig there or change the mission",
            off.join("; ")
        ))
    }
}
