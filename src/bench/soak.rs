//! `sffr bench soak`: long realtime missions as a user runs them — `sffr
//! launch` with three processes, then with the plant through the HIL
//! bridge to the rig emulator — each between two measurements of the
//! host's floor (the bare loop and cyclictest at the flight's period,
//! priority and idle-latency request). Per leg: resident memory of every
//! process over time, panics, SAFE entries, each loop's misses, skipped
//! periods and phase table, and the flight's misses per minute (from the
//! monitor's status line, a second apart).

use super::looptiming::{self, Cyclictest, Pass, Work};
use msgs::config::{LaunchConfig, RealtimeSetup};
use msgs::messages::LoopStats;
use msgs::timing::BlockMaxima;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The host's floor at the flight's period, just before or after a leg.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Floor {
    pub bare: Pass,
    #[serde(default)]
    pub cyclictest: Option<Cyclictest>,
    #[serde(default)]
    pub cyclictest_error: Option<String>,
}

/// One process's resident memory over a leg.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Memory {
    pub process: String,
    /// (minutes into the leg, KiB).
    pub samples: Vec<(f64, u64)>,
    /// (last − at minute 5) / at minute 5; None when the leg is shorter.
    pub growth_from_minute_5: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Leg {
    pub name: String,
    pub command: String,
    pub minutes: f64,
    pub floor_before: Floor,
    pub floor_after: Floor,
    pub memory: Vec<Memory>,
    /// "panicked" on any process's stderr.
    pub panics: usize,
    pub exit_ok: bool,
    pub success: Option<bool>,
    pub flight_loop: Option<LoopStats>,
    /// A realtime plant's own loop (the HIL bridge has none: the rig's clock rules).
    pub plant_loop: Option<LoopStats>,
    pub safe_entries: u64,
    /// The flight's deadline misses in each minute of mission time.
    pub misses_per_minute: Vec<u64>,
    /// The flight's response time, its maximum over each second (flight.json).
    #[serde(default)]
    pub response_blocks: Option<BlockMaxima>,
    /// The host's steal time (/proc/stat: the hypervisor ran someone else
    /// while this VM had work): (minutes into the leg, seconds since its start).
    #[serde(default)]
    pub host_steal_s: Vec<(f64, f64)>,
    /// The flight's "SAFE entered" log lines (cycle, cause, stale cycles).
    #[serde(default)]
    pub safe_log: Vec<String>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SoakReport {
    pub machine: super::all::Machine,
    pub rate_hz: f64,
    pub plant_rate_hz: f64,
    pub floor_seconds: f64,
    pub legs: Vec<Leg>,
}

/// What a soak is asked to do.
#[derive(Clone, Debug)]
pub struct SoakPlan {
    pub config: PathBuf,
    pub minutes: f64,
    pub floor_seconds: f64,
    pub out: PathBuf,
    pub hil: bool,
}

/// The host's steal time so far (s), all CPUs: /proc/stat's 8th `cpu` field, in USER_HZ.
fn steal_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/stat").ok()?;
    let jiffies: u64 = s.lines().next()?.split_whitespace().nth(8)?.parse().ok()?;
    // SAFETY: sysconf reads a constant of the running kernel.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (hz > 0).then(|| jiffies as f64 / hz as f64)
}

/// The "SAFE entered" lines of a log, from the message on (colour codes dropped).
fn safe_lines(log: &str) -> Vec<String> {
    let plain = |l: &str| {
        let mut out = String::new();
        let mut esc = false;
        for ch in l.chars() {
            match (esc, ch) {
                (false, '\u{1b}') => esc = true,
                (true, 'm') => esc = false,
                (true, _) => {}
                (false, c) => out.push(c),
            }
        }
        out
    };
    log.lines()
        .filter(|l| l.contains("SAFE entered"))
        .map(|l| plain(&l[l.find("SAFE entered").unwrap_or(0)..]))
        .collect()
}

/// A report the leg's processes wrote, if it is there and reads as `T`.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    std::fs::read_to_string(path).ok().and_then(|t| serde_json::from_str(&t).ok())
}

