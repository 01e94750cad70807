//! The `sffr` command.

use clap::{Parser, Subcommand};
use msgs::LaunchConfig;
use runtime::{ConfigArgs, LogArgs};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "sffr",
    version,
    about = "SFFR flight stack: launcher, in-process simulator, comparisons, campaigns, benchmarks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    log: LogArgs,
}

#[derive(Subcommand)]
enum SweepCmd {
    /// Join the outputs of `sweep --shard K/M` (every K once) into the
    /// sweep.json, sweep.md and plots an unsharded run writes.
    Merge {
        /// Shard output directories (each holds shard.json).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchCmd {
    /// The whole performance report in one run: dynamics, control step, IPC, loop, simulation speed.
    All {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "bench.json")]
        out: PathBuf,
        /// Tiny counts: checks that every part runs (CI), not its speed.
        #[arg(long)]
        quick: bool,
        /// Also write the markdown table here.
        #[arg(long)]
        markdown: Option<PathBuf>,
    },
    /// Dynamics per call (H, bias, ABA, RK4) over random states.
    Dynamics {
        #[arg(long, default_value_t = 200_000)]
        calls: usize,
    },
    /// Control step, RPEM + RSMC against model-based RSMC.
    ControlStep {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value_t = 20_000)]
        cycles: usize,
    },
    /// Simulation speed: the mission in one process and as three processes, lockstep, `--runs` times each (medians).
    Sim {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// Write the runs and medians as JSON here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// IPC one-way latency between two processes: iceoryx2, Zenoh, UDP.
    Ipc {
        #[arg(long, default_value_t = 20_000)]
        samples: usize,
    },
    /// The echo side of `bench ipc` (started by it).
    #[command(hide = true)]
    IpcEcho {
        #[arg(long, value_enum)]
        transport: sffr::runtime::ipc_bench::Transport,
        #[arg(long)]
        instance: String,
        #[arg(long, default_value_t = 0)]
        port: u16,
        #[arg(long, default_value_t = 300.0)]
        seconds: f64,
    },
    /// One long realtime mission as separate processes: memory, panics, misses, SAFE entries.
    Soak {
        #[arg(long, default_value = "launch.toml")]
        config: PathBuf,
        #[arg(long, default_value_t = 10.0)]
        minutes: f64,
        #[arg(long, default_value = "out/soak")]
        out: PathBuf,
    },
    /// Flight-loop timing at a fixed rate, cyclictest-style, without and with the real-time setup.
    Loop {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        #[arg(long, default_value_t = 30.0)]
        seconds: f64,
        /// SCHED_FIFO priority for the real-time pass.
        #[arg(long, default_value_t = 80)]
        priority: i32,
        /// Write both passes as JSON here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Benchmarks that are not criterion micro-benchmarks.
    #[command(subcommand)]
    Bench(BenchCmd),
    /// Start plant, flight and ground as separate processes and run the mission
    /// (exit 0 done, 2 bad mission file, 3 aborted with summary.json saying why, 1 failed).
    Launch {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/launch")]
        out: PathBuf,
        /// Also record every topic to this MCAP file (a `ground record` process).
        #[arg(long)]
        record: Option<PathBuf>,
    },
    /// Run one mission in one process, lockstep; write summary.json and timeseries.csv.
    Sim {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/sim")]
        out: PathBuf,
        /// Leave compute-time figures out so that the summary is byte-identical across runs.
        #[arg(long)]
        no_timing: bool,
        /// Also write the mission's messages to this MCAP file, with its 3D
        /// scene in Foxglove's schemas (and the URDF beside it).
        #[arg(long)]
        record: Option<PathBuf>,
        /// Leave the 3D scene out of the recording.
        #[arg(long, requires = "record")]
        no_scene: bool,
    },
    /// Monte-Carlo robustness campaign over model, target, sensor, actuator and rate mismatch.
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepCmd>,
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value_t = 200)]
        runs: usize,
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Controllers, comma-separated (default: all five).
        #[arg(long, value_delimiter = ',', default_value = "rsmc,csmc,bl-smc,st-smc,ctc-pd")]
        controllers: Vec<String>,
        /// Run only shard K of M (0 ≤ K < M; run r belongs to shard r mod M)
        /// and write OUT/shard.json for `sffr sweep merge`.
        #[arg(long, value_name = "K/M")]
        shard: Option<String>,
    },
    /// Each law's robustness knob swept (log grid) on the paper's cases, nominal, noisy and disturbed: fronts of CIF against tracking.
    Pareto {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/pareto")]
        out: PathBuf,
        /// Knob values per law (log grid; RSMC: this many η0 × 3 s*_act).
        #[arg(long, default_value_t = 7)]
        points: usize,
        /// Cases, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "capture/servo,capture/onoff,sine")]
        cases: Vec<String>,
        /// Conditions, comma-separated: nominal, noisy, disturbed.
        #[arg(long, value_delimiter = ',', default_value = "nominal,noisy,disturbed")]
        conditions: Vec<String>,
        /// Laws, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "rsmc,csmc,bl-smc,st-smc,ctc-pd")]
        controllers: Vec<String>,
        /// Also RSMC with its noise band of this many σ̂ (`rsmc-nb`, η0 swept); 0 leaves it out.
        #[arg(long, default_value_t = 1.5)]
        noise_band: f64,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
    },
    /// CSMC vs RSMC on capture/servo, capture/onoff and sine: the paper's Tables 1-2.
    Compare {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        #[arg(long)]
        no_timing: bool,
        /// Skip the report figures (PNG) of each case.
        #[arg(long)]
        no_figures: bool,
        /// Also run the chattering-free baselines bl-smc, st-smc and ctc-pd.
        #[arg(long)]
        baselines: bool,
        /// Also run these laws (comma-separated mission.controller names, e.g. tanh-smc).
        #[arg(long, value_delimiter = ',')]
        also: Vec<String>,
    },
}

