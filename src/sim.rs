//! `sffr sim`: plant truth and flight controller in one process, lockstep:
//! each control period the sensors are read, the controller computes, and
//! the plant integrates the period under the held command.

use crate::setup::{Setup, SetupError};
use flight::Controller;
use crate::summary::{EstimatorError, Gains, Percentiles, Summary};
use flight::controller::Estimator;
use flight::metrics::Metrics;
use flight::output_model::OutputModel;
use flight::outputs::{measured_outputs, tracking_errors};
use flight::plan::Plan;
use flight::{V14, N};
use msgs::config::{LaunchConfig, Scenario};
use plant::{SensorModel, Truth};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error("plant dynamics failed at t = {time_s:.3} s: {source}")]
    Dynamics { time_s: f64, source: plant::DynamicsError },
}

/// What to keep besides the summary.
#[derive(Clone, Copy, Debug)]
pub struct SimOptions {
    /// Measure compute time (makes the summary machine-dependent).
    pub timing: bool,
    /// Keep every n-th control cycle in the time series (0 = none).
    pub timeseries_every: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self { timing: true, timeseries_every: 5 }
    }
}

pub struct SimOutput {
    pub summary: Summary,
    /// CSV text: time, q̂, q̂_des, s, η, K, diag B̂1, u applied, energy.
    pub timeseries: String,
}

fn percentiles(mut v: Vec<f64>) -> Option<Percentiles> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    Some(Percentiles { p50: at(0.5), p99: at(0.99), max: v[v.len() - 1] })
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
    pub truth: Truth,
    pub sensors: SensorModel,
    pub controller: Controller,
    /// The newest sensor frame (what the controller steps on next).
    pub measurement: msgs::Measurement,
    /// Mean applied outputs over the last control period.
    pub applied_mean: [f64; 14],
    substeps: usize,
    dt_plant: f64,
}

impl Lockstep {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SimError> {
        let setup = Setup::new(cfg, base_dir)?;
        let truth = Truth::new(setup.truth_model.clone(), setup.initial.clone(), setup.actuators.clone(), setup.target);
        let mut sensors = SensorModel::new(&truth, cfg.plant.sensors, setup.end_effectors, cfg.mission.seed);
        let applied_mean = [0.0; 14];
        let measurement = sensors.measure(&truth, &applied_mean);
        let om = OutputModel::new(setup.flight_model.clone(), setup.end_effectors);
        let controller = Controller::new(cfg, om, &measurement).map_err(SetupError::from)?;
        Ok(Self { setup, truth, sensors, controller, measurement, applied_mean, substeps: cfg.substeps(), dt_plant: 1.0 / cfg.plant.rate_hz })
    }

    /// The controller's step on the newest frame.
    pub fn control(&mut self) -> V14 {
        self.controller.step(&self.measurement)
    }

    /// The plant integrates one control period under `command`, then the
    /// sensors are read.
    pub fn advance(&mut self, command: &V14) -> Result<(), SimError> {
        let mut sum = [0.0; 14];
        for _ in 0..self.substeps {
            let time_s = self.truth.time_s;
            let applied = self.truth.step(command.as_slice(), self.dt_plant).map_err(|source| SimError::Dynamics { time_s, source })?;
            for i in 0..14 {
                sum[i] += applied[i];
            }
        }
        self.applied_mean = sum.map(|x| x / self.substeps as f64);
        self.measurement = self.sensors.measure(&self.truth, &self.applied_mean);
        Ok(())
    }
}

