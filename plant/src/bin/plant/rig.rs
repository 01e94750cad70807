//! Test equipment: rigs that run the simulated dynamics behind the HIL
//! protocol (`docs/interfaces/hil-protocol.md`), so the bridge and the flight can be
//! flown against a rig without hardware. [`lockstep`] advances one control
//! period per command; [`realtime`] runs on its own clock, holds the newest
//! command and degrades the link on purpose ([`plant::link_faults`]).

use msgs::config::LaunchConfig;
use msgs::hil::{decode, encode, kind, payload, Datagram, MAX_DATAGRAM};
use msgs::messages::{ActuatorCommand, Mode, Percentiles, SensorFrame};
use plant::link_faults::{FaultCounters, FaultyLink, LinkFaults};
use plant::SimPlant;
use runtime::clock::mono_ns;
use runtime::stats::AnswerLatency;
use runtime::RuntimeError;
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::time::{Duration, Instant};

/// What a rig emulator saw.
#[derive(Default, Debug, Clone, serde::Serialize)]
pub struct RigReport {
    pub datagrams: u64,
    pub decode_errors: u64,
    pub frames_sent: u64,
    /// Commands taken (realtime: held until the next; zero-order hold).
    pub commands: u64,
    /// Commands refused by the plant's validity rules (zero applied).
    pub refused: u64,
    /// Periods run on zero actuation because no valid command came for
    /// `runtime.command_timeout_periods` periods.
    pub timeout_periods: u64,
    /// Periods the rig's own clock overran (it slept through them).
    pub overrun_periods: u64,
    /// Rig → bridge → flight → bridge → rig: from sending a frame to
    /// receiving the command that answers it (µs, this host's clock).
    pub round_trip_us: Option<Percentiles>,
    /// The injected link faults' counts, rig → bridge and bridge → rig.
    pub downlink: FaultCounters,
    pub uplink: FaultCounters,
}

/// The rig's plant, refused with the bridge's message when its frames
/// cannot fit a datagram (the bridge would refuse the mission anyway: the
/// rig says why at its own start, not at its first oversized frame).
fn rig_plant(cfg: &LaunchConfig, base_dir: &Path) -> Result<SimPlant, RuntimeError> {
    let sim = SimPlant::new(cfg, base_dir).map_err(|e| RuntimeError::Config(e.to_string()))?;
    let dims = sim.robot().dims().ok_or_else(|| RuntimeError::Config("the mission's robot names no sizes".into()))?;
    msgs::hil::fits(dims).map_err(RuntimeError::Config)?;
    Ok(sim)
}

fn failed(e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Failed(e.to_string())
}

fn timed_out(e: &std::io::Error) -> bool {
    matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut)
}

/// A lockstep rig: one control period per command for the frame it sent;
/// answers HELLO with its current frame. Stops on END or after
/// `idle_timeout` without a datagram.
pub fn lockstep(
    cfg: &LaunchConfig,
    base_dir: &Path,
    listen: SocketAddr,
    idle_timeout: Duration,
) -> Result<RigReport, RuntimeError> {
    let mut sim = rig_plant(cfg, base_dir)?;
    let sock = UdpSocket::bind(listen).map_err(runtime::error::io("binding the UDP socket"))?;
    sock.set_read_timeout(Some(Duration::from_millis(100)))
        .map_err(runtime::error::io("setting the UDP socket's read timeout"))?;
    let mut rep = RigReport::default();
    let mut out = Vec::with_capacity(MAX_DATAGRAM);
    let mut buf = [0u8; 2048];
    let mut current = sim.frame(&sim.zero());
    let mut last_seen = Instant::now();
    let mut seq = 0u64;
    loop {
        let (n, peer) = match sock.recv_from(&mut buf) {
            Ok(x) => x,
            Err(e) if timed_out(&e) && last_seen.elapsed() > idle_timeout => return Ok(rep),
            Err(e) if timed_out(&e) => continue,
            Err(e) => return Err(RuntimeError::Io { op: "receiving a datagram", source: e }),
        };
        last_seen = Instant::now();
        let Ok(d) = decode(&buf[..n]) else {
            rep.decode_errors += 1;
            continue;
        };
        rep.datagrams += 1;
        match d.kind {
            kind::HELLO => {}
            kind::ACTUATOR_COMMAND => {
                let Ok(c) = payload::<ActuatorCommand>(&d) else {
                    rep.decode_errors += 1;
                    continue;
                };
                if c.mode == Mode::End.code() {
                    return Ok(rep);
                }
                // Only the command for the frame we sent advances the rig.
                if c.sensor_sequence != current.header.sequence {
                    continue;
                }
                rep.commands += 1;
                let u = sim.admit(&c);
                let applied = sim.advance_period(&u).map_err(failed)?;
                current = sim.frame(&applied);
            }
            _ => {
                rep.decode_errors += 1;
                continue;
            }
        }
        current.header.sender_mono_ns = mono_ns();
        if encode(kind::SENSOR_FRAME, seq, Some(&current), &mut out).is_ok() {
            seq += 1;
            rep.frames_sent += 1;
            let _ = sock.send_to(&out, peer);
        }
    }
}

/// A rig with its own clock and a degraded link, in flight.
struct RealtimeRig {
    sim: SimPlant,
    sock: UdpSocket,
    peer: SocketAddr,
    rep: RigReport,
    out: Vec<u8>,
    seq: u64,
    current: SensorFrame,
    /// A frame sent → the command that answers it received: the round trip.
    rtt: AnswerLatency,
    down: FaultyLink,
    up: FaultyLink,
    last_heard: Instant,
}

