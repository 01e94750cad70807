//! A cycle's phases timed back to back: each [`Laps::lap`] closes the
//! phase that just ran, so the phases of a cycle add up to its execution
//! time (time between cycles, or a wait inside one, is left out by
//! [`Laps::resume`]). Fixed arrays: nothing is allocated per cycle. Off,
//! every call is one branch.
//!
//! The clock is the CPU's time-stamp counter through `quanta` (a read
//! costs ~12 ns here against ~30 ns for `clock_gettime`), calibrated to
//! CLOCK_MONOTONIC once per process; where the counter is not reliable
//! quanta reads CLOCK_MONOTONIC instead. Only durations come from it: the
//! loop's deadlines stay on CLOCK_MONOTONIC ([`crate::clock::mono_ns`]).

use crate::clock::mono_ns;
use msgs::timing::{CyclePhase, PHASES};

#[derive(Clone, Debug)]
pub struct Laps {
    /// None: off.
    clock: Option<quanta::Clock>,
    /// The end of the last lap (or the start of the cycle), raw counts.
    last: u64,
    /// This cycle's time per phase, by code (raw counts).
    counts: [u64; PHASES],
    /// Bit `code` set: the phase ran this cycle.
    ran: u32,
    /// A fault injected: the next lap of this phase runs this much longer (ns).
    stall: Option<(CyclePhase, u64)>,
}

impl Laps {
    /// Timing on (`on`: the clock calibrated now, the first time in a
    /// process) or off.
    pub fn new(on: bool) -> Self {
        let clock = on.then(quanta::Clock::new);
        Self { clock, last: 0, counts: [0; PHASES], ran: 0, stall: None }
    }

    pub fn off() -> Self {
        Self::new(false)
    }

    pub fn is_on(&self) -> bool {
        self.clock.is_some()
    }

    /// A cycle begins now: the last cycle's laps are cleared.
    pub fn begin(&mut self) {
        if let Some(c) = &self.clock {
            (self.counts, self.ran, self.last) = ([0; PHASES], 0, c.raw());
        }
    }

    /// The time since the last lap belongs to no phase (a wait): the
    /// next phase starts now.
    pub fn resume(&mut self) {
        if let Some(c) = &self.clock {
            self.last = c.raw();
        }
    }

    /// `phase` ran from the last lap until now.
    #[inline]
    pub fn lap(&mut self, phase: CyclePhase) {
        let Some(c) = &self.clock else { return };
        if let Some((p, ns)) = self.stall {
            if p == phase {
                self.stall = None;
                spin_for(ns);
            }
        }
        let now = c.raw();
        let i = phase.code() as usize;
        self.counts[i] += now.saturating_sub(self.last);
        self.ran |= 1 << i;
        self.last = now;
    }

    fn ns(&self, counts: u64) -> u64 {
        self.clock.as_ref().map_or(0, |c| c.delta_as_nanos(0, counts))
    }

    /// The cycle's execution time so far: the sum of its phases (ns).
    pub fn execution_ns(&self) -> u64 {
        self.ns(self.counts.iter().sum())
    }

    /// Each phase this cycle ran (its code) and its time in the clock's
    /// raw counts, in code order: what the loop's histograms keep, scaled
    /// to ns only when read ([`Laps::clock`]), so a cycle pays no scaling.
    #[inline]
    pub fn raw_phases(&self) -> impl Iterator<Item = (usize, u64)> + '_ {
        let mut bits = self.ran;
        std::iter::from_fn(move || {
            let i = bits.trailing_zeros() as usize;
            (bits != 0).then(|| {
                bits &= bits - 1;
                (i, self.counts[i])
            })
        })
    }

    /// The clock the raw counts are in (None: off).
    pub fn clock(&self) -> Option<&quanta::Clock> {
        self.clock.as_ref()
    }

    /// Each phase this cycle ran and its time (ns), in code order.
    pub fn phases(&self) -> impl Iterator<Item = (CyclePhase, u64)> + '_ {
        // Codes index CyclePhase::ALL (msgs' test `codes_index_the_phase_tables`).
        self.raw_phases().map(|(code, raw)| (CyclePhase::ALL[code], self.ns(raw)))
    }

    /// Fault injection: the next lap of `phase` takes `ns` longer (a
    /// busy wait, as an overrunning computation would take).
    pub fn stall_once(&mut self, phase: CyclePhase, ns: u64) {
        self.stall = Some((phase, ns));
    }
}

fn spin_for(ns: u64) {
    let until = mono_ns() + ns;
    while mono_ns() < until {
        std::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against CLOCK_MONOTONIC around the cycle: the phases' sum is the
    /// cycle's time less its wait, within the clocks' resolution.
    #[test]
    fn phases_add_up_to_the_execution_and_a_wait_is_left_out() {
        let mut l = Laps::new(true);
        let t0 = mono_ns();
        l.begin();
        l.lap(CyclePhase::Receive);
        let w0 = mono_ns();
        std::thread::sleep(std::time::Duration::from_millis(3)); // a frame wait
        let w1 = mono_ns();
        l.resume();
        l.stall_once(CyclePhase::Estimator, 2_000_000);
        l.lap(CyclePhase::Estimator);
        l.lap(CyclePhase::Command);
        l.lap(CyclePhase::Command);
        let t1 = mono_ns();
        let p: Vec<_> = l.phases().collect();
        assert_eq!(
            p.iter().map(|x| x.0).collect::<Vec<_>>(),
            [CyclePhase::Receive, CyclePhase::Estimator, CyclePhase::Command]
        );
        assert!(l.execution_ns().abs_diff(p.iter().map(|x| x.1).sum()) <= 3, "{p:?}");
        let outside = (t1 - t0) - (w1 - w0);
        assert!(l.execution_ns() <= outside + 1_000, "{} vs {outside}", l.execution_ns());
        assert!(l.execution_ns() + 50_000 >= outside, "{} vs {outside}", l.execution_ns());
        assert!(p[1].1 >= 2_000_000, "the stall is the estimator's: {p:?}");
        l.lap(CyclePhase::Estimator);
        assert!(l.phases().nth(1).unwrap().1 < 2_000_000 + 1_000_000, "a stall fires once");
    }

    #[test]
    fn off_it_times_nothing() {
        let mut l = Laps::off();
        l.begin();
        l.stall_once(CyclePhase::Law, 50_000_000);
        l.lap(CyclePhase::Law);
        l.resume();
        assert_eq!((l.phases().count(), l.execution_ns()), (0, 0));
    }
}
