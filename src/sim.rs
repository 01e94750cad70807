//! `sffr sim`: the plant and the flight application in one process,
//! lockstep, over in-memory ports: each control period the flight
//! application runs one cycle on the newest frame (the same
//! [`FlightApp`] the `flight` binary runs), the simulated plant (the same
//! [`SimPlant`] the `plant` binary runs) admits the command and integrates
//! the period, and the next frame comes back.

use flight::app::{FlightApp, FlightPorts, Link, Outcome};
use flight::Controller;
use ground::RecordSink;
use msgs::config::LaunchConfig;
use msgs::messages::{ActuatorCommand, Event, LoopStats, SensorFrame, Telemetry};
use msgs::summary::Summary;
use plant::{DynamicsFailure, Setup, SetupError, SimPlant};
use reference::output_model::OutputModel;
use reference::VecN;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Controller(#[from] flight::controller::ControllerError),
    #[error(transparent)]
    Law(#[from] flight::laws::LawError),
    #[error(transparent)]
    Dynamics(#[from] DynamicsFailure),
    #[error("recording: {0}")]
    Record(#[from] ground::RecordError),
    #[error("report: {0}")]
    Report(#[from] ground::plot::ReportError),
    #[error("the simulated plant's first frame (t = {0} s) is not valid")]
    InvalidFirstFrame(f64),
}

impl SimError {
    /// Bad input for a mission the file describes but that cannot be built
    /// (bad robot, bad estimator settings), failed for a run that failed.
    pub fn exit(&self) -> runtime::Exit {
        match self {
            SimError::Setup(_) | SimError::Controller(_) | SimError::Law(_) => runtime::Exit::BadInput,
            _ => runtime::Exit::Failed,
        }
    }
}

/// What to keep besides the summary.
#[derive(Clone, Copy, Debug)]
pub struct SimOptions {
    /// Measure compute time (makes the summary machine-dependent).
    pub timing: bool,
    /// Keep every n-th control cycle in the time series (0 = none).
    pub timeseries_every: usize,
    /// A progress bar on a terminal (log lines otherwise).
    pub progress: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self { timing: true, timeseries_every: 5, progress: false }
    }
}

pub struct SimOutput {
    pub summary: Summary,
    /// CSV text: time, q̂, q̂_des, s, η, K, diag B̂1, u applied, energy.
    pub timeseries: String,
}

fn csv_header(out: &mut String, dof: usize) {
    out.push_str("time_s");
    for name in ["y", "y_des", "s", "eta", "k", "b1", "u"] {
        for i in 1..=dof {
            let _ = write!(out, ",{name}{i}");
        }
    }
    out.push_str(",energy_j\n");
}

/// The controller and the simulated plant, stepped by hand (benchmarks):
/// the law on the flight model against the truth, without the application.
pub struct Lockstep {
    pub plant: SimPlant,
    pub controller: Controller,
    pub measurement: msgs::Measurement,
}

impl Lockstep {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SimError> {
        let mut plant = SimPlant::new(cfg, base_dir)?;
        let measurement = plant.frame(&plant.zero()).measurement;
        let controller = Controller::new(cfg, flight_model(cfg, base_dir)?, &measurement)?;
        Ok(Self { plant, controller, measurement })
    }

    /// The controller's step on the newest frame.
    pub fn control(&mut self) -> VecN {
        self.controller.step(&self.measurement)
    }

    /// The plant integrates one control period under `command`, then the sensors are read.
    pub fn advance(&mut self, command: &VecN) -> Result<(), SimError> {
        let applied = self.plant.advance_period(command)?;
        self.measurement = self.plant.frame(&applied).measurement;
        Ok(())
    }
}

fn flight_model(cfg: &LaunchConfig, base_dir: &Path) -> Result<OutputModel, SimError> {
    Ok(reference::robot::flight_model(cfg, base_dir)?)
}

/// Identified against true gains, every [`GainTracker::EVERY`]-th cycle:
/// the truth's input gain at the state the flight saw (before the
/// period's integration) beside the one the law just used. The error
/// figures cover the second half; the ratio series (for the report's
/// figure) the whole mission.
struct GainTracker {
    truth: Option<plant::score::TrueGain>,
    from_cycle: usize,
    per_output: Vec<Vec<f64>>,
    time_s: Vec<f64>,
    ratio: Vec<Vec<f64>>,
    /// Second-half samples inside the D_ii the law used on that cycle.
    within_d: u64,
}

/// The recording's metadata record of identified / true gains.
pub const GAIN_METADATA: &str = ground::report::TRUTH_GAINS;

impl GainTracker {
    const EVERY: usize = 10;

    fn new(cfg: &LaunchConfig, plant: &SimPlant, cycles: usize) -> Result<Self, SimError> {
        let rpem = flight::controller::estimator_kind(cfg) == msgs::config::EstimatorKind::Rpem;
        let truth = rpem.then(|| plant::score::TrueGain::new(cfg, plant.truth.model.clone())).transpose()?;
        let n = if rpem { cycles / Self::EVERY + 1 } else { 0 };
        Ok(Self {
            truth,
            from_cycle: cycles / 2,
            per_output: (0..plant.robot.dof).map(|_| Vec::with_capacity(n / 2 + 1)).collect(),
            time_s: Vec::with_capacity(n),
            ratio: Vec::with_capacity(n),
            within_d: 0,
        })
    }

    fn sample(&mut self, k: usize, ctl: &Controller, plant: &SimPlant) {
        let (Some(tg), flight::Estimator::Rpem { model, .. }) = (self.truth.as_mut(), &ctl.estimator()) else { return };
        if !k.is_multiple_of(Self::EVERY) {
            return;
        }
        let b = tg.at(&plant.truth, ctl.arm_outputs());
        let ratio: Vec<f64> = (0..b.n()).map(|i| ctl.last().b1_dominant[i] / b[(i, model.dominant[i])]).collect();
        self.time_s.push(ctl.last().time_s);
        if k >= self.from_cycle {
            for (i, r) in ratio.iter().enumerate() {
                let err = (r - 1.0).abs();
                self.per_output[i].push(err);
                self.within_d += u64::from(err <= ctl.last().d_diag[i]);
            }
        }
        self.ratio.push(ratio);
    }

    fn finish(
        mut self,
        sink: Option<&mut &mut dyn RecordSink>,
    ) -> Result<Option<msgs::summary::GainError>, ground::RecordError> {
        if self.truth.is_none() {
            return Ok(None);
        }
        if let Some(s) = sink {
            let json = serde_json::json!({ "time_s": self.time_s, "ratio": self.ratio }).to_string();
            s.metadata(GAIN_METADATA, [("json".to_string(), json)].into_iter().collect())?;
        }
        let mut all: Vec<f64> = self.per_output.iter().flatten().copied().collect();
        let within = self.within_d as f64 / all.len().max(1) as f64;
        let per_output_median = self.per_output.iter_mut().map(|v| msgs::summary::quantile(v, 0.5)).collect();
        Ok(Some(msgs::summary::GainError {
            median: msgs::summary::quantile(&mut all, 0.5),
            p95: msgs::summary::quantile(&mut all, 0.95),
            per_output_median,
            within_d: within,
            samples: self.per_output[0].len() as u64,
        }))
    }
}

/// In-memory ports: the newest command for the plant, everything into the
/// recording if there is one.
struct MemoryPorts<'a> {
    command: Option<ActuatorCommand>,
    sink: Option<&'a mut dyn RecordSink>,
}

impl FlightPorts for MemoryPorts<'_> {
    type Error = ground::RecordError;
    fn command(&mut self, c: &ActuatorCommand) -> Result<(), Self::Error> {
        self.command = Some(*c);
        match self.sink.as_mut() {
            Some(s) => s.command(c),
            None => Ok(()),
        }
    }
    fn telemetry(&mut self, t: &Telemetry) -> Result<(), Self::Error> {
        match self.sink.as_mut() {
            Some(s) => s.telemetry(t),
            None => Ok(()),
        }
    }
    fn event(&mut self, e: &Event) -> Result<(), Self::Error> {
        match self.sink.as_mut() {
            Some(s) => s.event(e),
            None => Ok(()),
        }
    }
    /// One process has no uplink: no command is ever judged, so no answer comes.
    fn ack(&mut self, _: &msgs::telecommand::CommandAck) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl MemoryPorts<'_> {
    fn sensor(&mut self, f: &SensorFrame) -> Result<(), ground::RecordError> {
        match self.sink.as_mut() {
            Some(s) => s.sensor(f),
            None => Ok(()),
        }
    }
}

/// Run the mission of `cfg` (relative paths from `base_dir`).
pub fn run(cfg: &LaunchConfig, base_dir: &Path, opts: SimOptions) -> Result<SimOutput, SimError> {
    run_recorded(cfg, base_dir, opts, None)
}

/// [`run`] on a truth already built from a mission file that differs from
/// `cfg` at most in what [`Setup`] does not read (the law and its
/// settings, the estimator's settings but not the flight model's mass
/// error, the sensors, the disturbances): campaigns and fronts fly
/// several laws on one truth and build it, with its nominal motion, once.
pub fn run_on(cfg: &LaunchConfig, base_dir: &Path, opts: SimOptions, setup: &Setup) -> Result<SimOutput, SimError> {
    flight::laws::check(cfg)?;
    fly(cfg, base_dir, opts, SimPlant::from_setup(cfg, setup), None)
}

/// [`run`], also writing the mission's messages to `sink` (and the
/// summary as the `summary` metadata record).
pub fn run_recorded(
    cfg: &LaunchConfig,
    base_dir: &Path,
    opts: SimOptions,
    sink: Option<&mut dyn RecordSink>,
) -> Result<SimOutput, SimError> {
    // The robot first: the laws' per-output gains are checked against its size.
    let plant = SimPlant::new(cfg, base_dir)?;
    flight::laws::check(cfg)?;
    fly(cfg, base_dir, opts, plant, sink)
}

fn fly(
    cfg: &LaunchConfig,
    base_dir: &Path,
    opts: SimOptions,
    mut plant: SimPlant,
    sink: Option<&mut dyn RecordSink>,
) -> Result<SimOutput, SimError> {
    let mut ports = MemoryPorts { command: None, sink };
    let mut frame = plant.frame(&plant.zero());
    ports.sensor(&frame)?;
    let model = flight_model(cfg, base_dir)?;
    let mut link = Link::for_robot(model.layout.robot);
    let first = link.take(std::slice::from_ref(&frame)).ok_or(SimError::InvalidFirstFrame(frame.header.sim_time_s))?;
    let mut app = FlightApp::new(cfg, model, link, first, opts.timing)?;
    app.start(&mut ports)?;
    let cycles = FlightApp::mission_cycles(cfg) as usize;
    let mut ts = String::new();
    if opts.timeseries_every > 0 {
        csv_header(&mut ts, plant.robot.dof as usize);
    }
    let mut progress = opts.progress.then(|| ground::progress::Progress::new(cycles as u64, "sffr sim"));
    let mut newest = Some(first);
    let mut diverged = false;
    let mut gains = GainTracker::new(cfg, &plant, cycles)?;
    for k in 0..cycles {
        if k % 1000 == 999 {
            if let Some(p) = progress.as_mut() {
                p.inc(1000);
            }
        }
        if app.cycle(newest.take(), &mut ports, LoopStats::default)? == Outcome::Diverged {
            diverged = true;
            break;
        }
        let cmd = ports.command.take().map(|c| plant.admit(&c)).unwrap_or_else(|| plant.zero());
        let cyc = app.ctl.last();
        gains.sample(k, &app.ctl, &plant);
        let applied = plant.advance_period(&cmd)?;
        frame = plant.frame(&applied);
        ports.sensor(&frame)?;
        newest = app.link.take(std::slice::from_ref(&frame));
        if opts.timeseries_every > 0 && k % opts.timeseries_every == 0 {
            let _ = write!(ts, "{:.4}", cyc.time_s);
            for v in [&cyc.y, &cyc.desired.q, &cyc.s, &cyc.eta, &cyc.k, &cyc.b1_dominant] {
                for x in v.iter() {
                    let _ = write!(ts, ",{x:.6e}");
                }
            }
            for x in applied.iter() {
                let _ = write!(ts, ",{x:.6e}");
            }
            let _ = writeln!(ts, ",{:.6e}", plant.truth.energy.total_j());
        }
    }
    if let Some(p) = progress {
        p.finish();
    }
    let last = if diverged { None } else { newest };
    let report = app.finish(cfg, last, &mut ports, LoopStats::default(), opts.timing)?;
    let mut summary = Summary::assemble(cfg, report, plant.report());
    summary.gain_error = gains.finish(ports.sink.as_mut())?;
    if let Some(s) = ports.sink.as_mut() {
        let json = serde_json::to_string(&summary).unwrap_or_default();
        s.metadata("summary", [("json".to_string(), json)].into_iter().collect())?;
    }
    Ok(SimOutput { summary, timeseries: ts })
}
