//! `flight run`: the flight application on the on-board services. Waits
//! for the plant's first valid frame (any start order), flies the mission
//! in the configured timing mode ([`crate::lockstep`], [`crate::realtime`])
//! and ends it: END, the last telemetry, the report with the loop's
//! statistics.

use crate::ports::FlightBus;
use flight::app::{FlightApp, Link};
use msgs::config::{LaunchConfig, TimingMode};
use msgs::messages::SensorFrame;
use msgs::summary::{FlightReport, StepTimes};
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

/// Run the mission; returns the flight report (with `loop`).
pub fn run(cfg: &LaunchConfig, base_dir: &Path, timing: bool) -> Result<FlightReport, RuntimeError> {
    let model = reference::robot::flight_model(cfg, base_dir).map_err(|e| RuntimeError::Config(e.to_string()))?;
    let mut io = FlightBus::open(cfg)?;
    let mut link = Link::default();
    let first = first_frame(cfg, &mut io, &mut link)?;
    tracing::info!(instance = %cfg.mission.instance, mode = ?cfg.runtime.mode, controller = %cfg.mission.controller, "first sensor frame; mission starts");
    // The loop's HDR histograms time the law's step (`loop.law_us`, also
    // the report's `control_step_us`) and the whole cycle
    // (`loop.compute_us`): bounded memory in a mission of any length.
    let mut app =
        FlightApp::new(cfg, model, link, first, false).map_err(|e| RuntimeError::Config(format!("estimator: {e}")))?;
    let mut stats = LoopCounters::default();
    app.start(&mut io.ports)?;
    // Held until the report is written: the wake-ups of both modes pay a
    // deep idle state's exit without it.
    let rt = runtime::realtime::hold(&cfg.flight.realtime, Scope::of(cfg.runtime.mode));
    let ending = match cfg.runtime.mode {
        TimingMode::Lockstep => crate::lockstep::fly(cfg, &mut io, &mut app, &mut stats, first)?,
        TimingMode::Realtime => crate::realtime::fly(cfg, &mut io, &mut app, &mut stats, first)?,
    };
    let mut l = stats.snapshot();
    l.safe_entries = app.counters().safe_entries;
    let mut report = app.finish(cfg, ending.last, &mut io.ports, l, timing)?;
    if timing {
        report.control_step_us = Some(StepTimes { p50: l.law_us.p50, p99: l.law_us.p99, max: l.law_us.max });
    }
    report.r#loop = Some(l);
    report.aborted = ending.aborted;
    report.realtime_setup = Some(rt.in_effect.clone());
    Ok(report)
}

/// The plant's first valid frame.
fn first_frame(cfg: &LaunchConfig, io: &mut FlightBus, link: &mut Link) -> Result<SensorFrame, RuntimeError> {
    let start_wait = Instant::now();
    loop {
        if let Some(f) = link.take(io.sensors.pending()?) {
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
