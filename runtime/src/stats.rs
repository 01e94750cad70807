//! Rate-group loop accounting: deadline misses, skipped cycles, and
//! wake-up latency, compute time and sensor age in HDR histograms.

use crate::clock::Tick;
use hdrhistogram::Histogram;
use msgs::messages::{LoopStats, Percentiles};

pub struct LoopCounters {
    pub cycles: u64,
    /// Periods whose deadline passed without their cycle completing.
    pub deadline_misses: u64,
    /// Of those, the periods slept through (no cycle ran for them).
    pub skipped_cycles: u64,
    wakeup: Histogram<u64>,
    frame_wait: Histogram<u64>,
    compute: Histogram<u64>,
    law: Histogram<u64>,
    sensor_age: Histogram<u64>,
    sensor_to_command: Histogram<u64>,
}

/// When one realtime cycle woke, started its work (after waiting for its
/// frame, if it waits) and finished (its command sent), CLOCK_MONOTONIC ns.
#[derive(Clone, Copy, Debug)]
pub struct CycleTimes {
    pub woke_ns: u64,
    pub start_ns: u64,
    pub done_ns: u64,
}

fn hist() -> Histogram<u64> {
    // 1 ns .. 100 s at 3 significant digits; allocated once, before the loop.
    Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("static histogram bounds are valid")
}

fn pct(h: &Histogram<u64>) -> Percentiles {
    if h.is_empty() {
        return Percentiles::default();
    }
    let us = |ns: u64| ns as f64 / 1e3;
    Percentiles {
        p50: us(h.value_at_quantile(0.5)),
        p99: us(h.value_at_quantile(0.99)),
        p999: us(h.value_at_quantile(0.999)),
        max: us(h.max()),
        samples: h.len(),
    }
}

impl Default for LoopCounters {
    fn default() -> Self {
        Self {
            cycles: 0,
            deadline_misses: 0,
            skipped_cycles: 0,
            wakeup: hist(),
            frame_wait: hist(),
            compute: hist(),
            law: hist(),
            sensor_age: hist(),
            sensor_to_command: hist(),
        }
    }
}

impl LoopCounters {
    /// One cycle started by `tick` (times in ns; `period_ns` = the tick's).
    /// Every period whose deadline passed without its cycle completing is a
    /// miss: the periods the loop slept through (also counted as skipped,
    /// F Prime's rate-group cycle slips) and this cycle if it finished after
    /// its period's end. Wake-up latency runs from the earliest unserved
    /// period start. `frame_stamp_ns`: the stamp of the frame the cycle
    /// flew on (its age at the start, and to the command at the end).
    pub fn record(&mut self, tick: &Tick, period_ns: u64, t: CycleTimes, frame_stamp_ns: Option<u64>) {
        self.cycles += 1;
        self.skipped_cycles += tick.skipped();
        self.deadline_misses += tick.skipped();
        if t.done_ns > tick.planned_ns + period_ns {
            self.deadline_misses += 1;
        }
        let _ = self.wakeup.record(t.woke_ns.saturating_sub(tick.earliest_ns).max(1));
        let _ = self.frame_wait.record(t.start_ns.saturating_sub(t.woke_ns).max(1));
        let _ = self.compute.record(t.done_ns.saturating_sub(t.start_ns).max(1));
        if let Some(at) = frame_stamp_ns {
            let _ = self.sensor_age.record(t.start_ns.saturating_sub(at).max(1));
            let _ = self.sensor_to_command.record(t.done_ns.saturating_sub(at).max(1));
        }
    }

    /// Compute time only (lockstep: no deadlines).
    pub fn record_compute(&mut self, ns: u64) {
        self.cycles += 1;
        let _ = self.compute.record(ns.max(1));
    }

    /// The control law's step within this cycle's compute (ns; None: no
    /// step ran this cycle, nothing is recorded).
    pub fn record_law(&mut self, ns: Option<u64>) {
        if let Some(ns) = ns {
            let _ = self.law.record(ns.max(1));
        }
    }

    pub fn snapshot(&self) -> LoopStats {
        LoopStats {
            cycles: self.cycles,
            deadline_misses: self.deadline_misses,
            skipped_cycles: self.skipped_cycles,
            wakeup_us: pct(&self.wakeup),
            frame_wait_us: pct(&self.frame_wait),
            compute_us: pct(&self.compute),
            law_us: pct(&self.law),
            sensor_age_us: pct(&self.sensor_age),
            sensor_to_command_us: pct(&self.sensor_to_command),
            safe_entries: 0,
        }
    }
}

/// A latency distribution (recorded in ns, reported in µs), bounded memory.
pub struct Latency(Histogram<u64>);

impl Default for Latency {
    fn default() -> Self {
        Self(hist())
    }
}

impl Latency {
    pub fn record_ns(&mut self, ns: u64) {
        let _ = self.0.record(ns.max(1));
    }

    /// None before the first sample.
    pub fn percentiles(&self) -> Option<Percentiles> {
        (!self.0.is_empty()).then(|| pct(&self.0))
    }
}

/// The latency from a numbered message (a sensor frame) to the message
/// that answers it (a command naming its sequence): the send times of the
/// last [`AnswerLatency::RING`] frames, by sequence. Frame 0 is left out
/// (it waits for the other side to start); answers to frames too old to
/// be kept are not counted.
pub struct AnswerLatency {
    sent: [(u64, u64); Self::RING],
    latency: Latency,
}

impl Default for AnswerLatency {
    fn default() -> Self {
        Self { sent: [(u64::MAX, 0); Self::RING], latency: Latency::default() }
    }
}

impl AnswerLatency {
    pub const RING: usize = 256;

