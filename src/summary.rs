//! `summary.json` of a mission run as separate processes: the flight's
//! `flight.json` and the plant's `plant.json` joined.

use msgs::config::LaunchConfig;
use msgs::summary::{FlightReport, PlantReport, Summary};
use std::path::Path;
use std::time::{Duration, Instant};

fn read<T: serde::de::DeserializeOwned>(p: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}

/// Join `dir/flight.json` and `dir/plant.json` into `dir/summary.json`,
/// waiting up to `wait` for the plant's half (it writes after the END
/// command). Returns the summary.
pub fn assemble_dir(cfg: &LaunchConfig, dir: &Path, wait: Duration) -> Result<Summary, String> {
    let s = join_dir(cfg, dir, wait)?;
    write_summary(dir, &s)?;
    Ok(s)
}

/// `dir/summary.json`.
pub fn write_summary(dir: &Path, s: &Summary) -> Result<(), String> {
    let json = serde_json::to_string_pretty(s).map_err(|e| e.to_string())?;
    runtime::cli::write_file(dir, "summary.json", &(json + "\n"))
}

/// The two halves in `dir` joined (the plant's waited for up to `wait`).
pub fn join_dir(cfg: &LaunchConfig, dir: &Path, wait: Duration) -> Result<Summary, String> {
    let flight: FlightReport = read(&dir.join("flight.json"))?;
    let t = Instant::now();
    let plant_path = dir.join("plant.json");
    while !plant_path.exists() && t.elapsed() < wait {
        std::thread::sleep(Duration::from_millis(10));
    }
    let plant: PlantReport = read(&plant_path)?;
    Ok(Summary::assemble(cfg, flight, plant))
}

/// One line of figures for the terminal.
pub fn print_summary(s: &Summary) {
    println!(
        "{} {} {} {}: energy {:.4} J, nominal {:.4} J, CIF {:.3}, success {}{}",
        s.scenario,
        s.controller,
        s.estimator,
        s.base_actuators,
        s.energy_j,
        s.nominal_energy_j,
        s.cif,
        s.success,
        s.real_time_factor.map(|r| format!(", {r:.0}× real time")).unwrap_or_default()
    );
    if let Some(l) = &s.r#loop {
        println!("{}", runtime::stats::loop_line(l));
    }
}