fn rss_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines().find(|l| l.starts_with("VmRSS:"))?.split_whitespace().nth(1)?.parse().ok()
}

/// The children of `pid` as (pid, name).
fn children(pid: u32) -> Vec<(u32, String)> {
    let list = std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children")).unwrap_or_default();
    let name = |c: u32| std::fs::read_to_string(format!("/proc/{c}/comm")).map(|s| s.trim().to_string()).ok();
    list.split_whitespace().filter_map(|c| c.parse().ok()).filter_map(|c| Some((c, name(c)?))).collect()
}

fn floor(cfg: &LaunchConfig, seconds: f64) -> Result<Floor, String> {
    let r = &cfg.flight.realtime;
    let rt = RealtimeSetup { cpu_affinity: Vec::new(), ..r.clone() };
    let bare = looptiming::run(cfg, cfg.flight.rate_hz, seconds, &rt, Work::Nothing, cfg.runtime.realtime_spin_us)?;
    let (cyclictest, cyclictest_error) = match looptiming::cyclictest(cfg.flight.rate_hz, seconds, &rt) {
        None => (None, Some("not installed (Debian: rt-tests)".into())),
        Some(Ok(c)) => (Some(c), None),
        Some(Err(e)) => (None, Some(e)),
    };
    Ok(Floor { bare, cyclictest, cyclictest_error })
}

/// The monitor's status lines: (mission time s, the flight's misses so far).
fn monitor_points(line: &str) -> Option<(f64, u64)> {
    let t = line.split("t=").nth(1)?.split_whitespace().next()?.parse().ok()?;
    let m = line.split(" misses=").nth(1)?.split_whitespace().next()?.parse().ok()?;
    Some((t, m))
}

/// The growth of a cumulative series `(t, total)` over each of `n` spans
/// of `width` (in t's unit), never negative.
fn increments<T: Copy + Default + PartialOrd + std::ops::Sub<Output = T>>(
    points: &[(f64, T)],
    width: f64,
    n: usize,
) -> Vec<T> {
    let at = |t: f64| points.iter().take_while(|p| p.0 <= t).last().map_or(T::default(), |p| p.1);
    let grown = |a: T, b: T| if b > a { b - a } else { T::default() };
    (0..n).map(|m| grown(at(m as f64 * width), at((m + 1) as f64 * width))).collect()
}

/// Misses in each whole minute of mission time from cumulative points (s, misses).
pub fn per_minute(points: &[(f64, u64)], minutes: f64) -> Vec<u64> {
    increments(points, 60.0, minutes.ceil() as usize)
}

/// A child's stdout (monitor points) and stderr (all of it) read in threads.
struct Watched {
    child: Child,
    points: Arc<Mutex<Vec<(f64, u64)>>>,
    stderr: std::thread::JoinHandle<String>,
}

fn watch(mut child: Child) -> Watched {
    let points = Arc::new(Mutex::new(Vec::new()));
    let (out, mut err) = (child.stdout.take(), child.stderr.take());
    let sink = points.clone();
    std::thread::spawn(move || {
        for line in out.map(BufReader::new).into_iter().flat_map(|r| r.lines().map_while(Result::ok)) {
            if let (Some(p), Ok(mut v)) = (monitor_points(&line), sink.lock()) {
                v.push(p);
            }
        }
    });
    let stderr = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(e) = err.as_mut() {
            let _ = e.read_to_string(&mut s);
        }
        s
    });
    Watched { child, points, stderr }
}

fn memory_of(process: &str, samples: Vec<(f64, u64)>) -> Memory {
    let at5 = samples.iter().find(|s| s.0 >= 5.0).map(|s| s.1);
    let growth = match (at5, samples.last()) {
        (Some(a), Some(l)) if a > 0 && l.0 > 5.0 => Some((l.1 as f64 - a as f64) / a as f64),
        _ => None,
    };
    Memory { process: process.to_string(), samples, growth_from_minute_5: growth }
}

