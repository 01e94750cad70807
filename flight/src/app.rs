//! The flight application: one control cycle of the rate group, the same
//! code whether the `flight` binary drives it over iceoryx2 (lockstep or
//! realtime) or `sffr sim` drives it in memory.
//!
//! Per cycle: sensor-link accounting (validation, gaps, duplicates), the
//! SAFE state machine (stale sensors → zero command, back on the next valid
//! frame), the estimator + law step, telemetry decimation, events, and the
//! flight side's figures of merit. The caller owns the clock and the
//! transport ([`FlightPorts`]); the application allocates nothing per cycle.

use crate::commanding::{Action, CommandGate, ModeView, Verdict};
use crate::controller::ControllerError;
use crate::controller::{Controller, Estimator};
use crate::mode::{FlightMode, Request, Transition};
use crate::record::MissionRecorder;
use crate::telemetry::{telemetry, FlightHeaders, FlightTopic, LinkCounters, Sent, TelemetryContext};
use msgs::config::LaunchConfig;
use msgs::messages::{
    ActuatorCommand, Event, EventKind, LoopStats, Mode, RobotId, SensorFrame, Telemetry, SCHEMA_VERSION,
};
use msgs::summary::{FlightReport, Restart};
use msgs::telecommand::{sender_str, CommandAck, CommandKind, Telecommand};
use msgs::timing::CyclePhase;
use reference::output_model::OutputModel;
use reference::types::VecN;
use runtime::laps::Laps;
use std::time::Instant;

/// The phases of a flight cycle, in the order they run (the process
/// shell's around the application's and the law's).
pub const FLIGHT_PHASES: &[CyclePhase] = &[
    CyclePhase::Receive,
    CyclePhase::Journal,
    CyclePhase::Telecommands,
    CyclePhase::Mode,
    CyclePhase::Navigation,
    CyclePhase::Outputs,
    CyclePhase::Estimator,
    CyclePhase::Law,
    CyclePhase::InputSolve,
    CyclePhase::Shape,
    CyclePhase::Command,
    CyclePhase::Telemetry,
    CyclePhase::Snapshot,
];

/// Largest |position| a frame may report (m): the mission volume.
pub const MAX_POSITION_M: f64 = 1e3;
/// Largest |rate| a frame may report (rad/s or m/s).
pub const MAX_RATE: f64 = 100.0;
/// Largest deviation of a quaternion's norm (the base's, each
/// end-effector's) from 1.
pub const MAX_QUAT_NORM_ERROR: f64 = 1e-3;

