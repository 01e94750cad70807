//! `sffr bench loop`: the flight loop's timing at a fixed rate, beside the
//! host's floor measured in the same run.
//!
//! Our loop runs the real control step as each cycle's work (the plant
//! advances in the same thread after it), under normal scheduling and
//! under SCHED_FIFO + mlockall. The floor is what the host gives any loop:
//! the same clock, deadlines and setup with no work (the bare loop), and
//! `cyclictest` (rt-tests) with the same period, priority and CPU
//! idle-latency request where it is installed. A miss means the same in
//! all of them: a wake-up a period or more late (for our loop, a deadline
//! passed without its cycle done, the periods slept through included).

use crate::sim::Lockstep;
use msgs::config::{LaunchConfig, RealtimeSetup};
use msgs::messages::LoopStats;
use msgs::summary::RealtimeInEffect;
use runtime::clock::{mono_ns, Ticker};
use runtime::realtime::{hold, Scope};
use runtime::stats::LoopCounters;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What each cycle does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// The control step, then the plant's period (the flight loop's work).
    ControlStep,
    /// Nothing: the host's floor on our clock.
    Nothing,
}

/// One timed pass.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Pass {
    pub label: String,
    pub stats: LoopStats,
    /// Misses per period elapsed.
    pub miss_rate: f64,
    pub setup: RealtimeInEffect,
}

/// Run `seconds` at `rate_hz` with `rt` held for the pass (normal
/// scheduling restored after it).
pub fn run(
    cfg: &LaunchConfig,
    rate_hz: f64,
    seconds: f64,
    rt: &RealtimeSetup,
    work: Work,
    spin_us: u32,
) -> Result<Pass, String> {
    let held = hold(rt, Scope::Loop);
    let stats = timed(cfg, rate_hz, seconds, work, spin_us);
    back_to_normal_scheduling();
    let stats = stats?;
    let mut label = label(rt, work);
    if spin_us > 0 {
        label.push_str(&format!(", sleep then spin {spin_us} µs"));
    }
    Ok(Pass { label, miss_rate: miss_rate(&stats), stats, setup: held.in_effect.clone() })
}

fn label(rt: &RealtimeSetup, work: Work) -> String {
    let what = match work {
        Work::ControlStep => "our loop",
        Work::Nothing => "bare loop (no work)",
    };
    let sched = if rt.sched_fifo_priority > 0 {
        format!("SCHED_FIFO {} + mlockall", rt.sched_fifo_priority)
    } else {
        "normal scheduling".into()
    };
    let idle = if rt.cpu_dma_latency_us >= 0 {
        format!("idle latency ≤ {} µs", rt.cpu_dma_latency_us)
    } else {
        "no idle-latency request".into()
    };
    format!("{what}, {sched}, {idle}")
}

fn timed(cfg: &LaunchConfig, rate_hz: f64, seconds: f64, work: Work, spin_us: u32) -> Result<LoopStats, String> {
    let mut c = cfg.clone();
    c.flight.rate_hz = rate_hz;
    c.plant.rate_hz = c.plant.rate_hz.max(rate_hz);
    let cycles_per_mission = (c.mission.duration() / c.control_period()) as usize;
    let new = || Lockstep::new(&c, Path::new(".")).map_err(|e| e.to_string());
    let mut ls = new()?;
    let mut k = 0;
    let period_ns = (1e9 / rate_hz).round() as u64;
    let mut ticker =
        Ticker::new(period_ns).and_then(|t| t.with_spin(spin_us as u64 * 1_000)).map_err(|e| e.to_string())?;
    let mut stats = LoopCounters::default();
    for cycle in 0..(seconds * rate_hz).round() as u64 {
        let tick = ticker.wait().map_err(|e| e.to_string())?;
        let woke = mono_ns();
        let u = (work == Work::ControlStep).then(|| ls.control());
        let done = mono_ns();
        let at = msgs::timing::Worst { cycle, time_s: cycle as f64 / rate_hz };
        let t = runtime::stats::CycleTimes::unwaited(woke, woke, done, at);
        stats.record(&tick, period_ns, t, None);
        if let Some(u) = u {
            ls.advance(&u).map_err(|e| e.to_string())?;
            k += 1;
            if k == cycles_per_mission {
                ls = new()?;
                k = 0;
            }
        }
    }
    Ok(stats.snapshot())
}

fn back_to_normal_scheduling() {
    // SAFETY: plain syscalls on this thread with a valid param.
    unsafe {
        let p = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &p);
        libc::munlockall();
    }
}

/// Misses per period elapsed (cycles run plus periods slept through).
pub fn miss_rate(s: &LoopStats) -> f64 {
    s.deadline_misses as f64 / (s.cycles + s.skipped_cycles).max(1) as f64
}