/// One leg: `sffr launch` with `sets` (through the HIL bridge to a rig
/// emulator started beside it when `hil`) until the mission ends.
fn leg(plan: &SoakPlan, cfg: &LaunchConfig, name: &str, sets: &[String], hil: bool) -> Result<Leg, String> {
    // The mission's own output (its time series is large) stays out of the report's folder.
    let dir = std::env::temp_dir().join(format!("sffr-soak-{}", std::process::id())).join(name.replace(' ', "-"));
    let floor_before = floor(cfg, plan.floor_seconds)?;
    let (extra, sets) = match hil {
        true => {
            let (child, url) = rig(plan)?;
            let hil_sets = ["runtime.plant=hil".to_string(), format!("runtime.rig={url}")];
            (Some(child), sets.iter().cloned().chain(hil_sets).collect::<Vec<_>>())
        }
        false => (None, sets.to_vec()),
    };
    let mut c = Command::new(std::env::current_exe().map_err(|e| e.to_string())?);
    c.arg("launch").arg("--config").arg(&plan.config).arg("--out").arg(&dir);
    for s in &sets {
        c.args(["--set", s]);
    }
    let command = format!("sffr launch --config {} --set {}", plan.config.display(), sets.join(" --set "));
    let mut w = watch(c.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().map_err(|e| e.to_string())?);
    let t0 = Instant::now();
    let mut mem: Vec<(String, Vec<(f64, u64)>)> = Vec::new();
    let mut extra = extra;
    let steal0 = steal_s();
    let mut host_steal_s = Vec::new();
    let status = loop {
        if let Some(s) = w.child.try_wait().map_err(|e| e.to_string())? {
            break s;
        }
        let minute = t0.elapsed().as_secs_f64() / 60.0;
        if let (Some(a), Some(b)) = (steal0, steal_s()) {
            host_steal_s.push((minute, b - a));
        }
        let mut procs = children(w.child.id());
        procs.extend(extra.as_ref().map(|e| (e.id(), "rig-emulator".to_string())));
        for (pid, n) in procs {
            if let Some(kib) = rss_kib(pid) {
                match mem.iter_mut().find(|m| m.0 == n) {
                    Some(m) => m.1.push((minute, kib)),
                    None => mem.push((n, vec![(minute, kib)])),
                }
            }
        }
        std::thread::sleep(Duration::from_secs(10));
    };
    let mut err = w.stderr.join().unwrap_or_default();
    if let Some(mut e) = extra.take() {
        let _ = e.kill();
        let _ = e.wait();
        if let Some(mut s) = e.stderr.take() {
            let _ = s.read_to_string(&mut err);
        }
    }
    let floor_after = floor(cfg, plan.floor_seconds)?;
    let summary: Option<msgs::summary::Summary> = read_json(&dir.join("summary.json"));
    let flight: Option<msgs::summary::FlightReport> = read_json(&dir.join("flight.json"));
    let points = w.points.lock().map(|v| v.clone()).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);
    let flight_loop = summary.as_ref().and_then(|s| s.r#loop);
    Ok(Leg {
        name: name.to_string(),
        command,
        minutes: plan.minutes,
        floor_before,
        floor_after,
        memory: mem.into_iter().map(|(n, s)| memory_of(&n, s)).collect(),
        panics: err.matches("panicked").count(),
        exit_ok: status.success(),
        success: summary.as_ref().map(|s| s.success),
        plant_loop: summary.as_ref().and_then(|s| s.plant_loop),
        safe_entries: flight_loop.map_or(0, |l| l.safe_entries),
        flight_loop,
        misses_per_minute: per_minute(&points, plan.minutes),
        response_blocks: flight.and_then(|f| f.response_blocks),
        host_steal_s,
        safe_log: safe_lines(&err),
    })
}

