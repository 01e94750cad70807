//! `sffr bench …`: the benchmarks that are not criterion's.

use crate::common::{bad, json, load, write, Error};
use crate::flags::BenchCmd;
use msgs::LaunchConfig;
use runtime::ConfigArgs;
use std::path::{Path, PathBuf};

/// `sffr bench …`.
pub(crate) fn bench(cmd: BenchCmd) -> Result<(), Error> {
    use sffr::bench;
    match cmd {
        BenchCmd::All { config, out, quick, markdown } => bench_all(&config, &out, quick, markdown.as_deref()),
        BenchCmd::Dynamics { calls } => {
            let d = bench::all::dynamics(calls.max(100));
            print!("{}", json(&d)?);
            Ok(())
        }
        BenchCmd::ControlStep { config, cycles } => {
            let (cfg, dir) = load(&config)?;
            let c = bench::all::control_step(&cfg, &dir, cycles.max(10)).map_err(Error::Failed)?;
            print!("{}", json(&c)?);
            Ok(())
        }
        BenchCmd::Robots { configs, calls, cycles, rounds, out, markdown } => {
            bench_robots(&configs, (calls.max(100), cycles.max(10), rounds), &out, markdown.as_deref())
        }
        BenchCmd::Sim { config, runs, out } => bench_sim(&config, runs, out.as_deref()),
        BenchCmd::Ipc { samples } => {
            let r = bench::all::ipc(samples.max(10)).map_err(Error::Failed)?;
            print!("{}", json(&r)?);
            Ok(())
        }
        BenchCmd::IpcEcho { transport, instance, port, seconds } => {
            bench::ipc::echo(transport, &instance, port, seconds).map_err(Error::Failed)
        }
        BenchCmd::Soak { config, minutes, floor_seconds, no_hil, out } => {
            let plan = sffr::bench::soak::SoakPlan { config, minutes, floor_seconds, out, hil: !no_hil };
            soak(&plan)
        }
        BenchCmd::Restart { config, out } => {
            load(&config)?;
            let r = bench::restart::restart(&config.config, &config.overrides(), |p| {
                tracing::info!(run = p, "sffr bench restart")
            })
            .map_err(Error::Failed)?;
            std::fs::write(&out, json(&r)?)
                .map_err(|e| Error::Failed(format!("cannot write {}: {e}", out.display())))?;
            println!("{}", bench::restart::markdown(&r));
            println!("wrote {}", out.display());
            Ok(())
        }
        BenchCmd::Loop { config, rate, seconds, priority, cpu_dma_latency_us, out } => {
            bench_loop(&config, rate, seconds, priority, cpu_dma_latency_us, out)
        }
    }
}

/// `sffr bench all`: the JSON, the table, and the table into `markdown`
/// (sections other tools own, from their marker on, stay).
pub(crate) fn bench_all(config: &ConfigArgs, out: &Path, quick: bool, markdown: Option<&Path>) -> Result<(), Error> {
    use sffr::bench::all;
    let (cfg, _) = load(config)?;
    let sizes = if quick { all::Sizes::quick() } else { all::Sizes::full() };
    let r = all::all(&config.config, &config.overrides(), &cfg, sizes, |p| tracing::info!(part = p, "sffr bench all"))
        .map_err(Error::Failed)?;
    std::fs::write(out, json(&r)?).map_err(|e| Error::Failed(format!("cannot write {}: {e}", out.display())))?;
    let md = all::markdown(&r);
    if let Some(p) = markdown {
        let kept =
            std::fs::read_to_string(p).ok().and_then(|old| old.find(all::KEPT_MARKER).map(|i| old[i..].to_string()));
        let text = match kept {
            Some(k) => format!("{md}\n{k}"),
            None => md.clone(),
        };
        std::fs::write(p, text).map_err(|e| Error::Failed(format!("cannot write {}: {e}", p.display())))?;
    }
    println!("{md}");
    println!("wrote {}", out.display());
    Ok(())
}

