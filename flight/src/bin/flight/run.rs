//! `flight run`: the flight application on the on-board services.
//! Realtime: absolute deadlines on a timerfd, every period one cycle (a
//! cycle that finishes after its period's end and every period the loop
//! slept through count as deadline misses; the latter are also counted as
//! skipped cycles); the period's phase locked to the sensor frames and the
//! cycle run on its frame's arrival (`runtime.frame_lead_us`). Lockstep:
//! one cycle per sensor frame.

use flight::app::{FlightApp, FlightPorts, Link, Outcome};
use msgs::config::{LaunchConfig, TimingMode};
use msgs::messages::{mono_ns, topic, ActuatorCommand, Event, SensorFrame, Telemetry};
use msgs::summary::{FlightReport, Percentiles};
use msgs::telecommand::{CommandAck, Telecommand};
use runtime::bus::{discard_notifications, drain, send, spin_then_wait, wait, wait_until, Bus, BusError, Pub, Sub};
use runtime::clock::{realtime_setup, PhaseLock, Ticker};
use runtime::stats::CycleTimes;
use runtime::{LoopCounters, RuntimeError};
use std::path::Path;
use std::time::{Duration, Instant};

/// How long the flight waits for the plant's first frame.
const FIRST_FRAME_TIMEOUT: Duration = Duration::from_secs(60);
/// How long a lockstep flight waits for the frame that answers a command.
const LOCKSTEP_ANSWER_TIMEOUT: Duration = Duration::from_secs(10);

/// The flight side's ports on the bus.
struct BusPorts {
    commands: Pub<ActuatorCommand>,
    command_ready: runtime::bus::Notify,
    telemetry: Pub<Telemetry>,
    events: Pub<Event>,
    acks: Pub<CommandAck>,
}

impl FlightPorts for BusPorts {
    type Error = BusError;
    fn command(&mut self, c: &ActuatorCommand) -> Result<(), BusError> {
        let mut c = *c;
        c.header.sender_mono_ns = mono_ns();
        send(&self.commands, c)?;
        let _ = self.command_ready.notify();
        Ok(())
    }
    fn telemetry(&mut self, t: &Telemetry) -> Result<(), BusError> {
        send(&self.telemetry, *t)
    }
    fn event(&mut self, e: &Event) -> Result<(), BusError> {
        send(&self.events, *e)
    }
    fn ack(&mut self, a: &CommandAck) -> Result<(), BusError> {
        let mut a = *a;
        a.header.sender_mono_ns = mono_ns();
        send(&self.acks, a)
    }
}

/// Telecommands pending on the bus. The subscriber holds
/// [`UPLINK_BUFFER`] samples: under a flood the oldest are overwritten
/// in shared memory, so a cycle never looks at more than that many.
struct Uplink {
    sub: Sub<Telecommand>,
    buf: Vec<Telecommand>,
}

/// Telecommands one cycle takes off the bus at most.
const UPLINK_BUFFER: usize = 16;

impl Uplink {
    /// Judge every pending command at this cycle boundary (none allocates).
    fn serve(&mut self, app: &mut FlightApp, ports: &mut BusPorts) -> Result<(), BusError> {
        self.buf.clear();
        let buf = &mut self.buf;
        drain(&self.sub, |c| {
            if buf.len() < UPLINK_BUFFER {
                buf.push(c)
            }
        })?;
        for c in &self.buf {
            app.telecommand(c, ports)?;
        }
        Ok(())
    }
}

/// The sensor side: frames land in a buffer sized once (no allocation per cycle).
struct Sensors {
    sub: Sub<SensorFrame>,
    ready: runtime::bus::Listen,
    buf: Vec<SensorFrame>,
}

impl Sensors {
    /// Pending frames, oldest first.
    fn pending(&mut self) -> Result<&[SensorFrame], BusError> {
        self.buf.clear();
        let buf = &mut self.buf;
        drain(&self.sub, |f| buf.push(f))?;
        Ok(&self.buf)
    }
}

/// A frame stamp on this host's clock, now (see `runtime::clock::stamp_on_this_clock`).
fn stamp_on_this_clock(stamp_ns: u64) -> Option<u64> {
    runtime::clock::stamp_on_this_clock(stamp_ns, mono_ns())
}