/// cyclictest's figures on the same period, priority and idle-latency request.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Cyclictest {
    pub command: String,
    pub samples: u64,
    /// Wake-ups a period or more late.
    pub misses: u64,
    pub miss_rate: f64,
    /// Wake-up latency quantiles (µs); none where the quantile lies beyond
    /// the histogram (`histogram_us`).
    pub p50_us: Option<f64>,
    pub p99_us: Option<f64>,
    pub p999_us: Option<f64>,
    pub max_us: f64,
    pub histogram_us: u64,
}

/// Run cyclictest like our FIFO pass; `None` when it is not installed.
pub fn cyclictest(rate_hz: f64, seconds: f64, rt: &RealtimeSetup) -> Option<Result<Cyclictest, String>> {
    let period_us = (1e6 / rate_hz).round() as u64;
    let loops = (seconds * rate_hz).round() as u64;
    let histogram_us = 10 * period_us;
    let mut args = vec![
        "-m".to_string(),
        format!("-p{}", rt.sched_fifo_priority),
        format!("-i{period_us}"),
        format!("-l{loops}"),
        format!("-h{histogram_us}"),
        "-q".to_string(),
    ];
    // cyclictest holds /dev/cpu_dma_latency at 0 unless told otherwise.
    args.push(if rt.cpu_dma_latency_us >= 0 {
        format!("--latency={}", rt.cpu_dma_latency_us)
    } else {
        "--laptop".into()
    });
    let out = match std::process::Command::new("cyclictest").args(&args).output() {
        Ok(o) => o,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
        Err(e) => return Some(Err(format!("cannot run cyclictest: {e}"))),
    };
    let command = format!("cyclictest {}", args.join(" "));
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Some(Err(format!("{command} failed ({}): {}", out.status, err.trim())));
    }
    Some(parse_histogram(&String::from_utf8_lossy(&out.stdout), period_us, histogram_us, command))
}

/// The figures of cyclictest's `-h` output: a `bucket count` line per µs,
/// then `# Histogram Overflows` and `# Max Latencies`.
pub fn parse_histogram(text: &str, period_us: u64, histogram_us: u64, command: String) -> Result<Cyclictest, String> {
    let mut buckets = Vec::new();
    let (mut overflows, mut max_us) = (0u64, 0f64);
    for line in text.lines() {
        let field = |name: &str| line.strip_prefix(name).and_then(|v| v.trim().parse::<u64>().ok());
        if let Some(v) = field("# Histogram Overflows:") {
            overflows = v;
        } else if let Some(v) = field("# Max Latencies:") {
            max_us = v as f64;
        } else if let Some((b, n)) = line.split_once(' ') {
            if let (Ok(b), Ok(n)) = (b.parse::<u64>(), n.trim().parse::<u64>()) {
                buckets.push((b, n));
            }
        }
    }
    let samples = buckets.iter().map(|(_, n)| n).sum::<u64>() + overflows;
    if samples == 0 {
        return Err(format!("{command}: no histogram in its output"));
    }
    let misses = buckets.iter().filter(|(b, _)| *b >= period_us).map(|(_, n)| n).sum::<u64>() + overflows;
    let quantile = |p: f64| {
        let rank = (p * samples as f64).ceil() as u64;
        let mut seen = 0;
        buckets
            .iter()
            .find(|(_, n)| {
                seen += n;
                seen >= rank
            })
            .map(|(b, _)| *b as f64)
    };
    Ok(Cyclictest {
        command,
        samples,
        misses,
        miss_rate: misses as f64 / samples as f64,
        p50_us: quantile(0.5),
        p99_us: quantile(0.99),
        p999_us: quantile(0.999),
        max_us,
        histogram_us,
    })
}

/// Our loop beside the host's floor, in one run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LoopReport {
    pub rate_hz: f64,
    pub seconds: f64,
    /// Our loop under normal scheduling, under SCHED_FIFO + mlockall, and
    /// the bare loop under the same real-time setup (the floor on our clock).
    pub ours_normal: Pass,
    pub ours_realtime: Pass,
    /// Our loop under the real-time setup, sleeping then spinning the last
    /// `runtime.realtime_spin_us` (or 100 µs where that is 0) of each wait.
    pub ours_realtime_spin: Pass,
    pub bare_realtime: Pass,
    /// cyclictest with the same period, priority and idle-latency request;
    /// absent where rt-tests is not installed.
    pub cyclictest: Option<Cyclictest>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cyclictest_error: Option<String>,
}

impl LoopReport {
    /// Our real-time misses over the bare loop's (both + 1, so that a
    /// floor of zero misses still gives a finite ratio).
    pub fn misses_over_floor(&self) -> f64 {
        (self.ours_realtime.stats.deadline_misses + 1) as f64 / (self.bare_realtime.stats.deadline_misses + 1) as f64
    }

