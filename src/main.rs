//! The `sffr` command.

use clap::{Parser, Subcommand};
use msgs::LaunchConfig;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "sffr", version, about = "SFFR flight stack: simulator, comparisons, launcher")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct ConfigArgs {
    /// Mission file.
    #[arg(long, default_value = "launch.toml")]
    config: PathBuf,
    /// Override a mission-file value by dotted path, e.g. mission.controller=csmc.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Service-name instance (overrides mission.instance): sffr/<instance>/<topic>.
    #[arg(long)]
    instance: Option<String>,
}

#[derive(Subcommand)]
enum PlantCmd {
    /// Run the simulated plant on the on-board services.
    Run {
        #[command(flatten)]
        config: ConfigArgs,
    },
    /// Stand in for the plant: bridge the on-board services to a rig over UDP.
    Hil {
        #[command(flatten)]
        config: ConfigArgs,
        /// The rig, udp://HOST:PORT (default: runtime.rig).
        #[arg(long)]
        rig: Option<String>,
    },
    /// A rig that runs the simulated dynamics behind the HIL protocol.
    RigEmulator {
        #[command(flatten)]
        config: ConfigArgs,
        /// Where to listen, udp://HOST:PORT.
        #[arg(long)]
        listen: String,
        /// Exit after this long without a datagram (s).
        #[arg(long, default_value_t = 30.0)]
        idle_timeout_s: f64,
    },
}

#[derive(Subcommand)]
enum FlightCmd {
    /// Run the flight controller loop; writes DIR/summary.json at the end.
    Run {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/flight")]
        out: PathBuf,
        #[arg(long)]
        no_timing: bool,
    },
}

#[derive(Subcommand)]
enum GroundCmd {
    /// Live monitor: a terminal view (q quits), or one status line per second.
    Monitor {
        #[command(flatten)]
        config: ConfigArgs,
        /// Status lines instead of the terminal view (also when stdout is not a terminal).
        #[arg(long)]
        headless: bool,
        /// Watch from another machine: the bridge's Zenoh endpoint, tcp/HOST:PORT.
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
        /// Stop after this many seconds (default: mission end).
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
    },
    /// Record every topic to an MCAP file until the mission ends.
    Record {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/run.mcap")]
        out: PathBuf,
        /// Record from another machine over Zenoh (telemetry and events only).
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
    },
    /// Vehicle side of the off-board link: telemetry and events out over Zenoh.
    Bridge {
        #[command(flatten)]
        config: ConfigArgs,
        /// Where ground stations connect, tcp/HOST:PORT.
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        listen: String,
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
        /// Keep the link up this long after the mission ends (s).
        #[arg(long, default_value_t = 1.0)]
        linger_s: f64,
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
    /// The plant process (truth).
    #[command(subcommand)]
    Plant(PlantCmd),
    /// The flight process.
    #[command(subcommand)]
    Flight(FlightCmd),
    /// The ground segment.
    #[command(subcommand)]
    Ground(GroundCmd),
    /// Benchmarks that are not criterion micro-benchmarks.
    #[command(subcommand)]
    Bench(BenchCmd),
    /// Start plant, flight and ground as separate processes and run the mission.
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
        /// Also write the mission's messages to this MCAP file.
        #[arg(long)]
        record: Option<PathBuf>,
    },
    /// The paper's figures (PNG) and tables (report.md) from MCAP recordings, side by side.
    Report {
        /// One or more recordings (e.g. a CSMC and an RSMC run of the same case).
        #[arg(required = true)]
        recordings: Vec<PathBuf>,
        #[arg(long, default_value = "out/report")]
        out: PathBuf,
        #[arg(long, default_value = "SFFR mission report")]
        title: String,
    },
    /// Monte-Carlo robustness campaign over model, target, sensor, actuator and rate mismatch.
    Sweep {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value_t = 200)]
        runs: usize,
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Controllers, comma-separated (default: all five).
        #[arg(long, value_delimiter = ',', default_value = "rsmc,csmc,bl-smc,st-smc,ctc-pd")]
        controllers: Vec<String>,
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
    },
}

