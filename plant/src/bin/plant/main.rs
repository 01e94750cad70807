//! The `plant` process: the truth side on the on-board services.
//!
//! * `plant run`: the simulated plant (lockstep or its own real-time clock).
//! * `plant hil`: stand in for the plant, bridging the services to a rig over UDP.
//! * `plant rig-emulator`: a rig that runs the simulated dynamics behind the HIL protocol.
//! * `plant dyn-eval`: evaluate the dynamics at states read as JSON.
//!
//! `run` and `hil` write `DIR/plant.json` (the truth side's figures:
//! energy, nominal energy, thruster bookkeeping) when the mission ends.

mod hil;
mod rig;
mod run;

use clap::{Parser, Subcommand};
use dynamics::Model;
use runtime::cli::write_file;
use runtime::{ConfigArgs, Exit, ExitError, LogArgs, RuntimeError};
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "plant",
    version,
    about = "SFFR plant: truth dynamics, actuators, target; HIL bridge and rig emulator"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    log: LogArgs,
}

/// The rig emulator's injected link faults (realtime only).
#[derive(clap::Args)]
struct FaultArgs {
    /// Realtime only, both directions: probability a datagram is lost.
    #[arg(long, default_value_t = 0.0)]
    loss: f64,
    /// Realtime only: one-way delay (ms).
    #[arg(long, default_value_t = 0.0)]
    delay_ms: f64,
    /// Realtime only: extra uniform delay in [0, jitter) (ms).
    #[arg(long, default_value_t = 0.0)]
    jitter_ms: f64,
    /// Realtime only: probability a datagram arrives twice.
    #[arg(long, default_value_t = 0.0)]
    duplicate: f64,
    /// Realtime only: probability a datagram is held one period (later ones overtake it).
    #[arg(long, default_value_t = 0.0)]
    reorder: f64,
}

