//! The `ground` process: what a flight engineer watches and keeps, on
//! board over iceoryx2 or off board over Zenoh (the only binary that links
//! Zenoh).
//!
//! One module a subcommand, over [`feed`] (where a loop's messages come
//! from, and when a mission is over):
//!
//! * [`monitor`]: `ground monitor`, terminal view, or one status line per second.
//! * [`record`]: `ground record`, the four on-board topics into an MCAP file.
//! * [`foxglove`]: `ground foxglove`, the mission live to Foxglove.
//! * [`bridge`]: `ground bridge`, the vehicle side of the off-board link.
//! * [`command`]: `ground command`, one telecommand on board, and its answer.
//! * `ground report`: the paper's figures and tables from recordings (here).

mod bridge;
mod command;
mod feed;
mod foxglove;
mod monitor;
mod record;

use clap::{Parser, Subcommand};
use runtime::{ConfigArgs, Exit, ExitError, LogArgs};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "ground", version, about = "SFFR ground segment: monitor, recorder, off-board link, reports")]
struct Cli {
    #[command(subcommand)]
    command: Action,
    #[command(flatten)]
    log: LogArgs,
}

#[derive(Subcommand)]
enum Action {
    /// Live monitor: a terminal view (q quits), or one status line per second.
    Monitor {
        #[command(flatten)]
        config: ConfigArgs,
        /// Status lines instead of the terminal view (also when stdout is not a terminal).
        #[arg(long)]
        headless: bool,
        /// Watch from another machine: the bridge's Zenoh endpoint, tcp/HOST:PORT or tls/HOST:PORT.
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
        /// Stop after this many seconds (default: mission end).
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
        /// The mission's nominal energy (J) for the CIF so far (default: the
        /// planned motion's, computed from the mission file).
        #[arg(long)]
        nominal_energy_j: Option<f64>,
    },
    /// Record the four on-board topics (sensor, command, telemetry, events) to an MCAP file until the mission ends.
    Record {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long, default_value = "out/run.mcap")]
        out: PathBuf,
        #[command(flatten)]
        source: SceneSource,
    },
    /// Serve the mission live to Foxglove (WebSocket protocol foxglove.websocket.v1):
    /// the four topics and the 3D scene, as a recording holds them.
    Foxglove {
        #[command(flatten)]
        config: ConfigArgs,
        /// Where Foxglove connects (ws://ADDR); port 0 picks a free one. Loopback
        /// only unless link.allow_insecure (the protocol has no authentication).
        #[arg(long, default_value = "127.0.0.1:8765")]
        listen: String,
        #[command(flatten)]
        source: SceneSource,
        /// Most sensor frames a second drawn into /tf and /scene (0 = every frame).
        #[arg(long, default_value_t = 50.0)]
        scene_hz: f64,
    },
    /// Vehicle side of the off-board link: telemetry and events out over Zenoh;
    /// over mutual TLS also telecommands in (forwarded on board) and their acks out.
    Bridge {
        #[command(flatten)]
        config: ConfigArgs,
        /// Where ground stations connect: tls/HOST:PORT (with [link] certificates) or tcp/HOST:PORT
        /// (loopback only unless link.allow_insecure).
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        listen: String,
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
        /// Keep the link up this long after the mission ends (s).
        #[arg(long, default_value_t = 1.0)]
        linger_s: f64,
    },
    /// Send one telecommand to the flight on board and print its answer
    /// (exit 0 accepted, 4 rejected, 1 no answer). See docs/interfaces/telecommands.md.
    Command {
        /// SAFE, RESUME, ABORT or SET_TLM_DECIMATION.
        kind: String,
        /// SET_TLM_DECIMATION: cycles per telemetry message (1-1000).
        argument: Option<String>,
        #[command(flatten)]
        config: ConfigArgs,
        /// Command from another machine through the bridge: tls/HOST:PORT (mutual TLS, [link] certificates).
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
        /// Who sends it (1-16 of A-Z a-z 0-9 . _ -).
        #[arg(long, default_value = "ground")]
        sender: String,
        /// The sender's sequence number (default: wall-clock µs, which grows across runs).
        #[arg(long)]
        sequence: Option<u64>,
        /// Valid from now (the newest telemetry's mission time) for this long (s).
        #[arg(long, default_value_t = 10.0)]
        valid_for: f64,
        /// An absolute mission-time window FROM,UNTIL (s) instead.
        #[arg(long, value_name = "FROM,UNTIL", value_delimiter = ',', num_args = 2)]
        window: Option<Vec<f64>>,
        /// How long to wait for telemetry and for the answer (s).
        #[arg(long, default_value_t = 3.0)]
        timeout: f64,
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
        /// Also draw the first recording: `animation.gif` (one frame per
        /// --every sensor frames) and stills `start.png` and `end.png`.
        #[arg(long)]
        animate: bool,
        /// Animation: one frame per this many sensor frames.
        #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
        every: u32,
        /// Animation: display time of each frame (ms).
        #[arg(long, default_value_t = 80)]
        frame_ms: u32,
    },
}