    /// Frame `sequence` went out (or came in) at `at_ns`.
    pub fn sent(&mut self, sequence: u64, at_ns: u64) {
        self.sent[sequence as usize % Self::RING] = (sequence, at_ns);
    }

    /// The answer to frame `sequence` at `now_ns`.
    pub fn answered(&mut self, sequence: u64, now_ns: u64) {
        let (s, at) = self.sent[sequence as usize % Self::RING];
        if s == sequence && s > 0 {
            self.latency.record_ns(now_ns.saturating_sub(at));
        }
    }

    pub fn percentiles(&self) -> Option<Percentiles> {
        self.latency.percentiles()
    }
}

/// `values` (quantiles of `p`) joined by "/" with `digits` decimals, or
/// "—" when `p` measured nothing.
pub fn quantiles_text(p: &Percentiles, values: &[f64], digits: usize) -> String {
    if !p.measured() {
        return "—".into();
    }
    values.iter().map(|v| format!("{v:.digits$}")).collect::<Vec<_>>().join("/")
}

/// One line of loop figures for the terminal ("—" where nothing was
/// measured: a lockstep loop has no wake-up, for one).
pub fn loop_line(l: &LoopStats) -> String {
    let (w, c, a, s) = (&l.wakeup_us, &l.compute_us, &l.sensor_age_us, &l.sensor_to_command_us);
    format!(
        "loop: {} cycles, {} deadline misses ({} of them skipped periods); wake-up p50/p99/p99.9/max {} µs; compute p50/p99 {} µs; sensor age p50/p99 {} µs; sensor→command p50/p99/max {} µs",
        l.cycles,
        l.deadline_misses,
        l.skipped_cycles,
        quantiles_text(w, &[w.p50, w.p99, w.p999, w.max], 0),
        quantiles_text(c, &[c.p50, c.p99], 1),
        quantiles_text(a, &[a.p50, a.p99], 0),
        quantiles_text(s, &[s.p50, s.p99, s.max], 0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_are_timed_from_their_frame_and_old_or_first_frames_are_not() {
        let mut a = AnswerLatency::default();
        a.sent(0, 0);
        a.answered(0, 5_000); // frame 0: left out
        assert!(a.percentiles().is_none());
        a.sent(1, 1_000_000);
        a.answered(1, 1_250_000);
        a.sent(1 + AnswerLatency::RING as u64, 9_000_000);
        a.answered(1, 9_500_000); // overwritten: too old to count
        let p = a.percentiles().unwrap();
        assert!((p.max - 250.0).abs() < 1.0, "{p:?}");
    }

    const T: u64 = 1_000_000;

    fn times(woke_ns: u64, done_ns: u64) -> CycleTimes {
        CycleTimes { woke_ns, start_ns: woke_ns, done_ns }
    }

    /// A cycle that waits for its frame: the wait is not compute, the age
    /// runs from the frame's stamp to the start, to the command at the end.
    #[test]
    fn the_frame_wait_is_apart_from_compute_and_ages_run_from_the_stamp() {
        let mut c = LoopCounters::default();
        let tick = Tick { planned_ns: 10 * T, earliest_ns: 10 * T, periods: 1 };
        let t = CycleTimes { woke_ns: 10 * T + 10_000, start_ns: 10 * T + 310_000, done_ns: 10 * T + 360_000 };
        c.record(&tick, T, t, Some(10 * T + 290_000));
        let s = c.snapshot();
        let near = |a: f64, b: f64| (a - b).abs() < 0.5;
        assert!(near(s.frame_wait_us.max, 300.0) && near(s.compute_us.max, 50.0), "{s:?}");
        assert!(near(s.sensor_age_us.max, 20.0) && near(s.sensor_to_command_us.max, 70.0), "{s:?}");
    }

    #[test]
    fn an_on_time_cycle_is_no_miss_and_a_late_finish_is_one() {
        let mut c = LoopCounters::default();
        let tick = Tick { planned_ns: 10 * T, earliest_ns: 10 * T, periods: 1 };
        c.record(&tick, T, times(10 * T + 5_000, 10 * T + 50_000), None);
        assert_eq!((c.cycles, c.deadline_misses, c.skipped_cycles), (1, 0, 0));
        c.record(
            &Tick { planned_ns: 11 * T, earliest_ns: 11 * T, periods: 1 },
            T,
            times(11 * T + 5_000, 12 * T + 1),
            None,
        );
        assert_eq!((c.cycles, c.deadline_misses, c.skipped_cycles), (2, 1, 0));
    }

    #[test]
    fn latency_percentiles_are_in_microseconds() {
        let mut l = Latency::default();
        assert!(l.percentiles().is_none());
        for ns in [1_000, 2_000, 3_000, 1_000_000] {
            l.record_ns(ns);
        }
        let p = l.percentiles().unwrap();
        assert!((p.p50 - 2.0).abs() < 0.01 && (p.max - 1000.0).abs() < 1.0, "{p:?}");
    }

    /// Three periods slept through: three misses (skipped) even though the
    /// cycle that finally ran finished within its own period, and its
    /// wake-up latency runs from the first of them.
    #[test]
    fn periods_slept_through_are_misses_and_lateness_is_not_hidden() {
        let mut c = LoopCounters::default();
        let tick = Tick { planned_ns: 13 * T, earliest_ns: 10 * T, periods: 4 };
        c.record(&tick, T, times(13 * T + 20_000, 13 * T + 60_000), None);
        assert_eq!((c.cycles, c.deadline_misses, c.skipped_cycles), (1, 3, 3));
        let s = c.snapshot();
        assert!((s.wakeup_us.max - 3_020.0).abs() < 5.0, "{:?}", s.wakeup_us);
    }
}
