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
mod run;

use clap::{Parser, Subcommand};
use dynamics::Model;
use runtime::cli::write_file;
use runtime::{ConfigArgs, LogArgs, RuntimeError};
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

fn config(c: &ConfigArgs) -> Result<(msgs::LaunchConfig, PathBuf), (String, u8)> {
    c.load().map_err(|e| (e, 2))
}

fn fail(e: RuntimeError) -> (String, u8) {
    let code = e.exit_code();
    (e.to_string(), code)
}

fn write_report(out: Option<&PathBuf>, r: &msgs::summary::PlantReport) -> Result<(), (String, u8)> {
    if let Some(dir) = out {
        let json = serde_json::to_string_pretty(r).map_err(|e| (e.to_string(), 1))?;
        write_file(dir, "plant.json", &(json + "\n")).map_err(|e| (e, 1))?;
    }
    Ok(())
}

fn run(cli: Cli) -> Result<(), (String, u8)> {
    match cli.command {
        Command::Run { config: c, out } => {
            let (cfg, dir) = config(&c)?;
            let r = run::run(&cfg, &dir).map_err(fail)?;
            write_report(out.as_ref(), &r)?;
            println!(
                "plant run: {:.3} s simulated, energy {:.4} J",
                r.time_s,
                r.energy_per_actuator_j.iter().sum::<f64>()
            );
            Ok(())
        }
        Command::Hil { config: c, rig, out } => {
            let (cfg, dir) = config(&c)?;
            let addr = hil::parse_udp(rig.as_deref().unwrap_or(&cfg.runtime.rig)).map_err(fail)?;
            // The nominal energy is this mission's, on the described robot.
            let setup = plant::Setup::new(&cfg, &dir).map_err(|e| (e.to_string(), 2))?;
            let base = plant::sim_plant::base_report(&cfg, &setup);
            // The rig must start where the mission does (noise-free readings).
            let mut quiet = cfg.clone();
            quiet.plant.sensors = Default::default();
            let start = plant::SimPlant::from_setup(&quiet, &setup).frame(&[0.0; 14]).measurement;
            let st = hil::bridge(&cfg, addr, &start).map_err(fail)?;
            if let Some(f) = &st.last_frame {
                let report = msgs::summary::PlantReport {
                    sensor_to_command_us: st.frame_to_command_us,
                    rig_to_command_us: st.rig_to_command_us,
                    ..plant::sim_plant::report_from_frame(&base, f)
                };
                write_report(out.as_ref(), &report)?;
            }
            println!(
                "plant hil: {} frames from the rig, {} rejected datagrams, {} stamped off this host's clock",
                st.received, st.decode_errors, st.rig_clock_unusable
            );
            Ok(())
        }
        Command::RigEmulator {
            config: c,
            listen,
            idle_timeout_s,
            loss,
            delay_ms,
            jitter_ms,
            duplicate,
            reorder,
            fault_seed,
        } => {
            let (cfg, dir) = config(&c)?;
            let addr = hil::parse_udp(&listen).map_err(fail)?;
            let idle = std::time::Duration::from_secs_f64(idle_timeout_s);
            let faults = plant::link_faults::LinkFaults {
                loss,
                delay_s: delay_ms / 1e3,
                jitter_s: jitter_ms / 1e3,
                duplicate,
                reorder,
            };
            faults.validate().map_err(|e| (format!("link faults: {e}"), 2))?;
            let realtime = cfg.runtime.mode == msgs::config::TimingMode::Realtime;
            if !realtime && !faults.is_perfect() {
                return Err(("link faults need a rig with its own clock: --set runtime.mode=realtime".into(), 2));
            }
            if realtime {
                let r = hil::rig_emulator_realtime(&cfg, &dir, addr, idle, faults, fault_seed).map_err(fail)?;
                println!("rig emulator (realtime): {}", serde_json::to_string(&r).map_err(|e| (e.to_string(), 1))?);
                return Ok(());
            }
            let st = hil::rig_emulator(&cfg, &dir, addr, idle).map_err(fail)?;
            println!("rig emulator: {} datagrams, {} rejected", st.received, st.decode_errors);
            Ok(())
        }
        Command::DynEval { file, urdf } => {
            let model = match urdf {
                Some(p) => Model::from_urdf_file(&p).map_err(|e| (e.to_string(), 2))?,
                None => Model::sffr14(),
            };
            let mut text = String::new();
            match file.as_deref() {
                None => std::io::stdin().read_to_string(&mut text),
                Some(p) if p.as_os_str() == "-" => std::io::stdin().read_to_string(&mut text),
                Some(p) => std::fs::File::open(p).and_then(|mut f| f.read_to_string(&mut text)),
            }
            .map_err(|e| (format!("cannot read input: {e}"), 2))?;
            let out = dynamics::dyn_eval::evaluate_json(&model, &text).map_err(|e| (e.to_string(), 2))?;
            println!("{out}");
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("plant", log, || run(cli))
}