/// Where `record` and `foxglove` take the mission from, and whether they draw its 3D scene.
#[derive(clap::Args)]
struct SceneSource {
    /// From another machine's bridge over Zenoh (telemetry and events only: no scene but the event log).
    #[arg(long, value_name = "ENDPOINT")]
    zenoh: Option<String>,
    /// Stop after this many seconds (default: mission end).
    #[arg(long, default_value_t = 3600.0)]
    seconds: f64,
    /// Leave out the 3D scene (Foxglove transforms, entities, logs, URDF).
    #[arg(long)]
    no_scene: bool,
}

impl SceneSource {
    /// The link (if any) and the scene (unless --no-scene) of the mission.
    fn open(
        &self,
        cfg: &msgs::LaunchConfig,
        dir: &std::path::Path,
    ) -> Result<(Option<ground::link::LinkConfig>, Option<ground::scene::Scene>), Error> {
        let link = secured(ground::link::Mode::Client, self.zenoh.as_deref(), cfg, dir)?;
        let scene = if self.no_scene { None } else { Some(ground::scene::Scene::new(cfg, dir).map_err(bad)?) };
        Ok((link, scene))
    }
}

/// The link to `endpoint` under the mission's `[link]` rules; a refusal is bad input (exit 2).
fn secured(
    mode: ground::link::Mode,
    endpoint: Option<&str>,
    cfg: &msgs::LaunchConfig,
    dir: &std::path::Path,
) -> Result<Option<ground::link::LinkConfig>, Error> {
    endpoint.map(|e| ground::link::secured(mode, e, &cfg.link, dir).map_err(bad)).transpose()
}

fn ready(line: String) -> impl FnOnce() {
    move || {
        use std::io::Write;
        println!("{line}");
        let _ = std::io::stdout().flush();
    }
}

/// Why `ground` stopped early ([`runtime::exit`] has the codes).
#[derive(Debug, thiserror::Error)]
enum Error {
    /// The mission file, an option, a recording, a refused link.
    #[error("{0}")]
    BadInput(String),
    #[error("{0}")]
    Failed(String),
    /// `ground command`: the flight rejected the telecommand.
    #[error("{0}")]
    Rejected(String),
}

impl ExitError for Error {
    fn exit(&self) -> Exit {
        match self {
            Error::BadInput(_) => Exit::BadInput,
            Error::Failed(_) => Exit::Failed,
            Error::Rejected(_) => Exit::Rejected,
        }
    }
}

fn bad(e: impl std::fmt::Display) -> Error {
    Error::BadInput(e.to_string())
}