/// A rig with its own clock (`runtime.mode = "realtime"`): after the first
/// HELLO it streams a frame every control period from its timerfd, holds
/// the newest command (zero-order hold, zero after the command timeout:
/// [`SimPlant::hold`]), and stops on END (or `idle_timeout` without a
/// datagram). Nothing waits for the flight.
///
/// `faults` degrade both directions (loss, delay, jitter, duplication,
/// reordering by one period; delays act at the rig's period: queues are
/// served once a period), deterministically from `seed`.
pub fn realtime(
    cfg: &LaunchConfig,
    base_dir: &Path,
    listen: SocketAddr,
    idle_timeout: Duration,
    faults: LinkFaults,
    seed: u64,
) -> Result<RigReport, RuntimeError> {
    let mut sim = rig_plant(cfg, base_dir)?;
    let sock = UdpSocket::bind(listen).map_err(runtime::error::io("binding the UDP socket"))?;
    let mut rep = RigReport::default();
    let Some(peer) = first_hello(&sock, &mut rep, idle_timeout)? else { return Ok(rep) };
    sock.set_nonblocking(true).map_err(runtime::error::io("making the UDP socket non-blocking"))?;
    let period_s = cfg.control_period();
    let current = sim.frame(&sim.zero());
    let mut rig = RealtimeRig {
        sim,
        sock,
        peer,
        rep,
        out: Vec::with_capacity(MAX_DATAGRAM),
        seq: 0,
        current,
        rtt: AnswerLatency::default(),
        down: FaultyLink::new(faults, period_s, seed),
        up: FaultyLink::new(faults, period_s, seed ^ 0x5EED),
        last_heard: Instant::now(),
    };
    rig.emit();
    let mut ticker = runtime::clock::Ticker::new((period_s * 1e9).round() as u64)
        .map_err(runtime::error::io("creating the period timer (timerfd)"))?;
    loop {
        let tick = ticker.wait().map_err(runtime::error::io("waiting on the period timer"))?;
        rig.rep.overrun_periods += tick.periods.saturating_sub(1);
        if rig.receive() || rig.last_heard.elapsed() > idle_timeout {
            return Ok(rig.finish());
        }
        if rig.sim.command_timed_out() {
            rig.rep.timeout_periods += 1;
        }
        let applied = rig.sim.advance_period(&rig.sim.held()).map_err(failed)?;
        rig.current = rig.sim.frame(&applied);
        rig.emit();
    }
}

/// Wait for the first HELLO (it names the bridge); None after `idle_timeout`.
fn first_hello(
    sock: &UdpSocket,
    rep: &mut RigReport,
    idle_timeout: Duration,
) -> Result<Option<SocketAddr>, RuntimeError> {
    sock.set_read_timeout(Some(Duration::from_millis(100)))
        .map_err(runtime::error::io("setting the UDP socket's read timeout"))?;
    let started = Instant::now();
    let mut buf = [0u8; 2048];
    loop {
        match sock.recv_from(&mut buf) {
            Ok((n, p)) => {
                rep.datagrams += 1;
                match decode(&buf[..n]) {
                    Ok(d) if d.kind == kind::HELLO => return Ok(Some(p)),
                    Ok(_) => {}
                    Err(_) => rep.decode_errors += 1,
                }
            }
            Err(e) if timed_out(&e) && started.elapsed() > idle_timeout => return Ok(None),
            Err(e) if timed_out(&e) => {}
            Err(e) => return Err(RuntimeError::Io { op: "receiving a datagram", source: e }),
        }
    }
}

impl RealtimeRig {
    /// Stamp and queue the current frame; send what the downlink has due.
    fn emit(&mut self) {
        self.current.header.sender_mono_ns = mono_ns();
        if encode(kind::SENSOR_FRAME, self.seq, Some(&self.current), &mut self.out).is_ok() {
            self.seq += 1;
            self.down.push(self.current.header.sender_mono_ns, &self.out);
            self.rep.frames_sent += 1;
            self.rtt.sent(self.current.header.sequence, self.current.header.sender_mono_ns);
        }
        while let Some(d) = self.down.pop_due(mono_ns()) {
            let _ = self.sock.send_to(&d, self.peer);
        }
    }

    /// Take what arrived through the uplink; true on END.
    fn receive(&mut self) -> bool {
        let mut buf = [0u8; 2048];
        while let Ok((n, _)) = self.sock.recv_from(&mut buf) {
            self.rep.datagrams += 1;
            self.last_heard = Instant::now();
            self.up.push(mono_ns(), &buf[..n]);
        }
        while let Some(bytes) = self.up.pop_due(mono_ns()) {
            match decode(&bytes) {
                Ok(d) if self.command(&d) => return true,
                Ok(_) => {}
                Err(_) => self.rep.decode_errors += 1,
            }
        }
        false
    }

    /// One datagram through the uplink; true if it was END.
    fn command(&mut self, d: &Datagram<'_>) -> bool {
        if d.kind != kind::ACTUATOR_COMMAND {
            return false; // a late HELLO: frames are streaming anyway
        }
        let Ok(c) = payload::<ActuatorCommand>(d) else {
            self.rep.decode_errors += 1;
            return false;
        };
        if c.mode == Mode::End.code() {
            return true;
        }
        self.rtt.answered(c.sensor_sequence, mono_ns());
        self.sim.hold(&c);
        if self.sim.held().iter().all(|&u| u == 0.0)
            && c.mode == Mode::Normal.code()
            && c.command.iter().any(|&u| u != 0.0)
        {
            self.rep.refused += 1;
        }
        self.rep.commands += 1;
        false
    }

    fn finish(mut self) -> RigReport {
        self.rep.round_trip_us = self.rtt.percentiles();
        (self.rep.downlink, self.rep.uplink) = (self.down.counters, self.up.counters);
        self.rep
    }
}
