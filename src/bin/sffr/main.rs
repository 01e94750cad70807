//! The `sffr` command: a thin shell over the `sffr` library, one module a
//! subcommand ([`flags`] holds the command line, [`common`] the error and
//! what the subcommands share).

mod bench;
mod common;
mod compare;
mod flags;
mod launch;
mod pareto;
mod results;
mod sim;
mod summary;
mod sweep;

use clap::Parser;
use common::{json, Error};
use flags::{Cli, Command, SweepCmd};
use std::path::Path;
use std::process::ExitCode;

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Sweep { action: Some(SweepCmd::Merge { dirs, out }), .. } => sweep::sweep_merge(&dirs, &out),
        Command::Sweep { action: None, config, runs, out, controllers, shard } => {
            sweep::sweep(&config, runs, &out, &controllers, shard.as_deref())
        }
        Command::Bench(b) => bench::bench(b),
        Command::Results(r) => results::results(r),
        Command::Launch { config, out, record } => launch::launch(&config, &out, record.as_deref()),
        Command::Summary { config, dir } => summary::summary(&config, &dir),
        Command::Doctor { json: as_json } => {
            let r = sffr::doctor::examine(Path::new("/"), &sffr::doctor::probe());
            if as_json {
                print!("{}", json(&r)?);
            } else {
                print!("{}", sffr::doctor::text(&r));
            }
            Ok(())
        }
        Command::Sim { config, out, no_timing, record, no_scene } => {
            sim::sim(&config, &out, !no_timing, record, no_scene)
        }
        Command::Pareto { config, out, points, cases, conditions, controllers, noise_band, no_figures } => {
            let grid = pareto::pareto_grid(points, noise_band)?;
            pareto::pareto(&config, &out, &grid, &cases, &conditions, &controllers, no_figures)
        }
        Command::Compare { config, out, no_timing, no_figures, baselines, also } => {
            compare::compare(&config, &out, !no_timing, !no_figures, baselines, &also)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("sffr", log, || run(cli))
}