/// The rig emulator on its own clock, listening on a free loopback port.
fn rig(plan: &SoakPlan) -> Result<(Child, String), String> {
    let port = std::net::UdpSocket::bind("127.0.0.1:0").and_then(|s| s.local_addr()).map_err(|e| e.to_string())?;
    let url = format!("udp://127.0.0.1:{}", port.port());
    let child = Command::new(crate::launch::sibling("plant")?)
        .args(["rig-emulator", "--listen", &url, "--set", "runtime.mode=realtime", "--idle-timeout-s", "60"])
        .arg("--config")
        .arg(&plan.config)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start the rig emulator: {e}"))?;
    Ok((child, url))
}

pub fn run(plan: &SoakPlan) -> Result<SoakReport, String> {
    let cfg = LaunchConfig::load(&plan.config, &[]).map_err(|e| e.to_string())?;
    let pid = std::process::id();
    let common = |inst: &str| {
        vec![
            "runtime.mode=realtime".to_string(),
            format!("mission.duration_s={}", plan.minutes * 60.0),
            format!("mission.instance={inst}"),
        ]
    };
    let mut legs = vec![leg(plan, &cfg, "three processes", &common(&format!("soak{pid}")), false)?];
    if plan.hil {
        legs.push(leg(plan, &cfg, "hil", &common(&format!("soakhil{pid}")), true)?);
    }
    Ok(SoakReport {
        machine: super::all::machine(),
        rate_hz: cfg.flight.rate_hz,
        plant_rate_hz: cfg.plant.rate_hz,
        floor_seconds: plan.floor_seconds,
        legs,
    })
}

/// (misses + 1) / periods: a rate that stays comparable when a short
/// floor run saw none.
fn rate(misses: u64, periods: u64) -> f64 {
    (misses + 1) as f64 / periods.max(1) as f64
}

fn periods(l: &LoopStats) -> u64 {
    l.cycles + l.skipped_cycles
}

/// The floor's higher miss rate of the two runs around a leg (the bare
/// loop's and cyclictest's, whichever is higher).
pub fn floor_rate(leg: &Leg) -> f64 {
    let one = |f: &Floor| {
        let bare = rate(f.bare.stats.deadline_misses, periods(&f.bare.stats));
        f.cyclictest.as_ref().map_or(bare, |c| bare.max(rate(c.misses, c.samples)))
    };
    one(&leg.floor_before).max(one(&leg.floor_after))
}

/// The targets of a leg: (what, goal, measured, met; None: not judged).
pub fn verdicts(leg: &Leg) -> Vec<(String, String, String, Option<bool>)> {
    let mut v = vec![(
        "SAFE entries".to_string(),
        "0".to_string(),
        leg.safe_entries.to_string(),
        Some(leg.safe_entries == 0 && leg.flight_loop.is_some()),
    )];
    if let Some(l) = &leg.flight_loop {
        let (ours, floor) = (rate(l.deadline_misses, periods(l)), floor_rate(leg));
        v.push((
            "flight misses per period, (misses + 1) / periods, against the floor's".into(),
            format!("≤ 1.2 × floor = {:.1e}", 1.2 * floor),
            format!("{ours:.1e} ({} of {})", l.deadline_misses, periods(l)),
            Some(ours <= 1.2 * floor),
        ));
    }
    for m in &leg.memory {
        let (text, met) = match m.growth_from_minute_5 {
            Some(g) => (format!("{:+.2} %", 100.0 * g), Some(g <= 0.01)),
            None => ("— (leg under 5 min)".into(), None),
        };
        v.push((format!("{}: resident memory, minute 5 → end", m.process), "≤ +1 %".into(), text, met));
    }
    v
}

/// The figure of a report: each leg's flight misses per minute.
pub fn figure(r: &SoakReport, dir: &Path) -> Result<ground::plot::Figure, ground::plot::ReportError> {
    let series = r
        .legs
        .iter()
        .map(|l| ground::plot::Series {
            name: l.name.clone(),
            points: l.misses_per_minute.iter().enumerate().map(|(m, &n)| (m as f64 + 1.0, n as f64)).collect(),
        })
        .collect();
    let case = format!("{} Hz flight loop, {} · {}", r.rate_hz, r.machine.cpu, r.machine.date_utc);
    ground::plot::series_figure(
        dir,
        "misses-per-minute.png",
        "flight deadline misses per minute of the soak",
        &case,
        ("minute of the mission", "misses in that minute"),
        series,
    )
}