fn load(args: &ConfigArgs) -> Result<(LaunchConfig, PathBuf), String> {
    let mut set = args.set.clone();
    if let Some(i) = &args.instance {
        set.push(format!("mission.instance={i}"));
    }
    let cfg = LaunchConfig::load(&args.config, &set).map_err(|e| e.to_string())?;
    let dir = args.config.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok((cfg, dir))
}

fn write(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let p = dir.join(name);
    std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))
}

/// A robot or mission the mission file names but that cannot be built
/// (missing or bad URDF) is bad input: exit code 2, like a bad file.
fn sim_error(e: sffr::sim::SimError) -> (String, u8) {
    let code = if matches!(e, sffr::sim::SimError::Setup(_)) { 2 } else { 1 };
    (e.to_string(), code)
}

fn runtime_error(e: sffr::runtime::plant_proc::RuntimeError) -> (String, u8) {
    let code = if matches!(e, sffr::runtime::plant_proc::RuntimeError::Setup(_)) { 2 } else { 1 };
    (e.to_string(), code)
}

fn check_endpoint(e: Option<&str>) -> Result<(), (String, u8)> {
    match e {
        Some(e) => ground::link::check_endpoint(e).map_err(|e| (e.to_string(), 2)),
        None => Ok(()),
    }
}

fn print_summary(s: &sffr::summary::Summary) {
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
        println!(
            "loop: {} cycles, {} deadline misses, {} skipped; wake-up p50/p99/p99.9/max {:.0}/{:.0}/{:.0}/{:.0} µs; compute p50/p99 {:.1}/{:.1} µs",
            l.cycles, l.deadline_misses, l.skipped_cycles, l.wakeup_us.p50, l.wakeup_us.p99, l.wakeup_us.p999, l.wakeup_us.max, l.compute_us.p50, l.compute_us.p99
        );
    }
}

