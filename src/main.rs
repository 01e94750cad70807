//! The `sffr` command.

use clap::{Parser, Subcommand};
use msgs::config::ControllerKind;
use msgs::LaunchConfig;
use runtime::{ConfigArgs, Exit, ExitError, LogArgs};
use std::path::{Path, PathBuf};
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
        transport: sffr::bench::ipc::Transport,
        #[arg(long)]
        instance: String,
        #[arg(long, default_value_t = 0)]
        port: u16,
        #[arg(long, default_value_t = 300.0)]
        seconds: f64,
    },
    /// The flight process killed or panicking at 20, 45 and 70 s, restarted warm by the launcher:
    /// outage, lost frames, CIF against the undisturbed mission, in realtime and lockstep.
    Restart {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "restart.json")]
        out: PathBuf,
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
    /// Flight-loop timing at a fixed rate, without and with the real-time setup, beside the
    /// host's floor (the same loop with no work, and cyclictest where rt-tests is installed).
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
        /// CPU idle-latency request held during every pass (µs; negative: none).
        /// Default: the mission file's `flight.realtime.cpu_dma_latency_us`.
        #[arg(long, allow_hyphen_values = true)]
        cpu_dma_latency_us: Option<i32>,
        /// Write every pass as JSON here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum ResultsCmd {
    /// Re-run experiments (all, or those named) into docs/results/NAME/ with
    /// their provenance (a release build: `cargo run --release -- results run`).
    Run {
        /// Experiments to run (default: every one).
        names: Vec<String>,
        /// The repository root.
        #[arg(long, default_value = ".")]
        root: PathBuf,
    },
    /// Render every results page, the index and the README's headline table
    /// from the committed data (nothing re-run).
    Render {
        /// Write nothing; fail (exit 1) naming every page that differs from its data.
        #[arg(long)]
        check: bool,
        #[arg(long, default_value = ".")]
        root: PathBuf,
    },
}

