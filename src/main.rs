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
}

#[derive(Subcommand)]
enum Command {
    /// Run one mission in one process, lockstep; write summary.json and timeseries.csv.
    Sim {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/sim")]
        out: PathBuf,
        /// Leave compute-time figures out so that the summary is byte-identical across runs.
        #[arg(long)]
        no_timing: bool,
    },
    /// CSMC vs RSMC on capture/servo, capture/onoff and sine: the paper's Tables 1-2.
    Compare {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        #[arg(long)]
        no_timing: bool,
    },
}

fn load(args: &ConfigArgs) -> Result<(LaunchConfig, PathBuf), String> {
    let cfg = LaunchConfig::load(&args.config, &args.set).map_err(|e| e.to_string())?;
    let dir = args.config.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok((cfg, dir))
}

fn write(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let p = dir.join(name);
    std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))
}

fn run(cli: Cli) -> Result<(), (String, u8)> {
    match cli.command {
        Command::Sim { config, out, no_timing } => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let opts = sffr::sim::SimOptions { timing: !no_timing, ..Default::default() };
            let res = sffr::sim::run(&cfg, &dir, opts).map_err(|e| (e.to_string(), 1))?;
            let json = serde_json::to_string_pretty(&res.summary).map_err(|e| (e.to_string(), 1))?;
            write(&out, "summary.json", &(json + "\n")).map_err(|e| (e, 1))?;
            write(&out, "timeseries.csv", &res.timeseries).map_err(|e| (e, 1))?;
            let s = &res.summary;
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
            println!("wrote {}/summary.json and timeseries.csv", out.display());
            Ok(())
        }
        Command::Compare { config, out, no_timing } => {
            let (cfg, dir) = load(&config).map_err(|e| (e, 2))?;
            let opts = sffr::sim::SimOptions { timing: !no_timing, timeseries_every: 0 };
            let cmp = sffr::compare::compare(&cfg, &dir, opts).map_err(|e| (e.to_string(), 1))?;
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
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err((e, code)) => {
            eprintln!("sffr: error: {e}");
            ExitCode::from(code)
        }
    }
}