/// A frame the controller may use: our schema, every number finite, a
/// unit quaternion, magnitudes within [`MAX_POSITION_M`] and [`MAX_RATE`].
pub fn frame_is_valid(f: &SensorFrame) -> bool {
    let m = &f.measurement;
    if f.header.schema_version != SCHEMA_VERSION || !f.has_shape() || !m.is_finite() || !f.header.sim_time_s.is_finite()
    {
        return false;
    }
    let unit = |q: &[f64; 4]| (q.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() < MAX_QUAT_NORM_ERROR;
    let mut rates = m.base_twist.iter().chain(m.joint_rate_radps.iter()).chain(m.ee_rate_radps.iter().flatten());
    unit(&m.base_quat_xyzw)
        && m.ee_quat_xyzw.iter().all(unit)
        && m.base_position_m.iter().chain(m.target_rel_position_m.iter()).all(|x| x.abs() <= MAX_POSITION_M)
        && rates.all(|x| x.abs() <= MAX_RATE)
}

/// Sensor-link accounting.
#[derive(Default, Clone, Copy, Debug)]
pub struct Link {
    pub frames: u64,
    pub rejected: u64,
    pub gaps: u64,
    pub duplicates: u64,
    last_seq: Option<u64>,
    /// This flight's robot: frames of another are refused (a default
    /// link's, of no robot, takes none).
    robot: RobotId,
}

impl Link {
    /// The robot this link takes frames of.
    pub fn robot(&self) -> RobotId {
        self.robot
    }

    /// A link that takes only frames of `robot`.
    pub fn for_robot(robot: RobotId) -> Self {
        Self { robot, ..Self::default() }
    }

    /// The robot of the first frame in `frames` that is of our schema but
    /// of another robot: the plant flies another robot or output layout.
    pub fn foreign_robot(&self, frames: &[SensorFrame]) -> Option<RobotId> {
        let own = self.robot;
        frames.iter().map(|f| f.header).find(|h| h.schema_version == SCHEMA_VERSION && h.robot != own).map(|h| h.robot)
    }

    /// The sequence number of the newest frame taken.
    pub fn last_sequence(&self) -> Option<u64> {
        self.last_seq
    }

    /// After a warm restart: as [`Link::take`], the frames the restored
    /// state had already taken left out uncounted (the bus hands a new
    /// subscriber the newest frame again).
    pub fn take_after_restart(&mut self, frames: &[SensorFrame]) -> Option<SensorFrame> {
        let seen = |f: &SensorFrame| self.last_seq.is_some_and(|s| f.header.sequence <= s);
        let fresh = frames.iter().position(|f| !seen(f)).unwrap_or(frames.len());
        self.take(&frames[fresh..])
    }

    /// Newest valid frame among `frames` (oldest first), if any is new.
    /// Invalid frames are counted and dropped; a sequence number at or
    /// below the last one taken is a duplicate (or reordered) and dropped;
    /// a jump forward counts the missing frames as gaps.
    pub fn take(&mut self, frames: &[SensorFrame]) -> Option<SensorFrame> {
        let mut newest = None;
        for f in frames {
            self.frames += 1;
            if !frame_is_valid(f) || f.header.robot != self.robot {
                self.rejected += 1;
                continue;
            }
            match self.last_seq {
                Some(s) if f.header.sequence <= s => {
                    self.duplicates += 1;
                    continue;
                }
                // Newer: the numbers skipped in between were lost (0 if none).
                Some(s) => self.gaps += f.header.sequence - s - 1,
                None => {}
            }
            self.last_seq = Some(f.header.sequence);
            newest = Some(*f);
        }
        newest
    }
}

reference::state_fields!(Link { frames, rejected, gaps, duplicates, last_seq } unsaved { robot });

/// Warm restarts a report can list (later ones are counted in the last).
pub(crate) const MAX_RESTARTS: usize = 16;

/// Where the flight application's messages go.
pub trait FlightPorts {
    type Error;
    fn command(&mut self, c: &ActuatorCommand) -> Result<(), Self::Error>;
    fn telemetry(&mut self, t: &Telemetry) -> Result<(), Self::Error>;
    fn event(&mut self, e: &Event) -> Result<(), Self::Error>;
    /// The answer to a telecommand.
    fn ack(&mut self, a: &CommandAck) -> Result<(), Self::Error>;
}

fn is_power_of_ten(mut n: u64) -> bool {
    while n >= 10 && n.is_multiple_of(10) {
        n /= 10;
    }
    n == 1
}

/// What a cycle decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// A command went out (NORMAL or SAFE), or the last one is held.
    Continue,
    /// The tracking error left the divergence limit: end the mission.
    Diverged,
    /// An ABORT command was executed: this cycle commanded zeros (SAFE);
    /// end the mission (END, reports) — see [`FlightApp::abort_cause`].
    Aborted,
}

