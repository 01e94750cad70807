//! Rate-group loop accounting: deadline misses, skipped cycles; release
//! jitter (wake-up latency), execution, response time, each phase of the
//! cycle and sensor age in HDR histograms, each timed quantity with its
//! high-water mark's cycle (docs/design/timing.md).

use crate::clock::Tick;
use crate::laps::Laps;
use hdrhistogram::Histogram;
use msgs::messages::{LoopStats, Percentiles};
use msgs::timing::{BlockMaxima, CyclePhase, PhaseTiming, Worst, PHASES, PHASES_MAX};

pub struct LoopCounters {
    pub cycles: u64,
    /// Periods whose deadline passed without their cycle completing.
    pub deadline_misses: u64,
    /// Of those, the periods slept through (no cycle ran for them).
    pub skipped_cycles: u64,
    wakeup: Timed,
    frame_wait: Histogram<u64>,
    compute: Timed,
    response: Timed,
    law: Histogram<u64>,
    sensor_age: Histogram<u64>,
    sensor_to_command: Histogram<u64>,
    /// Per phase code, its timing if the loop times it (allocated at
    /// start, [`LoopCounters::with_phases`]).
    phases: [Option<Timed>; PHASES],
    /// The phases' histograms are in this clock's raw counts (the laps'
    /// clock, taken at the first cycle recorded).
    phase_clock: Option<quanta::Clock>,
    blocks: Option<Blocks>,
}

/// The response time's maximum per block of periods, into a series
/// reserved at start ([`LoopCounters::keep_block_maxima`]): no allocation
/// per cycle, blocks past the capacity counted and dropped.
struct Blocks {
    periods: u64,
    in_block: u64,
    max_ns: u64,
    out: BlockMaxima,
}

impl Blocks {
    /// A cycle that served `periods` periods (slept-through ones included)
    /// with response time `ns`.
    fn record(&mut self, periods: u64, ns: u64) {
        self.in_block += periods.max(1);
        self.max_ns = self.max_ns.max(ns);
        if self.in_block < self.periods {
            return;
        }
        let m = &mut self.out.response_max_us;
        if m.len() < m.capacity() {
            m.push(self.max_ns as f32 / 1e3);
        } else {
            self.out.dropped += 1;
        }
        (self.in_block, self.max_ns) = (0, 0);
    }
}

/// When one realtime cycle woke, started its work (after waiting for its
/// frame, if it waits) and finished (its command sent), CLOCK_MONOTONIC ns;
/// how long it executed (its phases' sum: the frame wait left out), and
/// which cycle it was.
#[derive(Clone, Copy, Debug)]
pub struct CycleTimes {
    pub woke_ns: u64,
    pub start_ns: u64,
    pub done_ns: u64,
    pub execution_ns: u64,
    pub at: Worst,
}

impl CycleTimes {
    /// A cycle that did not wait for its frame: it executed from start to done.
    pub fn unwaited(woke_ns: u64, start_ns: u64, done_ns: u64, at: Worst) -> Self {
        Self { woke_ns, start_ns, done_ns, execution_ns: done_ns.saturating_sub(start_ns), at }
    }
}

fn hist() -> Histogram<u64> {
    // 1 ns .. 100 s at 2 significant digits (1 %), allocated once, before
    // the loop: 4 k counters, so the telemetry's quantiles of 20 of them
    // cost microseconds (3 digits: 28 k each, ~130 µs a telemetry cycle).
    Histogram::new_with_bounds(1, 100_000_000_000, 2).expect("static histogram bounds are valid")
}

/// As [`hist`], in a time-stamp counter's raw counts (to 10¹² counts: 100 s
/// at 10 GHz).
fn raw_hist() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 1_000_000_000_000, 2).expect("static histogram bounds are valid")
}

/// A timed quantity: its distribution and its high-water mark's cycle.
struct Timed {
    h: Histogram<u64>,
    worst_ns: u64,
    worst: Worst,
}

impl Timed {
    fn new(h: Histogram<u64>) -> Self {
        Self { h, worst_ns: 0, worst: Worst::default() }
    }

