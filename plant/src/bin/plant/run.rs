//! `plant run`: the simulated truth behind the on-board services.
//! `lockstep` advances one control period per command (woken by iceoryx2
//! events); `realtime` runs its own fixed-rate clock with a zero-order
//! hold of the newest valid command and zeroes actuation when commands stop.

use msgs::config::{LaunchConfig, TimingMode};
use msgs::messages::{robot_mismatch, topic, ActuatorCommand, Mode, SensorFrame, SCHEMA_VERSION};
use msgs::summary::PlantReport;
use msgs::timing::{CyclePhase, Worst};
use msgs::MissionInfo;
use plant::SimPlant;
use reference::VecN;
use runtime::bus::{drain, send, spin_then_wait, Bus, Listen, Pub, Sub};
use runtime::clock::mono_ns;
use runtime::clock::Ticker;
use runtime::laps::Laps;
use runtime::stats::{AnswerLatency, CycleTimes};
use runtime::{LoopCounters, RuntimeError};
use std::path::Path;
use std::time::Duration;

struct PlantSide {
    sim: SimPlant,
    commands: Sub<ActuatorCommand>,
    command_ready: Listen,
    frames: Pub<SensorFrame>,
    ready: runtime::bus::Notify,
    /// The mission told to the ground with the first frame and every
    /// `info_every` frames after (one a second).
    mission: Pub<MissionInfo>,
    info_every: u64,
    /// Frame sent → its answering command received.
    latency: AnswerLatency,
    /// A realtime step's phases.
    laps: Laps,
}

/// The phases of a realtime plant step, in the order they run.
const PLANT_PHASES: &[CyclePhase] =
    &[CyclePhase::PlantCommands, CyclePhase::Integrate, CyclePhase::Sense, CyclePhase::Publish];

impl PlantSide {
    fn publish(&mut self, applied_mean: &[f64]) -> Result<(), RuntimeError> {
        let frame = self.sim.frame(applied_mean);
        self.laps.lap(CyclePhase::Sense);
        send(&self.frames, frame)?;
        let _ = self.ready.notify();
        if frame.header.sequence.is_multiple_of(self.info_every) {
            send(&self.mission, self.sim.mission_info())?;
        }
        self.latency.sent(frame.header.sequence, mono_ns());
        self.laps.lap(CyclePhase::Publish);
        Ok(())
    }

    /// A command arrived: the latency from the frame it answers (frame 0
    /// is left out: it waits for the flight to start). A flight of
    /// another robot or output layout stops the plant, naming both.
    fn answered(&mut self, c: &ActuatorCommand, cfg: &LaunchConfig) -> Result<(), RuntimeError> {
        let (theirs, ours) = (c.header.robot, self.sim.robot);
        if c.header.schema_version == SCHEMA_VERSION && theirs != ours {
            let theirs_who = format!("the flight on sffr/{}/command", cfg.mission.instance);
            return Err(RuntimeError::Config(robot_mismatch(&theirs_who, theirs, "this plant", ours)));
        }
        self.latency.answered(c.sensor_sequence, mono_ns());
        Ok(())
    }

    fn report(&self) -> PlantReport {
        PlantReport { sensor_to_command_us: self.latency.percentiles(), ..self.sim.report() }
    }
}

fn dynamics(e: plant::DynamicsFailure) -> RuntimeError {
    RuntimeError::Failed(e.to_string())
}

/// Run the plant until the flight process ends the mission (or a signal);
/// returns the truth side's report.
pub fn run(cfg: &LaunchConfig, base_dir: &Path) -> Result<PlantReport, RuntimeError> {
    // The truth's set-up (mostly its nominal motion) and the bus do not
    // depend on each other: built side by side, the first frame goes out sooner.
    let (sim, opened) = std::thread::scope(|s| {
        let sim = s.spawn(|| SimPlant::new(cfg, base_dir));
        let opened = open_bus(cfg);
        (sim.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)), opened)
    });
    let sim = sim.map_err(|e| RuntimeError::Config(e.to_string()))?;
    let (bus, commands, command_ready, frames, ready, mission) = opened?;
    let info_every = (1.0 / cfg.control_period()).round().max(1.0) as u64;
    let (latency, laps) = (AnswerLatency::default(), Laps::new(cfg.runtime.mode == TimingMode::Realtime));
    let mut p = PlantSide { sim, commands, command_ready, frames, ready, mission, info_every, latency, laps };
    tracing::info!(instance = %cfg.mission.instance, mode = ?cfg.runtime.mode, "plant up; first frame published");
    // Held until the report is made: both modes wake on the flight's events or the clock.
    let rt = runtime::realtime::hold(&cfg.plant.realtime, runtime::realtime::Scope::of(cfg.runtime.mode));
    p.publish(&p.sim.zero())?;
    let report = match cfg.runtime.mode {
        TimingMode::Lockstep => lockstep(cfg, &bus, &mut p),
        TimingMode::Realtime => realtime(cfg, &bus, &mut p),
    }?;
    Ok(PlantReport { realtime_setup: Some(rt.in_effect.clone()), ..report })
}

type Opened = (Bus, Sub<ActuatorCommand>, Listen, Pub<SensorFrame>, runtime::bus::Notify, Pub<MissionInfo>);

/// The plant's bus and its services: commands in, frames out, each with
/// its event; the mission out to the ground.
fn open_bus(cfg: &LaunchConfig) -> Result<Opened, RuntimeError> {
    let bus = Bus::new(&cfg.mission.instance, "plant")?;
    let commands = bus.subscriber::<ActuatorCommand>(topic::COMMAND)?;
    let command_ready = bus.listener(topic::COMMAND_READY)?;
    let frames = bus.publisher::<SensorFrame>(topic::SENSOR)?;
    let ready = bus.notifier(topic::SENSOR_READY)?;
    let mission = bus.publisher::<MissionInfo>(topic::MISSION)?;
    Ok((bus, commands, command_ready, frames, ready, mission))
}