/// The flight application of one mission.
pub struct FlightApp {
    pub link: Link,
    pub ctl: Controller,
    rec: MissionRecorder,
    cx: TelemetryContext,
    headers: FlightHeaders,
    /// The newest valid frame.
    frame: SensorFrame,
    mode: FlightMode,
    /// What the operator's accepted telecommands ask (SAFE, ABORT).
    request: Request,
    gate: CommandGate,
    period_s: f64,
    stale: u32,
    stale_limit: u32,
    tel_every: u64,
    /// A NORMAL cycle ran whose applied outputs are still to be recorded.
    have_cycle: bool,
    counters: LinkCounters,
    resets_seen: u64,
    fallbacks_seen: msgs::summary::Fallbacks,
    /// The command really sent last (zeros in SAFE).
    sent: VecN,
    cycle: u64,
    timing: bool,
    /// The law's step time in the last cycle (ns); None when none ran.
    law_ns: Option<u64>,
    /// This cycle's phases (off unless [`FlightApp::time_phases`]).
    laps: Laps,
    started: Instant,
    /// The last command sent, as sent (a warm restart in lockstep sends it again).
    last_command: ActuatorCommand,
    restarts: [Restart; MAX_RESTARTS],
    n_restarts: usize,
    /// Restored, no command sent yet: when the last one before the crash went (monotonic ns).
    outage_from_ns: Option<u64>,
    /// Why this process started cold although a checkpoint was there.
    cold_reason: Option<String>,
}

impl FlightApp {
    /// Build the law for `cfg` on the flight side's own (mismatched)
    /// `model`, from the first valid frame `first` that `link` took.
    /// `timing`: keep each control step's compute time for the report.
    pub fn new(
        cfg: &LaunchConfig,
        model: OutputModel,
        mut link: Link,
        first: SensorFrame,
        timing: bool,
    ) -> Result<Self, ControllerError> {
        let robot = model.layout.robot;
        let model_dims = model.layout.dims();
        // The application's link takes its own robot's frames.
        link.robot = robot;
        let ctl = Controller::new(cfg, model, &first.measurement)?;
        let cycles = (cfg.mission.duration() / cfg.control_period()).round() as usize;
        Ok(Self {
            link,
            ctl,
            rec: MissionRecorder::new(cfg, cycles, timing),
            cx: TelemetryContext::new(cfg),
            headers: FlightHeaders::for_robot(robot),
            frame: first,
            mode: FlightMode::Nominal,
            request: Request::None,
            gate: CommandGate::new(&cfg.flight.commands),
            period_s: cfg.control_period(),
            stale: 0,
            stale_limit: cfg.runtime.stale_cycles.max(1),
            tel_every: cfg.runtime.telemetry_every.max(1) as u64,
            have_cycle: false,
            counters: LinkCounters::default(),
            resets_seen: 0,
            fallbacks_seen: Default::default(),
            sent: VecN::zeros(model_dims.dof()),
            cycle: 0,
            timing,
            law_ns: None,
            laps: Laps::off(),
            started: Instant::now(),
            last_command: ActuatorCommand::zeroed(model_dims),
            restarts: [Restart::default(); MAX_RESTARTS],
            n_restarts: 0,
            outage_from_ns: None,
            cold_reason: None,
        })
    }

    /// Time each cycle's phases ([`FLIGHT_PHASES`]) from now on.
    pub fn time_phases(&mut self) {
        self.laps = Laps::new(true);
    }

    /// The cycle's phase clock: the process shell laps the phases it runs
    /// around [`cycle`](Self::cycle) (receive, journal, telecommands,
    /// snapshot) on it.
    pub fn laps(&mut self) -> &mut Laps {
        &mut self.laps
    }

    /// Control cycles run so far.
    pub fn cycles_done(&self) -> u64 {
        self.cycle
    }

    /// Run one journaled cycle again (a warm restart): the link as it was
    /// after that cycle's frames were taken, its telecommands, the cycle;
    /// nothing is sent.
    pub fn replay(&mut self, link: Link, frame: Option<SensorFrame>, telecommands: &[Telecommand]) {
        // The journal's counters; the robot is this application's.
        self.link = Link { robot: self.link.robot, ..link };
        let mut quiet = LastCommand::default();
        for t in telecommands {
            let Ok(()) = self.telecommand(t, &mut quiet);
        }
        let Ok(_) = self.cycle(frame, &mut quiet, LoopStats::default);
    }