fn failed(e: impl std::fmt::Display) -> Error {
    Error::Failed(e.to_string())
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Action::Monitor { config, headless, zenoh, seconds, nominal_energy_j } => {
            let (cfg, dir) = config.load().map_err(Error::BadInput)?;
            let link = secured(ground::link::Mode::Client, zenoh.as_deref(), &cfg, &dir)?;
            let model = reference::robot::described(&cfg, &dir).map_err(bad)?;
            let layout = reference::Layout::new(&cfg, &model).map_err(bad)?;
            let nominal = match nominal_energy_j {
                Some(n) => n,
                None => reference::PlannedMission::new(&cfg, &dir).map_err(bad)?.nominal.energy_j,
            };
            let mission = monitor::Mission {
                nominal_energy_j: Some(nominal),
                robot: layout.robot,
                labels: layout.labels(),
                mission_hash: reference::mission::mission_hash(&cfg),
            };
            monitor::monitor(&cfg, link.as_ref(), headless, seconds, mission).map_err(failed)?;
            Ok(())
        }
        Action::Record { config, out, source } => record(&config, &out, &source),
        Action::Foxglove { config, listen, source, scene_hz } => foxglove(&config, &listen, &source, scene_hz),
        Action::Bridge { config, listen, seconds, linger_s } => bridge(&config, &listen, seconds, linger_s),
        Action::Command { kind, argument, config, zenoh, sender, sequence, valid_for, window, timeout } => {
            let (cfg, dir) = config.load().map_err(Error::BadInput)?;
            let link = secured(ground::link::Mode::Client, zenoh.as_deref(), &cfg, &dir)?;
            if link.as_ref().is_some_and(|l| !l.commands) {
                return Err(bad(ground::link::NO_COMMANDS));
            }
            let request = ground::command::parse(&kind, argument.as_deref()).map_err(Error::BadInput)?;
            msgs::telecommand::check_sender(&sender).map_err(Error::BadInput)?;
            let window_ok = valid_for > 0.0 && valid_for <= msgs::telecommand::MAX_WINDOW_S;
            if !(window_ok && timeout > 0.0 && timeout.is_finite()) {
                return Err(Error::BadInput(format!(
                    "--valid-for must be in (0, {}] s and --timeout positive",
                    msgs::telecommand::MAX_WINDOW_S
                )));
            }
            let o = command::CommandOptions {
                request,
                sender,
                sequence,
                window: window.map(|w| (w[0], w[1])),
                valid_for_s: valid_for,
                timeout: std::time::Duration::from_secs_f64(timeout),
            };
            command(&cfg, &o, link.as_ref())
        }
        Action::Report { recordings, out, title, animate, every, frame_ms } => {
            report(&recordings, &out, &title, animate.then_some((every, frame_ms)))
        }
    }
}

/// `ground record`.
fn record(config: &ConfigArgs, out: &std::path::Path, source: &SceneSource) -> Result<(), Error> {
    let (cfg, dir) = config.load().map_err(Error::BadInput)?;
    let (link, scene) = source.open(&cfg, &dir)?;
    let outputs = reference::robot::output_labels(&cfg, &dir).map_err(bad)?;
    if let Some(d) = out.parent() {
        std::fs::create_dir_all(d).map_err(|e| Error::Failed(format!("cannot create {}: {e}", d.display())))?;
    }
    let r = record::record(
        &cfg,
        out,
        link.as_ref(),
        scene,
        &outputs,
        source.seconds,
        ready(format!("ground record: recording to {}", out.display())),
    )
    .map_err(failed)?;
    println!(
        "ground record: {} sensor, {} command, {} telemetry, {} events, {} scene{}; lost {:?}; decode errors {}; {:.1} MB JSON → {:.1} MB MCAP in {:.2} s",
        r.messages[0], r.messages[1], r.messages[2], r.messages[3], r.scene_messages, other_robot_note(r.scene_frames_of_another_robot), r.lost, r.decode_errors, r.json_bytes as f64 / 1e6, r.file_bytes as f64 / 1e6, r.wall_s
    );
    Ok(())
}

/// The scene's word on frames it did not draw (empty when it drew them all).
fn other_robot_note(frames: u64) -> String {
    match frames {
        0 => String::new(),
        n => format!(" ({n} sensor frames of another robot than this mission file's not drawn)"),
    }
}