/// How long a lockstep plant waits for a command before it offers its
/// newest frame again to subscribers that connected since.
const REOFFER: Duration = Duration::from_millis(10);

/// One control period per command, woken by the flight's command events.
fn lockstep(cfg: &LaunchConfig, bus: &Bus, p: &mut PlantSide) -> Result<PlantReport, RuntimeError> {
    let spin = Duration::from_micros(cfg.runtime.lockstep_spin_us as u64);
    loop {
        if bus.terminated() {
            return Ok(p.report());
        }
        spin_then_wait(&p.commands, &p.command_ready, spin, REOFFER)?;
        // The command for the newest frame (sequence seq − 1).
        let mut cmd = None;
        let want = p.sim.seq - 1;
        drain(&p.commands, |c| {
            if c.sensor_sequence == want {
                cmd = Some(c);
            }
        })?;
        let Some(c) = cmd else {
            // Not answered (a timeout, a stale notification, a flight's
            // first one): a flight process may have connected since the
            // last frame (a restarted one: this wait is part of its
            // outage); hand it the history (the newest frame).
            use iceoryx2::port::update_connections::UpdateConnections;
            let _ = p.frames.update_connections();
            let _ = p.ready.notify();
            continue;
        };
        p.answered(&c, cfg)?;
        if c.mode == Mode::End.code() {
            return Ok(p.report());
        }
        let u = p.sim.admit(&c);
        let applied_mean = p.sim.advance_period(&u).map_err(dynamics)?;
        p.publish(&applied_mean)?;
    }
}

/// The plant's own fixed-rate clock: the newest command held, zero after
/// the command timeout ([`SimPlant::hold`]), a frame every control period.
fn realtime(cfg: &LaunchConfig, bus: &Bus, p: &mut PlantSide) -> Result<PlantReport, RuntimeError> {
    let mut ticker = Ticker::new((1e9 / cfg.plant.rate_hz).round() as u64)
        .map_err(runtime::error::io("creating the period timer (timerfd)"))?
        .with_spin(cfg.runtime.realtime_spin_us as u64 * 1_000)
        .map_err(runtime::error::io("setting the period timer's spin"))?;
    let mut mean = PeriodMean::new(p.sim.robot.dof as usize, cfg.substeps());
    // Without a flight process the plant still stops eventually.
    let give_up_s = cfg.mission.duration() + 30.0;
    let mut overruns = 0u64;
    let mut stats = LoopCounters::with_phases(PLANT_PHASES);
    let period_ns = ticker.period_ns;
    let report = |p: &PlantSide, stats: &LoopCounters| PlantReport { r#loop: Some(stats.snapshot()), ..p.report() };
    let mut step = 0u64;
    loop {
        let tick = ticker.wait().map_err(runtime::error::io("waiting on the period timer"))?;
        let woke = mono_ns();
        p.laps.begin();
        if bus.terminated() {
            return Ok(report(p, &stats));
        }
        let mut newest = None;
        drain(&p.commands, |c| newest = Some(c))?;
        if let Some(c) = newest {
            p.answered(&c, cfg)?;
            if c.mode == Mode::End.code() {
                return Ok(report(p, &stats));
            }
            p.sim.hold(&c);
        }
        p.laps.lap(CyclePhase::PlantCommands);
        // A late wake-up (the timer counted more than one period)
        // catches up: one step per period elapsed, so the truth's
        // time stays the wall clock's and the frames keep their
        // phase (stepping once would let both slip a step a time).
        if tick.periods > 1 {
            overruns += tick.skipped();
            if overruns == tick.skipped() || overruns.is_power_of_two() {
                tracing::warn!(overrun_periods = overruns, "plant woke late; steps caught up");
            }
        }
        let at = Worst { cycle: step, time_s: p.sim.truth.time_s };
        for _ in 0..tick.periods {
            let u = p.sim.held();
            let a = p.sim.step(&u).map_err(dynamics)?;
            let applied_mean = mean.add(a.as_slice());
            p.laps.lap(CyclePhase::Integrate);
            if let Some(applied_mean) = applied_mean {
                p.publish(&applied_mean)?;
            }
        }
        let (done, execution) = (mono_ns(), p.laps.execution_ns());
        let times = CycleTimes { woke_ns: woke, start_ns: woke, done_ns: done, execution_ns: execution, at };
        stats.record(&tick, period_ns, times, None);
        stats.record_phases(&p.laps, at);
        step += tick.periods;
        if p.sim.truth.time_s > give_up_s {
            return Err(RuntimeError::Protocol(format!("no END from flight {give_up_s:.0} s into the mission")));
        }
    }
}

/// The mean applied outputs over a control period's plant steps.
struct PeriodMean {
    sum: VecN,
    n: usize,
    substeps: usize,
}

impl PeriodMean {
    fn new(dof: usize, substeps: usize) -> Self {
        Self { sum: VecN::zeros(dof), n: 0, substeps }
    }

    /// One step's applied outputs; the period's mean when it is complete.
    fn add(&mut self, applied: &[f64]) -> Option<VecN> {
        for (s, a) in self.sum.iter_mut().zip(applied) {
            *s += a;
        }
        self.n += 1;
        if self.n < self.substeps {
            return None;
        }
        let mean = self.sum.map(|x| x / self.n as f64);
        (self.sum, self.n) = (self.sum.zeros_like(), 0);
        Some(mean)
    }
}
