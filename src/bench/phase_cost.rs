//! What timing the cycle's phases costs (docs/design/timing.md): the
//! default mission flown in one process by two flight applications on the
//! same frames — one timing its phases into the loop's histograms as the
//! flight binary does, one not — each cycle of both timed, in alternating
//! order; and the laps and histograms alone, as many as a cycle takes.

use super::all::StepTime;
use flight::app::{FlightApp, LastCommand, Link, FLIGHT_PHASES};
use msgs::config::LaunchConfig;
use msgs::messages::LoopStats;
use msgs::timing::Worst;
use runtime::clock::mono_ns;
use runtime::laps::Laps;
use runtime::LoopCounters;
use serde::{Deserialize, Serialize};
use std::hint::black_box;
use std::path::Path;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PhaseTimingCost {
    /// Phases a cycle laps (the flight's: [`FLIGHT_PHASES`]).
    pub phases: usize,
    /// The application's cycle without and with its phases timed.
    pub untimed_cycle: StepTime,
    pub timed_cycle: StepTime,
    /// timed p50 − untimed p50 (µs; noise can make it negative).
    pub added_p50_us: f64,
    /// The timing alone, per cycle: the cycle's start, one lap a phase,
    /// the phases into their histograms (µs, mean over many cycles).
    pub direct_us: f64,
}

/// A flight application on `cfg`'s first frame, its phases timed or not.
fn app(cfg: &LaunchConfig, dir: &Path, first: msgs::SensorFrame, timed: bool) -> Result<FlightApp, String> {
    let model = reference::robot::flight_model(cfg, dir).map_err(|e| e.to_string())?;
    let mut link = Link::for_robot(model.layout.robot);
    let first = link.take(&[first]).ok_or("no valid first frame")?;
    let mut app = FlightApp::new(cfg, model, link, first, false).map_err(|e| e.to_string())?;
    if timed {
        app.time_phases();
    }
    Ok(app)
}

/// One cycle of `app` on `frame`, timed (µs); the timed one also records
/// its phases as the flight binary does.
fn cycle(
    app: &mut FlightApp,
    stats: Option<&mut LoopCounters>,
    frame: Option<msgs::SensorFrame>,
) -> (f64, LastCommand) {
    let mut ports = LastCommand::default();
    let t0 = mono_ns();
    app.laps().begin();
    let Ok(_) = app.cycle(frame, &mut ports, LoopStats::default);
    if let Some(s) = stats {
        let at = Worst { cycle: app.cycles_done(), time_s: app.frame().header.sim_time_s };
        s.record_compute(app.laps().execution_ns(), at);
        s.record_phases(app.laps(), at);
    }
    ((mono_ns() - t0) as f64 / 1e3, ports)
}

/// `cycles` cycles of `cfg`'s mission (flown again as needed).
pub fn cost(cfg: &LaunchConfig, dir: &Path, cycles: usize) -> Result<PhaseTimingCost, String> {
    let per_mission = FlightApp::mission_cycles(cfg) as usize;
    let (mut untimed, mut timed) = (Vec::with_capacity(cycles), Vec::with_capacity(cycles));
    let mut stats = LoopCounters::with_phases(FLIGHT_PHASES);
    while untimed.len() < cycles {
        let mut plant = plant::SimPlant::new(cfg, dir).map_err(|e| e.to_string())?;
        let first = plant.frame(&plant.zero());
        let (mut a, mut b) = (app(cfg, dir, first, false)?, app(cfg, dir, first, true)?);
        let (mut fa, mut fb) = (Some(*a.frame()), Some(*b.frame()));
        for k in 0..per_mission.min(cycles - untimed.len()) {
            // Alternate which goes first: neither always finds the other's caches.
            let ((ta, pa), (tb, pb)) = if k % 2 == 0 {
                let x = cycle(&mut a, None, fa.take());
                (x, cycle(&mut b, Some(&mut stats), fb.take()))
            } else {
                let y = cycle(&mut b, Some(&mut stats), fb.take());
                (cycle(&mut a, None, fa.take()), y)
            };
            untimed.push(ta);
            timed.push(tb);
            let (ca, cb) = (pa.0.ok_or("no command")?, pb.0.ok_or("no command")?);
            if ca.command != cb.command {
                return Err(format!("cycle {k}: timing the phases changed the command"));
            }
            let u = plant.admit(&ca);
            let applied = plant.advance_period(&u).map_err(|e| e.to_string())?;
            let f = plant.frame(&applied);
            (fa, fb) = (a.link.take(&[f]), b.link.take(&[f]));
        }
    }
    let (untimed_cycle, timed_cycle) = (StepTime::of(untimed), StepTime::of(timed));
    Ok(PhaseTimingCost {
        phases: FLIGHT_PHASES.len(),
        added_p50_us: timed_cycle.p50_us - untimed_cycle.p50_us,
        untimed_cycle,
        timed_cycle,
        direct_us: direct(cycles.max(10_000)),
    })
}

/// The timing alone: `n` cycles of a start, a lap per flight phase and
/// the phases recorded (µs per cycle).
fn direct(n: usize) -> f64 {
    let mut laps = Laps::new(true);
    let mut stats = LoopCounters::with_phases(FLIGHT_PHASES);
    let t0 = mono_ns();
    for k in 0..n as u64 {
        laps.begin();
        for &p in FLIGHT_PHASES {
            laps.lap(p);
        }
        stats.record_phases(black_box(&laps), Worst { cycle: k, time_s: 0.0 });
    }
    (mono_ns() - t0) as f64 / 1e3 / n as f64
}
