//! Hardware-in-the-loop: the bridge that stands in for the plant on the
//! on-board services, and a rig emulator that runs the simulated dynamics
//! behind the protocol (the codec is `msgs::hil`).

use msgs::config::LaunchConfig;
use msgs::hil::{
    decode, encode, kind, payload, start_mismatch, WireError, CONNECT_TIMEOUT, HELLO_PERIOD, MAX_DATAGRAM,
    SILENCE_TIMEOUT,
};
use msgs::messages::{mono_ns, topic, ActuatorCommand, Header, Mode, SensorFrame, SCHEMA_VERSION};
use msgs::Measurement;
use plant::SimPlant;
use runtime::bus::{drain, send, Bus};
use runtime::RuntimeError;
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::time::{Duration, Instant};

/// How many times the bridge sends END (each its own datagram sequence).
pub const END_COPIES: usize = 3;

/// `udp://HOST:PORT` → socket address.
pub fn parse_udp(url: &str) -> Result<SocketAddr, RuntimeError> {
    let rest =
        url.strip_prefix("udp://").ok_or_else(|| RuntimeError::Config(format!("'{url}': expected udp://HOST:PORT")))?;
    rest.parse().map_err(|e| RuntimeError::Config(format!("'{url}': {e}")))
}

/// Link health of one end.
#[derive(Default, Debug, Clone, Copy)]
pub struct WireStats {
    pub received: u64,
    pub decode_errors: u64,
    /// The newest frame from the rig (the bridge's end).
    pub last_frame: Option<SensorFrame>,
    /// The bridge's end: a frame's arrival from the rig → the command that
    /// answers it leaving for the rig (µs: the bus, the flight's wait and
    /// compute; not the wire).
    pub frame_to_command_us: Option<msgs::messages::Percentiles>,
    /// The rig's end, less the last hop: a frame stamped at the rig
    /// (`Header.sender_mono_ns`, read as this host's CLOCK_MONOTONIC) →
    /// its answer leaving for the rig (µs). The full round trip but for
    /// one datagram back to the rig. Frames whose stamp is not on this
    /// host's clock (`runtime::clock::stamp_on_this_clock`) are left out and counted in `rig_clock_unusable`.
    pub rig_to_command_us: Option<msgs::messages::Percentiles>,
    pub rig_clock_unusable: u64,
}

