//! The `flight` process: the flight application (`flight::app`) on the
//! on-board services, on a fixed-rate loop. It links only the contract,
//! the dynamics library, the flight algorithms, iceoryx2 and the runtime
//! helpers; it sees only its mission file, its own mismatched model and
//! sensor frames.
//!
//! `flight run --out DIR` writes `DIR/flight.json` (the flight side's
//! figures, with loop statistics) when the mission ends.
//!
//! Exit codes ([`runtime::exit`]): 0 the mission ran to its end (or
//! diverged, which the report says); 2 a bad mission file; 3 the mission
//! was aborted — ABORT, the plant stopped answering (lockstep) or a signal
//! arrived — after SAFE and END, with `flight.json` written and its
//! `aborted` field saying why; 1 any other failure (no report).

mod fault;
mod lockstep;
mod ports;
mod realtime;
mod run;
mod store;

use clap::{Parser, Subcommand};
use runtime::cli::write_file;
use runtime::{ConfigArgs, LogArgs};
use runtime::{Exit, ExitError, RuntimeError};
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
        /// Started again after a flight process of this mission died
        /// (`sffr launch` passes it): a missing checkpoint is then reported.
        #[arg(long)]
        restarted: bool,
        /// End the mission at once from its checkpoint — SAFE, END, the
        /// report's `aborted` saying WHY (exit 3): what `sffr launch` runs
        /// when its restart policy is spent.
        #[arg(long, value_name = "WHY")]
        end_mission: Option<String>,
    },
}

/// Why `flight` stopped early ([`runtime::exit`] has the codes).
#[derive(Debug, thiserror::Error)]
enum Error {
    /// The mission file or the law's gains.
    #[error("{0}")]
    BadInput(String),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// The report could not be written.
    #[error("{0}")]
    Output(String),
    /// The mission ended early but cleanly, its report written.
    #[error("mission aborted: {0}")]
    Aborted(String),
}

impl ExitError for Error {
    fn exit(&self) -> Exit {
        match self {
            Error::BadInput(_) => Exit::BadInput,
            Error::Runtime(e) => e.exit(),
            Error::Output(_) => Exit::Failed,
            Error::Aborted(_) => Exit::Aborted,
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    let Command::Run { config, out, no_timing, restarted, end_mission } = cli.command;
    let (cfg, dir) = config.load().map_err(Error::BadInput)?;
    // The robot first: the laws' per-output gains are checked against its size.
    reference::robot::described(&cfg, &dir).map_err(|e| Error::BadInput(e.to_string()))?;
    flight::laws::check(&cfg).map_err(|e| Error::BadInput(e.to_string()))?;
    let r = run::run(&cfg, &dir, !no_timing, &run::Start { restarted, end_mission })?;
    let json = serde_json::to_string_pretty(&r).map_err(|e| Error::Output(e.to_string()))?;
    write_file(&out, "flight.json", &(json + "\n")).map_err(Error::Output)?;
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
        Some(why) => {
            Err(Error::Aborted(format!("{why} (SAFE entered, END sent, {}/flight.json written)", out.display())))
        }
        None => Ok(()),
    }
}

/// A panic is a crash: its message and place on stderr in one line, then
/// SIGABRT at once — no unwinding, no backtrace to symbolise (that took
/// 200 ms of a restart's outage); the launcher restarts the process warm,
/// and a core dump (where `ulimit -c` allows) holds the state post mortem.
fn crash_on_panic() {
    std::panic::set_hook(Box::new(|info| {
        eprintln!("flight: crashed: {info}");
        std::process::abort();
    }));
}

fn main() -> ExitCode {
    crash_on_panic();
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("flight", log, || run(cli))
}