    /// A restored application flies on: the restart is recorded, and the
    /// first command sent closes its outage (a WARM_RESTART event).
    /// `frames_missed`: frames the plant sent meanwhile that it never saw
    /// (then the estimator's histories restart, as after SAFE).
    pub fn resume(&mut self, snapshot_cycle: u64, replayed: u64, last_command_ns: u64, frames_missed: u64) {
        let r = Restart {
            sim_time_s: self.frame.header.sim_time_s,
            cycle: self.cycle,
            snapshot_cycle,
            replayed_cycles: replayed,
            outage_ms: f64::NAN,
            frames_missed,
        };
        self.restarts[self.n_restarts.min(MAX_RESTARTS - 1)] = r;
        self.n_restarts = (self.n_restarts + 1).min(MAX_RESTARTS);
        self.outage_from_ns = Some(last_command_ns);
        self.started = Instant::now();
        if frames_missed > 0 {
            self.ctl.restart_after_gap();
        }
    }

    /// Send the last command again (lockstep, after a warm restart: the
    /// plant takes it only if it had not).
    pub fn resend_last_command<P: FlightPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        let c = self.last_command;
        self.sent_now(ports)?;
        ports.command(&c)
    }

    /// The warm restarts of this mission so far.
    pub fn restarts(&self) -> &[Restart] {
        &self.restarts[..self.n_restarts.min(MAX_RESTARTS)]
    }

    /// A command goes out now: the first after a warm restart ends its outage.
    fn sent_now<P: FlightPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        let Some(from) = self.outage_from_ns.take() else { return Ok(()) };
        let now = runtime::clock::mono_ns();
        let ms = if from > 0 && now >= from { (now - from) as f64 / 1e6 } else { f64::NAN };
        if let Some(r) = self.n_restarts.min(MAX_RESTARTS).checked_sub(1).map(|i| &mut self.restarts[i]) {
            r.outage_ms = ms;
        }
        let r = self.restarts().last().copied().unwrap_or_default();
        tracing::warn!(
            outage_ms = ms,
            cycle = r.cycle,
            sim_time_s = r.sim_time_s,
            replayed_cycles = r.replayed_cycles,
            frames_missed = r.frames_missed,
            "warm restart: flying on"
        );
        let text = format!("outage {ms:.0} ms, {} frames missed", r.frames_missed);
        self.event(ports, EventKind::WarmRestart, &text)
    }

    /// Started cold although a checkpoint was there: a COLD_START event and the report say why.
    pub fn cold_start<P: FlightPorts>(&mut self, ports: &mut P, why: &str) -> Result<(), P::Error> {
        tracing::warn!(reason = why, "cold start: the checkpoint was refused");
        self.cold_reason = Some(why.to_string());
        self.event(ports, EventKind::ColdStart, why)
    }

    /// Control cycles in the mission.
    pub fn mission_cycles(cfg: &LaunchConfig) -> u64 {
        (cfg.mission.duration() / cfg.control_period()).round() as u64
    }

    /// In SAFE (zero command), whatever the cause.
    pub fn is_safe(&self) -> bool {
        self.mode.is_safe()
    }

    /// The newest valid frame.
    pub fn frame(&self) -> &SensorFrame {
        &self.frame
    }

    pub fn counters(&self) -> LinkCounters {
        LinkCounters {
            frames: self.link.frames,
            rejected: self.link.rejected,
            gaps: self.link.gaps,
            duplicates: self.link.duplicates,
            ..self.counters
        }
    }

    /// The mission starts (MISSION_START event; the wall clock of the
    /// real-time factor starts here).
    pub fn start<P: FlightPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        self.started = Instant::now();
        self.event(ports, EventKind::MissionStart, "mission_start")
    }

    fn event<P: FlightPorts>(&mut self, ports: &mut P, kind: EventKind, code: &str) -> Result<(), P::Error> {
        let h = self.headers.next(FlightTopic::Event, self.frame.header.sim_time_s);
        ports.event(&Event::new(h, kind, code))
    }

    fn command<P: FlightPorts>(&mut self, ports: &mut P, u: VecN, m: Mode) -> Result<(), P::Error> {
        let header = self.headers.next(FlightTopic::Command, self.frame.header.sim_time_s);
        self.sent = u;
        let command = u.into();
        self.last_command =
            ActuatorCommand { header, command, mode: m.code(), sensor_sequence: self.frame.header.sequence };
        self.sent_now(ports)?;
        ports.command(&self.last_command)
    }

    fn send_telemetry<P: FlightPorts>(&mut self, ports: &mut P, loop_stats: LoopStats) -> Result<(), P::Error> {
        let header = self.headers.next(FlightTopic::Telemetry, self.frame.header.sim_time_s);
        let sent = Sent { command: self.sent, safe: self.mode.is_safe() };
        let t = telemetry(header, &self.cx, &self.ctl, &self.frame, &sent, &self.counters(), loop_stats);
        ports.telemetry(&t)
    }

    /// One cycle of the rate group. `newest`: the newest valid new frame
    /// since the last cycle ([`Link::take`]), None if none came.
    /// `loop_stats` is asked only when telemetry goes out this cycle.
    pub fn cycle<P: FlightPorts>(
        &mut self,
        newest: Option<SensorFrame>,
        ports: &mut P,
        loop_stats: impl FnOnce() -> LoopStats,
    ) -> Result<Outcome, P::Error> {
        let k = self.cycle;
        self.cycle += 1;
        self.counters.cycle = k;
        self.law_ns = None;
        self.gate.tick(self.period_s);
        match newest {
            Some(f) => {
                let applied_ok = !self.have_cycle || self.rec.record_applied(&f.measurement.applied);
                self.have_cycle = false;
                self.frame = f;
                if !applied_ok {
                    return Ok(Outcome::Diverged);
                }
                self.stale = 0;
                self.counters.last_frame_cycle = k;
            }
            None => self.stale = self.stale.saturating_add(1),
        }
        let (mode, transition) = self.mode.next(self.request, self.stale >= self.stale_limit);
        self.mode = mode;
        match transition {
            Transition::Entered(cause) => {
                self.counters.safe_entered_cycle = k;
                self.counters.safe_entries += 1;
                let code = cause.entered_code();
                tracing::warn!(
                    cycle = k,
                    cause = code,
                    stale_cycles = self.stale,
                    last_frame_cycle = self.counters.last_frame_cycle,
                    "SAFE entered"
                );
                self.event(ports, EventKind::SafeEntered, code)?;
            }
            Transition::Left(cause) => {
                let code = cause.left_code();
                self.ctl.restart_after_gap();
                tracing::warn!(cycle = k, cause = code, sim_time_s = self.frame.header.sim_time_s, "SAFE left");
                self.event(ports, EventKind::SafeLeft, code)?;
            }
            Transition::Stay => {}
        }
        self.laps.lap(CyclePhase::Mode);
        if self.mode.is_safe() {
            self.command(ports, self.sent.zeros_like(), Mode::Safe)?;
            self.laps.lap(CyclePhase::Command);
        } else if self.stale == 0 {
            self.law_cycle(ports)?;
        }
        // Below the stale limit without a frame the plant holds the last command.
        // Every cycle while SAFE or just out of it, so the ground sees the timing.
        if k.is_multiple_of(self.tel_every) || self.mode.is_safe() || self.stale > 0 {
            self.send_telemetry(ports, loop_stats())?;
            self.laps.lap(CyclePhase::Telemetry);
        }
        Ok(if matches!(self.request, Request::Abort { .. }) { Outcome::Aborted } else { Outcome::Continue })
    }

    /// The estimator and the law on the fresh frame, and their command.
    fn law_cycle<P: FlightPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        // Timed phases: the step is its phases (no clock read of its own).
        let now = |laps: &Laps| if laps.is_on() { laps.execution_ns() } else { runtime::clock::mono_ns() };
        let t0 = now(&self.laps);
        let u = self.ctl.step_timed(&self.frame.measurement, &mut self.laps);
        let law_ns = now(&self.laps) - t0;
        self.law_ns = Some(law_ns);
        if self.timing {
            self.rec.step_us.push(law_ns as f64 / 1e3);
        }
        self.rec.record_cycle(&self.ctl, &self.frame.measurement);
        self.have_cycle = true;
        self.estimator_events(ports)?;
        self.command(ports, u, Mode::Normal)?;
        self.laps.lap(CyclePhase::Command);
        Ok(())
    }

    /// How long the control law's step took in the last [`cycle`](Self::cycle)
    /// (ns; None when it did not run: SAFE, or no fresh frame). The
    /// loop's accounting takes it beside the whole cycle's compute time.
    pub fn law_step_ns(&self) -> Option<u64> {
        self.law_ns
    }

    /// Judge one telecommand at this cycle boundary (call before
    /// [`cycle`](Self::cycle)); what is accepted takes effect in the next
    /// cycle. Every command judged is answered (ack + COMMAND_ACCEPTED or
    /// COMMAND_REJECTED event); one beyond the rate limit is only counted
    /// (a COMMANDS_DROPPED event at the 1st, 10th, 100th, … drop).
    pub fn telecommand<P: FlightPorts>(&mut self, tc: &Telecommand, ports: &mut P) -> Result<(), P::Error> {
        let now = self.frame.header.sim_time_s;
        let verdict = self.gate.judge(tc, now, ModeView { commanded_safe: self.request.holds_safe() });
        let kind = CommandKind::name_of(tc.kind);
        let sender = sender_str(&tc.sender).unwrap_or("?");
        let status = match verdict {
            Verdict::Dropped => {
                let n = self.gate.counters.dropped;
                if is_power_of_ten(n) {
                    tracing::warn!(dropped = n, "telecommands beyond the rate limit dropped");
                    self.event(ports, EventKind::CommandsDropped, "rate_limit")?;
                }
                return Ok(());
            }
            Verdict::Rejected(s) => {
                tracing::warn!(
                    kind,
                    sender,
                    sequence = tc.header.sequence,
                    reason = s.name(),
                    sim_time_s = now,
                    "telecommand rejected"
                );
                self.event_parts(ports, EventKind::CommandRejected, &[kind, " ", s.name()])?;
                s
            }
            Verdict::Accepted(a) => {
                match a {
                    Action::Safe => self.request = Request::Safe,
                    // An ABORT is final: a RESUME after it changes nothing.
                    Action::Resume if self.request == Request::Safe => self.request = Request::None,
                    Action::Resume => {}
                    Action::Abort => self.request = Request::Abort { sender: tc.sender, sequence: tc.header.sequence },
                    Action::SetTelemetryDecimation(n) => self.tel_every = n as u64,
                }
                tracing::info!(
                    kind,
                    sender,
                    sequence = tc.header.sequence,
                    argument = tc.argument,
                    sim_time_s = now,
                    "telecommand accepted"
                );
                self.event_parts(ports, EventKind::CommandAccepted, &[kind, " by ", sender])?;
                msgs::telecommand::AckStatus::Accepted
            }
        };
        let header = self.headers.next(FlightTopic::Ack, now);
        ports.ack(&CommandAck {
            header,
            sender: tc.sender,
            command_sequence: tc.header.sequence,
            kind: tc.kind,
            status: status.code(),
            counters: self.gate.counters,
        })
    }

    /// Why an ABORT ended the mission, once one was accepted.
    pub fn abort_cause(&self) -> Option<String> {
        match self.request {
            Request::Abort { sender, sequence } => {
                Some(format!("ABORT commanded by {} (sequence {sequence})", sender_str(&sender).unwrap_or("?")))
            }
            _ => None,
        }
    }

    /// An event whose code is `parts` joined (no allocation; cut at 32 bytes).
    fn event_parts<P: FlightPorts>(&mut self, ports: &mut P, kind: EventKind, parts: &[&str]) -> Result<(), P::Error> {
        let h = self.headers.next(FlightTopic::Event, self.frame.header.sim_time_s);
        ports.event(&Event::from_parts(h, kind, parts))
    }

    /// An event when the estimator reset itself to the prior (divergence).
    fn estimator_events<P: FlightPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        if let Estimator::Rpem { model, .. } = &self.ctl.estimator() {
            let r = model.resets();
            if r > self.resets_seen {
                self.resets_seen = r;
                tracing::warn!(cycle = self.cycle, resets = r, "estimator reset to its prior");
                self.event(ports, EventKind::EstimatorReset, "rpem_reset_to_prior")?;
            }
        }
        let (now, seen) = (self.ctl.fallbacks(), self.fallbacks_seen);
        self.fallbacks_seen = now;
        for (code, n, before) in [
            ("h_not_pd", now.h_not_pd, seen.h_not_pd),
            ("j_singular", now.j_singular, seen.j_singular),
            ("k_no_positive", now.k_no_positive, seen.k_no_positive),
            ("u_non_finite", now.u_non_finite, seen.u_non_finite),
            ("d_unavailable", now.d_unavailable, seen.d_unavailable),
        ] {
            // The 1st, 10th, 100th, … of each cause: a persistent fallback
            // is seen without flooding the event channel.
            if n > before && is_power_of_ten(n) {
                tracing::warn!(cycle = self.cycle, cause = code, count = n, "control step fell back");
                self.event(ports, EventKind::ControlFallback, code)?;
            }
        }
        Ok(())
    }

    /// The mission ends: `last` is the frame after the last cycle (None if
    /// none came). Sends END, the last telemetry and MISSION_END; returns
    /// the flight report (with the real-time factor if `timed`).
    pub fn finish<P: FlightPorts>(
        mut self,
        cfg: &LaunchConfig,
        last: Option<SensorFrame>,
        ports: &mut P,
        loop_stats: LoopStats,
        timed: bool,
    ) -> Result<FlightReport, P::Error> {
        let wall_s = self.started.elapsed().as_secs_f64();
        if let Some(f) = last {
            if self.have_cycle {
                self.rec.record_applied(&f.measurement.applied);
            }
            self.frame = f;
        }
        self.rec.record_final(&self.ctl, &self.frame.measurement);
        self.command(ports, self.sent.zeros_like(), Mode::End)?;
        self.send_telemetry(ports, loop_stats)?;
        self.event(ports, EventKind::MissionEnd, "mission_end")?;
        let t = self.frame.header.sim_time_s;
        let restarts = self.restarts().to_vec();
        let mut report = self.rec.finish(cfg, &self.ctl, t, timed.then_some(wall_s));
        report.commands = self.gate.counters;
        report.restarts = restarts;
        report.cold_start = self.cold_reason;
        Ok(report)
    }
}

