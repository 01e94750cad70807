//! `sffr launch`: start the sibling binaries `plant`, `flight` and the
//! headless `ground monitor` (and `ground record`), supervise them —
//! a flight process that dies is started again under the mission's
//! restart policy (`[runtime.restart]`) and warm-starts from its checkpoint
//! (docs/design/warm-restart.md) — and join the flight's and the plant's
//! reports into `summary.json`.

use runtime::ConfigArgs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

/// A sibling binary of this executable (`plant`, `flight`, `ground`):
/// the launcher and the processes it starts are installed side by side.
pub fn sibling(name: &str) -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let dir = exe.parent().ok_or("this executable has no directory")?;
    // Test binaries live one level down, in deps/.
    for d in [dir, dir.parent().unwrap_or(dir)] {
        let p = d.join(name);
        if p.is_file() {
            return Ok(p);
        }
    }
    Err(format!(
        "cannot find the '{name}' binary beside {} (build the workspace: cargo build --release)",
        exe.display()
    ))
}

/// The variables `cargo run` sets for the process it runs (besides `CARGO_PKG_*`).
const CARGO_RUN_SETS: [&str; 5] =
    ["CARGO_MANIFEST_DIR", "CARGO_MANIFEST_PATH", "CARGO_CRATE_NAME", "CARGO_BIN_NAME", "CARGO_PRIMARY_PACKAGE"];

/// The process binaries `launch` starts.
const SIBLINGS: [&str; 3] = ["plant", "flight", "ground"];

