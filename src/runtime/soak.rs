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

#[derive(Debug, serde::Serialize)]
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
    let mut p = Command::new(super::launch::sibling("plant")?);
    p.args(["run", "--out"]).arg(out_dir);
    common(&mut p);
    let mut plant = p.stderr(Stdio::piped()).stdout(Stdio::null()).spawn().map_err(|e| e.to_string())?;
    let mut f = Command::new(super::launch::sibling("flight")?);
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
    let summary: serde_json::Value = std::fs::read_to_string(out_dir.join("flight.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    let l = &summary["loop"];
    Ok(SoakReport {
        minutes,
        plant_rss_kib: (early.0, late.0),
        flight_rss_kib: (early.1, late.1),
        panics: err.matches("panicked").count(),
        cycles: l["cycles"].as_u64().unwrap_or(0),
        deadline_misses: l["deadline_misses"].as_u64().unwrap_or(0),
        safe_entries: l["safe_entries"].as_u64().unwrap_or(0),
        wakeup_p99_us: l["wakeup_us"]["p99"].as_f64().unwrap_or(0.0),
        wakeup_max_us: l["wakeup_us"]["max"].as_f64().unwrap_or(0.0),
        flight_exit_ok: status.success(),
    })
}
