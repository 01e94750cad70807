//! `ground monitor --headless`: subscribes telemetry and events and prints
//! one status line per second; ends at the mission-end event.

use super::plant_proc::RuntimeError;
use super::transport::{drain, Bus};
use msgs::config::LaunchConfig;
use msgs::messages::{event, topic, Event, Telemetry};
use std::time::{Duration, Instant};

pub fn monitor_headless(cfg: &LaunchConfig, max_seconds: f64) -> Result<(), RuntimeError> {
    let bus = Bus::new(&cfg.mission.instance, "ground")?;
    let tel = bus.subscriber::<Telemetry>(topic::TELEMETRY)?;
    let ev = bus.subscriber::<Event>(topic::EVENTS)?;
    let start = Instant::now();
    let mut last: Option<Telemetry> = None;
    let mut received = 0u64;
    let mut ended = false;
    let mut next_line = start + Duration::from_secs(1);
    while !ended && start.elapsed().as_secs_f64() < max_seconds && !bus.terminated() {
        // Poll often (so the mission-end event is not missed), print once a second.
        std::thread::sleep(Duration::from_millis(20));
        drain(&tel, |t| {
            received += 1;
            last = Some(t);
        })?;
        drain(&ev, |e| {
            println!("ground: event t={:.3} s kind={} {}", e.header.sim_time_s, e.kind, e.code_str());
            if e.kind == event::MISSION_END {
                ended = true;
            }
        })?;
        if Instant::now() < next_line && !ended {
            continue;
        }
        next_line += Duration::from_secs(1);
        match &last {
            Some(t) => {
                let l = &t.loop_stats;
                let emax = t.outputs.iter().zip(&t.desired).map(|(y, d)| (y - d).abs()).fold(0.0, f64::max);
                println!(
                    "ground: t={:7.2} s {} energy={:.4} J |e|max={:.2e} ee=[{:.2e} {:.2e}] m cycles={} misses={} wake p99={:.0} µs compute p99={:.1} µs sensor age p99={:.0} µs frames={} rejected={} gaps={} telemetry={}",
                    t.header.sim_time_s,
                    if t.safe != 0 { "SAFE" } else { "NOMINAL" },
                    t.energy_j,
                    emax,
                    t.ee_error_m[0],
                    t.ee_error_m[1],
                    l.cycles,
                    l.deadline_misses,
                    l.wakeup_us.p99,
                    l.compute_us.p99,
                    l.sensor_age_us.p99,
                    t.sensor_frames,
                    t.sensor_rejected,
                    t.sensor_gaps,
                    received
                );
            }
            None => println!("ground: waiting for telemetry on sffr/{}/telemetry", cfg.mission.instance),
        }
    }
    Ok(())
}