/// `sffr bench robots`: the JSON, the table on stdout and into `markdown`.
pub(crate) fn bench_robots(
    configs: &[PathBuf],
    (calls, cycles, rounds): (usize, usize, usize),
    out: &Path,
    markdown: Option<&Path>,
) -> Result<(), Error> {
    let mut loaded = Vec::with_capacity(configs.len());
    for c in configs {
        let args = ConfigArgs { config: c.clone(), profile: Vec::new(), set: Vec::new(), instance: None };
        loaded.push((c.clone(), load(&args)?.0));
    }
    let r = sffr::bench::robots::run(&loaded, calls, cycles, rounds).map_err(Error::Failed)?;
    std::fs::write(out, json(&r)?).map_err(|e| Error::Failed(format!("cannot write {}: {e}", out.display())))?;
    let md = sffr::bench::robots::markdown(&r);
    if let Some(p) = markdown {
        std::fs::write(p, &md).map_err(|e| Error::Failed(format!("cannot write {}: {e}", p.display())))?;
    }
    println!("{md}");
    println!("wrote {}", out.display());
    Ok(())
}

/// `sffr bench sim`: the mission in one process and as three, `runs` times each.
pub(crate) fn bench_sim(config: &ConfigArgs, runs: usize, out: Option<&Path>) -> Result<(), Error> {
    let (cfg, _) = load(config)?;
    if runs == 0 {
        return Err(bad("--runs must be at least 1"));
    }
    let r = sffr::bench::all::sim_speed_runs(&config.config, &config.overrides(), &cfg, runs).map_err(Error::Failed)?;
    println!(
        "{:.0} s mission, {} runs: one process {:.3} s median = {:.0}× real time; three processes {:.3} s = {:.0}×",
        r.mission_s,
        runs,
        r.one_process_wall_s_median,
        r.mission_s / r.one_process_wall_s_median,
        r.three_processes_wall_s_median,
        r.mission_s / r.three_processes_wall_s_median
    );
    if let Some(p) = out {
        std::fs::write(p, json(&r)?).map_err(|e| Error::Failed(format!("cannot write {}: {e}", p.display())))?;
    }
    Ok(())
}

/// `sffr bench soak`.
pub(crate) fn soak(plan: &sffr::bench::soak::SoakPlan) -> Result<(), Error> {
    LaunchConfig::load(&plan.config, &[]).map_err(bad)?;
    if !(plan.minutes >= 0.5) || !(plan.floor_seconds >= 1.0) {
        return Err(bad("--minutes must be at least 0.5 and --floor-seconds at least 1"));
    }
    let r = sffr::bench::soak::run(plan).map_err(Error::Failed)?;
    let text = json(&r)?;
    write(&plan.out, "soak.json", &text)?;
    sffr::bench::soak::figure(&r, &plan.out).map_err(|e| Error::Failed(e.to_string()))?;
    print!("{}", sffr::bench::soak::markdown(&r));
    let failed: Vec<String> = r
        .legs
        .iter()
        .filter(|l| l.panics > 0 || !l.exit_ok)
        .map(|l| format!("{}: {} panics, exit ok = {}", l.name, l.panics, l.exit_ok))
        .collect();
    if !failed.is_empty() {
        return Err(Error::Failed(format!("soak failed: {}", failed.join("; "))));
    }
    Ok(())
}

/// `sffr bench loop`: our loop beside the host's floor.
pub(crate) fn bench_loop(
    config: &ConfigArgs,
    rate: f64,
    seconds: f64,
    priority: i32,
    latency_us: Option<i32>,
    out: Option<PathBuf>,
) -> Result<(), Error> {
    let (cfg, _) = load(config)?;
    if !(rate > 0.0 && seconds > 0.0) {
        return Err(bad("--rate and --seconds must be positive"));
    }
    if !(1..=99).contains(&priority) {
        return Err(bad("--priority must be 1-99"));
    }
    let latency_us = latency_us.unwrap_or(cfg.flight.realtime.cpu_dma_latency_us);
    let r = sffr::bench::looptiming::measure(&cfg, rate, seconds, priority, latency_us).map_err(Error::Failed)?;
    if let Some(p) = out {
        std::fs::write(&p, json(&r)?).map_err(|e| Error::Failed(format!("cannot write {}: {e}", p.display())))?;
    }
    Ok(())
}
