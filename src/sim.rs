//! `sffr sim`: plant truth and flight controller in one process, lockstep:
//! each control period the sensors are read, the controller computes, and
//! the plant integrates the period under the held command.

use crate::setup::{Setup, SetupError};
use flight::Controller;
use crate::record::{MissionRecorder, PlantTotals};
use crate::summary::Summary;
use flight::output_model::OutputModel;
use flight::{V14, N};
use msgs::config::LaunchConfig;
use crate::sim_plant::SimPlant;
use plant::{SensorModel, Truth};
use crate::telemetry::{telemetry, FlightHeaders, FlightTopic, LinkCounters, TelemetryContext};
use ground::RecordSink;
use msgs::messages::{event, mode, ActuatorCommand, Event, SensorFrame};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Dynamics(#[from] crate::sim_plant::DynamicsFailure),
    #[error("recording: {0}")]
    Record(#[from] ground::RecordError),
    #[error("report: {0}")]
    Report(#[from] ground::report::ReportError),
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

fn csv_header(out: &mut String) {
    out.push_str("time_s");
    for name in ["y", "y_des", "s", "eta", "k", "b1", "u"] {
        for i in 1..=N {
            let _ = write!(out, ",{name}{i}");
        }
    }
    out.push_str(",energy_j\n");
}

/// Plant truth, sensors and flight controller wired lockstep in one
/// process: the same library code the separate processes run.
pub struct Lockstep {
    pub setup: Setup,
    pub plant: SimPlant,
    pub controller: Controller,
    /// The newest sensor frame (what the controller steps on next).
    pub frame: SensorFrame,
    pub measurement: msgs::Measurement,
    /// Mean applied outputs over the last control period.
    pub applied_mean: [f64; 14],
}

impl Lockstep {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SimError> {
        let setup = Setup::new(cfg, base_dir)?;
        let mut plant = SimPlant::from_setup(cfg, &setup);
        let applied_mean = [0.0; 14];
        let frame = plant.frame(&applied_mean);
        let measurement = frame.measurement;
        let om = OutputModel::new(setup.flight_model.clone(), setup.end_effectors);
        let controller = Controller::new(cfg, om, &measurement).map_err(SetupError::from)?;
        Ok(Self { setup, plant, controller, frame, measurement, applied_mean })
    }

    /// The controller's step on the newest frame.
    pub fn control(&mut self) -> V14 {
        self.controller.step(&self.measurement)
    }

    /// The plant integrates one control period under `command`, then the
    /// sensors are read.
    pub fn advance(&mut self, command: &V14) -> Result<(), SimError> {
        let u: [f64; 14] = std::array::from_fn(|i| command[i]);
        self.applied_mean = self.plant.advance_period(&u)?;
        self.frame = self.plant.frame(&self.applied_mean);
        self.measurement = self.frame.measurement;
        Ok(())
    }
}

/// Run the mission of `cfg` (relative paths from `base_dir`).
pub fn run(cfg: &LaunchConfig, base_dir: &Path, opts: SimOptions) -> Result<SimOutput, SimError> {
    run_recorded(cfg, base_dir, opts, None)
}

/// The messages a mission of separate processes would put on the bus,
/// produced in process for a recording (same headers, telemetry decimated
/// by `runtime.telemetry_every`).
struct BusImage<'a> {
    sink: &'a mut dyn RecordSink,
    cx: TelemetryContext,
    every: usize,
    headers: FlightHeaders,
    resets: u64,
}

impl BusImage<'_> {
    fn event(&mut self, t: f64, kind: u32, code: &str) -> Result<(), SimError> {
        let h = self.headers.next(FlightTopic::Event, t);
        Ok(self.sink.event(&Event::new(h, kind, code))?)
    }
    fn command(&mut self, frame: &SensorFrame, u: &V14, m: u32) -> Result<(), SimError> {
        let header = self.headers.next(FlightTopic::Command, frame.header.sim_time_s);
        let c = ActuatorCommand { header, command: std::array::from_fn(|i| u[i]), mode: m, sensor_sequence: frame.header.sequence };
        Ok(self.sink.command(&c)?)
    }
    fn cycle(&mut self, k: usize, ctl: &Controller, frame: &SensorFrame, u: &V14, last: bool) -> Result<(), SimError> {
        self.sink.sensor(frame)?;
        if !last {
            self.command(frame, u, mode::NORMAL)?;
        }
        if k % self.every == 0 || last {
            let header = self.headers.next(FlightTopic::Telemetry, frame.header.sim_time_s);
            let counters = LinkCounters { frames: k as u64 + 1, cycle: k as u64, last_frame_cycle: k as u64, ..Default::default() };
            self.sink.telemetry(&telemetry(header, &self.cx, ctl, frame, false, &counters, Default::default()))?;
        }
        if let flight::Estimator::Rpem { model, .. } = &ctl.estimator {
            if model.resets() > self.resets {
                self.resets = model.resets();
                self.event(frame.header.sim_time_s, event::ESTIMATOR_RESET, "rpem_reset_to_prior")?;
            }
        }
        Ok(())
    }
}

/// [`run`], also writing the mission's messages to `sink` (and the
/// summary as the `summary` metadata record).
pub fn run_recorded(cfg: &LaunchConfig, base_dir: &Path, opts: SimOptions, sink: Option<&mut dyn RecordSink>) -> Result<SimOutput, SimError> {
    let mut ls = Lockstep::new(cfg, base_dir)?;
    let mut bus = match sink {
        Some(sink) => Some(BusImage { sink, cx: TelemetryContext::new(cfg, ls.setup.nominal.energy_j), every: cfg.runtime.telemetry_every.max(1) as usize, headers: FlightHeaders::default(), resets: 0 }),
        None => None,
    };
    if let Some(b) = bus.as_mut() {
        b.event(ls.frame.header.sim_time_s, event::MISSION_START, "mission_start")?;
    }
    let cycles = (cfg.mission.duration() / cfg.control_period()).round() as usize;
    // Figures of merit on the truth (noise-free sensors at the same instant).
    let mut exact = SensorModel::new(&ls.plant.truth, Default::default(), ls.setup.end_effectors, 0);
    let mut rec = MissionRecorder::new(cfg, cycles, opts.timing);
    let mut ts = String::new();
    if opts.timeseries_every > 0 {
        csv_header(&mut ts);
    }
    let mut progress = opts.progress.then(|| ground::progress::Progress::new(cycles as u64, "sffr sim"));
    let wall = Instant::now();
    for k in 0..cycles {
        if k % 1000 == 999 {
            if let Some(p) = progress.as_mut() {
                p.inc(1000);
            }
        }
        let t0 = opts.timing.then(Instant::now);
        let cmd = ls.control();
        if let Some(t0) = t0 {
            rec.step_us.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        rec.record_cycle(&ls.controller, &exact.measure(&ls.plant.truth, &ls.applied_mean));
        if let Some(b) = bus.as_mut() {
            b.cycle(k, &ls.controller, &ls.frame, &cmd, false)?;
        }
        let cyc = ls.controller.last;
        ls.advance(&cmd)?;
        let going = rec.record_applied(&ls.applied_mean);
        if opts.timeseries_every > 0 && k % opts.timeseries_every == 0 {
            let _ = write!(ts, "{:.4}", cyc.time_s);
            for v in [&cyc.y, &cyc.desired.q, &cyc.s, &cyc.eta, &cyc.k, &cyc.b1_diag] {
                for x in v.iter() {
                    let _ = write!(ts, ",{x:.6e}");
                }
            }
            for x in ls.applied_mean {
                let _ = write!(ts, ",{x:.6e}");
            }
            let _ = writeln!(ts, ",{:.6e}", ls.plant.truth.energy.total_j());
        }
        if !going {
            break;
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    if let Some(p) = progress {
        p.finish();
    }
    rec.record_final(&ls.controller, &exact.measure(&ls.plant.truth, &ls.applied_mean));
    let totals = plant_totals(&ls.plant.truth);
    let last_cmd = V14::zeros();
    if let Some(b) = bus.as_mut() {
        b.cycle(cycles, &ls.controller, &ls.frame, &last_cmd, true)?;
        b.command(&ls.frame, &last_cmd, mode::END)?;
        b.event(ls.frame.header.sim_time_s, event::MISSION_END, "mission_end")?;
    }
    let summary = rec.finish(
        cfg,
        &ls.controller,
        ls.setup.nominal.energy_j,
        ls.setup.nominal.max_ik_residual,
        ls.setup.onoff_amplitude,
        &totals,
        opts.timing.then_some(wall_s),
    );
    if let Some(b) = bus.as_mut() {
        let json = serde_json::to_string(&summary).unwrap_or_default();
        b.sink.metadata("summary", [("json".to_string(), json)].into_iter().collect())?;
    }
    Ok(SimOutput { summary, timeseries: ts })
}

/// The plant's bookkeeping as the sensor frames report it.
pub fn plant_totals(truth: &Truth) -> PlantTotals {
    let mut e = [0.0; 14];
    e.copy_from_slice(&truth.energy.per_actuator_j);
    PlantTotals { time_s: truth.time_s, energy_per_actuator_j: e, thruster_impulse_ns: truth.energy.thruster_impulse_ns(), switches: truth.switches() }
}