    fn record(&mut self, ns: u64, at: Worst) {
        let ns = ns.max(1);
        self.h.saturating_record(ns);
        if ns > self.worst_ns {
            (self.worst_ns, self.worst) = (ns, at);
        }
    }

    /// Its quantiles (to the histogram's 1 %) and its worst, exact.
    fn figures(&self) -> (Percentiles, Worst) {
        self.figures_scaled(|ns| ns)
    }

    /// As [`Timed::figures`] of a histogram kept in other units, `ns`
    /// scaling one to nanoseconds (monotone: the quantiles keep their order).
    fn figures_scaled(&self, ns: impl Fn(u64) -> u64) -> (Percentiles, Worst) {
        let mut p = pct_scaled(&self.h, &ns);
        if p.measured() {
            // A bucket's upper edge may lie past the exact worst: capped, in order.
            p.max = ns(self.worst_ns) as f64 / 1e3;
            (p.p50, p.p99, p.p999) = (p.p50.min(p.max), p.p99.min(p.max), p.p999.min(p.max));
        }
        (p, self.worst)
    }
}

fn pct(h: &Histogram<u64>) -> Percentiles {
    pct_scaled(h, |ns| ns)
}

fn pct_scaled(h: &Histogram<u64>, ns: impl Fn(u64) -> u64) -> Percentiles {
    if h.is_empty() {
        return Percentiles::default();
    }
    let us = |v: u64| ns(v) as f64 / 1e3;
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
            wakeup: Timed::new(hist()),
            frame_wait: hist(),
            compute: Timed::new(hist()),
            response: Timed::new(hist()),
            law: hist(),
            sensor_age: hist(),
            sensor_to_command: hist(),
            phases: std::array::from_fn(|_| None),
            phase_clock: None,
            blocks: None,
        }
    }
}

impl LoopCounters {
    /// Counters that also time `phases` (at most [`PHASES_MAX`]).
    pub fn with_phases(phases: &[CyclePhase]) -> Self {
        let mut c = Self::default();
        for p in phases.iter().take(PHASES_MAX) {
            c.phases[p.code() as usize] = Some(Timed::new(raw_hist()));
        }
        c
    }

    /// Also keep the response time's maximum over each block of
    /// `block_periods` periods of `period_s`, room for `capacity` blocks
    /// reserved now (the mission's length in blocks, say).
    pub fn keep_block_maxima(&mut self, block_periods: u64, period_s: f64, capacity: usize) {
        let out = BlockMaxima {
            block_periods: block_periods.max(1),
            period_s,
            response_max_us: Vec::with_capacity(capacity),
            dropped: 0,
        };
        self.blocks = Some(Blocks { periods: block_periods.max(1), in_block: 0, max_ns: 0, out });
    }

    /// The block maxima so far (None unless kept); the block in progress is left out.
    pub fn block_maxima(&self) -> Option<BlockMaxima> {
        self.blocks.as_ref().map(|b| b.out.clone())
    }

    /// One cycle started by `tick` (times in ns; `period_ns` = the tick's).
    /// Every period whose deadline passed without its cycle completing is a
    /// miss: the periods the loop slept through (also counted as skipped,
    /// F Prime's rate-group cycle slips) and this cycle if it finished after
    /// its period's end. Wake-up latency runs from the earliest unserved
    /// period start, and so does the response time (to `done`).
    /// `frame_stamp_ns`: the stamp of the frame the cycle flew on (its age
    /// at the start, and to the command at the end).
    pub fn record(&mut self, tick: &Tick, period_ns: u64, t: CycleTimes, frame_stamp_ns: Option<u64>) {
        self.cycles += 1;
        self.skipped_cycles += tick.skipped();
        self.deadline_misses += tick.skipped();
        if t.done_ns > tick.planned_ns + period_ns {
            self.deadline_misses += 1;
        }
        self.wakeup.record(t.woke_ns.saturating_sub(tick.earliest_ns), t.at);
        // All of woke → done that was not execution: the wait for the frame.
        let _ = self.frame_wait.record(t.done_ns.saturating_sub(t.woke_ns).saturating_sub(t.execution_ns).max(1));
        self.compute.record(t.execution_ns, t.at);
        let response_ns = t.done_ns.saturating_sub(tick.earliest_ns);
        self.response.record(response_ns, t.at);
        if let Some(b) = &mut self.blocks {
            b.record(tick.periods, response_ns);
        }
        if let Some(at) = frame_stamp_ns {
            let _ = self.sensor_age.record(t.start_ns.saturating_sub(at).max(1));
            let _ = self.sensor_to_command.record(t.done_ns.saturating_sub(at).max(1));
        }
    }

