//! The `plant` command.

use clap::{Parser, Subcommand};
use plant::Model;
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "plant", version, about = "SFFR plant: truth dynamics, actuators, target")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate H, bias, accelerations, CoM, momenta and kinetic energy at
    /// states read as JSON (from FILE, or stdin for '-' or none).
    DynEval {
        file: Option<PathBuf>,
        /// Robot description (default: the bundled robots/sffr14.urdf).
        #[arg(long)]
        urdf: Option<PathBuf>,
    },
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::DynEval { file, urdf } => {
            let model = match urdf {
                Some(p) => Model::from_urdf_file(&p).map_err(|e| e.to_string())?,
                None => Model::sffr14(),
            };
            let mut text = String::new();
            match file.as_deref() {
                None => std::io::stdin().read_to_string(&mut text),
                Some(p) if p.as_os_str() == "-" => std::io::stdin().read_to_string(&mut text),
                Some(p) => std::fs::File::open(p).and_then(|mut f| f.read_to_string(&mut text)),
            }
            .map_err(|e| format!("cannot read input: {e}"))?;
            let out = plant::dyn_eval::evaluate_json(&model, &text).map_err(|e| e.to_string())?;
            println!("{out}");
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("plant: error: {e}");
            ExitCode::from(2)
        }
    }
}
