//! Figures of merit of one mission, accumulated the same way in one process
//! (`sffr sim`) and across processes (`sffr flight run`): from the frame the
//! controller stepped on, the outputs applied over the cycle, and the
//! plant's totals.

use crate::summary::{EstimatorError, Gains, Percentiles, Summary};
use flight::controller::{Controller, Estimator};
use flight::metrics::Metrics;
use flight::outputs::{measured_outputs, tracking_errors};
use flight::plan::Plan;
use flight::{V14, N};
use msgs::config::{LaunchConfig, Scenario};
use msgs::Measurement;
use nalgebra::Vector3;

/// The plant's bookkeeping at the end of the mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantTotals {
    pub time_s: f64,
    pub energy_per_actuator_j: [f64; 14],
    pub thruster_impulse_ns: f64,
    pub switches: [u64; 6],
}

pub struct MissionRecorder {
    pub metrics: Metrics,
    lambda: V14,
    scenario: Scenario,
    settle_t: f64,
    pending: Option<(V14, V14)>,
    pub step_us: Vec<f64>,
}

/// A frame's end-effector distances to the plan's grasp points (capture, after release).
pub fn ee_errors(plan: &Plan, m: &Measurement) -> Option<[f64; 2]> {
    match plan {
        Plan::Capture(p) if m.time_s >= p.t_release_s => {
            Some([0, 1].map(|i| (Vector3::from(m.ee_position_m[i]) - p.grasp_point(i, m.time_s)).norm()))
        }
        _ => None,
    }
}

impl MissionRecorder {
    pub fn new(cfg: &LaunchConfig, cycles: usize, timing: bool) -> Self {
        Self {
            metrics: Metrics::new(1.0),
            lambda: V14::from_column_slice(&cfg.control.lambda),
            scenario: cfg.mission.scenario,
            settle_t: cfg.capture.t_release_s + cfg.capture.reach_s + cfg.capture.settle_s,
            pending: None,
            step_us: Vec::with_capacity(if timing { cycles } else { 0 }),
        }
    }

    /// The cycle the controller just ran on `frame` (the frame it stepped on,
    /// or the truth at that instant).
    pub fn record_cycle(&mut self, ctl: &Controller, frame: &Measurement) {
        let cyc = &ctl.last;
        let (y, yd) = measured_outputs(frame, self.scenario, ctl.arm_outputs());
        let (e, ed) = tracking_errors(&y, &yd, &cyc.desired, self.scenario);
        self.pending = Some((e, ed + self.lambda.component_mul(&e)));
        if let Some(err) = ee_errors(&ctl.plan, frame) {
            self.metrics.record_ee(err, frame.time_s >= self.settle_t);
        }
    }

    /// The outputs applied over that cycle. Returns false once diverged.
    pub fn record_applied(&mut self, applied_mean: &[f64; 14]) -> bool {
        if let Some((e, s)) = self.pending.take() {
            self.metrics.record(&e, &s, &V14::from_column_slice(applied_mean));
        }
        !self.metrics.diverged
    }

    /// The frame after the last cycle.
    pub fn record_final(&mut self, ctl: &Controller, frame: &Measurement) {
        if let Some(err) = ee_errors(&ctl.plan, frame) {
            self.metrics.record_ee(err, true);
        }
    }

    fn percentiles(mut v: Vec<f64>) -> Option<Percentiles> {
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        Some(Percentiles { p50: at(0.5), p99: at(0.99), max: v[v.len() - 1] })
    }

    /// The summary (`real_time_factor` from `wall_s` when timed).
    pub fn finish(
        self,
        cfg: &LaunchConfig,
        ctl: &Controller,
        nominal_energy_j: f64,
        nominal_ik_residual: f64,
        onoff_amplitude: [f64; 6],
        totals: &PlantTotals,
        wall_s: Option<f64>,
    ) -> Summary {
        let metrics = self.metrics;
        let scenario = self.scenario;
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
        let energy: f64 = totals.energy_per_actuator_j.iter().sum();
        let rms = metrics.tracking_rms();
        let ee_final = metrics.ee_error_final_m.to_vec();
        let success = !metrics.diverged
            && match scenario {
                Scenario::Capture => ee_final.iter().all(|&e| e <= cfg.capture.success_tolerance_m),
                Scenario::Sine => (0..N).all(|i| rms[i] <= 0.05 * cfg.sine.amplitude[i].abs()),
            };
        let name = |v: &dyn erased::Name| v.name();
        Summary {
            scenario: name(&cfg.mission.scenario),
            controller: name(&cfg.mission.controller),
            // ctc-pd always runs on the flight model.
            estimator: if cfg.mission.controller == msgs::config::ControllerKind::CtcPd { "model".into() } else { name(&cfg.mission.estimator) },
            base_actuators: name(&cfg.mission.base_actuators),
            duration_s: totals.time_s,
            seed: cfg.mission.seed,
            flight_rate_hz: cfg.flight.rate_hz,
            plant_rate_hz: cfg.plant.rate_hz,
            energy_j: energy,
            energy_per_actuator_j: totals.energy_per_actuator_j.to_vec(),
            nominal_energy_j,
            cif: energy / nominal_energy_j,
            tracking_rms: rms.iter().copied().collect(),
            tracking_max: metrics.tracking_max.iter().copied().collect(),
            ee_error_final_m: if scenario == Scenario::Capture { ee_final } else { Vec::new() },
            ee_error_max_after_settle_m: if scenario == Scenario::Capture { metrics.ee_error_max_after_settle_m.to_vec() } else { Vec::new() },
            total_variation: metrics.total_variation.iter().copied().collect(),
            sign_changes_u: metrics.sign_changes_u.to_vec(),
            sign_changes_s: metrics.sign_changes_s.to_vec(),
            onoff_switches: totals.switches.to_vec(),
            onoff_amplitude: onoff_amplitude.to_vec(),
            thruster_impulse_ns: totals.thruster_impulse_ns,
            estimator_error,
            control_step_us: Self::percentiles(self.step_us),
            real_time_factor: wall_s.map(|w| totals.time_s / w),
            k_fallback_cycles: ctl.k_fallbacks,
            estimator_resets: resets,
            nominal_ik_residual,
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
            r#loop: None,
        }
    }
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