/// Ports that keep the last command and drop everything else: a
/// journaled cycle replayed, a benchmark of the cycle.
#[derive(Default)]
pub struct LastCommand(pub Option<ActuatorCommand>);

impl FlightPorts for LastCommand {
    type Error = std::convert::Infallible;
    fn command(&mut self, c: &ActuatorCommand) -> Result<(), Self::Error> {
        self.0 = Some(*c);
        Ok(())
    }
    fn telemetry(&mut self, _: &Telemetry) -> Result<(), Self::Error> {
        Ok(())
    }
    fn event(&mut self, _: &Event) -> Result<(), Self::Error> {
        Ok(())
    }
    fn ack(&mut self, _: &CommandAck) -> Result<(), Self::Error> {
        Ok(())
    }
}

// What a warm start needs: the link, the controller's state, the figures
// so far, the headers' numbering, the newest frame, the mode and the
// operator's request, the telecommand gate (each sender's last accepted
// sequence, the rate limiter, its counts), the cycle count, the last
// command and the restarts. Built from the mission file: the rest.
reference::state_fields!(FlightApp {
    link,
    ctl,
    rec,
    headers,
    frame,
    mode,
    request,
    gate,
    stale,
    tel_every,
    have_cycle,
    counters,
    resets_seen,
    fallbacks_seen,
    sent,
    cycle,
    last_command,
    restarts,
    n_restarts,
} unsaved { cx, period_s, stale_limit, timing, law_ns, laps, started, outage_from_ns, cold_reason });
