//! Realtime: absolute deadlines on a timerfd, one cycle every period. A
//! cycle that finishes after its period's end and every period the loop
//! slept through count as deadline misses (the latter also as skipped
//! cycles). With `runtime.frame_lead_us` > 0 the period's phase is locked
//! to the sensor frames and the cycle runs on its frame's arrival.

use crate::ports::FlightBus;
use crate::run::Ending;
use flight::app::{FlightApp, Outcome};
use msgs::config::LaunchConfig;
use msgs::messages::SensorFrame;
use msgs::timing::CyclePhase;
use runtime::bus::wait_until;
use runtime::clock::mono_ns;
use runtime::clock::{PhaseLock, Tick, Ticker};
use runtime::stats::CycleTimes;
use runtime::{LoopCounters, RuntimeError};

/// A frame stamp on this host's clock, now (see `runtime::clock::stamp_on_this_clock`).
fn on_this_clock(stamp_ns: u64) -> Option<u64> {
    runtime::clock::stamp_on_this_clock(stamp_ns, mono_ns())
}

/// The loop's clock: the ticker and, phase-locked, the lock on the frames.
///
/// Phase-locked (`frame_lead_us` > 0): each period starts `lead` before
/// its frame is expected and the cycle runs on the frame's arrival,
/// waiting at most half a period (then flying on the held frame, well
/// before the deadline); the lock follows the frames' stamps. The first
/// period: `lead` before the next frame after the first one.
struct Clock {
    ticker: Ticker,
    lock: PhaseLock,
    period_ns: u64,
    lead_ns: u64,
}

impl Clock {
    fn new(cfg: &LaunchConfig, first: &SensorFrame) -> std::io::Result<Self> {
        let period_ns = (cfg.control_period() * 1e9).round() as u64;
        let lead_ns = cfg.runtime.frame_lead_us as u64 * 1_000;
        let ticker = match on_this_clock(first.header.sender_mono_ns) {
            Some(at) if lead_ns > 0 => {
                let next = at + period_ns * ((mono_ns() - at) / period_ns + 1);
                Ticker::starting_at(next - lead_ns, period_ns)?
            }
            _ => Ticker::new(period_ns)?,
        };
        let ticker = ticker.with_spin(cfg.runtime.realtime_spin_us as u64 * 1_000)?;
        Ok(Self { ticker, lock: PhaseLock::new(period_ns, lead_ns), period_ns, lead_ns })
    }

    /// Whether `f` is this period's frame (see `PhaseLock::is_this_periods`).
    fn is_this_periods(&self, tick: &Tick, f: &Option<SensorFrame>) -> bool {
        f.is_some_and(|f| {
            on_this_clock(f.header.sender_mono_ns).is_none_or(|at| self.lock.is_this_periods(tick.planned_ns, at))
        })
    }

    /// The newest frame, waiting up to half a period for this period's
    /// when what is pending is an earlier period's.
    fn frame(
        &self,
        tick: &Tick,
        io: &mut FlightBus,
        app: &mut FlightApp,
        mut newest: Option<SensorFrame>,
    ) -> Result<Option<SensorFrame>, RuntimeError> {
        if self.lead_ns == 0 || self.is_this_periods(tick, &newest) {
            return Ok(newest);
        }
        let until = tick.planned_ns + self.period_ns / 2;
        while mono_ns() < until {
            wait_until(&io.sensors.ready, until)?;
            if let Some(f) = app.link.take(io.sensors.pending()?) {
                newest = Some(f);
                if self.is_this_periods(tick, &newest) {
                    break;
                }
            }
        }
        Ok(newest)
    }

    /// Follow the frames' phase (a stamp on another host's clock: its
    /// arrival `start_ns` instead).
    fn follow(&mut self, tick: &Tick, frame: Option<SensorFrame>, start_ns: u64, k: u64) -> std::io::Result<()> {
        let (true, Some(f)) = (self.lead_ns > 0, frame) else { return Ok(()) };
        let at = on_this_clock(f.header.sender_mono_ns).unwrap_or(start_ns);
        if let Some(d) = self.lock.observe(tick.planned_ns, at) {
            self.ticker.shift(d)?;
            tracing::info!(
                shift_us = d / 1_000,
                shifts = self.lock.shifts,
                cycle = k,
                "control period moved onto the sensor frames' phase"
            );
        }
        Ok(())
    }
}