fn pct_cells(p: &msgs::timing::Percentiles) -> String {
    if !p.measured() {
        return "— | — | — | —".into();
    }
    format!("{:.1} | {:.1} | {:.1} | {:.1}", p.p50, p.p99, p.p999, p.max)
}

/// A loop's three figures and its phases, one table; the worst of each
/// against the loop's period.
fn loop_table(m: &mut String, who: &str, l: &LoopStats, period_us: f64) {
    use std::fmt::Write as _;
    let _ = writeln!(
        m,
        "\n**{who}**: {} cycles, {} deadline misses ({} of them skipped periods), period {period_us:.0} µs.\n",
        l.cycles, l.deadline_misses, l.skipped_cycles
    );
    let _ = writeln!(m, "| figure | p50 µs | p99 µs | p99.9 µs | max µs | max / period | worst at cycle | t (s) |");
    let _ = writeln!(m, "|---|---:|---:|---:|---:|---:|---:|---:|");
    let rows = [
        ("release jitter (wake-up)", &l.wakeup_us, l.wakeup_worst),
        ("execution", &l.compute_us, l.compute_worst),
        ("response", &l.response_us, l.response_worst),
    ];
    let phases = l.phases.iter().map(|p| (p.name(), &p.us, p.worst));
    for (name, p, w) in rows.into_iter().chain(phases) {
        let _ = writeln!(m, "| {name} | {} | {:.3} | {} | {:.2} |", pct_cells(p), p.max / period_us, w.cycle, w.time_s);
    }
}

fn floor_row(m: &mut String, when: &str, f: &Floor) {
    use std::fmt::Write as _;
    let s = &f.bare.stats;
    let _ = writeln!(
        m,
        "| {when} | {} | {} / {} | {:.0} | {:.0} |",
        f.bare.label,
        s.deadline_misses,
        periods(s),
        s.wakeup_us.p99,
        s.wakeup_us.max
    );
    match (&f.cyclictest, &f.cyclictest_error) {
        (Some(c), _) => {
            let p99 = c.p99_us.map_or(format!("> {}", c.histogram_us), |v| format!("{v:.0}"));
            let _ = writeln!(
                m,
                "| {when} | cyclictest (`{}`) | {} / {} | {p99} | {:.0} |",
                c.command, c.misses, c.samples, c.max_us
            );
        }
        (None, e) => {
            let _ = writeln!(m, "| {when} | cyclictest | did not run: {} | | |", e.as_deref().unwrap_or("?"));
        }
    }
}

fn memory_table(m: &mut String, leg: &Leg) {
    use std::fmt::Write as _;
    let _ = writeln!(m, "\n| process | first sample KiB | minute 5 KiB | last KiB (minute) | growth minute 5 → end |");
    let _ = writeln!(m, "|---|---:|---:|---:|---:|");
    for p in &leg.memory {
        let at5 = p.samples.iter().find(|s| s.0 >= 5.0).map_or("—".into(), |s| s.1.to_string());
        let (first, last) = (p.samples.first(), p.samples.last());
        let growth = p.growth_from_minute_5.map_or("—".into(), |g| format!("{:+.2} %", 100.0 * g));
        let _ = writeln!(
            m,
            "| {} | {} | {at5} | {} ({:.1}) | {growth} |",
            p.process,
            first.map_or(0, |s| s.1),
            last.map_or(0, |s| s.1),
            last.map_or(0.0, |s| s.0)
        );
    }
}

/// The host's steal time in each whole minute of the leg (s), from (minutes, s) samples.
pub fn steal_per_minute(samples: &[(f64, f64)], minutes: f64) -> Vec<f64> {
    increments(samples, 1.0, minutes.ceil() as usize)
}

