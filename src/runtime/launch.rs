//! `sffr launch`: start plant, flight and the headless ground monitor as
//! child processes of this executable, supervise them, and collect the
//! flight's summary.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

/// The common options every process takes.
#[derive(Clone, Debug)]
pub struct ProcessArgs {
    pub config: PathBuf,
    pub set: Vec<String>,
    pub instance: Option<String>,
}

impl ProcessArgs {
    fn apply(&self, c: &mut Command) {
        c.arg("--config").arg(&self.config);
        for s in &self.set {
            c.arg("--set").arg(s);
        }
        if let Some(i) = &self.instance {
            c.arg("--instance").arg(i);
        }
    }
}

fn spawn(exe: &Path, sub: &[&str], args: &ProcessArgs, extra: &[&str]) -> std::io::Result<Child> {
    let mut c = Command::new(exe);
    c.args(sub);
    args.apply(&mut c);
    c.args(extra);
    c.spawn()
}

fn stop(child: &mut Child, grace: Duration) -> Option<ExitStatus> {
    let t = Instant::now();
    while t.elapsed() < grace {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(2) {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    child.wait().ok()
}

/// Start `ground record` and wait for its ready line (its subscribers exist).
fn start_recorder(exe: &Path, args: &ProcessArgs, path: &Path, seconds: f64) -> Result<Child, String> {
    use std::io::BufRead;
    let mut c = Command::new(exe);
    c.args(["ground", "record"]);
    args.apply(&mut c);
    c.arg("--out").arg(path).arg("--seconds").arg(format!("{seconds}"));
    c.stdout(std::process::Stdio::piped());
    let mut child = c.spawn().map_err(|e| format!("cannot start the recorder: {e}"))?;
    let stdout = child.stdout.take().ok_or("the recorder has no stdout")?;
    let mut lines = std::io::BufReader::new(stdout).lines();
    match lines.next() {
        Some(Ok(l)) => println!("{l}"),
        _ => {
            let status = stop(&mut child, Duration::ZERO);
            return Err(format!("the recorder did not start ({status:?})"));
        }
    }
    // Pass the rest of its output through.
    std::thread::spawn(move || {
        for l in lines.map_while(Result::ok) {
            println!("{l}");
        }
    });
    Ok(child)
}

/// Run the mission as three processes; the flight's exit status decides.
pub fn launch(args: &ProcessArgs, out: &Path, cfg: &msgs::LaunchConfig, record: Option<&Path>) -> Result<(), String> {
    let duration_s = cfg.mission.duration();
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let out_s = out.to_string_lossy().to_string();
    // The recorder first, subscribed before the first message is sent.
    let mut recorder = match record {
        Some(p) => Some(start_recorder(&exe, args, p, duration_s + 60.0)?),
        None => None,
    };
    let mut plant = match cfg.runtime.plant {
        msgs::config::PlantKind::Sim => spawn(&exe, &["plant", "run"], args, &[]),
        msgs::config::PlantKind::Hil => spawn(&exe, &["plant", "hil"], args, &["--rig", &cfg.runtime.rig]),
    }
    .map_err(|e| format!("cannot start the plant: {e}"))?;
    let mut flight = spawn(&exe, &["flight", "run"], args, &["--out", &out_s]).map_err(|e| format!("cannot start flight: {e}"))?;
    let ground_s = format!("{}", duration_s + 60.0);
    let mut ground = spawn(&exe, &["ground", "monitor", "--headless", "--seconds", &ground_s], args, &[])
        .map_err(|e| format!("cannot start the ground monitor: {e}"))?;
    // Supervise: the flight ends the mission; a plant that dies first fails it.
    let status = loop {
        if let Ok(Some(s)) = flight.try_wait() {
            break Ok(s);
        }
        if let Ok(Some(s)) = plant.try_wait() {
            if !s.success() {
                eprintln!("sffr launch: the plant exited with {s}; stopping flight and ground");
                let _ = stop(&mut flight, Duration::from_secs(1));
                let _ = stop(&mut ground, Duration::ZERO);
                break Err(format!("the plant exited with {s}"));
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let plant_status = stop(&mut plant, Duration::from_secs(3));
    let _ = stop(&mut ground, Duration::from_millis(1500));
    if let Some(r) = recorder.as_mut() {
        // It ends by itself shortly after the mission-end event.
        match stop(r, Duration::from_secs(10)) {
            Some(s) if s.success() => {}
            s => eprintln!("sffr launch: warning: the recorder ended with {s:?}"),
        }
    }
    let status = status?;
    if !status.success() {
        return Err(format!("flight exited with {status}"));
    }
    if let Some(s) = plant_status {
        if !s.success() {
            eprintln!("sffr launch: warning: the plant exited with {s}");
        }
    }
    Ok(())
}