    /// Our real-time wake-up p99 over the bare loop's.
    pub fn wakeup_p99_over_floor(&self) -> f64 {
        self.ours_realtime.stats.wakeup_us.p99 / self.bare_realtime.stats.wakeup_us.p99.max(1.0)
    }
}

/// Every pass at `rate_hz` for `seconds` each; `priority` and
/// `cpu_dma_latency_us` (negative: no request) for the real-time passes,
/// the request for the normal pass too.
pub fn measure(
    cfg: &LaunchConfig,
    rate_hz: f64,
    seconds: f64,
    priority: i32,
    cpu_dma_latency_us: i32,
) -> Result<LoopReport, String> {
    let normal = RealtimeSetup { cpu_dma_latency_us, ..Default::default() };
    let rt =
        RealtimeSetup { sched_fifo_priority: priority, mlockall: true, cpu_affinity: Vec::new(), cpu_dma_latency_us };
    let ours_normal = run(cfg, rate_hz, seconds, &normal, Work::ControlStep, 0)?;
    print(&ours_normal);
    let ours_realtime = run(cfg, rate_hz, seconds, &rt, Work::ControlStep, 0)?;
    print(&ours_realtime);
    let spin = if cfg.runtime.realtime_spin_us > 0 { cfg.runtime.realtime_spin_us } else { 100 };
    let ours_realtime_spin = run(cfg, rate_hz, seconds, &rt, Work::ControlStep, spin)?;
    print(&ours_realtime_spin);
    let bare_realtime = run(cfg, rate_hz, seconds, &rt, Work::Nothing, 0)?;
    print(&bare_realtime);
    let (cyclictest, cyclictest_error) = match cyclictest(rate_hz, seconds, &rt) {
        None => {
            println!("cyclictest: not installed (Debian: apt-get install rt-tests); the bare loop is the floor");
            (None, None)
        }
        Some(Ok(c)) => {
            print_cyclictest(&c);
            (Some(c), None)
        }
        Some(Err(e)) => {
            tracing::warn!(error = %e, "cyclictest did not run");
            (None, Some(e))
        }
    };
    let r = LoopReport {
        rate_hz,
        seconds,
        ours_normal,
        ours_realtime,
        ours_realtime_spin,
        bare_realtime,
        cyclictest,
        cyclictest_error,
    };
    println!(
        "ours (real-time setup) / bare loop: misses {:.2}×, wake-up p99 {:.2}×",
        r.misses_over_floor(),
        r.wakeup_p99_over_floor()
    );
    Ok(r)
}

pub fn print(p: &Pass) {
    let s = &p.stats;
    println!(
        "{}: {} cycles, {} deadline misses ({:.2e}; {} of them skipped periods); wake-up p50 {:.0} / p99 {:.0} / p99.9 {:.0} / max {:.0} µs; compute p50 {:.1} / p99 {:.1} µs",
        p.label,
        s.cycles,
        s.deadline_misses,
        p.miss_rate,
        s.skipped_cycles,
        s.wakeup_us.p50,
        s.wakeup_us.p99,
        s.wakeup_us.p999,
        s.wakeup_us.max,
        s.compute_us.p50,
        s.compute_us.p99,
    );
}

pub fn print_cyclictest(c: &Cyclictest) {
    let q = |v: Option<f64>| v.map_or(format!("> {}", c.histogram_us), |v| format!("{v:.0}"));
    println!(
        "cyclictest (the host's floor, `{}`): {} samples, {} late by a period or more ({:.2e}); latency p50 {} / p99 {} / p99.9 {} / max {:.0} µs",
        c.command,
        c.samples,
        c.misses,
        c.miss_rate,
        q(c.p50_us),
        q(c.p99_us),
        q(c.p999_us),
        c.max_us
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cyclictests_histogram_gives_misses_and_quantiles() {
        let mut text = String::from("# /dev/cpu_dma_latency set to 0us\n# Histogram\n");
        for b in 0..30u64 {
            let n = match b {
                5 => 90,
                12 => 8,
                20 => 1,
                _ => 0,
            };
            text.push_str(&format!("{b:06} {n:06}\n"));
        }
        text.push_str("# Total: 000000100\n# Max Latencies: 00045\n# Histogram Overflows: 00001\n");
        let c = parse_histogram(&text, 10, 30, "cyclictest".into()).unwrap();
        assert_eq!((c.samples, c.misses), (100, 10));
        assert_eq!((c.p50_us, c.p99_us, c.p999_us), (Some(5.0), Some(20.0), None));
        assert_eq!(c.max_us, 45.0);
        assert!(parse_histogram("nothing", 10, 30, "x".into()).is_err());
    }
}
