//! `sffr bench loop`: the flight loop's timing at a fixed rate, like
//! `cyclictest`, with the real control step as the cycle's work (the plant
//! advances in the same thread after it), with and without the real-time
//! setup.

use crate::sim::Lockstep;
use msgs::config::{LaunchConfig, RealtimeSetup};
use msgs::messages::LoopStats;
use runtime::clock::{mono_ns, realtime_setup, Ticker};
use runtime::stats::LoopCounters;
use std::path::Path;

/// Run `seconds` at `rate_hz`; `rt` applied first (warnings returned).
pub fn run(
    cfg: &LaunchConfig,
    rate_hz: f64,
    seconds: f64,
    rt: Option<&RealtimeSetup>,
) -> Result<(LoopStats, Vec<String>), String> {
    let warnings = rt.map(realtime_setup).unwrap_or_default();
    let mut c = cfg.clone();
    c.flight.rate_hz = rate_hz;
    c.plant.rate_hz = c.plant.rate_hz.max(rate_hz);
    let cycles_per_mission = (c.mission.duration() / c.control_period()) as usize;
    let new = || Lockstep::new(&c, Path::new(".")).map_err(|e| e.to_string());
    let mut ls = new()?;
    let mut k = 0;
    let period_ns = (1e9 / rate_hz).round() as u64;
    let mut ticker = Ticker::new(period_ns).map_err(|e| e.to_string())?;
    let mut stats = LoopCounters::default();
    let n = (seconds * rate_hz).round() as u64;
    for _ in 0..n {
        let tick = ticker.wait().map_err(|e| e.to_string())?;
        let woke = mono_ns();
        let u = ls.control();
        let done = mono_ns();
        stats.record(
            &tick,
            period_ns,
            runtime::stats::CycleTimes { woke_ns: woke, start_ns: woke, done_ns: done },
            None,
        );
        ls.advance(&u).map_err(|e| e.to_string())?;
        k += 1;
        if k == cycles_per_mission {
            ls = new()?;
            k = 0;
        }
    }
    Ok((stats.snapshot(), warnings))
}

/// Misses per period elapsed (cycles run plus periods slept through).
pub fn miss_rate(s: &LoopStats) -> f64 {
    s.deadline_misses as f64 / (s.cycles + s.skipped_cycles).max(1) as f64
}

pub fn print(label: &str, s: &LoopStats) {
    println!(
        "{label}: {} cycles, {} deadline misses ({:.2e}; {} of them skipped periods); wake-up p50 {:.0} / p99 {:.0} / p99.9 {:.0} / max {:.0} µs; compute p50 {:.1} / p99 {:.1} / max {:.1} µs",
        s.cycles,
        s.deadline_misses,
        miss_rate(s),
        s.skipped_cycles,
        s.wakeup_us.p50,
        s.wakeup_us.p99,
        s.wakeup_us.p999,
        s.wakeup_us.max,
        s.compute_us.p50,
        s.compute_us.p99,
        s.compute_us.max
    );
}
