//! Fault injection for the warm-restart and timing tests:
//! `SFFR_FLIGHT_FAULT=KIND@T` acts at the first cycle whose frame is at
//! mission time ≥ T s, after that cycle's inputs are journaled — `kill`
//! dies by SIGKILL to itself, `panic` by a panic (which aborts the
//! process: SIGABRT, as a SIGSEGV would end it), `stall:PHASE:MS` makes
//! the next run of that cycle phase (`estimator`, `law`, …) take MS ms
//! longer (an overrun its timing must name).
//! Once per mission: a process restored past T does not fire again;
//! `KIND@T+every` fires in every process (a restart storm). Unset, nothing
//! happens (one comparison a cycle).

use msgs::timing::CyclePhase;
use runtime::laps::Laps;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Kill,
    Panic,
    Stall(CyclePhase, f64),
}

/// `stall:PHASE:MS`.
fn stall(kind: &str) -> Option<Kind> {
    let (phase, ms) = kind.strip_prefix("stall:")?.split_once(':')?;
    let phase = CyclePhase::from_name(phase)?;
    let ms: f64 = ms.parse().ok().filter(|ms: &f64| ms.is_finite() && *ms > 0.0)?;
    Some(Kind::Stall(phase, ms))
}

#[derive(Clone, Copy, Debug)]
pub struct Fault {
    what: Option<(Kind, f64)>,
    /// Fires at the next cycle at or past T.
    armed: bool,
}

/// `KIND@T` or `KIND@T+every`; None (with a warning) for anything else.
fn parse(s: &str) -> Option<(Kind, f64, bool)> {
    let (spec, every) = match s.strip_suffix("+every") {
        Some(x) => (x, true),
        None => (s, false),
    };
    let (kind, t) = spec.split_once('@')?;
    let kind = match kind {
        "kill" => Kind::Kill,
        "panic" => Kind::Panic,
        other => stall(other)?,
    };
    let t: f64 = t.parse().ok().filter(|t: &f64| t.is_finite())?;
    Some((kind, t, every))
}

impl Fault {
    pub fn from_env() -> Self {
        let Ok(s) = std::env::var("SFFR_FLIGHT_FAULT") else { return Self { what: None, armed: false } };
        match parse(&s) {
            Some((kind, t, every)) => {
                tracing::warn!(fault = %s, "fault injection armed (SFFR_FLIGHT_FAULT)");
                Self { what: Some((kind, t)), armed: every }
            }
            None => {
                tracing::warn!(
                    fault = %s,
                    "SFFR_FLIGHT_FAULT not understood (kill@T, panic@T, stall:PHASE:MS@T, …+every); ignored"
                );
                Self { what: None, armed: false }
            }
        }
    }

    /// The cycle on a frame at `t_s` is about to run (its phases on `laps`).
    pub fn before_cycle(&mut self, t_s: f64, laps: &mut Laps) {
        let Some((kind, at)) = self.what else { return };
        if t_s < at {
            self.armed = true;
            return;
        }
        if !self.armed {
            return;
        }
        tracing::error!(sim_time_s = t_s, ?kind, "injected fault fires");
        match kind {
            // SAFETY: kill(2) on this process.
            Kind::Kill => unsafe {
                libc::kill(libc::getpid(), libc::SIGKILL);
            },
            Kind::Panic => panic!("injected fault at t = {t_s} s (SFFR_FLIGHT_FAULT)"),
            Kind::Stall(phase, ms) => {
                self.armed = false;
                laps.stall_once(phase, (ms * 1e6) as u64);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_nonsense_does_not() {
        assert_eq!(parse("kill@20"), Some((Kind::Kill, 20.0, false)));
        assert_eq!(parse("panic@45.5+every"), Some((Kind::Panic, 45.5, true)));
        assert_eq!(parse("kill@"), None);
        assert_eq!(parse("boom@3"), None);
        assert_eq!(parse("kill@nan"), None);
        assert_eq!(parse("stall:estimator:5@2"), Some((Kind::Stall(CyclePhase::Estimator, 5.0), 2.0, false)));
        assert_eq!(parse("stall:warp:5@2"), None);
        assert_eq!(parse("stall:law:-1@2"), None);
    }
}
