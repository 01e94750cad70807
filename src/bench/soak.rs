//! `sffr bench soak`: one long realtime mission as separate plant and
//! flight processes; reports their resident memory early and late, panics
//! seen on their stderr, deadline misses and SAFE entries.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn rss_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines().find(|l| l.starts_with("VmRSS:"))?.split_whitespace().nth(1)?.parse().ok()
}

#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct SoakReport {
    pub minutes: f64,
    pub plant_rss_kib: (u64, u64),
    pub flight_rss_kib: (u64, u64),
    pub panics: usize,
    pub cycles: u64,
    pub deadline_misses: u64,
    pub safe_entries: u64,
    pub wakeup_p99_us: f64,
    pub wakeup_max_us: f64,
    pub flight_exit_ok: bool,
}

pub fn run(config: &Path, minutes: f64, out_dir: &Path) -> Result<SoakReport, String> {
    let inst = format!("soak{}", std::process::id());
    let dur = format!("mission.duration_s={}", minutes * 60.0);
    let common = |c: &mut Command| {
        c.arg("--config").arg(config).args(["--set", "runtime.mode=realtime", "--set", &dur, "--instance", &inst]);
    };
    let mut p = Command::new(crate::launch::sibling("plant")?);
    p.args(["run", "--out"]).arg(out_dir);
    common(&mut p);
    let mut plant = p.stderr(Stdio::piped()).stdout(Stdio::null()).spawn().map_err(|e| e.to_string())?;
    let mut f = Command::new(crate::launch::sibling("flight")?);
    f.args(["run", "--out"]).arg(out_dir);
    common(&mut f);
    let mut flight = f.stderr(Stdio::piped()).stdout(Stdio::null()).spawn().map_err(|e| e.to_string())?;
    std::thread::sleep(Duration::from_secs(5));
    let early = (rss_kib(plant.id()).unwrap_or(0), rss_kib(flight.id()).unwrap_or(0));
    let end = Instant::now() + Duration::from_secs_f64(minutes * 60.0 - 10.0);
    let mut late = early;
    while Instant::now() < end {
        std::thread::sleep(Duration::from_secs(1));
        if let (Some(a), Some(b)) = (rss_kib(plant.id()), rss_kib(flight.id())) {
            late = (a, b);
        }
    }
    let status = flight.wait().map_err(|e| e.to_string())?;
    let _ = plant.wait();
    let mut err = String::new();
    for c in [&mut plant, &mut flight] {
        if let Some(mut s) = c.stderr.take() {
            let _ = s.read_to_string(&mut err);
        }
    }
    // No report, or one without loop statistics, is a failed soak — never
    // "0 cycles, 0 misses".
    let path = out_dir.join("flight.json");
    let tail = || err.lines().rev().take(5).collect::<Vec<_>>().join(" | ");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!("soak: the flight wrote no {} ({e}; flight {status}; stderr: {})", path.display(), tail())
    })?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("soak: {} is not JSON: {e}", path.display()))?;
    let l = &summary["loop"];
    let u =
        |k: &str| l[k].as_u64().ok_or_else(|| format!("soak: {} has no loop.{k} (flight {status})", path.display()));
    let f = |k: &str| {
        l["wakeup_us"][k].as_f64().ok_or_else(|| format!("soak: {} has no loop.wakeup_us.{k}", path.display()))
    };
    Ok(SoakReport {
        minutes,
        plant_rss_kib: (early.0, late.0),
        flight_rss_kib: (early.1, late.1),
        panics: err.matches("panicked").count(),
        cycles: u("cycles")?,
        deadline_misses: u("deadline_misses")?,
        safe_entries: u("safe_entries")?,
        wakeup_p99_us: f("p99")?,
        wakeup_max_us: f("max")?,
        flight_exit_ok: status.success(),
    })
}