    /// Execution time only (lockstep: no deadlines).
    pub fn record_compute(&mut self, ns: u64, at: Worst) {
        self.cycles += 1;
        self.compute.record(ns, at);
    }

    /// The phases of the cycle at `at` (those this loop times).
    pub fn record_phases(&mut self, laps: &Laps, at: Worst) {
        if self.phase_clock.is_none() {
            self.phase_clock = laps.clock().cloned();
        }
        for (code, raw) in laps.raw_phases() {
            if let Some(t) = &mut self.phases[code] {
                t.record(raw, at);
            }
        }
    }

    /// The control law's step within this cycle's compute (ns; None: no
    /// step ran this cycle, nothing is recorded).
    pub fn record_law(&mut self, ns: Option<u64>) {
        if let Some(ns) = ns {
            let _ = self.law.record(ns.max(1));
        }
    }

    pub fn snapshot(&self) -> LoopStats {
        let (wakeup_us, wakeup_worst) = self.wakeup.figures();
        let (compute_us, compute_worst) = self.compute.figures();
        let (response_us, response_worst) = self.response.figures();
        LoopStats {
            cycles: self.cycles,
            deadline_misses: self.deadline_misses,
            skipped_cycles: self.skipped_cycles,
            wakeup_us,
            wakeup_worst,
            frame_wait_us: pct(&self.frame_wait),
            compute_us,
            compute_worst,
            response_us,
            response_worst,
            law_us: pct(&self.law),
            sensor_age_us: pct(&self.sensor_age),
            sensor_to_command_us: pct(&self.sensor_to_command),
            safe_entries: 0,
            phases: self.phase_table(),
        }
    }