#[derive(Subcommand)]
enum Command {
    /// The figures the docs quote: re-run experiments, or render their pages from the committed data.
    #[command(subcommand)]
    Results(ResultsCmd),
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
        /// Also record the four on-board topics to this MCAP file (a `ground record` process).
        #[arg(long)]
        record: Option<PathBuf>,
    },
    /// This host's real-time readiness: preemption, idle states, frequency, isolation,
    /// SMT, RT throttling, permissions — each with a verdict and its remedy.
    Doctor {
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Join DIR/flight.json and DIR/plant.json of separately started `flight run --out DIR`
    /// and `plant run --out DIR` into DIR/summary.json, as `launch` writes it.
    Summary {
        #[command(flatten)]
        config: ConfigArgs,
        /// The directory both processes wrote their reports to.
        dir: PathBuf,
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

/// Why `sffr` stopped early ([`runtime::exit`] has the codes).
#[derive(Debug, thiserror::Error)]
enum Error {
    /// The mission file, an option, an input file.
    #[error("{0}")]
    BadInput(String),
    #[error("{0}")]
    Failed(String),
    /// The mission ended early but cleanly, its summary saying why.
    #[error("mission aborted: {0}")]
    Aborted(String),
    #[error(transparent)]
    Sim(#[from] sffr::sim::SimError),
}

impl ExitError for Error {
    fn exit(&self) -> Exit {
        match self {
            Error::BadInput(_) => Exit::BadInput,
            Error::Failed(_) => Exit::Failed,
            Error::Aborted(_) => Exit::Aborted,
            Error::Sim(e) => e.exit(),
        }
    }
}

fn bad(e: impl std::fmt::Display) -> Error {
    Error::BadInput(e.to_string())
}

fn failed(e: impl std::fmt::Display) -> Error {
    Error::Failed(e.to_string())
}

/// The mission file with every law's gains checked.
fn load(args: &ConfigArgs) -> Result<(LaunchConfig, PathBuf), Error> {
    let (cfg, dir) = args.load().map_err(Error::BadInput)?;
    flight::laws::check(&cfg).map_err(bad)?;
    Ok((cfg, dir))
}

/// A law by its mission-file name; an unknown one is bad input.
fn controller(name: &str, option: &str) -> Result<ControllerKind, Error> {
    ControllerKind::from_name(name).ok_or_else(|| {
        let known: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        Error::BadInput(format!("{option}: unknown controller '{name}' ({})", known.join(", ")))
    })
}

fn controllers(names: &[String], option: &str) -> Result<Vec<ControllerKind>, Error> {
    names.iter().map(|c| controller(c, option)).collect()
}

/// `text` to `dir/name`.
fn write(dir: &Path, name: &str, text: &str) -> Result<(), Error> {
    runtime::cli::write_file(dir, name, text).map_err(Error::Failed)
}

/// `value` as pretty JSON with a final newline.
fn json(value: &impl serde::Serialize) -> Result<String, Error> {
    Ok(serde_json::to_string_pretty(value).map_err(failed)? + "\n")
}

/// A progress bar of `total` steps that a campaign's workers advance.
fn progress(total: usize, name: &str) -> std::sync::Mutex<ground::progress::Progress> {
    std::sync::Mutex::new(ground::progress::Progress::new(total as u64, name))
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Sweep { action: Some(SweepCmd::Merge { dirs, out }), .. } => sweep_merge(&dirs, &out),
        Command::Sweep { action: None, config, runs, out, controllers, shard } => {
            sweep(&config, runs, &out, &controllers, shard.as_deref())
        }
        Command::Bench(b) => bench(b),
        Command::Results(r) => results(r),
        Command::Launch { config, out, record } => launch(&config, &out, record.as_deref()),
        Command::Summary { config, dir } => summary(&config, &dir),
        Command::Doctor { json: as_json } => {
            let r = sffr::doctor::examine(Path::new("/"), &sffr::doctor::probe());
            if as_json {
                print!("{}", json(&r)?);
            } else {
                print!("{}", sffr::doctor::text(&r));
            }
            Ok(())
        }
        Command::Sim { config, out, no_timing, record, no_scene } => sim(&config, &out, !no_timing, record, no_scene),
        Command::Pareto { config, out, points, cases, conditions, controllers, noise_band, no_figures } => {
            let grid = pareto_grid(points, noise_band)?;
            pareto(&config, &out, &grid, &cases, &conditions, &controllers, no_figures)
        }
        Command::Compare { config, out, no_timing, no_figures, baselines, also } => {
            compare(&config, &out, !no_timing, !no_figures, baselines, &also)
        }
    }
}

/// `sffr results run | render`.
fn results(cmd: ResultsCmd) -> Result<(), Error> {
    use sffr::results;
    match cmd {
        ResultsCmd::Run { names, root } => {
            let chosen = if names.is_empty() {
                results::EXPERIMENTS.iter().collect::<Vec<_>>()
            } else {
                names.iter().map(|n| results::find(n)).collect::<Result<Vec<_>, _>>().map_err(Error::BadInput)?
            };
            let mut progress = ground::progress::Progress::new(chosen.len() as u64, "sffr results run");
            for e in chosen {
                let p = results::run(&root, e).map_err(Error::Failed)?;
                progress.inc(1);
                println!("{}: {} in {:.0} s", e.name, p.command, p.wall_s);
            }
            progress.finish();
            println!("now `sffr results render` and commit docs/results and README.md");
            Ok(())
        }
        ResultsCmd::Render { check, root } => {
            let stale = results::render(&root, check).map_err(Error::Failed)?;
            for p in &stale {
                println!("{} {}", if check { "differs from its data:" } else { "wrote" }, p.display());
            }
            if check && !stale.is_empty() {
                return Err(Error::Failed(format!(
                    "{} generated files differ from the committed data (sffr results render writes them)",
                    stale.len()
                )));
            }
            if stale.is_empty() {
                println!("every results page is current");
            }
            Ok(())
        }
    }
}

/// `sffr sweep merge`.
fn sweep_merge(dirs: &[PathBuf], out: &Path) -> Result<(), Error> {
    let mut shards = Vec::new();
    for d in dirs {
        let p = d.join("shard.json");
        let text =
            std::fs::read_to_string(&p).map_err(|e| Error::BadInput(format!("cannot read {}: {e}", p.display())))?;
        let shard = serde_json::from_str::<sffr::sweep::Sweep>(&text)
            .map_err(|e| Error::BadInput(format!("{}: not a sweep shard: {e}", p.display())))?;
        shards.push(shard);
    }
    let sw = sffr::sweep::merge(shards).map_err(Error::BadInput)?;
    let md = write_sweep(&sw, out)?;
    println!("{md}");
    println!("merged {} shards into {}/sweep.json, sweep.md and plots", dirs.len(), out.display());
    Ok(())
}

/// A campaign's sweep.json, sweep.md and plots; returns the markdown.
fn write_sweep(sw: &sffr::sweep::Sweep, out: &Path) -> Result<String, Error> {
    write(out, "sweep.json", &json(sw)?)?;
    let md = sffr::sweep::markdown(sw);
    write(out, "sweep.md", &md)?;
    sffr::sweep::plots(sw, out).map_err(failed)?;
    Ok(md)
}

/// `sffr sweep`, whole or one shard of it.
fn sweep(config: &ConfigArgs, runs: usize, out: &Path, names: &[String], shard: Option<&str>) -> Result<(), Error> {
    // Validate the file and the names first: bad input is exit code 2.
    load(config)?;
    let shard = shard.map(sffr::sweep::Shard::parse).transpose().map_err(Error::BadInput)?;
    let kinds = controllers(names, "--controllers")?;
    if runs == 0 {
        return Err(bad("--runs must be at least 1"));
    }
    let mine = (0..runs).filter(|&r| shard.is_none_or(|s| s.contains(r))).count();
    let progress = progress(mine * kinds.len(), "sffr sweep");
    let t0 = std::time::Instant::now();
    let sw = sffr::sweep::sweep(&config.config, &config.overrides(), runs, &kinds, shard, || {
        if let Ok(mut p) = progress.lock() {
            p.inc(1)
        }
    })
    .map_err(|e| match e {
        sffr::sweep::SweepError::Config(_) => bad(e),
        e => failed(e),
    })?;
    if let Ok(p) = progress.into_inner() {
        p.finish();
    }
    if let Some(s) = shard {
        write(out, "shard.json", &json(&sw)?)?;
        println!(
            "shard {}/{}: {mine} of {runs} runs; wrote {}/shard.json in {:.1} s (join the shards with `sffr sweep merge DIR…`)",
            s.index,
            s.count,
            out.display(),
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let md = write_sweep(&sw, out)?;
    println!("{md}");
    println!("wrote {}/sweep.json, sweep.md and plots in {:.1} s", out.display(), t0.elapsed().as_secs_f64());
    Ok(())
}

/// `sffr bench …`.
fn bench(cmd: BenchCmd) -> Result<(), Error> {
    use sffr::bench;
    match cmd {
        BenchCmd::All { config, out, quick, markdown } => bench_all(&config, &out, quick, markdown.as_deref()),
        BenchCmd::Dynamics { calls } => {
            let d = bench::all::dynamics(calls.max(100));
            print!("{}", json(&d)?);
            Ok(())
        }
        BenchCmd::ControlStep { config, cycles } => {
            let (cfg, _) = load(&config)?;
            let c = bench::all::control_step(&cfg, cycles.max(10)).map_err(Error::Failed)?;
            print!("{}", json(&c)?);
            Ok(())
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
        BenchCmd::Soak { config, minutes, out } => soak(&config, minutes, &out),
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
fn bench_all(config: &ConfigArgs, out: &Path, quick: bool, markdown: Option<&Path>) -> Result<(), Error> {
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

/// `sffr bench sim`: the mission in one process and as three, `runs` times each.
fn bench_sim(config: &ConfigArgs, runs: usize, out: Option<&Path>) -> Result<(), Error> {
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
fn soak(config: &Path, minutes: f64, out: &Path) -> Result<(), Error> {
    LaunchConfig::load(config, &[]).map_err(bad)?;
    if !(minutes >= 0.5) {
        return Err(bad("--minutes must be at least 0.5"));
    }
    let r = sffr::bench::soak::run(config, minutes, out).map_err(Error::Failed)?;
    let text = json(&r)?;
    print!("{text}");
    write(out, "soak.json", &text)?;
    if r.panics > 0 || !r.flight_exit_ok {
        return Err(Error::Failed(format!("soak failed: {} panics, flight exit ok = {}", r.panics, r.flight_exit_ok)));
    }
    Ok(())
}

/// `sffr bench loop`: our loop beside the host's floor.
fn bench_loop(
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

/// `sffr launch`: exit 0 done, 2 bad mission file, 3 aborted (summary.json says why), 1 failed.
fn launch(config: &ConfigArgs, out: &Path, record: Option<&Path>) -> Result<(), Error> {
    // Validate here once, so a bad file is one error with exit code 2.
    let (cfg, dir) = load(config)?;
    // The robot it names, so that a bad one is bad input too.
    reference::robot::flight_model(&cfg, &dir).map_err(bad)?;
    if cfg.runtime.mode == msgs::config::TimingMode::Realtime {
        let host = sffr::doctor::examine(Path::new("/"), &sffr::doctor::probe());
        match host.verdict {
            sffr::doctor::Verdict::Warn => tracing::warn!(verdict = %host.one_line(), "real-time readiness"),
            _ => tracing::info!(verdict = %host.one_line(), "real-time readiness"),
        }
    }
    let s = sffr::launch::launch(config, out, &cfg, record).map_err(Error::Failed)?;
    sffr::summary::print_summary(&s);
    println!("wrote {}/summary.json", out.display());
    match &s.aborted {
        Some(why) => Err(Error::Aborted(why.clone())),
        None => Ok(()),
    }
}

/// `sffr summary`: the halves of separately started processes joined.
fn summary(config: &ConfigArgs, dir: &Path) -> Result<(), Error> {
    let (cfg, _) = load(config)?;
    let s = sffr::summary::assemble_dir(&cfg, dir, std::time::Duration::ZERO).map_err(Error::BadInput)?;
    sffr::summary::print_summary(&s);
    println!("wrote {}/summary.json", dir.display());
    Ok(())
}

/// `sffr sim`, with `record` the mission's messages (and 3D scene) to MCAP.
fn sim(config: &ConfigArgs, out: &Path, timing: bool, record: Option<PathBuf>, no_scene: bool) -> Result<(), Error> {
    let (cfg, dir) = load(config)?;
    let opts = sffr::sim::SimOptions { timing, progress: true, ..Default::default() };
    let res = match &record {
        None => sffr::sim::run(&cfg, &dir, opts)?,
        Some(path) => sim_recorded(&cfg, &dir, opts, path, no_scene)?,
    };
    write(out, "summary.json", &json(&res.summary)?)?;
    write(out, "timeseries.csv", &res.timeseries)?;
    sffr::summary::print_summary(&res.summary);
    println!("wrote {}/summary.json and timeseries.csv", out.display());
    Ok(())
}

fn sim_recorded(
    cfg: &LaunchConfig,
    dir: &Path,
    opts: sffr::sim::SimOptions,
    path: &Path,
    no_scene: bool,
) -> Result<sffr::sim::SimOutput, Error> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| Error::Failed(format!("cannot create {}: {e}", d.display())))?;
    }
    let meta = ground::recorder::recording_metadata(cfg, "sffr sim");
    let rec = if no_scene {
        ground::McapRecorder::create(path, &meta)
    } else {
        let scene = ground::scene::Scene::new(cfg, dir).map_err(bad)?;
        ground::McapRecorder::create_with_scene(path, &meta, scene)
    };
    let mut rec = rec.map_err(failed)?;
    let res = sffr::sim::run_recorded(cfg, dir, opts, Some(&mut rec))?;
    let st = rec.finish().map_err(failed)?;
    println!(
        "recorded {} messages ({} of them on the 3D scene's channels) to {}",
        st.messages.iter().sum::<u64>() + st.scene_messages,
        st.scene_messages,
        path.display()
    );
    Ok(res)
}

fn pareto_grid(points: usize, noise_band: f64) -> Result<sffr::pareto::Grid, Error> {
    if points == 0 {
        return Err(bad("--points must be at least 1"));
    }
    if !(noise_band.is_finite() && noise_band >= 0.0) {
        return Err(Error::BadInput(format!("--noise-band must be ≥ 0, got {noise_band}")));
    }
    Ok(sffr::pareto::Grid { noise_band_sigmas: noise_band, ..sffr::pareto::Grid::new(points) })
}

/// `sffr pareto`.
fn pareto(
    config: &ConfigArgs,
    out: &Path,
    grid: &sffr::pareto::Grid,
    cases: &[String],
    conditions: &[String],
    names: &[String],
    no_figures: bool,
) -> Result<(), Error> {
    use sffr::pareto::{Condition, ParetoError, CASES};
    load(config)?;
    let kinds = controllers(names, "--controllers")?;
    let known = || CASES.iter().map(|k| k.0);
    let case_names = cases
        .iter()
        .map(|c| {
            known().find(|k| k == c).ok_or_else(|| {
                Error::BadInput(format!("--cases: no case '{c}' (cases: {})", known().collect::<Vec<_>>().join(", ")))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let conds = conditions
        .iter()
        .map(|c| {
            Condition::from_name(c).ok_or_else(|| {
                Error::BadInput(format!("--conditions: no condition '{c}' (conditions: nominal, noisy, disturbed)"))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let set = config.overrides();
    let t0 = std::time::Instant::now();
    let cfg = LaunchConfig::load(&config.config, &set).map_err(bad)?;
    let per_case = sffr::pareto::settings(&cfg, grid, &kinds).map_err(bad)?.len();
    let progress = progress(per_case * case_names.len() * conds.len(), "sffr pareto");
    let mut p = sffr::pareto::pareto(&config.config, &set, &case_names, &conds, &kinds, grid, || {
        if let Ok(mut p) = progress.lock() {
            p.inc(1)
        }
    })
    .map_err(|e| match e {
        ParetoError::Config(_) | ParetoError::Law { .. } => bad(e),
        e => failed(e),
    })?;
    if let Ok(p) = progress.into_inner() {
        p.finish();
    }
    if !no_figures {
        p.figures = sffr::pareto::plots(&p, out).map_err(failed)?;
    }
    write(out, "pareto.json", &json(&p)?)?;
    let md = sffr::pareto::markdown(&p);
    write(out, "pareto.md", &md)?;
    println!("{md}");
    println!(
        "wrote {}/pareto.json and pareto.md ({} runs) in {:.1} s",
        out.display(),
        p.points.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `sffr compare`.
fn compare(
    config: &ConfigArgs,
    out: &Path,
    timing: bool,
    figures: bool,
    baselines: bool,
    also: &[String],
) -> Result<(), Error> {
    let (cfg, dir) = load(config)?;
    let opts = sffr::sim::SimOptions { timing, timeseries_every: 0, progress: false };
    let mut extra: Vec<ControllerKind> = if baselines { sffr::compare::BASELINES.to_vec() } else { Vec::new() };
    extra.extend(controllers(also, "--also")?);
    let cmp = sffr::compare::compare(&cfg, &dir, opts, figures.then_some(out), &extra)?;
    let md = sffr::compare::markdown(&cmp);
    write(out, "compare.md", &md)?;
    write(out, "compare.json", &json(&cmp)?)?;
    println!("{md}");
    println!("wrote {}/compare.md and compare.json", out.display());
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("sffr", log, || run(cli))
}