/// `ground foxglove`.
fn foxglove(config: &ConfigArgs, listen: &str, source: &SceneSource, scene_hz: f64) -> Result<(), Error> {
    if !(scene_hz.is_finite() && scene_hz >= 0.0) {
        return Err(Error::BadInput(format!("--scene-hz {scene_hz}: needs a rate ≥ 0 (0 = every frame)")));
    }
    let (cfg, dir) = config.load().map_err(Error::BadInput)?;
    let addr: std::net::SocketAddr = listen
        .parse()
        .map_err(|e| Error::BadInput(format!("--listen {listen}: not an address ({e}); e.g. 127.0.0.1:8765")))?;
    if !addr.ip().is_loopback() && !cfg.link.allow_insecure {
        return Err(Error::BadInput(format!("--listen {listen}: off loopback the Foxglove WebSocket (no authentication) needs link.allow_insecure = true")));
    }
    let (link, scene) = source.open(&cfg, &dir)?;
    let r = foxglove::foxglove(&cfg, listen, link.as_ref(), scene, scene_hz, source.seconds, |a| {
        use std::io::Write;
        println!("ground foxglove: serving ws://{a}");
        let _ = std::io::stdout().flush();
    })
    .map_err(failed)?;
    println!(
        "ground foxglove: {} sensor, {} command, {} telemetry, {} events{}; lost {:?}; {} clients; {} messages queued, {} dropped (slow viewers), {} bad requests; {:.2} s",
        r.messages[0], r.messages[1], r.messages[2], r.messages[3], other_robot_note(r.scene_frames_of_another_robot), r.lost, r.server.clients, r.server.queued, r.server.dropped, r.server.bad_requests, r.wall_s
    );
    Ok(())
}

/// `ground bridge`.
fn bridge(config: &ConfigArgs, listen: &str, seconds: f64, linger_s: f64) -> Result<(), Error> {
    let (cfg, dir) = config.load().map_err(Error::BadInput)?;
    let link = secured(ground::link::Mode::Peer, Some(listen), &cfg, &dir)?.ok_or_else(|| bad("no endpoint"))?;
    let r = bridge::bridge(
        &cfg,
        &link,
        seconds,
        std::time::Duration::from_secs_f64(linger_s.max(0.0)),
        ready(format!("ground bridge: listening on {listen}")),
    )
    .map_err(failed)?;
    println!(
        "ground bridge: forwarded {} telemetry, {} events; telecommands {} ({}), {} acks, {} undecodable",
        r.telemetry,
        r.events,
        r.commands,
        if link.commands { "accepted from the link" } else { "off: plain TCP" },
        r.acks,
        r.command_decode_errors
    );
    Ok(())
}

/// `ground command`: exit 0 accepted, 4 rejected.
fn command(
    cfg: &msgs::LaunchConfig,
    o: &command::CommandOptions,
    link: Option<&ground::link::LinkConfig>,
) -> Result<(), Error> {
    let ack = command::command(cfg, o, link).map_err(failed)?;
    println!("ground command: {} at mission time {:.3} s", ack.describe(), ack.header.sim_time_s);
    match ack.status() {
        Some(msgs::telecommand::AckStatus::Accepted) => Ok(()),
        _ => Err(Error::Rejected(format!("rejected: {}", ack.describe()))),
    }
}

/// `ground report`, and with `animation` (one frame per `every` sensor
/// frames, `frame_ms` each) the animation and its stills.
fn report(
    recordings: &[PathBuf],
    out: &std::path::Path,
    title: &str,
    animation: Option<(u32, u32)>,
) -> Result<(), Error> {
    let mut runs = Vec::new();
    for p in recordings {
        runs.push(ground::Recording::open(p).map_err(bad)?);
    }
    let refs: Vec<&ground::Recording> = runs.iter().collect();
    let figs = ground::report::write_report(&refs, out, title).map_err(failed)?;
    println!("wrote {}/report.md and {} figures", out.display(), figs.len());
    if let Some((every, frame_ms)) = animation {
        use ground::animation::{animate, still, AnimationOptions};
        let opts = AnimationOptions { every: every as usize, frame_ms, ..Default::default() };
        let a = animate(&runs[0], &out.join("animation.gif"), opts).map_err(failed)?;
        still(&runs[0], a.first, &out.join("start.png"), (640, 480)).map_err(failed)?;
        still(&runs[0], a.last, &out.join("end.png"), (640, 480)).map_err(failed)?;
        println!(
            "wrote {}/animation.gif ({} frames, one per {every} sensor frames), start.png and end.png",
            out.display(),
            a.frames
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let log = cli.log.log_format;
    runtime::cli::main_with("ground", log, || run(cli))
}