/// The mission file with every law's gains checked.
fn load(args: &ConfigArgs) -> Result<(LaunchConfig, PathBuf), String> {
    let (cfg, dir) = args.load()?;
    flight::laws::check(&cfg).map_err(|e| e.to_string())?;
    Ok((cfg, dir))
}

use msgs::config::ControllerKind;
use runtime::cli::write_file as write;

/// A law by its mission-file name; an unknown one is bad input (exit 2).
fn controller(name: &str, option: &str) -> Result<ControllerKind, (String, u8)> {
    ControllerKind::from_name(name).ok_or_else(|| {
        let known: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        (format!("{option}: unknown controller '{name}' ({})", known.join(", ")), 2)
    })
}

fn sim_error(e: sffr::sim::SimError) -> (String, u8) {
    let code = e.exit_code();
    (e.to_string(), code)
}

fn run(cli: Cli) -> Result<(), (String, u8)> {
    match cli.command {
        Command::Sweep { action: Some(SweepCmd::Merge { dirs, out }), .. } => {
            let mut shards = Vec::new();
            for d in &dirs {
                let p = d.join("shard.json");
                let text = std::fs::read_to_string(&p).map_err(|e| (format!("cannot read {}: {e}", p.display()), 2))?;
                shards.push(
                    serde_json::from_str::<sffr::sweep::Sweep>(&text)
                        .map_err(|e| (format!("{}: not a sweep shard: {e}", p.display()), 2))?,
                );
            }
            let sw = sffr::sweep::merge(shards).map_err(|e| (e, 2))?;
            let json = serde_json::to_string_pretty(&sw).map_err(|e| (e.to_string(), 1))?;
            write(&out, "sweep.json", &(json + "\n")).map_err(|e| (e, 1))?;
            let md = sffr::sweep::markdown(&sw);
            write(&out, "sweep.md", &md).map_err(|e| (e, 1))?;
            sffr::sweep::plots(&sw, &out).map_err(|e| (e.to_string(), 1))?;
            println!("{md}");
            println!("merged {} shards into {}/sweep.json, sweep.md and plots", dirs.len(), out.display());
            Ok(())
        }
        Command::Sweep { action: None, config, runs, out, controllers, shard } => {
            // Validate the file and the names first: bad input is exit code 2.
            load(&config).map_err(|e| (e, 2))?;
            let shard = shard.as_deref().map(sffr::sweep::Shard::parse).transpose().map_err(|e| (e, 2))?;
            let mut kinds = Vec::new();
            for c in &controllers {
                let k = controller(c, "--controllers")?;
                kinds.push(k);
            }
            if runs == 0 {
                return Err(("--runs must be at least 1".into(), 2));
            }
            let set = config.overrides();
            let mine = (0..runs).filter(|&r| shard.is_none_or(|s| s.contains(r))).count();
            let progress =
                std::sync::Mutex::new(ground::progress::Progress::new((mine * kinds.len()) as u64, "sffr sweep"));
            let t0 = std::time::Instant::now();
            let sw = sffr::sweep::sweep(&config.config, &set, runs, &kinds, shard, || {
                if let Ok(mut p) = progress.lock() {
                    p.inc(1)
                }
            })
            .map_err(|e| match e {
                sffr::sweep::SweepError::Config(_) => (e.to_string(), 2),
                e => (e.to_string(), 1),
            })?;
            if let Ok(p) = progress.into_inner() {
                p.finish();
            }
            let json = serde_json::to_string_pretty(&sw).map_err(|e| (e.to_string(), 1))?;
            if let Some(s) = shard {
                write(&out, "shard.json", &(json + "\n")).map_err(|e| (e, 1))?;
                println!("shard {}/{}: {mine} of {runs} runs; wrote {}/shard.json in {:.1} s (join the shards with `sffr sweep merge DIR…`)", s.index, s.count, out.display(), t0.elapsed().as_secs_f64());
                return Ok(());
            }
            write(&out, "sweep.json", &(json + "\n")).map_err(|e| (e, 1))?;
            let md = sffr::sweep::markdown(&sw);
            write(&out, "sweep.md", &md).map_err(|e| (e, 1))?;
            sffr::sweep::plots(&sw, &out).map_err(|e| (e.to_string(), 1))?;
            println!("{md}");
            println!("wrote {}/sweep.json, sweep.md and plots in {:.1} s", out.display(), t0.elapsed().as_secs_f64());
            Ok(())
        }
        Command::Bench(BenchCmd::All { config, out, quick, markdown }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            let sizes =
                if quick { sffr::runtime::bench_all::Sizes::quick() } else { sffr::runtime::bench_all::Sizes::full() };
            let r = sffr::runtime::bench_all::all(&config.config, &config.overrides(), &cfg, sizes, |p| {
                tracing::info!(part = p, "sffr bench all")
            })
            .map_err(|e| (e, 1))?;
            let json = serde_json::to_string_pretty(&r).map_err(|e| (e.to_string(), 1))?;
            std::fs::write(&out, json + "\n").map_err(|e| (format!("cannot write {}: {e}", out.display()), 1))?;
            let md = sffr::runtime::bench_all::markdown(&r);
            if let Some(p) = markdown {
                // Sections other tools own (the peers table) stay, from their marker on.
                let kept = std::fs::read_to_string(&p)
                    .ok()
                    .and_then(|old| old.find(sffr::runtime::bench_all::KEPT_MARKER).map(|i| old[i..].to_string()));
                let text = match kept {
                    Some(k) => format!("{md}\n{k}"),
                    None => md.clone(),
                };
                std::fs::write(&p, text).map_err(|e| (format!("cannot write {}: {e}", p.display()), 1))?;
            }
            println!("{md}");
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::Bench(BenchCmd::Dynamics { calls }) => {
            let d = sffr::runtime::bench_all::dynamics(calls.max(100));
            println!("{}", serde_json::to_string_pretty(&d).map_err(|e| (e.to_string(), 1))?);
            Ok(())
        }
        Command::Bench(BenchCmd::ControlStep { config, cycles }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            let c = sffr::runtime::bench_all::control_step(&cfg, cycles.max(10)).map_err(|e| (e, 1))?;
            println!("{}", serde_json::to_string_pretty(&c).map_err(|e| (e.to_string(), 1))?);
            Ok(())
        }
        Command::Bench(BenchCmd::Sim { config, runs, out }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            if runs == 0 {
                return Err(("--runs must be at least 1".into(), 2));
            }
            let r = sffr::runtime::bench_all::sim_speed_runs(&config.config, &config.overrides(), &cfg, runs)
                .map_err(|e| (e, 1))?;
            println!(
                "{:.0} s mission, {} runs: one process {:.3} s median = {:.0}× real time; three processes {:.3} s = {:.0}×",
                r.mission_s, runs, r.one_process_wall_s_median, r.mission_s / r.one_process_wall_s_median, r.three_processes_wall_s_median, r.mission_s / r.three_processes_wall_s_median
            );
            if let Some(p) = out {
                let json = serde_json::to_string_pretty(&r).map_err(|e| (e.to_string(), 1))?;
                std::fs::write(&p, json + "\n").map_err(|e| (format!("cannot write {}: {e}", p.display()), 1))?;
            }
            Ok(())
        }
        Command::Bench(BenchCmd::Ipc { samples }) => {
            let r = sffr::runtime::bench_all::ipc(samples.max(10)).map_err(|e| (e, 1))?;
            println!("{}", serde_json::to_string_pretty(&r).map_err(|e| (e.to_string(), 1))?);
            Ok(())
        }
        Command::Bench(BenchCmd::IpcEcho { transport, instance, port, seconds }) => {
            sffr::runtime::ipc_bench::echo(transport, &instance, port, seconds).map_err(|e| (e, 1))
        }
        Command::Bench(BenchCmd::Soak { config, minutes, out }) => {
            LaunchConfig::load(&config, &[]).map_err(|e| (e.to_string(), 2))?;
            if !(minutes >= 0.5) {
                return Err(("--minutes must be at least 0.5".into(), 2));
            }
            let r = sffr::runtime::soak::run(&config, minutes, &out).map_err(|e| (e, 1))?;
            let json = serde_json::to_string_pretty(&r).map_err(|e| (e.to_string(), 1))?;
            println!("{json}");
            write(&out, "soak.json", &json).map_err(|e| (e, 1))?;
            if r.panics > 0 || !r.flight_exit_ok {
                return Err((format!("soak failed: {} panics, flight exit ok = {}", r.panics, r.flight_exit_ok), 1));
            }
            Ok(())
        }
        Command::Bench(BenchCmd::Loop { config, rate, seconds, priority, out }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            if !(rate > 0.0 && seconds > 0.0) {
                return Err(("--rate and --seconds must be positive".into(), 2));
            }
            let (plain, _) = sffr::runtime::bench_loop::run(&cfg, rate, seconds, None).map_err(|e| (e, 1))?;
            sffr::runtime::bench_loop::print("normal scheduling", &plain);
            let rt =
                msgs::config::RealtimeSetup { sched_fifo_priority: priority, mlockall: true, cpu_affinity: Vec::new() };
            let (fifo, warnings) =
                sffr::runtime::bench_loop::run(&cfg, rate, seconds, Some(&rt)).map_err(|e| (e, 1))?;
            for w in &warnings {
                tracing::warn!(what = %w, "real-time setup refused; measured without it");
            }
            sffr::runtime::bench_loop::print(&format!("SCHED_FIFO {priority} + mlockall"), &fifo);
            if let Some(p) = out {
                let j = serde_json::json!({ "rate_hz": rate, "seconds": seconds, "normal": plain, "realtime": fifo, "realtime_warnings": warnings });
                std::fs::write(&p, serde_json::to_string_pretty(&j).unwrap_or_default())
                    .map_err(|e| (format!("cannot write {}: {e}", p.display()), 1))?;
            }
            Ok(())
        }
        Command::Launch { config, out, record } => {
            // Validate here once, so a bad file is one error with exit code 2.
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            // The planned motion's nominal energy, for the monitor's CIF so far.
            let planned = reference::PlannedMission::new(&cfg, &dir).map_err(|e| (e.to_string(), 2))?;
            let s =
                sffr::runtime::launch::launch(&config, &out, &cfg, record.as_deref(), Some(planned.nominal.energy_j))
                    .map_err(|e| (e, 1))?;
            sffr::summary::print_summary(&s);
            println!("wrote {}/summary.json", out.display());
            match &s.aborted {
                Some(why) => Err((format!("mission aborted: {why}"), 3)),
                None => Ok(()),
            }
        }
        Command::Sim { config, out, no_timing, record, no_scene } => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let opts = sffr::sim::SimOptions { timing: !no_timing, progress: true, ..Default::default() };
            let res = match &record {
                None => sffr::sim::run(&cfg, &dir, opts).map_err(sim_error)?,
                Some(path) => {
                    if let Some(d) = path.parent() {
                        std::fs::create_dir_all(d).map_err(|e| (format!("cannot create {}: {e}", d.display()), 1))?;
                    }
                    let meta = ground::recorder::recording_metadata(&cfg, "sffr sim");
                    let rec = if no_scene {
                        ground::McapRecorder::create(path, &meta)
                    } else {
                        let scene = ground::scene::Scene::new(&cfg, &dir).map_err(|e| (e.to_string(), 2))?;
                        ground::McapRecorder::create_with_scene(path, &meta, scene)
                    };
                    let mut rec = rec.map_err(|e| (e.to_string(), 1))?;
                    let res = sffr::sim::run_recorded(&cfg, &dir, opts, Some(&mut rec)).map_err(sim_error)?;
                    let st = rec.finish().map_err(|e| (e.to_string(), 1))?;
                    println!(
                        "recorded {} messages ({} of them on the 3D scene's channels) to {}",
                        st.messages.iter().sum::<u64>() + st.scene_messages,
                        st.scene_messages,
                        path.display()
                    );
                    res
                }
            };
            let json = serde_json::to_string_pretty(&res.summary).map_err(|e| (e.to_string(), 1))?;
            write(&out, "summary.json", &(json + "\n")).map_err(|e| (e, 1))?;
            write(&out, "timeseries.csv", &res.timeseries).map_err(|e| (e, 1))?;
            sffr::summary::print_summary(&res.summary);
            println!("wrote {}/summary.json and timeseries.csv", out.display());
            Ok(())
        }
        Command::Pareto { config, out, points, cases, conditions, controllers, noise_band, no_figures } => {
            load(&config).map_err(|e| (e, 2))?;
            if points == 0 {
                return Err(("--points must be at least 1".into(), 2));
            }
            let mut kinds = Vec::new();
            for c in &controllers {
                kinds.push(controller(c, "--controllers")?);
            }
            let mut case_names = Vec::new();
            for c in &cases {
                let known = sffr::pareto::CASES.iter().map(|k| k.0);
                let name = known.clone().find(|k| k == c).ok_or_else(|| {
                    (format!("--cases: no case '{c}' (cases: {})", known.collect::<Vec<_>>().join(", ")), 2)
                })?;
                case_names.push(name);
            }
            let mut conds = Vec::new();
            for c in &conditions {
                conds.push(sffr::pareto::Condition::from_name(c).ok_or_else(|| {
                    (format!("--conditions: no condition '{c}' (conditions: nominal, noisy, disturbed)"), 2)
                })?);
            }
            if !(noise_band.is_finite() && noise_band >= 0.0) {
                return Err((format!("--noise-band must be ≥ 0, got {noise_band}"), 2));
            }
            let grid = sffr::pareto::Grid { noise_band_sigmas: noise_band, ..sffr::pareto::Grid::new(points) };
            let set = config.overrides();
            let t0 = std::time::Instant::now();
            let per_case = sffr::pareto::settings(
                &LaunchConfig::load(&config.config, &set).map_err(|e| (e.to_string(), 2))?,
                &grid,
                &kinds,
            )
            .map_err(|e| (e.to_string(), 2))?
            .len();
            let progress = std::sync::Mutex::new(ground::progress::Progress::new(
                (per_case * case_names.len() * conds.len()) as u64,
                "sffr pareto",
            ));
            let mut p = sffr::pareto::pareto(&config.config, &set, &case_names, &conds, &kinds, &grid, || {
                if let Ok(mut p) = progress.lock() {
                    p.inc(1)
                }
            })
            .map_err(|e| match e {
                sffr::pareto::ParetoError::Config(_) | sffr::pareto::ParetoError::Law { .. } => (e.to_string(), 2),
                e => (e.to_string(), 1),
            })?;
            if let Ok(p) = progress.into_inner() {
                p.finish();
            }
            if !no_figures {
                p.figures = sffr::pareto::plots(&p, &out).map_err(|e| (e.to_string(), 1))?;
            }
            let json = serde_json::to_string_pretty(&p).map_err(|e| (e.to_string(), 1))?;
            write(&out, "pareto.json", &(json + "\n")).map_err(|e| (e, 1))?;
            let md = sffr::pareto::markdown(&p);
            write(&out, "pareto.md", &md).map_err(|e| (e, 1))?;
            println!("{md}");
            println!(
                "wrote {}/pareto.json and pareto.md ({} runs) in {:.1} s",
                out.display(),
                p.points.len(),
                t0.elapsed().as_secs_f64()
            );
            Ok(())
        }
        Command::Compare { config, out, no_timing, no_figures, baselines, also } => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let opts = sffr::sim::SimOptions { timing: !no_timing, timeseries_every: 0, progress: false };
            let mut extra: Vec<ControllerKind> = if baselines { sffr::compare::BASELINES.to_vec() } else { Vec::new() };
            for name in &also {
                extra.push(controller(name, "--also")?);
            }
            let cmp = sffr::compare::compare(&cfg, &dir, opts, (!no_figures).then_some(out.as_path()), &extra)
                .map_err(sim_error)?;
            let md = sffr::compare::markdown(&cmp);
            let json = serde_json::to_string_pretty(&cmp).map_err(|e| (e.to_string(), 1))?;
            write(&out, "compare.md", &md).map_err(|e| (e, 1))?;
            write(&out, "compare.json", &(json + "\n")).map_err(|e| (e, 1))?;
            println!("{md}");
            println!("wrote {}/compare.md and compare.json", out.display());
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("sffr", log, || run(cli))
}
