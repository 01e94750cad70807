//! What the flight's warm-restart checkpoint costs a cycle
//! (`flight::checkpoint`): the default mission flown in one process, each
//! cycle's journal entry, control cycle and snapshot (when due) timed
//! apart, on a region in memory as the flight process maps it.

use super::all::StepTime;
use flight::app::{FlightApp, LastCommand, Link};
use flight::checkpoint::{mission_hash, Checkpoint, Entry, Layout};
use msgs::config::LaunchConfig;
use msgs::messages::LoopStats;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CheckpointCost {
    pub snapshot_every: u64,
    pub region_bytes: usize,
    pub snapshot_bytes: usize,
    pub entry_bytes: usize,
    /// The application's cycle (telecommands, link, SAFE logic, the control step, telemetry).
    pub cycle: StepTime,
    pub journal: StepTime,
    /// The cycles that wrote one.
    pub snapshot: StepTime,
    /// (Σ journal + Σ snapshot) / cycles (µs): the checkpoint's cost per cycle.
    pub mean_per_cycle_us: f64,
}

fn us(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e6
}

/// `cycles` cycles of `cfg`'s mission (missions flown again as needed).
pub fn cost(cfg: &LaunchConfig, dir: &Path, cycles: usize) -> Result<CheckpointCost, String> {
    let per_mission = FlightApp::mission_cycles(cfg) as usize;
    let (mut cycle, mut journal, mut snapshot) = (Vec::new(), Vec::new(), Vec::new());
    let (mut layout, mut snapshot_bytes, mut entry_bytes) = (None, 0, 0);
    while cycle.len() < cycles {
        let mut plant = plant::SimPlant::new(cfg, dir).map_err(|e| e.to_string())?;
        let model = reference::robot::flight_model(cfg, dir).map_err(|e| e.to_string())?;
        let mut link = Link::for_robot(model.layout.robot);
        let first = link.take(&[plant.frame(&plant.zero())]).ok_or("no valid first frame")?;
        let mut app = FlightApp::new(cfg, model, link, first, false).map_err(|e| e.to_string())?;
        let l = Layout::for_app(&app, cfg.flight.checkpoint.snapshot_every as u64);
        let mut region = vec![0u8; l.region_bytes()];
        let mut ck = Checkpoint::format(&mut region, l, mission_hash(cfg), &first);
        let mut ports = LastCommand::default();
        let mut newest = Some(first);
        for _ in 0..per_mission.min(cycles - cycle.len()) {
            let t = Instant::now();
            entry_bytes = entry_bytes
                .max(ck.journal(app.cycles_done(), &Entry { link: app.link, frame: newest, telecommands: &[] }));
            journal.push(us(t));
            let t = Instant::now();
            let Ok(_) = app.cycle(newest.take(), &mut ports, LoopStats::default);
            cycle.push(us(t));
            let t = Instant::now();
            let n = ck.snapshot(&app);
            if n > 0 {
                snapshot.push(us(t));
                snapshot_bytes = n;
            }
            let c = ports.0.take().ok_or("no command")?;
            let u = plant.admit(&c);
            let applied = plant.advance_period(&u).map_err(|e| e.to_string())?;
            newest = app.link.take(&[plant.frame(&applied)]);
        }
        layout = Some(l);
    }
    let layout = layout.ok_or("no cycle flown")?;
    let mean_per_cycle_us = (journal.iter().sum::<f64>() + snapshot.iter().sum::<f64>()) / cycle.len() as f64;
    Ok(CheckpointCost {
        snapshot_every: layout.snapshot_every,
        region_bytes: layout.region_bytes(),
        snapshot_bytes,
        entry_bytes,
        cycle: StepTime::of(cycle),
        journal: StepTime::of(journal),
        snapshot: StepTime::of(snapshot),
        mean_per_cycle_us,
    })
}