impl FaultArgs {
    fn faults(&self) -> plant::link_faults::LinkFaults {
        plant::link_faults::LinkFaults {
            loss: self.loss,
            delay_s: self.delay_ms / 1e3,
            jitter_s: self.jitter_ms / 1e3,
            duplicate: self.duplicate,
            reorder: self.reorder,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run the simulated plant on the on-board services.
    Run {
        #[command(flatten)]
        config: ConfigArgs,
        /// Write the truth side's report here (DIR/plant.json).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Stand in for the plant: bridge the on-board services to a rig over UDP.
    Hil {
        #[command(flatten)]
        config: ConfigArgs,
        /// The rig, udp://HOST:PORT (default: runtime.rig).
        #[arg(long)]
        rig: Option<String>,
        /// Write the truth side's report here (DIR/plant.json), from the rig's last frame.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// A rig that runs the simulated dynamics behind the HIL protocol: lockstep
    /// (one control period per command), or with runtime.mode=realtime its own
    /// clock (frames every period, zero-order hold, zero on command timeout).
    RigEmulator {
        #[command(flatten)]
        config: ConfigArgs,
        /// Where to listen, udp://HOST:PORT.
        #[arg(long)]
        listen: String,
        /// Exit after this long without a datagram (s).
        #[arg(long, default_value_t = 30.0)]
        idle_timeout_s: f64,
        #[command(flatten)]
        faults: FaultArgs,
        /// Seed of the injected faults.
        #[arg(long, default_value_t = 1)]
        fault_seed: u64,
    },
    /// Evaluate H, bias, accelerations, CoM, momenta and kinetic energy at
    /// states read as JSON (from FILE, or stdin for '-' or none).
    DynEval {
        file: Option<PathBuf>,
        /// Robot description (default: the bundled robots/sffr14.urdf).
        #[arg(long)]
        urdf: Option<PathBuf>,
    },
}

/// Why `plant` stopped early ([`runtime::exit`] has the codes).
#[derive(Debug, thiserror::Error)]
enum Error {
    /// The mission file, an option, an input file.
    #[error("{0}")]
    BadInput(String),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// The report could not be written.
    #[error("{0}")]
    Output(String),
}

impl ExitError for Error {
    fn exit(&self) -> Exit {
        match self {
            Error::BadInput(_) => Exit::BadInput,
            Error::Runtime(e) => e.exit(),
            Error::Output(_) => Exit::Failed,
        }
    }
}

fn bad(e: impl std::fmt::Display) -> Error {
    Error::BadInput(e.to_string())
}

fn write_report(out: Option<&PathBuf>, r: &msgs::summary::PlantReport) -> Result<(), Error> {
    if let Some(dir) = out {
        let json = serde_json::to_string_pretty(r).map_err(|e| Error::Output(e.to_string()))?;
        write_file(dir, "plant.json", &(json + "\n")).map_err(Error::Output)?;
    }
    Ok(())
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Run { config, out } => {
            let (cfg, dir) = config.load().map_err(Error::BadInput)?;
            let r = run::run(&cfg, &dir)?;
            write_report(out.as_ref(), &r)?;
            let energy_j: f64 = r.energy_per_actuator_j.iter().sum();
            println!("plant run: {:.3} s simulated, energy {energy_j:.4} J", r.time_s);
            Ok(())
        }
        Command::Hil { config, rig, out } => hil(&config, rig.as_deref(), out.as_ref()),
        Command::RigEmulator { config, listen, idle_timeout_s, faults, fault_seed } => {
            rig_emulator(&config, &listen, idle_timeout_s, faults.faults(), fault_seed)
        }
        Command::DynEval { file, urdf } => dyn_eval(file.as_deref(), urdf.as_deref()),
    }
}

/// `plant hil`: the bridge to the rig, and the truth side's report from its last frame.
fn hil(config: &ConfigArgs, rig: Option<&str>, out: Option<&PathBuf>) -> Result<(), Error> {
    let (cfg, dir) = config.load().map_err(Error::BadInput)?;
    let addr = hil::parse_udp(rig.unwrap_or(&cfg.runtime.rig))?;
    // The nominal energy is this mission's, on the described robot.
    let setup = plant::Setup::new(&cfg, &dir).map_err(bad)?;
    let base = plant::sim_plant::base_report(&cfg, &setup);
    // The rig must start where the mission does (noise-free readings).
    let mut quiet = cfg.clone();
    quiet.plant.sensors = Default::default();
    let mut sim = plant::SimPlant::from_setup(&quiet, &setup);
    let start = sim.frame(&sim.zero()).measurement;
    // The bridge waits on the rig's socket and the flight's events: it pays the idle exit too.
    let rt = runtime::realtime::hold(&cfg.plant.realtime, runtime::realtime::Scope::of(cfg.runtime.mode));
    let info = reference::mission::mission_info(&cfg, &setup.flight_model.layout, setup.nominal.energy_j);
    let st = hil::serve(&cfg, addr, &start, setup.robot, info)?;
    if let Some(f) = &st.last_frame {
        let report = msgs::summary::PlantReport {
            sensor_to_command_us: st.frame_to_command_us,
            rig_to_command_us: st.rig_to_command_us,
            realtime_setup: Some(rt.in_effect.clone()),
            ..plant::sim_plant::report_from_frame(&base, f)
        };
        write_report(out, &report)?;
    }
    println!(
        "plant hil: {} frames from the rig, {} rejected datagrams, {} stamped off this host's clock",
        st.received, st.decode_errors, st.rig_clock_unusable
    );
    Ok(())
}

/// `plant rig-emulator`: lockstep, or on its own clock with link faults.
fn rig_emulator(
    config: &ConfigArgs,
    listen: &str,
    idle_timeout_s: f64,
    faults: plant::link_faults::LinkFaults,
    fault_seed: u64,
) -> Result<(), Error> {
    let (cfg, dir) = config.load().map_err(Error::BadInput)?;
    let addr = hil::parse_udp(listen)?;
    let idle = std::time::Duration::from_secs_f64(idle_timeout_s);
    faults.validate().map_err(|e| Error::BadInput(format!("link faults: {e}")))?;
    let realtime = cfg.runtime.mode == msgs::config::TimingMode::Realtime;
    if !realtime && !faults.is_perfect() {
        return Err(bad("link faults need a rig with its own clock: --set runtime.mode=realtime"));
    }
    // A rig's own clock needs what the plant's does (the plant's setup stands for the rig's).
    let _rt = runtime::realtime::hold(&cfg.plant.realtime, runtime::realtime::Scope::of(cfg.runtime.mode));
    if realtime {
        let r = rig::realtime(&cfg, &dir, addr, idle, faults, fault_seed)?;
        println!("rig emulator (realtime): {}", serde_json::to_string(&r).map_err(|e| Error::Output(e.to_string()))?);
        return Ok(());
    }
    let st = rig::lockstep(&cfg, &dir, addr, idle)?;
    println!("rig emulator: {} datagrams, {} rejected", st.datagrams, st.decode_errors);
    Ok(())
}

/// `plant dyn-eval`: the dynamics at states read as JSON.
fn dyn_eval(file: Option<&std::path::Path>, urdf: Option<&std::path::Path>) -> Result<(), Error> {
    let model = match urdf {
        Some(p) => Model::from_urdf_file(p).map_err(bad)?,
        None => Model::sffr14(),
    };
    let mut text = String::new();
    match file {
        None => std::io::stdin().read_to_string(&mut text),
        Some(p) if p.as_os_str() == "-" => std::io::stdin().read_to_string(&mut text),
        Some(p) => std::fs::File::open(p).and_then(|mut f| f.read_to_string(&mut text)),
    }
    .map_err(|e| Error::BadInput(format!("cannot read input: {e}")))?;
    let out = dynamics::dyn_eval::evaluate_json(&model, &text).map_err(bad)?;
    println!("{out}");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("plant", log, || run(cli))
}
