//! Rate-group loop accounting: deadline misses, skipped cycles, and
//! wake-up latency, compute time and sensor age in HDR histograms.

use hdrhistogram::Histogram;
use msgs::messages::{LoopStats, Percentiles};

pub struct LoopCounters {
    pub cycles: u64,
    pub deadline_misses: u64,
    pub skipped_cycles: u64,
    wakeup: Histogram<u64>,
    compute: Histogram<u64>,
    sensor_age: Histogram<u64>,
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
    Percentiles { p50: us(h.value_at_quantile(0.5)), p99: us(h.value_at_quantile(0.99)), p999: us(h.value_at_quantile(0.999)), max: us(h.max()) }
}

impl Default for LoopCounters {
    fn default() -> Self {
        Self { cycles: 0, deadline_misses: 0, skipped_cycles: 0, wakeup: hist(), compute: hist(), sensor_age: hist() }
    }
}

impl LoopCounters {
    /// One cycle: times in ns; `deadline_ns` = end of its period.
    pub fn record(&mut self, planned_ns: u64, woke_ns: u64, done_ns: u64, deadline_ns: u64, sensor_age_ns: Option<u64>) {
        self.cycles += 1;
        if done_ns > deadline_ns {
            self.deadline_misses += 1;
        }
        let _ = self.wakeup.record(woke_ns.saturating_sub(planned_ns).max(1));
        let _ = self.compute.record(done_ns.saturating_sub(woke_ns).max(1));
        if let Some(a) = sensor_age_ns {
            let _ = self.sensor_age.record(a.max(1));
        }
    }

    /// Compute time only (lockstep: no deadlines).
    pub fn record_compute(&mut self, ns: u64) {
        self.cycles += 1;
        let _ = self.compute.record(ns.max(1));
    }

    pub fn snapshot(&self) -> LoopStats {
        LoopStats {
            cycles: self.cycles,
            deadline_misses: self.deadline_misses,
            skipped_cycles: self.skipped_cycles,
            wakeup_us: pct(&self.wakeup),
            compute_us: pct(&self.compute),
            sensor_age_us: pct(&self.sensor_age),
            safe_entries: 0,
        }
    }
}

/// One line of loop figures for the terminal.
pub fn loop_line(l: &LoopStats) -> String {
    format!(
        "loop: {} cycles, {} deadline misses, {} skipped; wake-up p50/p99/p99.9/max {:.0}/{:.0}/{:.0}/{:.0} µs; compute p50/p99 {:.1}/{:.1} µs",
        l.cycles, l.deadline_misses, l.skipped_cycles, l.wakeup_us.p50, l.wakeup_us.p99, l.wakeup_us.p999, l.wakeup_us.max, l.compute_us.p50, l.compute_us.p99
    )
}
