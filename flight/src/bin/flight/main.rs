//! The `flight` process: the flight application (`flight::app`) on the
//! on-board services, on a fixed-rate loop. It links only the contract,
//! the dynamics library, the flight algorithms, iceoryx2 and the runtime
//! helpers; it sees only its mission file, its own mismatched model and
//! sensor frames.
//!
//! `flight run --out DIR` writes `DIR/flight.json` (the flight side's
//! figures, with loop statistics) when the mission ends.
//!
//! Exit codes: 0 the mission ran to its end (or diverged, which the report
//! says); 2 a bad mission file; 3 the mission was aborted — the plant
//! stopped answering (lockstep) or a signal arrived — after SAFE and END,
//! with `flight.json` written and its `aborted` field saying why; 1 any
//! other failure (no report).

mod lockstep;
mod ports;
mod realtime;
mod run;

/// The mission ended early but cleanly (see the module doc).
const EXIT_ABORTED: u8 = 3;

use clap::{Parser, Subcommand};
use runtime::cli::write_file;
use runtime::{ConfigArgs, LogArgs};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "flight", version, about = "SFFR flight: estimator and control law on a fixed-rate loop")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    log: LogArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run the flight loop; writes DIR/flight.json at the end.
    Run {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/flight")]
        out: PathBuf,
        /// Leave compute-time figures out of the report.
        #[arg(long)]
        no_timing: bool,
    },
}

fn run(cli: Cli) -> Result<(), (String, u8)> {
    match cli.command {
        Command::Run { config, out, no_timing } => {
            let (cfg, dir) = config.load().map_err(|e| (e, 2))?;
            flight::laws::check(&cfg).map_err(|e| (e.to_string(), 2))?;
            let r = run::run(&cfg, &dir, !no_timing).map_err(|e| {
                let code = e.exit_code();
                (e.to_string(), code)
            })?;
            let json = serde_json::to_string_pretty(&r).map_err(|e| (e.to_string(), 1))?;
            write_file(&out, "flight.json", &(json + "\n")).map_err(|e| (e, 1))?;
            let rms = r.tracking.tracking_rms.iter().fold(0.0f64, |a, &x| a.max(x));
            println!(
                "flight: {} {} {}: {:.3} s, worst tracking RMS {:.3e}, diverged {}{}",
                r.scenario,
                r.controller,
                r.estimator,
                r.duration_s,
                rms,
                r.diverged,
                r.real_time_factor.map(|x| format!(", {x:.0}× real time")).unwrap_or_default()
            );
            if let Some(l) = &r.r#loop {
                println!("{}", runtime::stats::loop_line(l));
            }
            println!("wrote {}/flight.json", out.display());
            match &r.aborted {
                Some(why) => Err((
                    format!("mission aborted: {why} (SAFE entered, END sent, {}/flight.json written)", out.display()),
                    EXIT_ABORTED,
                )),
                None => Ok(()),
            }
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("flight", log, || run(cli))
}