    /// The phases that ran at least once, in code order.
    fn phase_table(&self) -> msgs::Bounded<PhaseTiming, PHASES_MAX> {
        let mut table = [PhaseTiming::default(); PHASES_MAX];
        let mut n = 0;
        let timed = self.phases.iter().enumerate().filter_map(|(i, t)| Some((i, t.as_ref()?)));
        // with_phases keeps at most PHASES_MAX: the table always holds them.
        for ((code, t), slot) in timed.filter(|(_, t)| !t.h.is_empty()).zip(&mut table) {
            let (us, worst) = match &self.phase_clock {
                Some(c) => t.figures_scaled(|raw| c.delta_as_nanos(0, raw)),
                None => t.figures(),
            };
            *slot = PhaseTiming { phase: code as u32, us, worst };
            n += 1;
        }
        msgs::Bounded::from_slice(&table[..n]).expect("at most PHASES_MAX phases")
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

/// The phase whose high-water mark is the highest, and that mark as
/// "estimator 5012 µs at cycle 1000 (t = 2.00 s)"; "—" when no phase was timed.
pub fn worst_phase_text(l: &LoopStats) -> String {
    let worst = l.phases.iter().max_by(|a, b| a.us.max.total_cmp(&b.us.max));
    match worst {
        Some(p) => format!("{} {:.0} µs at cycle {} (t = {:.2} s)", p.name(), p.us.max, p.worst.cycle, p.worst.time_s),
        None => "—".into(),
    }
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
        CycleTimes::unwaited(woke_ns, woke_ns, done_ns, Worst::default())
    }

    /// A cycle that waits for its frame: the wait is not compute, the age
    /// runs from the frame's stamp to the start, to the command at the end.
    #[test]
    fn the_frame_wait_is_apart_from_compute_and_ages_run_from_the_stamp() {
        let mut c = LoopCounters::default();
        let tick = Tick { planned_ns: 10 * T, earliest_ns: 10 * T, periods: 1 };
        let t = CycleTimes::unwaited(10 * T + 10_000, 10 * T + 310_000, 10 * T + 360_000, Worst::default());
        c.record(&tick, T, t, Some(10 * T + 290_000));
        let s = c.snapshot();
        // The histograms keep 2 significant digits: 1 %.
        let near = |a: f64, b: f64| (a - b).abs() <= 0.01 * b;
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
        assert!((p.p50 - 2.0).abs() < 0.02 && (p.max - 1000.0).abs() < 10.0, "{p:?}");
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

    /// Blocks close on periods served (slept-through ones count), keep
    /// their largest response, and past the reserved room are counted, not kept.
    #[test]
    fn block_maxima_close_on_periods_and_stay_within_their_room() {
        let mut c = LoopCounters::default();
        c.keep_block_maxima(3, 1e-3, 2);
        let mut planned = 10 * T;
        for (periods, response_us) in [(1, 100), (1, 700), (1, 200), (2, 50), (1, 2_500), (1, 10), (1, 20), (1, 30)] {
            planned += periods * T;
            let earliest = planned - (periods - 1) * T;
            let tick = Tick { planned_ns: planned, earliest_ns: earliest, periods };
            c.record(&tick, T, times(earliest, earliest + response_us * 1_000), None);
        }
        let b = c.block_maxima().unwrap();
        assert_eq!(b.response_max_us, [700.0, 2_500.0], "{b:?}");
        assert_eq!((b.block_periods, b.dropped), (3, 1), "{b:?}");
        assert!(LoopCounters::default().block_maxima().is_none());
    }

    #[test]
    fn the_worst_phase_is_named_with_its_cycle() {
        let mut l = LoopStats::default();
        assert_eq!(worst_phase_text(&l), "—");
        let p = |phase: CyclePhase, max: f64, cycle: u64| PhaseTiming {
            phase: phase.code(),
            us: Percentiles { max, samples: 9, ..Default::default() },
            worst: Worst { cycle, time_s: cycle as f64 * 2e-3 },
        };
        l.phases =
            msgs::Bounded::from_slice(&[p(CyclePhase::Receive, 40.0, 7), p(CyclePhase::Law, 5012.0, 1000)]).unwrap();
        assert_eq!(worst_phase_text(&l), "law 5012 µs at cycle 1000 (t = 2.00 s)");
    }

    /// Each timed quantity keeps the cycle of its worst; a phase the loop
    /// does not time is not in its table.
    #[test]
    fn high_water_marks_name_their_cycle() {
        let mut c = LoopCounters::with_phases(&[CyclePhase::Receive, CyclePhase::Estimator]);
        for k in 0..5u64 {
            let at = Worst { cycle: k, time_s: k as f64 * 1e-3 };
            let tick = Tick { planned_ns: (10 + k) * T, earliest_ns: (10 + k) * T, periods: 1 };
            let slow = if k == 3 { 400_000 } else { 0 };
            c.record(
                &tick,
                T,
                CycleTimes::unwaited((10 + k) * T, (10 + k) * T, (10 + k) * T + 50_000 + slow, at),
                None,
            );
            let mut laps = Laps::new(true);
            laps.begin();
            if k == 2 {
                laps.stall_once(CyclePhase::Estimator, 300_000);
            }
            for p in [CyclePhase::Receive, CyclePhase::Estimator, CyclePhase::Law] {
                laps.lap(p);
            }
            c.record_phases(&laps, at);
        }
        let s = c.snapshot();
        assert_eq!((s.compute_worst.cycle, s.response_worst.cycle), (3, 3), "{s:?}");
        assert!((s.response_us.max - 450.0).abs() < 1.0, "{:?}", s.response_us);
        let names: Vec<_> = s.phases.iter().map(|p| p.name()).collect();
        assert_eq!(names, ["receive", "estimator"]);
        let e = s.phase(CyclePhase::Estimator).unwrap();
        assert_eq!((e.worst.cycle, e.worst.time_s, e.us.samples), (2, 2e-3, 5), "{e:?}");
        assert!(e.us.max >= 300.0, "{e:?}");
    }
}