/// Run the mission of `cfg` (relative paths from `base_dir`).
pub fn run(cfg: &LaunchConfig, base_dir: &Path, opts: SimOptions) -> Result<SimOutput, SimError> {
    let mut ls = Lockstep::new(cfg, base_dir)?;
    let period = cfg.control_period();
    let cycles = (cfg.mission.duration() / period).round() as usize;
    let scenario = cfg.mission.scenario;
    let mut exact = SensorModel::new(&ls.truth, Default::default(), ls.setup.end_effectors, 0);
    let lambda = V14::from_column_slice(&cfg.control.lambda);
    let mut metrics = Metrics::new(1.0);
    let mut step_us = Vec::with_capacity(if opts.timing { cycles } else { 0 });
    let mut ts = String::new();
    if opts.timeseries_every > 0 {
        csv_header(&mut ts);
    }
    let settle_t = cfg.capture.t_release_s + cfg.capture.reach_s + cfg.capture.settle_s;
    let wall = Instant::now();
    for k in 0..cycles {
        let t0 = opts.timing.then(Instant::now);
        let cmd = ls.control();
        if let Some(t0) = t0 {
            step_us.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        let cyc = ls.controller.last;
        // Truth-side errors at the same instant, for the figures of merit.
        let exact_now = exact.measure(&ls.truth, &ls.applied_mean);
        let (y, yd) = measured_outputs(&exact_now, scenario, ls.controller.arm_outputs());
        let (e, ed) = tracking_errors(&y, &yd, &cyc.desired, scenario);
        let s_true = ed + lambda.component_mul(&e);
        if let Plan::Capture(p) = &ls.controller.plan {
            if cyc.time_s >= p.t_release_s {
                let err = [0, 1].map(|i| (nalgebra::Vector3::from(exact_now.ee_position_m[i]) - p.grasp_point(i, cyc.time_s)).norm());
                metrics.record_ee(err, cyc.time_s >= settle_t);
            }
        }
        ls.advance(&cmd)?;
        metrics.record(&e, &s_true, &V14::from_column_slice(&ls.applied_mean));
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
            let _ = writeln!(ts, ",{:.6e}", ls.truth.energy.total_j());
        }
        if metrics.diverged {
            break;
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();

    // Final end-effector error at the end of the mission.
    let Lockstep { setup, truth, controller: ctl, applied_mean, .. } = ls;
    let exact_end = exact.measure(&truth, &applied_mean);
    if let Plan::Capture(p) = &ctl.plan {
        let err = [0, 1].map(|i| (nalgebra::Vector3::from(exact_end.ee_position_m[i]) - p.grasp_point(i, truth.time_s)).norm());
        metrics.record_ee(err, true);
    }

    let (estimator_error, resets) = match &ctl.estimator {
        Estimator::Rpem { model, .. } => {
            let mut list = Vec::new();
            for (i, inputs) in model.params.prominent.iter().enumerate() {
                for &j in inputs {
                    let st = &model.stats[i];
                    list.push(EstimatorError { output: i + 1, input: j + 1, mean: st.mean, variance: st.variance() });
                }
            }
            (list, model.resets())
        }
        Estimator::Model(_) => (Vec::new(), 0),
    };
    let energy = truth.energy.total_j();
    let rms = metrics.tracking_rms();
    let ee_final = metrics.ee_error_final_m.to_vec();
    let success = !metrics.diverged
        && match scenario {
            Scenario::Capture => ee_final.iter().all(|&e| e <= cfg.capture.success_tolerance_m),
            Scenario::Sine => (0..N).all(|i| rms[i] <= 0.05 * cfg.sine.amplitude[i].abs()),
        };
    let name = |v: &dyn erased::Name| v.name();
    let summary = Summary {
        scenario: name(&cfg.mission.scenario),
        controller: name(&cfg.mission.controller),
        estimator: name(&cfg.mission.estimator),
        base_actuators: name(&cfg.mission.base_actuators),
        duration_s: truth.time_s,
        seed: cfg.mission.seed,
        flight_rate_hz: cfg.flight.rate_hz,
        plant_rate_hz: cfg.plant.rate_hz,
        energy_j: energy,
        energy_per_actuator_j: truth.energy.per_actuator_j.clone(),
        nominal_energy_j: setup.nominal.energy_j,
        cif: energy / setup.nominal.energy_j,
        tracking_rms: rms.iter().copied().collect(),
        tracking_max: metrics.tracking_max.iter().copied().collect(),
        ee_error_final_m: if scenario == Scenario::Capture { ee_final } else { Vec::new() },
        ee_error_max_after_settle_m: if scenario == Scenario::Capture { metrics.ee_error_max_after_settle_m.to_vec() } else { Vec::new() },
        total_variation: metrics.total_variation.iter().copied().collect(),
        sign_changes_u: metrics.sign_changes_u.to_vec(),
        sign_changes_s: metrics.sign_changes_s.to_vec(),
        onoff_switches: truth.switches().to_vec(),
        onoff_amplitude: setup.onoff_amplitude.to_vec(),
        thruster_impulse_ns: truth.energy.thruster_impulse_ns(),
        estimator_error,
        control_step_us: percentiles(step_us),
        real_time_factor: opts.timing.then(|| truth.time_s / wall_s),
        k_fallback_cycles: ctl.k_fallbacks,
        estimator_resets: resets,
        nominal_ik_residual: setup.nominal.max_ik_residual,
        diverged: metrics.diverged,
        success,
        gains: Gains {
            lambda: cfg.control.lambda.clone(),
            eta0: cfg.control.eta0.clone(),
            s_act: cfg.control.s_act.clone(),
            f_bound: cfg.control.f_bound.clone(),
            d_diag: cfg.control.d_diag,
            d_offdiag: cfg.control.d_offdiag,
            erp: name(&cfg.control.erp),
        },
    };
    Ok(SimOutput { summary, timeseries: ts })
}

/// Lower-case names of the mission enums, as the mission file spells them.
mod erased {
    pub trait Name {
        fn name(&self) -> String;
    }
    impl<T: serde::Serialize> Name for T {
        fn name(&self) -> String {
            serde_json::to_value(self).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()
        }
    }
}