fn run(cli: Cli) -> Result<(), (String, u8)> {
    match cli.command {
        Command::Plant(PlantCmd::Run { config }) => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            sffr::runtime::plant_proc::run(&cfg, &dir).map_err(runtime_error)
        }
        Command::Plant(PlantCmd::Hil { config, rig }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            let addr = sffr::runtime::hil::parse_udp(rig.as_deref().unwrap_or(&cfg.runtime.rig)).map_err(|e| (e.to_string(), 2))?;
            let st = sffr::runtime::hil::bridge(&cfg, addr).map_err(|e| (e.to_string(), 1))?;
            println!("plant hil: {} frames from the rig, {} rejected datagrams", st.received, st.decode_errors);
            Ok(())
        }
        Command::Plant(PlantCmd::RigEmulator { config, listen, idle_timeout_s }) => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let addr = sffr::runtime::hil::parse_udp(&listen).map_err(|e| (e.to_string(), 2))?;
            let st = sffr::runtime::hil::rig_emulator(&cfg, &dir, addr, std::time::Duration::from_secs_f64(idle_timeout_s))
                .map_err(|e| (e.to_string(), 1))?;
            println!("rig emulator: {} datagrams, {} rejected", st.received, st.decode_errors);
            Ok(())
        }
        Command::Flight(FlightCmd::Run { config, out, no_timing }) => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let s = sffr::runtime::flight_proc::run(&cfg, &dir, !no_timing).map_err(runtime_error)?;
            let json = serde_json::to_string_pretty(&s).map_err(|e| (e.to_string(), 1))?;
            write(&out, "summary.json", &(json + "\n")).map_err(|e| (e, 1))?;
            print_summary(&s);
            println!("wrote {}/summary.json", out.display());
            Ok(())
        }
        Command::Ground(GroundCmd::Monitor { config, headless, zenoh, seconds }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            check_endpoint(zenoh.as_deref())?;
            sffr::runtime::ground_proc::monitor(&cfg, zenoh.as_deref(), headless, seconds).map_err(|e| (e.to_string(), 1))?;
            Ok(())
        }
        Command::Ground(GroundCmd::Record { config, out, zenoh, seconds }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            check_endpoint(zenoh.as_deref())?;
            if let Some(d) = out.parent() {
                std::fs::create_dir_all(d).map_err(|e| (format!("cannot create {}: {e}", d.display()), 1))?;
            }
            let r = sffr::runtime::ground_proc::record(&cfg, &out, zenoh.as_deref(), seconds, || {
                println!("ground record: recording to {}", out.display());
                use std::io::Write;
                let _ = std::io::stdout().flush();
            })
            .map_err(|e| (e.to_string(), 1))?;
            println!(
                "ground record: {} sensor, {} command, {} telemetry, {} events; lost {:?}; decode errors {}; {:.1} MB JSON → {:.1} MB MCAP in {:.2} s",
                r.messages[0], r.messages[1], r.messages[2], r.messages[3], r.lost, r.decode_errors, r.json_bytes as f64 / 1e6, r.file_bytes as f64 / 1e6, r.wall_s
            );
            Ok(())
        }
        Command::Ground(GroundCmd::Bridge { config, listen, seconds, linger_s }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            check_endpoint(Some(&listen))?;
            let r = sffr::runtime::ground_proc::bridge(&cfg, &listen, seconds, std::time::Duration::from_secs_f64(linger_s.max(0.0)), || {
                println!("ground bridge: listening on {listen}");
                use std::io::Write;
                let _ = std::io::stdout().flush();
            })
            .map_err(|e| (e.to_string(), 1))?;
            println!("ground bridge: forwarded {} telemetry, {} events", r.telemetry, r.events);
            Ok(())
        }
        Command::Sweep { config, runs, out, controllers } => {
            // Validate the file and the names first: bad input is exit code 2.
            load(&config).map_err(|e| (e, 2))?;
            let mut kinds = Vec::new();
            for c in &controllers {
                let k = msgs::config::ControllerKind::ALL.into_iter().find(|k| k.name() == c).ok_or_else(|| (format!("--controllers: unknown controller '{c}' (rsmc, csmc, bl-smc, st-smc, ctc-pd)"), 2))?;
                kinds.push(k);
            }
            if runs == 0 {
                return Err(("--runs must be at least 1".into(), 2));
            }
            let mut set = config.set.clone();
            if let Some(i) = &config.instance {
                set.push(format!("mission.instance={i}"));
            }
            let progress = std::sync::Mutex::new(ground::progress::Progress::new((runs * kinds.len()) as u64, "sffr sweep"));
            let t0 = std::time::Instant::now();
            let sw = sffr::sweep::sweep(&config.config, &set, runs, &kinds, || {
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
            write(&out, "sweep.json", &(json + "\n")).map_err(|e| (e, 1))?;
            let md = sffr::sweep::markdown(&sw);
            write(&out, "sweep.md", &md).map_err(|e| (e, 1))?;
            sffr::sweep::plots(&sw, &out).map_err(|e| (e.to_string(), 1))?;
            println!("{md}");
            println!("wrote {}/sweep.json, sweep.md and plots in {:.1} s", out.display(), t0.elapsed().as_secs_f64());
            Ok(())
        }
        Command::Report { recordings, out, title } => {
            let mut runs = Vec::new();
            for p in &recordings {
                runs.push(ground::Recording::open(p).map_err(|e| (e.to_string(), 2))?);
            }
            let refs: Vec<&ground::Recording> = runs.iter().collect();
            let figs = ground::report::write_report(&refs, &out, &title).map_err(|e| (e.to_string(), 1))?;
            println!("wrote {}/report.md and {} figures", out.display(), figs.len());
            Ok(())
        }
        Command::Bench(BenchCmd::All { config, out, quick, markdown }) => {
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            let sizes = if quick { sffr::runtime::bench_all::Sizes::quick() } else { sffr::runtime::bench_all::Sizes::full() };
            let r = sffr::runtime::bench_all::all(&config.config, &cfg, sizes, |p| eprintln!("sffr bench all: {p}…")).map_err(|e| (e, 1))?;
            let json = serde_json::to_string_pretty(&r).map_err(|e| (e.to_string(), 1))?;
            std::fs::write(&out, json + "\n").map_err(|e| (format!("cannot write {}: {e}", out.display()), 1))?;
            let md = sffr::runtime::bench_all::markdown(&r);
            if let Some(p) = markdown {
                std::fs::write(&p, &md).map_err(|e| (format!("cannot write {}: {e}", p.display()), 1))?;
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
        Command::Bench(BenchCmd::Ipc { samples }) => {
            let r = sffr::runtime::bench_all::ipc(samples.max(10)).map_err(|e| (e, 1))?;
            println!("{}", serde_json::to_string_pretty(&r).map_err(|e| (e.to_string(), 1))?);
            Ok(())
        }
        Command::Bench(BenchCmd::IpcEcho { transport, instance, port, seconds }) => sffr::runtime::ipc_bench::echo(transport, &instance, port, seconds).map_err(|e| (e, 1)),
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
            let rt = msgs::config::RealtimeSetup { sched_fifo_priority: priority, mlockall: true, cpu_affinity: Vec::new() };
            let (fifo, warnings) = sffr::runtime::bench_loop::run(&cfg, rate, seconds, Some(&rt)).map_err(|e| (e, 1))?;
            for w in &warnings {
                eprintln!("sffr bench loop: warning: {w}; measured without it");
            }
            sffr::runtime::bench_loop::print(&format!("SCHED_FIFO {priority} + mlockall"), &fifo);
            if let Some(p) = out {
                let j = serde_json::json!({ "rate_hz": rate, "seconds": seconds, "normal": plain, "realtime": fifo, "realtime_warnings": warnings });
                std::fs::write(&p, serde_json::to_string_pretty(&j).unwrap_or_default()).map_err(|e| (format!("cannot write {}: {e}", p.display()), 1))?;
            }
            Ok(())
        }
        Command::Launch { config, out, record } => {
            // Validate here once, so a bad file is one error with exit code 2.
            let (cfg, _) = load(&config).map_err(|e| (e, 2))?;
            let args = sffr::runtime::launch::ProcessArgs { config: config.config.clone(), set: config.set.clone(), instance: config.instance.clone() };
            sffr::runtime::launch::launch(&args, &out, &cfg, record.as_deref()).map_err(|e| (e, 1))?;
            Ok(())
        }
        Command::Sim { config, out, no_timing, record } => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let opts = sffr::sim::SimOptions { timing: !no_timing, progress: true, ..Default::default() };
            let res = match &record {
                None => sffr::sim::run(&cfg, &dir, opts).map_err(sim_error)?,
                Some(path) => {
                    if let Some(d) = path.parent() {
                        std::fs::create_dir_all(d).map_err(|e| (format!("cannot create {}: {e}", d.display()), 1))?;
                    }
                    let meta = sffr::runtime::ground_proc::recording_metadata(&cfg, "sffr sim");
                    let mut rec = ground::McapRecorder::create(path, &meta).map_err(|e| (e.to_string(), 1))?;
                    let res = sffr::sim::run_recorded(&cfg, &dir, opts, Some(&mut rec)).map_err(sim_error)?;
                    let st = rec.finish().map_err(|e| (e.to_string(), 1))?;
                    println!("recorded {} messages to {}", st.messages.iter().sum::<u64>(), path.display());
                    res
                }
            };
            let json = serde_json::to_string_pretty(&res.summary).map_err(|e| (e.to_string(), 1))?;
            write(&out, "summary.json", &(json + "\n")).map_err(|e| (e, 1))?;
            write(&out, "timeseries.csv", &res.timeseries).map_err(|e| (e, 1))?;
            print_summary(&res.summary);
            println!("wrote {}/summary.json and timeseries.csv", out.display());
            Ok(())
        }
        Command::Compare { config, out, no_timing, no_figures, baselines } => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let opts = sffr::sim::SimOptions { timing: !no_timing, timeseries_every: 0, progress: false };
            let cmp = sffr::compare::compare(&cfg, &dir, opts, (!no_figures).then_some(out.as_path()), baselines).map_err(sim_error)?;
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
    // iceoryx2 warns on stderr that no config file was loaded; its defaults
    // are what we want, so only errors are shown.
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err((e, code)) => {
            eprintln!("sffr: error: {e}");
            ExitCode::from(code)
        }
    }
}
