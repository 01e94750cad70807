//! `flight run`: the flight application on the on-board services. Waits
//! for the plant's first valid frame (any start order), starts cold or
//! warm from the mission's checkpoint ([`begin`]), flies the mission in the
//! configured timing mode ([`crate::lockstep`], [`crate::realtime`]) and
//! ends it: END, the last telemetry, the report with the loop's statistics.

use crate::ports::FlightBus;
use crate::store::Store;
use flight::app::{FlightApp, Link};
use flight::checkpoint::{mission_hash, restore, ColdStart};
use msgs::config::{LaunchConfig, TimingMode};
use msgs::messages::{robot_mismatch, RobotId, SensorFrame};
use msgs::summary::{FlightReport, StepTimes};
use reference::output_model::OutputModel;
use runtime::bus::wait;
use runtime::realtime::Scope;
use runtime::{LoopCounters, RuntimeError};
use std::path::Path;
use std::time::{Duration, Instant};

/// How long the flight waits for the plant's first frame.
const FIRST_FRAME_TIMEOUT: Duration = Duration::from_secs(60);

/// How a timing mode's loop ended.
pub struct Ending {
    /// The frame after the last cycle, if one came.
    pub last: Option<SensorFrame>,
    /// Why the mission ended early (the report carries it; exit code 3).
    pub aborted: Option<String>,
}

/// How this process was started.
#[derive(Clone, Debug, Default)]
pub struct Start {
    /// Started again after a flight process died (by `sffr launch`): a
    /// missing checkpoint is then a cold start worth an event.
    pub restarted: bool,
    /// End the mission at once from the checkpoint (SAFE, END, the report
    /// saying this): the launcher's last word when its restart policy is spent.
    pub end_mission: Option<String>,
}

/// Run the mission; returns the flight report (with `loop`).
pub fn run(cfg: &LaunchConfig, base_dir: &Path, timing: bool, start: &Start) -> Result<FlightReport, RuntimeError> {
    let model = reference::robot::flight_model(cfg, base_dir).map_err(|e| RuntimeError::Config(e.to_string()))?;
    let mut io = FlightBus::open(cfg)?;
    let mut link = Link::for_robot(model.layout.robot);
    let first = first_frame(cfg, &mut io, &mut link)?;
    tracing::info!(instance = %cfg.mission.instance, mode = ?cfg.runtime.mode, controller = %cfg.mission.controller, "first sensor frame; mission starts");
    let t0 = Instant::now();
    let (mut app, first) = begin(cfg, &mut io, model, link, first, start.restarted)?;
    tracing::info!(ms = t0.elapsed().as_secs_f64() * 1e3, "flight application ready (checkpoint included)");
    // A plant on its own clock sent frames meanwhile: the first cycle flies
    // on the newest (the estimator reads no setup time as one period).
    let first = app.link.take_after_restart(io.sensors.pending()?).or(first);
    app.time_phases();
    let mut stats = LoopCounters::with_phases(flight::app::FLIGHT_PHASES);
    if cfg.runtime.mode == TimingMode::Realtime {
        // One-second blocks, room for the whole mission: the series an
        // extreme-value fit of the response time needs.
        let block = cfg.flight.rate_hz.round().max(1.0);
        stats.keep_block_maxima(block as u64, 1.0 / cfg.flight.rate_hz, cfg.mission.duration_s.ceil() as usize + 2);
    }
    // Held until the report is written: the wake-ups of both modes pay a
    // deep idle state's exit without it.
    let rt = runtime::realtime::hold(&cfg.flight.realtime, Scope::of(cfg.runtime.mode));
    let ending = match (&start.end_mission, cfg.runtime.mode) {
        (Some(why), _) => {
            tracing::error!(reason = %why, "ending the mission from its checkpoint");
            Ending { last: first, aborted: Some(why.clone()) }
        }
        (None, TimingMode::Lockstep) => crate::lockstep::fly(cfg, &mut io, &mut app, &mut stats, first)?,
        (None, TimingMode::Realtime) => {
            let joining = start.restarted || app.cycles_done() > 0;
            crate::realtime::fly(cfg, &mut io, &mut app, &mut stats, first, joining)?
        }
    };
    let mut l = stats.snapshot();
    l.safe_entries = app.counters().safe_entries;
    let mut report = app.finish(cfg, ending.last, &mut io.ports, l, timing)?;
    if timing {
        report.control_step_us = Some(StepTimes { p50: l.law_us.p50, p99: l.law_us.p99, max: l.law_us.max });
    }
    report.r#loop = Some(l);
    report.response_blocks = stats.block_maxima();
    report.aborted = ending.aborted;
    report.realtime_setup = Some(rt.in_effect.clone());
    // The mission is over (ended or aborted): nothing to restart from.
    if let Some(s) = io.store.take() {
        report.checkpoint = Some(s.stats());
        s.remove();
    }
    Ok(report)
}

