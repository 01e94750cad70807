//! `sffr`'s command line: the clap types, and the parsers that check a
//! law, case or condition by name as the option is read.

use clap::{Parser, Subcommand};
use msgs::config::ControllerKind;
use runtime::{ConfigArgs, LogArgs};
use sffr::pareto::Condition;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "sffr",
    version,
    about = "SFFR flight stack: launcher, in-process simulator, comparisons, campaigns, benchmarks"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
    #[command(flatten)]
    pub(crate) log: LogArgs,
}

#[derive(Subcommand)]
pub(crate) enum SweepCmd {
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
pub(crate) enum BenchCmd {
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
    /// How the cost grows with the robot: per mission file, its ABA and RK4 step, the control
    /// step (RPEM + RSMC, model-based RSMC) and the checkpoint's size, all in one run.
    Robots {
        /// Mission files, one robot each.
        #[arg(long, num_args = 1.., default_values = ["robots/arm9.toml", "robots/dual-arm12.toml", "robots/arm13.toml", "robots/arm13-pose.toml", "launch.toml", "robots/dual-arm20.toml"])]
        configs: Vec<PathBuf>,
        #[arg(long, default_value_t = 100_000)]
        calls: usize,
        #[arg(long, default_value_t = 10_000)]
        cycles: usize,
        /// Rounds over all robots in turn; each robot's median round is kept.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        #[arg(long, default_value = "robots-cost.json")]
        out: PathBuf,
        /// Also write the markdown table here.
        #[arg(long)]
        markdown: Option<PathBuf>,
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
    /// Long realtime missions as `sffr launch` runs them — three processes, then the plant
    /// through the HIL bridge to the rig emulator — each between two measurements of the host's
    /// floor: memory, panics, SAFE entries, misses per minute, each loop's phases.
    Soak {
        #[arg(long, default_value = "launch.toml")]
        config: PathBuf,
        /// Minutes of each leg.
        #[arg(long, default_value_t = 30.0)]
        minutes: f64,
        /// Seconds of each floor measurement (bare loop, then cyclictest).
        #[arg(long, default_value_t = 60.0)]
        floor_seconds: f64,
        /// The three-process leg only.
        #[arg(long)]
        no_hil: bool,
        /// Where soak.json and its figure go.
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
pub(crate) enum ResultsCmd {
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
pub(crate) enum Command {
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
        #[arg(long, value_delimiter = ',', default_value = "rsmc,csmc,bl-smc,st-smc,ctc-pd", value_parser = law)]
        controllers: Vec<ControllerKind>,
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
        #[arg(long, value_delimiter = ',', default_value = "capture/servo,capture/onoff,sine", value_parser = case)]
        cases: Vec<&'static str>,
        /// Conditions, comma-separated: nominal, noisy, disturbed.
        #[arg(long, value_delimiter = ',', default_value = "nominal,noisy,disturbed", value_parser = condition)]
        conditions: Vec<Condition>,
        /// Laws, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "rsmc,csmc,bl-smc,st-smc,ctc-pd", value_parser = law)]
        controllers: Vec<ControllerKind>,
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
        #[arg(long, value_delimiter = ',', value_parser = law)]
        also: Vec<ControllerKind>,
    },
}

/// A law by its mission-file name (`--controllers`, `--also`).
fn law(name: &str) -> Result<ControllerKind, String> {
    ControllerKind::from_name(name).ok_or_else(|| {
        let known: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        format!("unknown controller '{name}' ({})", known.join(", "))
    })
}

/// One of the paper's cases by name (`--cases`).
fn case(name: &str) -> Result<&'static str, String> {
    let known = || sffr::compare::CASES.iter().map(|c| c.0);
    known()
        .find(|k| *k == name)
        .ok_or_else(|| format!("no case '{name}' (cases: {})", known().collect::<Vec<_>>().join(", ")))
}

/// A condition by name (`--conditions`).
fn condition(name: &str) -> Result<Condition, String> {
    Condition::from_name(name).ok_or_else(|| {
        let known: Vec<&str> = Condition::ALL.iter().map(|c| c.name()).collect();
        format!("no condition '{name}' (conditions: {})", known.join(", "))
    })
}