/// The HIL bridge: the plant's services on one side, the rig on the other.
/// Runs until the flight ends the mission; fails with a message naming the
/// rig when it never answers or stops answering (the flight then sees no
/// frames and fails safe on its own), or when its first frame is not the
/// mission's initial state `start` (noise-free): then nothing reaches the
/// flight and the rig gets END.
pub fn bridge(cfg: &LaunchConfig, rig: SocketAddr, start: &Measurement) -> Result<WireStats, RuntimeError> {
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
    let started = Instant::now();
    // When the oldest unanswered command went out.
    let mut awaiting_since = started;
    // A frame's arrival → its answer leaving for the rig.
    let mut latency = runtime::stats::AnswerLatency::default();
    // A frame's stamp at the rig → its answer leaving for the rig.
    let mut from_rig = runtime::stats::AnswerLatency::default();
    let finish =
        |mut stats: WireStats, latency: &runtime::stats::AnswerLatency, from_rig: &runtime::stats::AnswerLatency| {
            stats.frame_to_command_us = latency.percentiles();
            stats.rig_to_command_us = from_rig.percentiles();
            stats
        };
    loop {
        if bus.terminated() {
            return Ok(finish(stats, &latency, &from_rig));
        }
        if !connected && started.elapsed() > CONNECT_TIMEOUT {
            return Err(RuntimeError::Protocol(format!(
                "no answer from the rig at udp://{rig} within {} s: is it running and listening there? (HELLO sent every 100 ms, {} datagrams rejected)",
                CONNECT_TIMEOUT.as_secs(),
                stats.decode_errors
            )));
        }
        if connected && awaiting && awaiting_since.elapsed() > SILENCE_TIMEOUT {
            return Err(RuntimeError::Protocol(format!(
                "the rig at udp://{rig} stopped answering: no sensor frame for {} s after a command ({} frames received before)",
                SILENCE_TIMEOUT.as_secs(),
                stats.received
            )));
        }
        if !connected && last_hello.elapsed() > HELLO_PERIOD {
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
                // END is the rig's only stop signal: on a lossy link send it
                // more than once (a rig stops at the first; the copies are
                // ignored as the rig is gone).
                if c.mode == Mode::End.code() {
                    for _ in 1..END_COPIES {
                        if encode(kind::ACTUATOR_COMMAND, seq, Some(&c), &mut out).is_ok() {
                            seq += 1;
                            let _ = sock.send(&out);
                        }
                    }
                }
                let now = mono_ns();
                latency.answered(c.sensor_sequence, now);
                from_rig.answered(c.sensor_sequence, now);
                if !awaiting {
                    awaiting_since = Instant::now();
                }
                awaiting = true;
            }
            end |= c.mode == Mode::End.code();
        })?;
        if end {
            return Ok(finish(stats, &latency, &from_rig));
        }
        // Frames from the rig go on the bus: block on the socket and the
        // command event at once (a rig with its own clock sends frames
        // whether a command is due or not; waiting on one alone would hold
        // a frame back until the other came).
        let (datagram, command) = wait_either(&sock, &command_ready, 20);
        if command {
            let _ = command_ready.try_wait(|_| {});
        }
        if !datagram {
            use iceoryx2::port::update_connections::UpdateConnections;
            let _ = frames.update_connections();
            continue;
        }
        while let Ok(n) = sock.recv(&mut buf) {
            match decode(&buf[..n]).and_then(|d| {
                if d.kind == kind::SENSOR_FRAME {
                    payload::<SensorFrame>(&d)
                } else {
                    Err(WireError::Kind(d.kind))
                }
            }) {
                Ok(f) => {
                    if !connected {
                        // The first frame decides whether this rig can fly the mission at all.
                        let refusal = if f.header.schema_version != SCHEMA_VERSION {
                            Some(format!(
                                "the rig at udp://{rig} sends frames of schema {} (Header.schema_version); this build reads schema {SCHEMA_VERSION} (docs/hil-protocol.md), so the flight would drop every frame",
                                f.header.schema_version
                            ))
                        } else {
                            let off = start_mismatch(start, &f.measurement);
                            (!off.is_empty()).then(|| format!(
                                "the rig at udp://{rig} did not start in the mission's initial state (launch.toml), so the flight's plan and CIF's nominal would not be its motion: {}; start the rig there or change the mission",
                                off.join("; ")
                            ))
                        };
                        if let Some(why) = refusal {
                            let end = ActuatorCommand {
                                header: Header {
                                    schema_version: SCHEMA_VERSION,
                                    sequence: 0,
                                    sim_time_s: f.header.sim_time_s,
                                    sender_mono_ns: mono_ns(),
                                },
                                command: [0.0; 14],
                                mode: Mode::End.code(),
                                sensor_sequence: f.header.sequence,
                            };
                            if encode(kind::ACTUATOR_COMMAND, seq, Some(&end), &mut out).is_ok() {
                                let _ = sock.send(&out);
                            }
                            return Err(RuntimeError::Protocol(why));
                        }
                    }
                    stats.received += 1;
                    let now = mono_ns();
                    latency.sent(f.header.sequence, now);
                    match runtime::clock::stamp_on_this_clock(f.header.sender_mono_ns, now) {
                        Some(stamp) => from_rig.sent(f.header.sequence, stamp),
                        None => stats.rig_clock_unusable += 1,
                    }
                    stats.last_frame = Some(f);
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

/// Wait up to `timeout_ms` for a datagram on `sock` or a notification on
/// `events`: which of the two is ready.
fn wait_either(sock: &UdpSocket, events: &runtime::bus::Listen, timeout_ms: i32) -> (bool, bool) {
    use iceoryx2::prelude::FileDescriptorBased;
    use std::os::fd::AsRawFd;
    // SAFETY: the listener's fd lives as long as `events`; it is only polled here.
    let event_fd = unsafe { events.file_descriptor().native_handle() };
    let mut p = [
        libc::pollfd { fd: sock.as_raw_fd(), events: libc::POLLIN, revents: 0 },
        libc::pollfd { fd: event_fd, events: libc::POLLIN, revents: 0 },
    ];
    // SAFETY: two valid pollfds for the duration of the call.
    if unsafe { libc::poll(p.as_mut_ptr(), 2, timeout_ms) } <= 0 {
        return (false, false);
    }
    (p[0].revents & libc::POLLIN != 0, p[1].revents & libc::POLLIN != 0)
}

/// A rig that runs the simulated dynamics behind the protocol (lockstep:
/// one control period per command). Answers HELLO with its current frame.
pub fn rig_emulator(
    cfg: &LaunchConfig,
    base_dir: &Path,
    listen: SocketAddr,
    idle_timeout: Duration,
) -> Result<WireStats, RuntimeError> {
    let mut sim = SimPlant::new(cfg, base_dir).map_err(|e| RuntimeError::Config(e.to_string()))?;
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
                if c.mode == Mode::End.code() {
                    return Ok(stats);
                }
                // Only the command for the frame we sent advances the rig.
                if c.sensor_sequence != current.header.sequence {
                    continue;
                }
                let u = sim.admit(&c);
                let applied = sim.advance_period(&u).map_err(|e| RuntimeError::Failed(e.to_string()))?;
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

/// What the real-time rig emulator saw.
#[derive(Default, Debug, Clone, serde::Serialize)]
pub struct RigReport {
    pub datagrams: u64,
    pub decode_errors: u64,
    pub frames_sent: u64,
    /// Valid commands taken (held until the next; zero-order hold).
    pub commands: u64,
    /// Commands refused by the plant's validity rules (zero applied).
    pub refused: u64,
    /// Periods run on zero actuation because no command came for
    /// `runtime.command_timeout_periods` periods.
    pub timeout_periods: u64,
    /// Periods the rig's own clock overran (it slept through them).
    pub overrun_periods: u64,
    /// Rig → bridge → flight → bridge → rig: from sending a frame to
    /// receiving the command that answers it (µs, this host's clock).
    pub round_trip_us: Option<msgs::messages::Percentiles>,
    /// The injected link faults' counts, rig → bridge and bridge → rig.
    pub downlink: plant::link_faults::LinkCounters,
    pub uplink: plant::link_faults::LinkCounters,
}

/// A rig with its own clock (`runtime.mode = "realtime"`): after the first
/// HELLO it streams a frame every control period from its timerfd, holds
/// the newest valid command (zero-order hold), applies zero after
/// `runtime.command_timeout_periods` periods without one, and stops on END
/// (or `idle_timeout` without a datagram). Nothing waits for the flight.
///
/// `faults` degrade both directions (loss, delay, jitter, duplication,
/// reordering by one period; delays act at the rig's period: queues are
/// served once a period), deterministically from `seed`.
pub fn rig_emulator_realtime(
    cfg: &LaunchConfig,
    base_dir: &Path,
    listen: SocketAddr,
    idle_timeout: Duration,
    faults: plant::link_faults::LinkFaults,
    seed: u64,
) -> Result<RigReport, RuntimeError> {
    use plant::link_faults::FaultyLink;
    let mut sim = SimPlant::new(cfg, base_dir).map_err(|e| RuntimeError::Config(e.to_string()))?;
    let sock = UdpSocket::bind(listen)?;
    let mut rep = RigReport::default();
    let mut out = Vec::with_capacity(MAX_DATAGRAM);
    let mut buf = [0u8; 2048];
    let mut current = sim.frame(&[0.0; 14]);
    let mut seq = 0u64;
    // The first HELLO names the bridge; answer it with the initial frame.
    sock.set_read_timeout(Some(Duration::from_millis(100)))?;
    let started = Instant::now();
    let peer = loop {
        match sock.recv_from(&mut buf) {
            Ok((n, p)) => {
                rep.datagrams += 1;
                match decode(&buf[..n]) {
                    Ok(d) if d.kind == kind::HELLO => break p,
                    Ok(_) => {}
                    Err(_) => rep.decode_errors += 1,
                }
            }
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {
                if started.elapsed() > idle_timeout {
                    return Ok(rep);
                }
            }
            Err(e) => return Err(e.into()),
        }
    };
    sock.set_nonblocking(true)?;
    // A frame sent → the command that answers it received: the round trip.
    let mut rtt = runtime::stats::AnswerLatency::default();
    let period_s = cfg.control_period();
    let mut down = FaultyLink::new(faults, period_s, seed);
    let mut up = FaultyLink::new(faults, period_s, seed ^ 0x5EED);
    let mut emit = |current: &mut SensorFrame,
                    seq: &mut u64,
                    rep: &mut RigReport,
                    rtt: &mut runtime::stats::AnswerLatency,
                    down: &mut FaultyLink| {
        current.header.sender_mono_ns = mono_ns();
        if encode(kind::SENSOR_FRAME, *seq, Some(&*current), &mut out).is_ok() {
            *seq += 1;
            down.push(current.header.sender_mono_ns, &out);
            rep.frames_sent += 1;
            rtt.sent(current.header.sequence, current.header.sender_mono_ns);
        }
        while let Some(d) = down.pop_due(mono_ns()) {
            let _ = sock.send_to(&d, peer);
        }
    };
    emit(&mut current, &mut seq, &mut rep, &mut rtt, &mut down);
    let period_ns = (period_s * 1e9).round() as u64;
    let mut ticker = runtime::clock::Ticker::new(period_ns)?;
    let mut hold = [0.0; 14];
    let mut since_command = 0u64;
    let mut last_heard = Instant::now();
    loop {
        let tick = ticker.wait()?;
        rep.overrun_periods += tick.periods.saturating_sub(1);
        since_command += tick.periods;
        while let Ok((n, _)) = sock.recv_from(&mut buf) {
            rep.datagrams += 1;
            last_heard = Instant::now();
            up.push(mono_ns(), &buf[..n]);
        }
        while let Some(bytes) = up.pop_due(mono_ns()) {
            let d = match decode(&bytes) {
                Ok(d) => d,
                Err(_) => {
                    rep.decode_errors += 1;
                    continue;
                }
            };
            if d.kind != kind::ACTUATOR_COMMAND {
                continue; // a late HELLO: frames are streaming anyway
            }
            let Ok(c) = payload::<ActuatorCommand>(&d) else {
                rep.decode_errors += 1;
                continue;
            };
            if c.mode == Mode::End.code() {
                rep.round_trip_us = rtt.percentiles();
                (rep.downlink, rep.uplink) = (down.counters, up.counters);
                return Ok(rep);
            }
            rtt.answered(c.sensor_sequence, mono_ns());
            let u = sim.admit(&c);
            if u == [0.0; 14] && c.mode == Mode::Normal.code() && c.command != [0.0; 14] {
                rep.refused += 1;
            }
            hold = u;
            since_command = 0;
            rep.commands += 1;
        }
        if last_heard.elapsed() > idle_timeout {
            rep.round_trip_us = rtt.percentiles();
            (rep.downlink, rep.uplink) = (down.counters, up.counters);
            return Ok(rep);
        }
        let u = if since_command > cfg.runtime.command_timeout_periods as u64 {
            rep.timeout_periods += 1;
            [0.0; 14]
        } else {
            hold
        };
        let applied = sim.advance_period(&u).map_err(|e| RuntimeError::Failed(e.to_string()))?;
        current = sim.frame(&applied);
        emit(&mut current, &mut seq, &mut rep, &mut rtt, &mut down);
    }
}
