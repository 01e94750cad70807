//! Lockstep: one cycle per sensor frame; the plant steps while the flight
//! waits for the frame that answers its command.

use crate::ports::FlightBus;
use crate::run::Ending;
use flight::app::{FlightApp, Outcome};
use msgs::config::LaunchConfig;
use msgs::messages::SensorFrame;
use runtime::bus::spin_then_wait;
use runtime::{LoopCounters, RuntimeError};
use std::time::{Duration, Instant};

/// How long a lockstep flight waits for the frame that answers a command.
const ANSWER_TIMEOUT: Duration = Duration::from_secs(10);

/// Fly the mission's cycles from the `first` frame. A warm-started
/// application sends its last command again first (the plant takes it
/// only if it never had it) and, when it had flown on the plant's newest
/// frame (`first` None), waits for the answer.
pub fn fly(
    cfg: &LaunchConfig,
    io: &mut FlightBus,
    app: &mut FlightApp,
    stats: &mut LoopCounters,
    first: Option<SensorFrame>,
) -> Result<Ending, RuntimeError> {
    let spin = Duration::from_micros(cfg.runtime.lockstep_spin_us as u64);
    let cycles = FlightApp::mission_cycles(cfg);
    // A cold start mid-mission (a refused checkpoint) flies the rest of it.
    let k0 = app.cycles_done().max((app.frame().header.sim_time_s / cfg.control_period()).round() as u64);
    if app.cycles_done() > 0 {
        app.resend_last_command(&mut io.ports)?;
    }
    let mut newest = match first {
        Some(f) => Some(f),
        None if k0 >= cycles => None,
        None => match next_frame(io, app, spin)? {
            Ok(f) => Some(f),
            Err(why) => return Ok(Ending { last: None, aborted: Some(why) }),
        },
    };
    let mut aborted = None;
    for k in k0..cycles {
        app.laps().begin();
        let outcome = io.cycle(app, newest.take(), stats)?;
        let at = FlightBus::cycle_id(app);
        stats.record_compute(app.laps().execution_ns(), at);
        stats.record_phases(app.laps(), at);
        stats.record_law(app.law_step_ns());
        match outcome {
            Outcome::Diverged => {
                tracing::warn!(cycle = k, "tracking diverged; mission ends");
                return Ok(Ending { last: None, aborted });
            }
            // The SAFE command of this cycle is answered, then the loop ends.
            Outcome::Aborted => aborted = app.abort_cause(),
            Outcome::Continue => {}
        }
        let answer = next_frame(io, app, spin)?;
        if let Err(why) = &answer {
            fail_safe(io, app, stats, k, why)?;
        }
        match (answer, aborted.is_some()) {
            (Ok(f), false) => newest = Some(f),
            (Ok(f), true) => return Ok(Ending { last: Some(f), aborted }),
            (Err(why), _) => return Ok(Ending { last: None, aborted: Some(why) }),
        }
    }
    Ok(Ending { last: newest, aborted })
}

/// The plant's answer: any newer valid frame (a jump of the sequence
/// numbers is counted as lost frames by the link, never waited for), or
/// why none came (the mission ends).
fn next_frame(
    io: &mut FlightBus,
    app: &mut FlightApp,
    spin: Duration,
) -> Result<Result<SensorFrame, String>, RuntimeError> {
    let want = app.frame().header.sequence + 1;
    let asked = Instant::now();
    loop {
        if let Some(f) = app.link.take(io.sensors.pending()?) {
            return Ok(Ok(f));
        }
        if io.bus.terminated() {
            return Ok(Err("stopped by a signal".into()));
        }
        if asked.elapsed() > ANSWER_TIMEOUT {
            return Ok(Err(format!("the plant sent no frame {want} within {} s", ANSWER_TIMEOUT.as_secs())));
        }
        spin_then_wait(&io.sensors.sub, &io.sensors.ready, spin, Duration::from_millis(50))?;
    }
}

/// Fail safe before ending: the cycles without a frame put the vehicle in
/// SAFE (zero command, SAFE_ENTERED event), as the realtime loop's stale
/// limit does.
fn fail_safe(
    io: &mut FlightBus,
    app: &mut FlightApp,
    stats: &LoopCounters,
    k: u64,
    why: &str,
) -> Result<(), RuntimeError> {
    if !app.is_safe() {
        tracing::error!(cycle = k, cause = %why, "no answer from the plant; SAFE, then END");
    }
    while !app.is_safe() {
        app.cycle(None, &mut io.ports, || stats.snapshot())?;
    }
    Ok(())
}