/// Fly the mission's periods from the `first` frame (after a warm start,
/// the first one it had not flown on). `joining`: a process started again
/// joins the mission in progress — its period count follows that frame's
/// time; the mission's first process flies all its periods from its start.
pub fn fly(
    cfg: &LaunchConfig,
    io: &mut FlightBus,
    app: &mut FlightApp,
    stats: &mut LoopCounters,
    first: Option<SensorFrame>,
    joining: bool,
) -> Result<Ending, RuntimeError> {
    let first = match first {
        Some(f) => f,
        None => match fresh_frame(io, app)? {
            Some(f) => f,
            None => return Ok(Ending { last: None, aborted: Some("stopped by a signal".into()) }),
        },
    };
    let mut clock = Clock::new(cfg, &first).map_err(runtime::error::io("creating the period timer (timerfd)"))?;
    let cycles = FlightApp::mission_cycles(cfg);
    let mut k = if joining { (first.header.sim_time_s / cfg.control_period()).round() as u64 } else { 0 };
    let mut first = Some(first);
    let mut misses_logged = 0u64;
    while k < cycles {
        let tick = clock.ticker.wait().map_err(runtime::error::io("waiting on the period timer"))?;
        let woke = mono_ns();
        app.laps().begin();
        // Periods that passed without a cycle are missed (counted by
        // `stats.record`) and count towards the mission's length.
        k += tick.skipped();
        let pending = match first.take() {
            Some(f) => Some(f),
            None => app.link.take(io.sensors.pending()?),
        };
        app.laps().lap(CyclePhase::Receive);
        let newest = clock.frame(&tick, io, app, pending)?;
        // A wait for this period's frame is not execution.
        app.laps().resume();
        let start = mono_ns();
        let outcome = io.cycle(app, newest, stats)?;
        let at = FlightBus::cycle_id(app);
        let (done_ns, execution_ns) = (mono_ns(), app.laps().execution_ns());
        let times = CycleTimes { woke_ns: woke, start_ns: start, done_ns, execution_ns, at };
        stats.record(&tick, clock.period_ns, times, Some(app.frame().header.sender_mono_ns));
        stats.record_phases(app.laps(), at);
        stats.record_law(app.law_step_ns());
        clock
            .follow(&tick, newest, start, k)
            .map_err(runtime::error::io("shifting the period timer onto the frames"))?;
        log_misses(stats, &mut misses_logged, k);
        k += 1;
        match outcome {
            Outcome::Diverged => {
                tracing::warn!(cycle = k, "tracking diverged; mission ends");
                break;
            }
            Outcome::Aborted => return Ok(Ending { last: None, aborted: app.abort_cause() }),
            Outcome::Continue => {}
        }
        if io.bus.terminated() {
            return Ok(Ending { last: None, aborted: Some("stopped by a signal".into()) });
        }
    }
    Ok(Ending { last: None, aborted: None })
}

/// A warm-started application's first frame it had not flown on.
fn fresh_frame(io: &mut FlightBus, app: &mut FlightApp) -> Result<Option<SensorFrame>, RuntimeError> {
    loop {
        if let Some(f) = app.link.take_after_restart(io.sensors.pending()?) {
            return Ok(Some(f));
        }
        if io.bus.terminated() {
            return Ok(None);
        }
        runtime::bus::wait(&io.sensors.ready, std::time::Duration::from_millis(100))?;
    }
}

/// A warning at the 1st, 2nd, 4th, … deadline miss.
fn log_misses(stats: &LoopCounters, logged: &mut u64, k: u64) {
    if stats.deadline_misses > *logged && stats.deadline_misses.is_power_of_two() {
        tracing::warn!(
            deadline_misses = stats.deadline_misses,
            skipped_cycles = stats.skipped_cycles,
            cycle = k,
            "deadline misses"
        );
    }
    *logged = stats.deadline_misses;
}