/// Run the mission; returns the flight report (with `loop`).
pub fn run(cfg: &LaunchConfig, base_dir: &Path, timing: bool) -> Result<FlightReport, RuntimeError> {
    let model = reference::robot::flight_model(cfg, base_dir).map_err(|e| RuntimeError::Config(e.to_string()))?;
    let bus = Bus::new(&cfg.mission.instance, "flight")?;
    let mut sensors = Sensors {
        sub: bus.subscriber::<SensorFrame>(topic::SENSOR)?,
        ready: bus.listener(topic::SENSOR_READY)?,
        buf: Vec::with_capacity(16),
    };
    let mut ports = BusPorts {
        commands: bus.publisher::<ActuatorCommand>(topic::COMMAND)?,
        command_ready: bus.notifier(topic::COMMAND_READY)?,
        telemetry: bus.publisher::<Telemetry>(topic::TELEMETRY)?,
        events: bus.publisher::<Event>(topic::EVENTS)?,
        acks: bus.publisher::<CommandAck>(topic::COMMAND_ACK)?,
    };
    let mut uplink = Uplink {
        sub: bus.subscriber_with_buffer::<Telecommand>(topic::TELECOMMAND, UPLINK_BUFFER)?,
        buf: Vec::with_capacity(UPLINK_BUFFER),
    };
    let period = cfg.control_period();
    let cycles = FlightApp::mission_cycles(cfg);
    let mut link = Link::default();
    // Wait for the plant (any start order): its first valid frame.
    let start_wait = Instant::now();
    let first = loop {
        if let Some(f) = link.take(sensors.pending()?) {
            break f;
        }
        if bus.terminated() {
            return Err(RuntimeError::Protocol("stopped before the plant appeared".into()));
        }
        if start_wait.elapsed() > FIRST_FRAME_TIMEOUT {
            return Err(RuntimeError::Protocol(format!(
                "no sensor frame on sffr/{}/sensor within {} s: is the plant running?",
                cfg.mission.instance,
                FIRST_FRAME_TIMEOUT.as_secs()
            )));
        }
        wait(&sensors.ready, Duration::from_millis(100))?;
    };
    tracing::info!(instance = %cfg.mission.instance, mode = ?cfg.runtime.mode, controller = %cfg.mission.controller, "first sensor frame; mission starts");
    // Compute times go to the loop's HDR histogram (bounded memory in a
    // mission of any length), not to a per-cycle list.
    // The loop's histograms time the law's step (`loop.law_us`, also the
    // report's `control_step_us`) and the whole cycle (`loop.compute_us`).
    let mut app =
        FlightApp::new(cfg, model, link, first, false).map_err(|e| RuntimeError::Config(format!("estimator: {e}")))?;
    let mut stats = LoopCounters::default();
    app.start(&mut ports)?;
    let mut last = None;
    // Why the mission ended early (the report carries it; exit code 3).
    let mut aborted: Option<String> = None;
    match cfg.runtime.mode {
        TimingMode::Lockstep => {
            let spin = Duration::from_micros(cfg.runtime.lockstep_spin_us as u64);
            let mut newest = Some(first);
            for k in 0..=cycles {
                let frame = newest.take();
                if k == cycles || aborted.is_some() {
                    last = frame;
                    break;
                }
                let t0 = mono_ns();
                uplink.serve(&mut app, &mut ports)?;
                let outcome = app.cycle(frame, &mut ports, || stats.snapshot())?;
                stats.record_compute(mono_ns() - t0);
                stats.record_law(app.law_step_ns());
                // The answer is out: the plant is stepping now.
                discard_notifications(&sensors.ready);
                match outcome {
                    Outcome::Diverged => {
                        tracing::warn!(cycle = k, "tracking diverged; mission ends");
                        break;
                    }
                    // The SAFE command of this cycle is answered, then the loop ends.
                    Outcome::Aborted => aborted = app.abort_cause(),
                    Outcome::Continue => {}
                }
                // The plant answers with the next frame: any newer valid
                // one (a jump of the sequence numbers is counted as lost
                // frames by the link, never waited for).
                let want = app.frame().header.sequence + 1;
                let asked = Instant::now();
                newest = loop {
                    let pending = sensors.pending()?;
                    if let Some(f) = app.link.take(pending) {
                        break Some(f);
                    }
                    if bus.terminated() {
                        aborted = Some("stopped by a signal".into());
                        break None;
                    }
                    if asked.elapsed() > LOCKSTEP_ANSWER_TIMEOUT {
                        aborted = Some(format!(
                            "the plant sent no frame {want} within {} s",
                            LOCKSTEP_ANSWER_TIMEOUT.as_secs()
                        ));
                        break None;
                    }
                    spin_then_wait(&sensors.sub, &sensors.ready, spin, Duration::from_millis(50))?;
                };
                if let (Some(why), false) = (&aborted, app.is_safe()) {
                    // Fail safe before ending: the cycles without a frame put
                    // the vehicle in SAFE (zero command, SAFE_ENTERED event),
                    // as the realtime loop's stale limit does.
                    tracing::error!(cycle = k, cause = %why, "no answer from the plant; SAFE, then END");
                    while !app.is_safe() {
                        app.cycle(None, &mut ports, || stats.snapshot())?;
                    }
                }
            }
        }
        TimingMode::Realtime => {
            for w in realtime_setup(&cfg.flight.realtime) {
                tracing::warn!(what = %w, "real-time setup refused; continuing without it");
            }
            let period_ns = (period * 1e9).round() as u64;
            // Phase-locked (frame_lead_us > 0): each period starts `lead`
            // before its frame is expected and the cycle runs on the
            // frame's arrival, waiting at most half a period (then flying
            // on the held frame, well before the deadline); the lock
            // follows the frames' stamps. The first period: `lead` before
            // the next frame after the first one.
            let lead_ns = cfg.runtime.frame_lead_us as u64 * 1_000;
            let wait_limit_ns = period_ns / 2;
            let mut lock = PhaseLock::new(period_ns, lead_ns);
            let mut ticker = match stamp_on_this_clock(first.header.sender_mono_ns) {
                Some(at) if lead_ns > 0 => {
                    let next = at + period_ns * ((mono_ns() - at) / period_ns + 1);
                    Ticker::starting_at(next - lead_ns, period_ns)?
                }
                _ => Ticker::new(period_ns)?,
            };
            let mut first = Some(first);
            let mut k = 0u64;
            let mut misses_logged = 0u64;
            while k < cycles {
                let tick = ticker.wait()?;
                let woke = mono_ns();
                // Periods that passed without a cycle are missed (counted by
                // `stats.record`) and count towards the mission's length.
                k += tick.skipped();
                let mut newest = match first.take() {
                    Some(f) => Some(f),
                    None => app.link.take(sensors.pending()?),
                };
                // Wait for this period's frame if what is pending is an
                // earlier period's (see PhaseLock::is_this_periods).
                let this_period = |f: &Option<SensorFrame>| {
                    f.is_some_and(|f| {
                        stamp_on_this_clock(f.header.sender_mono_ns)
                            .is_none_or(|at| lock.is_this_periods(tick.planned_ns, at))
                    })
                };
                if lead_ns > 0 && !this_period(&newest) {
                    let until = tick.planned_ns + wait_limit_ns;
                    while mono_ns() < until {
                        wait_until(&sensors.ready, until)?;
                        if let Some(f) = app.link.take(sensors.pending()?) {
                            newest = Some(f);
                            if this_period(&newest) {
                                break;
                            }
                        }
                    }
                }
                let start = mono_ns();
                uplink.serve(&mut app, &mut ports)?;
                let outcome = app.cycle(newest, &mut ports, || stats.snapshot())?;
                let done = mono_ns();
                let stamp = app.frame().header.sender_mono_ns;
                stats.record(
                    &tick,
                    period_ns,
                    CycleTimes { woke_ns: woke, start_ns: start, done_ns: done },
                    Some(stamp),
                );
                stats.record_law(app.law_step_ns());
                if let (true, Some(f)) = (lead_ns > 0, newest) {
                    // A stamp on another host's clock: its arrival instead.
                    let at = stamp_on_this_clock(f.header.sender_mono_ns).unwrap_or(start);
                    if let Some(d) = lock.observe(tick.planned_ns, at) {
                        ticker.shift(d)?;
                        tracing::info!(
                            shift_us = d / 1_000,
                            shifts = lock.shifts,
                            cycle = k,
                            "control period moved onto the sensor frames' phase"
                        );
                    }
                }
                if stats.deadline_misses > misses_logged && stats.deadline_misses.is_power_of_two() {
                    tracing::warn!(
                        deadline_misses = stats.deadline_misses,
                        skipped_cycles = stats.skipped_cycles,
                        cycle = k,
                        "deadline misses"
                    );
                }
                misses_logged = stats.deadline_misses;
                k += 1;
                match outcome {
                    Outcome::Diverged => {
                        tracing::warn!(cycle = k, "tracking diverged; mission ends");
                        break;
                    }
                    Outcome::Aborted => {
                        aborted = app.abort_cause();
                        break;
                    }
                    Outcome::Continue => {}
                }
                if bus.terminated() {
                    aborted = Some("stopped by a signal".into());
                    break;
                }
            }
        }
    }
    let safe_entries = app.counters().safe_entries;
    let mut l = stats.snapshot();
    l.safe_entries = safe_entries;
    let mut report = app.finish(cfg, last, &mut ports, l, timing)?;
    if timing {
        report.control_step_us = Some(Percentiles { p50: l.law_us.p50, p99: l.law_us.p99, max: l.law_us.max });
    }
    report.r#loop = Some(l);
    report.aborted = aborted;
    Ok(report)
}