/// The application this process flies: restored from the mission's
/// checkpoint when one of this mission and run is there (a warm start),
/// else built from the first frame (a cold start, with a COLD_START event
/// saying why a checkpoint there was refused). Returns the frame to fly
/// on first (None when the restored state had flown on the live one).
fn begin(
    cfg: &LaunchConfig,
    io: &mut FlightBus,
    model: OutputModel,
    link: Link,
    first: SensorFrame,
    restarted: bool,
) -> Result<(FlightApp, Option<SensorFrame>), RuntimeError> {
    let ck = &cfg.flight.checkpoint;
    let path = ck.file(&cfg.mission.instance);
    let refused = match (ck.enabled, crate::store::read(&path)) {
        (false, _) => None,
        (true, Some(bytes)) => match restore(&bytes, cfg, model.clone(), &first) {
            Ok(r) => {
                io.store = Store::adopt(&path, r.layout).map_err(|e| unwritable(&path, e)).ok();
                let mut app = r.app;
                let last = app.link.last_sequence().unwrap_or(0);
                let live = app.link.take_after_restart(std::slice::from_ref(&first));
                let missed = live.map_or(0, |f| f.header.sequence.saturating_sub(last + 1));
                tracing::warn!(
                    snapshot_cycle = r.snapshot_cycle,
                    replayed_cycles = r.replayed,
                    frames_missed = missed,
                    "warm start from the checkpoint"
                );
                app.resume(r.snapshot_cycle, r.replayed, r.last_command_ns, missed);
                return Ok((app, live));
            }
            Err(e) => Some(e.to_string()),
        },
        (true, None) => restarted.then(|| ColdStart::Missing.to_string()),
    };
    let mut app =
        FlightApp::new(cfg, model, link, first, false).map_err(|e| RuntimeError::Config(format!("estimator: {e}")))?;
    if ck.enabled {
        let every = ck.snapshot_every as u64;
        io.store = Store::create(&path, &app, every, mission_hash(cfg), &first).map_err(|e| unwritable(&path, e)).ok();
    }
    app.start(&mut io.ports)?;
    if let Some(why) = refused {
        app.cold_start(&mut io.ports, &why)?;
    }
    Ok((app, Some(first)))
}

/// A checkpoint that cannot be written leaves the mission flying without one.
fn unwritable(path: &Path, e: std::io::Error) {
    tracing::error!(path = %path.display(), error = %e, "cannot write the checkpoint; flying without warm restart");
}

/// The plant flies another robot or output layout than this flight: its
/// frames are never used, and the flight stops naming both.
fn another_robot(cfg: &LaunchConfig, theirs: RobotId, link: &Link) -> RuntimeError {
    let theirs_who = format!("the plant on sffr/{}/sensor", cfg.mission.instance);
    RuntimeError::Config(robot_mismatch(&theirs_who, theirs, "this flight", link.robot()))
}

/// The plant's first valid frame.
fn first_frame(cfg: &LaunchConfig, io: &mut FlightBus, link: &mut Link) -> Result<SensorFrame, RuntimeError> {
    let start_wait = Instant::now();
    loop {
        let pending = io.sensors.pending()?;
        if let Some(theirs) = link.foreign_robot(pending) {
            return Err(another_robot(cfg, theirs, link));
        }
        if let Some(f) = link.take(pending) {
            return Ok(f);
        }
        if io.bus.terminated() {
            return Err(RuntimeError::Protocol("stopped before the plant appeared".into()));
        }
        if start_wait.elapsed() > FIRST_FRAME_TIMEOUT {
            return Err(RuntimeError::Protocol(format!(
                "no sensor frame on sffr/{}/sensor within {} s: is the plant running?",
                cfg.mission.instance,
                FIRST_FRAME_TIMEOUT.as_secs()
            )));
        }
        wait(&io.sensors.ready, Duration::from_millis(100))?;
    }
}