/// Where the misses fell, what the host's steal time was then, and what
/// the floor can and cannot say of them.
fn bursts(m: &mut String, leg: &Leg) {
    use std::fmt::Write as _;
    let steal = steal_per_minute(&leg.host_steal_s, leg.minutes);
    let steal_in = |i: usize| steal.get(i).map_or(String::new(), |s| format!("; steal {:.2} s", s));
    let busy: Vec<String> = leg
        .misses_per_minute
        .iter()
        .enumerate()
        .filter(|(_, &n)| n > 0)
        .map(|(i, n)| format!("minute {} ({n}{})", i + 1, steal_in(i)))
        .collect();
    let floor_misses = |f: &Floor| f.bare.stats.deadline_misses + f.cyclictest.as_ref().map_or(0, |c| c.misses);
    let _ = writeln!(
        m,
        "\nFlight misses by minute: {}. The floor was measured just before ({} misses) and just after ({} misses), not during the leg: a burst here cannot be matched in time to one of the floor's; a floor run with misses says the host itself was missing periods around the leg.",
        if busy.is_empty() { "none in any minute".to_string() } else { busy.join(", ") },
        floor_misses(&leg.floor_before),
        floor_misses(&leg.floor_after)
    );
    if let Some((worst, s)) = steal.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) {
        let total = leg.host_steal_s.last().map_or(0.0, |p| p.1);
        let quiet = leg.misses_per_minute.iter().zip(&steal).filter(|(&n, _)| n == 0).map(|(_, s)| *s);
        let quiet: Vec<f64> = quiet.collect();
        let quiet_mean = quiet.iter().sum::<f64>() / quiet.len().max(1) as f64;
        let _ = writeln!(
            m,
            "\nHost steal time (/proc/stat, both CPUs): {total:.1} s over the leg, most in minute {} ({s:.2} s); {quiet_mean:.2} s a minute on average in the minutes without a miss.",
            worst + 1
        );
    }
    for line in &leg.safe_log {
        let _ = writeln!(m, "\nThe flight's log: `{line}`");
    }
}

/// The extreme-value step on a leg's response-time block maxima.
fn extremes(m: &mut String, leg: &Leg) {
    use std::fmt::Write as _;
    let Some(b) = &leg.response_blocks else {
        let _ = writeln!(m, "\nNo block maxima of the response time in this leg's data: no extreme-value step.");
        return;
    };
    let e = super::evt::analyse(b);
    let _ = write!(
        m,
        "\n**Extreme values** of the flight's response time: {} blocks of {} periods (1 s each){}; {} of them had a response over the period ({:.0} µs), {:.1e} of the blocks.",
        e.blocks,
        e.block_periods,
        if b.dropped > 0 { format!(", {} past the reserved room dropped", b.dropped) } else { String::new() },
        e.blocks_over,
        e.period_us,
        e.blocks_over as f64 / e.blocks.max(1) as f64
    );
    if let Some(i) = e.independence.as_ref().filter(|i| i.independent) {
        let _ = write!(
            m,
            " Independence check, Ljung–Box on the blocks' ranks: Q = {:.1} over {} lags, under χ²'s 5 % point {:.1}.",
            i.q, i.lags, i.critical
        );
    }
    match (&e.none_because, e.fit, e.p_block, e.p_period) {
        (None, Some(f), Some(pb), Some(pp)) => {
            let _ = writeln!(
                m,
                " GEV by probability-weighted moments: location {:.1} µs, scale {:.1} µs, shape k = {:.3} (Hosking's sign: k < 0 a heavy tail); Kolmogorov–Smirnov distance to the blocks {:.3}. P(a block's response > the period) = {pb:.1e}, so per period {pp:.1e} — an extrapolation that holds only as far as the host stays as it was during the leg and the blocks stay independent.",
                f.location,
                f.scale,
                f.shape,
                e.ks_distance.unwrap_or(f64::NAN)
            );
        }
        (why, ..) => {
            let _ = writeln!(m, " No estimate: {}.", why.as_deref().unwrap_or("the fit failed"));
        }
    }
}