/// Under `cargo run` (which builds only the package it runs, so the
/// sibling binaries would be missing on a fresh clone, or stale after an
/// edit), build them first with the same cargo, manifest and profile; a
/// no-op when they are fresh. Outside cargo (an installed stack) nothing
/// is built. Cargo's output goes to stderr.
pub fn build_siblings_under_cargo() -> Result<(), String> {
    let (Ok(cargo), Ok(dir), Ok(pkg)) =
        (std::env::var("CARGO"), std::env::var("CARGO_MANIFEST_DIR"), std::env::var("CARGO_PKG_NAME"))
    else {
        return Ok(());
    };
    if pkg != env!("CARGO_PKG_NAME") {
        return Ok(());
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let profile = exe.parent().and_then(|d| d.file_name()).and_then(|n| n.to_str()).unwrap_or("debug").to_string();
    let mut c = Command::new(cargo);
    c.arg("build").arg("--manifest-path").arg(Path::new(&dir).join("Cargo.toml"));
    // What `cargo run` set for this process is not the user's environment:
    // build scripts that watch a variable (ring's watches
    // CARGO_MANIFEST_DIR) would see it changed and rebuild their crate and
    // everything above it.
    for (k, _) in std::env::vars_os() {
        let k = k.to_string_lossy();
        if k.starts_with("CARGO_PKG_") || CARGO_RUN_SETS.contains(&k.as_ref()) {
            c.env_remove(k.as_ref());
        }
    }
    // With this package in the selection the features resolve as for
    // `cargo run` (the workspace-hack crate unifies the rest): the
    // siblings reuse its artifacts instead of building their own.
    c.args(["-p", env!("CARGO_PKG_NAME")]);
    for p in SIBLINGS {
        c.args(["-p", p]);
    }
    match profile.as_str() {
        "debug" => {}
        "release" => {
            c.arg("--release");
        }
        other => {
            c.args(["--profile", other]);
        }
    }
    tracing::info!(profile = %profile, "building the sibling binaries (cargo run builds only sffr)");
    let status = c
        .stdout(std::process::Stdio::null())
        .status()
        .map_err(|e| format!("cannot run cargo to build the sibling binaries: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("building the sibling binaries {SIBLINGS:?} failed ({status})"))
    }
}

fn spawn(bin: &str, sub: &[&str], args: &ConfigArgs, extra: &[&str]) -> Result<Child, String> {
    let mut c = Command::new(sibling(bin)?);
    c.args(sub);
    args.apply(&mut c);
    c.args(extra);
    c.spawn().map_err(|e| format!("cannot start {bin}: {e}"))
}

fn stop(child: &mut Child, grace: Duration) -> Option<ExitStatus> {
    if let Some(s) = runtime::child::wait_timeout(child, grace) {
        return Some(s);
    }
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    if let Some(s) = runtime::child::wait_timeout(child, Duration::from_secs(2)) {
        return Some(s);
    }
    let _ = child.kill();
    child.wait().ok()
}

/// How long the recorder may take to subscribe.
const RECORDER_READY_TIMEOUT: Duration = Duration::from_secs(20);

/// Start `ground record` and wait until its subscribers are on all four
/// topics (seen on the bus), so it misses nothing the others send.
fn start_recorder(args: &ConfigArgs, cfg: &msgs::LaunchConfig, path: &Path, seconds: f64) -> Result<Child, String> {
    use msgs::messages::{topic, ActuatorCommand, Event, SensorFrame, Telemetry};
    let mut c = Command::new(sibling("ground")?);
    c.args(["record"]);
    args.apply(&mut c);
    c.arg("--out").arg(path).arg("--seconds").arg(format!("{seconds}"));
    let mut child = c.spawn().map_err(|e| format!("cannot start the recorder: {e}"))?;
    let bus = runtime::Bus::new(&cfg.mission.instance, "launcher").map_err(|e| e.to_string())?;
    let t = Instant::now();
    loop {
        let counts = [
            bus.subscribers::<SensorFrame>(topic::SENSOR),
            bus.subscribers::<ActuatorCommand>(topic::COMMAND),
            bus.subscribers::<Telemetry>(topic::TELEMETRY),
            bus.subscribers::<Event>(topic::EVENTS),
        ];
        if counts.iter().all(|n| matches!(n, Ok(k) if *k >= 1)) {
            tracing::debug!(waited_ms = t.elapsed().as_millis() as u64, "recorder subscribed");
            return Ok(child);
        }
        if let Ok(Some(s)) = child.try_wait() {
            return Err(format!("the recorder exited with {s} before subscribing"));
        }
        if t.elapsed() > RECORDER_READY_TIMEOUT {
            let _ = stop(&mut child, Duration::ZERO);
            return Err(format!("the recorder did not subscribe within {} s", RECORDER_READY_TIMEOUT.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The longest the launcher waits between looks at its children and at
/// the signal flag; a child's exit wakes it at once (its pidfd).
const SUPERVISE_POLL: Duration = Duration::from_millis(5);

/// The processes of one launched mission.
struct Processes {
    plant: Child,
    flight: Child,
    ground: Child,
    recorder: Option<Child>,
    /// How the flight process is started (again).
    flight_args: FlightArgs,
    supervisor: Supervisor,
}

/// What starting a flight process takes.
struct FlightArgs {
    config: ConfigArgs,
    out: String,
}

impl FlightArgs {
    fn spawn(&self, extra: &[&str]) -> Result<Child, String> {
        let mut args = vec!["--out", &self.out];
        args.extend_from_slice(extra);
        spawn("flight", &["run"], &self.config, &args)
    }
}

/// The restart policy at work: when flight processes died, and whether
/// the launcher gave up.
struct Supervisor {
    policy: msgs::config::RestartPolicy,
    started: Instant,
    restarts: Vec<Instant>,
    exits: Vec<String>,
    gave_up: Option<String>,
}

/// How a flight process ended, for the log and the summary.
fn describe(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(101), _) => "exit code 101 (a panic)".into(),
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(9)) => "killed by SIGKILL".into(),
        (None, Some(11)) => "killed by SIGSEGV".into(),
        (None, Some(6)) => "killed by SIGABRT (a panic, or abort)".into(),
        (None, Some(s)) => format!("killed by signal {s}"),
        (None, None) => status.to_string(),
    }
}

/// A flight exit the mission may survive: a signal, a panic or any code
/// but the documented ones (0 ended, 2 bad input, 3 aborted).
fn restartable(status: &ExitStatus) -> bool {
    !matches!(status.code(), Some(0) | Some(2) | Some(3))
}

impl Supervisor {
    fn new(policy: msgs::config::RestartPolicy) -> Self {
        Self { policy, started: Instant::now(), restarts: Vec::new(), exits: Vec::new(), gave_up: None }
    }

    /// A flight process died with `status`: may it be started again?
    fn allow(&mut self, status: &ExitStatus) -> bool {
        let now = Instant::now();
        let at = now.duration_since(self.started).as_secs_f64();
        self.exits.push(format!("{at:.3} s after launch: {}", describe(status)));
        let window = Duration::from_secs_f64(self.policy.window_s);
        let recent = self.restarts.iter().filter(|t| now.duration_since(**t) <= window).count();
        if recent < self.policy.max_restarts as usize {
            self.restarts.push(now);
            return true;
        }
        self.gave_up = Some(format!(
            "flight restart policy spent: {} restarts within {} s, then {}",
            recent,
            self.policy.window_s,
            describe(status)
        ));
        false
    }

    /// The launcher's record, beside the flight's own, in the summary.
    fn record(&self, s: &mut msgs::summary::Summary) {
        if self.exits.is_empty() {
            return;
        }
        let mut sup = s.supervision.take().unwrap_or_default();
        sup.max_restarts = self.policy.max_restarts;
        sup.window_s = self.policy.window_s;
        sup.flight_exits = self.exits.clone();
        sup.gave_up = self.gave_up.clone();
        s.supervision = Some(sup);
    }
}

/// Run the mission as three processes; the flight's exit status decides.
pub fn launch(
    args: &ConfigArgs,
    out: &Path,
    cfg: &msgs::LaunchConfig,
    record: Option<&Path>,
) -> Result<msgs::summary::Summary, String> {
    // SIGINT/SIGTERM to the launcher is forwarded to its children below and
    // they are reaped: a `kill` of the launcher leaves no orphan (a Ctrl-C
    // at a terminal reaches the whole process group anyway).
    runtime::clock::catch_signals();
    build_siblings_under_cargo()?;
    // Stale halves of an earlier run must not be joined into this one.
    for f in ["flight.json", "plant.json", "summary.json"] {
        let _ = std::fs::remove_file(out.join(f));
    }
    let _ = std::fs::remove_file(cfg.flight.checkpoint.file(&cfg.mission.instance));
    let mut p = start(args, out, cfg, record)?;
    let status = p.supervise();
    let plant_status = p.wind_down();
    let status = status?;
    // Exit 3: the flight ended the mission early but cleanly (ABORT, the
    // plant silent), having written its report: the summary says why.
    if !status.success() && status.code() != Some(runtime::Exit::Aborted.code() as i32) {
        return Err(format!("flight exited with {status}"));
    }
    if let Some(s) = plant_status {
        if !s.success() {
            tracing::warn!(status = %s, "the plant exited with an error");
        }
    }
    let mut s = crate::summary::join_dir(cfg, out, Duration::from_secs(5))?;
    p.supervisor.record(&mut s);
    crate::summary::write_summary(out, &s)?;
    Ok(s)
}

/// The recorder first (subscribed before the first message is sent), then
/// plant, flight and the headless monitor.
fn start(args: &ConfigArgs, out: &Path, cfg: &msgs::LaunchConfig, record: Option<&Path>) -> Result<Processes, String> {
    let duration_s = cfg.mission.duration();
    let out_s = out.to_string_lossy().to_string();
    let recorder = match record {
        Some(p) => Some(start_recorder(args, cfg, p, duration_s + 60.0)?),
        None => None,
    };
    let plant = match cfg.runtime.plant {
        msgs::config::PlantKind::Sim => spawn("plant", &["run"], args, &["--out", &out_s]),
        msgs::config::PlantKind::Hil => spawn("plant", &["hil"], args, &["--rig", &cfg.runtime.rig, "--out", &out_s]),
    }?;
    let flight_args = FlightArgs { config: args.clone(), out: out_s };
    let flight = flight_args.spawn(&[])?;
    let ground_s = format!("{}", duration_s + 60.0);
    let ground = spawn("ground", &["monitor", "--headless", "--seconds", &ground_s], args, &[])?;
    Ok(Processes { plant, flight, ground, recorder, flight_args, supervisor: Supervisor::new(cfg.runtime.restart) })
}

impl Processes {
    /// Until the flight ends the mission: its exit status. A flight that
    /// dies is started again while the policy allows, then the mission is
    /// ended from its checkpoint; a plant that dies first fails it; a
    /// signal to the launcher stops them all.
    fn supervise(&mut self) -> Result<ExitStatus, String> {
        loop {
            if let Ok(Some(s)) = self.flight.try_wait() {
                if !restartable(&s) {
                    return Ok(s);
                }
                match self.restart_flight(&s)? {
                    Ok(next) => self.flight = next,
                    Err(ended) => return Ok(ended),
                }
            }
            if runtime::clock::signalled() {
                tracing::warn!("signal received; stopping flight, plant and ground");
                // The flight first: on SIGTERM it leaves the loop, commands
                // zero and sends END, which stops the plant.
                let _ = stop(&mut self.flight, Duration::ZERO);
                let _ = stop(&mut self.plant, Duration::from_secs(1));
                let _ = stop(&mut self.ground, Duration::ZERO);
                if let Some(r) = self.recorder.as_mut() {
                    let _ = stop(r, Duration::from_secs(1));
                }
                return Err("interrupted by a signal; flight, plant and ground stopped".into());
            }
            if let Ok(Some(s)) = self.plant.try_wait() {
                if !s.success() {
                    tracing::error!(status = %s, "the plant exited; stopping flight and ground");
                    let _ = stop(&mut self.flight, Duration::from_secs(1));
                    let _ = stop(&mut self.ground, Duration::ZERO);
                    return Err(format!("the plant exited with {s}"));
                }
            }
            runtime::child::wait_any(&mut [&mut self.flight, &mut self.plant], SUPERVISE_POLL);
        }
    }

    /// A flight process died with `status`: the next one, warm-starting
    /// (`Ok`) — or, the policy spent, the exit of one that ended the
    /// mission from the checkpoint (`Err`: SAFE, END, exit 3).
    fn restart_flight(&mut self, status: &ExitStatus) -> Result<Result<Child, ExitStatus>, String> {
        if self.supervisor.allow(status) {
            tracing::warn!(
                status = %describe(status),
                restarts = self.supervisor.restarts.len(),
                "the flight process died; starting it again (warm restart)"
            );
            return self.flight_args.spawn(&["--restarted"]).map(Ok);
        }
        let why = self.supervisor.gave_up.clone().unwrap_or_default();
        tracing::error!(reason = %why, "ending the mission: SAFE and END from the flight's checkpoint");
        let mut last = self.flight_args.spawn(&["--restarted", "--end-mission", &why])?;
        match stop(&mut last, Duration::from_secs(30)) {
            Some(s) if !restartable(&s) => Ok(Err(s)),
            s => Err(format!("{why}; the flight process ending the mission failed too ({s:?})")),
        }
    }

    /// The mission is over: the others end (the recorder by itself shortly
    /// after the mission-end event); the plant's status.
    fn wind_down(&mut self) -> Option<ExitStatus> {
        let plant_status = stop(&mut self.plant, Duration::from_secs(3));
        let _ = stop(&mut self.ground, Duration::from_millis(1500));
        if let Some(r) = self.recorder.as_mut() {
            match stop(r, Duration::from_secs(10)) {
                Some(s) if s.success() => {}
                s => tracing::warn!(status = ?s, "the recorder ended badly"),
            }
        }
        plant_status
    }
}