fn leg_section(m: &mut String, r: &SoakReport, leg: &Leg) {
    use std::fmt::Write as _;
    let _ = writeln!(m, "\n## {} ({} min)\n\n`{}`\n", leg.name, leg.minutes, leg.command);
    let _ = writeln!(
        m,
        "Exit ok: {}; mission success: {}; panics: {}; SAFE entries: {}.",
        leg.exit_ok,
        leg.success.map_or("—".into(), |s| s.to_string()),
        leg.panics,
        leg.safe_entries
    );
    let _ = writeln!(m, "\n| target | goal | measured | met |\n|---|---|---|---|");
    for (what, goal, got, met) in verdicts(leg) {
        let met = match met {
            Some(true) => "yes",
            Some(false) => "**no**",
            None => "not judged",
        };
        let _ = writeln!(m, "| {what} | {goal} | {got} | {met} |");
    }
    let _ = writeln!(m, "\n| floor | loop | misses / periods | wake-up p99 µs | max µs |\n|---|---|---:|---:|---:|");
    floor_row(m, "before", &leg.floor_before);
    floor_row(m, "after", &leg.floor_after);
    bursts(m, leg);
    let period_us = 1e6 / r.rate_hz;
    match &leg.flight_loop {
        Some(l) => loop_table(m, "flight loop", l, period_us),
        None => {
            let _ = writeln!(m, "\nThe flight wrote no loop statistics (see its exit).");
        }
    }
    if let Some(l) = &leg.plant_loop {
        let who = format!("plant loop (its own {} Hz clock)", r.plant_rate_hz);
        loop_table(m, &who, l, 1e6 / r.plant_rate_hz);
    }
    extremes(m, leg);
    memory_table(m, leg);
}

/// The soak page: each leg's verdicts, floors, loops, phases and memory.
pub fn markdown(r: &SoakReport) -> String {
    use std::fmt::Write as _;
    let mut m = String::new();
    let _ = writeln!(m, "# Soak\n");
    let _ = writeln!(
        m,
        "Long realtime missions as a user runs them, each between two measurements of the host's floor ({} s of the bare loop, then {} s of cyclictest, at the flight's {} Hz period, priority and idle-latency request). Machine: {} · {} cores · Linux {} · {}.",
        r.floor_seconds, r.floor_seconds, r.rate_hz, r.machine.cpu, r.machine.cores, r.machine.kernel, r.machine.date_utc
    );
    let _ = writeln!(m, "\n![flight deadline misses per minute](misses-per-minute.png)");
    for leg in &r.legs {
        leg_section(&mut m, r, leg);
    }
    let _ = writeln!(m, "\n## Extreme values: the method\n\nPer leg, the flight's response time is kept as its maximum over each second (250 periods), in mission order. The blocks are first checked for independence (Ljung–Box over {} lags on their ranks, at 5 %): the host's interference comes in bursts, and a fit that took one burst for many independent blocks would understate the tail. Only where the check passes, a generalized-extreme-value law is fitted to the blocks by probability-weighted moments (Hosking, Wallis & Wood 1985) and its probability of a block over the period is turned into one per period. Its preconditions: the blocks independent (checked), identically distributed over the leg (the host unchanged: not checked, the steal time beside the misses says how far that held), long enough for the maximum to be in the GEV's domain, and a period beyond the blocks' range is an extrapolation. The worst observed response as a fraction of the period is in each loop's table (`max / period`).", super::evt::LAGS);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_monitors_line_gives_time_and_misses_and_minutes_split_them() {
        let line = "ground: t=  61.50 s REACH NOMINAL rsmc/rpem energy=0.1 J CIF=— |e|max=1e-3 ee=— cycles=15000 misses=7 wake p99=40 µs";
        assert_eq!(monitor_points(line), Some((61.5, 7)));
        assert_eq!(monitor_points("ground: waiting for telemetry (iceoryx2)"), None);
        let pts = [(10.0, 0), (59.0, 2), (61.0, 3), (130.0, 9)];
        assert_eq!(per_minute(&pts, 3.0), [2, 1, 6]);
    }
}
