//! The flight side's figures of merit of one mission ([`FlightReport`]),
//! accumulated from the frame the controller stepped on and the outputs
//! the plant reports applied over the cycle: only what the flight sees.

use crate::controller::{Controller, Estimator};
use msgs::config::{LaunchConfig, Scenario};
use msgs::summary::{EstimatorError, FlightReport, Gains, StepTimes};
use msgs::{Bounded, Measurement, EE_MAX};

/// One distance per end-effector (m).
pub(crate) type EeErrors = Bounded<f64, EE_MAX>;
use nalgebra::Vector3;
use reference::metrics::Metrics;
use reference::outputs::{measured_outputs, tracking_errors};
use reference::plan::Plan;
use reference::VecN;

pub(crate) struct MissionRecorder {
    pub metrics: Metrics,
    lambda: VecN,
    scenario: Scenario,
    settle_t: f64,
    pending: Option<(VecN, VecN)>,
    pub step_us: Vec<f64>,
}

/// A frame's end-effector distances to the plan's grasp points (m;
/// capture, after release), one per end-effector.
pub(crate) fn ee_errors(plan: &Plan, m: &Measurement) -> Option<EeErrors> {
    match plan {
        Plan::Capture(p) if m.time_s >= p.t_release_s => {
            let mut err = EeErrors::zeroed(m.ee_position_m.len())?;
            for (i, e) in err.iter_mut().enumerate() {
                *e = (Vector3::from(m.ee_position_m[i]) - p.grasp_point(i, m.time_s)).norm();
            }
            Some(err)
        }
        _ => None,
    }
}

impl MissionRecorder {
    pub fn new(cfg: &LaunchConfig, cycles: usize, timing: bool) -> Self {
        Self {
            metrics: Metrics::new(cfg.control.s_act.len(), cfg.robot.end_effectors.len(), 1.0)
                .with_s_act(&cfg.control.s_act),
            lambda: VecN::from_column_slice(&cfg.control.lambda),
            scenario: cfg.mission.scenario,
            settle_t: cfg.capture.settled_s(),
            pending: None,
            step_us: Vec::with_capacity(if timing { cycles } else { 0 }),
        }
    }

    /// The cycle the controller just ran on `frame` (the frame it stepped on,
    /// or the truth at that instant).
    pub(crate) fn record_cycle(&mut self, ctl: &Controller, frame: &Measurement) {
        let cyc = &ctl.last();
        let (y, yd) = measured_outputs(frame, ctl.layout(), ctl.arm_outputs());
        let (e, ed) = tracking_errors(&y, &yd, &cyc.desired, ctl.layout());
        self.pending = Some((e, ed + self.lambda.component_mul(&e)));
        if let Some(err) = ee_errors(ctl.plan(), frame) {
            self.metrics.record_ee(&err, frame.time_s >= self.settle_t);
        }
    }

    /// The outputs applied over that cycle. Returns false once diverged.
    pub(crate) fn record_applied(&mut self, applied_mean: &[f64]) -> bool {
        if let Some((e, s)) = self.pending.take() {
            self.metrics.record(&e, &s, &VecN::from_column_slice(applied_mean));
        }
        !self.metrics.diverged
    }

    /// The frame after the last cycle.
    pub(crate) fn record_final(&mut self, ctl: &Controller, frame: &Measurement) {
        if let Some(err) = ee_errors(ctl.plan(), frame) {
            self.metrics.record_ee(&err, true);
        }
    }

    /// The flight report (`real_time_factor` from `wall_s` when timed;
    /// `time_s`: mission time of the last frame).
    pub fn finish(mut self, cfg: &LaunchConfig, ctl: &Controller, time_s: f64, wall_s: Option<f64>) -> FlightReport {
        let metrics = self.metrics;
        let scenario = self.scenario;
        let (estimator_error, resets) = match &ctl.estimator() {
            Estimator::Rpem { model, .. } => {
                let mut list = Vec::new();
                for (m, st) in model.stats.iter().enumerate() {
                    for &j in &model.inputs_of[m] {
                        list.push(EstimatorError {
                            output: model.output_of[m] + 1,
                            input: j + 1,
                            mean: st.mean,
                            variance: st.variance(),
                        });
                    }
                }
                (list, model.resets())
            }
            Estimator::Model(..) => (Vec::new(), 0),
        };
        let capture = scenario == Scenario::Capture;
        FlightReport {
            scenario: cfg.mission.scenario.name().into(),
            controller: cfg.mission.controller.name().into(),
            estimator: if ctl.model_based() { "model".into() } else { "rpem".into() },
            base_actuators: cfg.mission.base_actuators.name().into(),
            duration_s: time_s,
            seed: cfg.mission.seed,
            flight_rate_hz: cfg.flight.rate_hz,
            tracking: metrics.tracking(capture),
            total_variation: metrics.total_variation.iter().copied().collect(),
            sign_changes_u: metrics.sign_changes_u.to_vec(),
            sign_changes_s: metrics.sign_changes_s.to_vec(),
            beyond_s_act_fraction: metrics.beyond_s_act_fraction(),
            estimator_error,
            control_step_us: StepTimes::of(&mut self.step_us),
            real_time_factor: wall_s.map(|w| time_s / w),
            k_fallback_cycles: ctl.fallbacks().k_no_positive,
            fallbacks: ctl.fallbacks(),
            estimator_resets: resets,
            diverged: metrics.diverged,
            aborted: None,
            commands: Default::default(),
            gains: Gains {
                lambda: cfg.control.lambda.clone(),
                eta0: cfg.control.eta0.clone(),
                s_act: cfg.control.s_act.clone(),
                f_bound: cfg.control.f_bound.clone(),
                d_diag: cfg.control.d_diag,
                d_offdiag: cfg.control.d_offdiag,
                erp: cfg.control.erp.name().into(),
                uncertainty: cfg.control.uncertainty.name().into(),
                structure: cfg.estimator.rpem.structure.name().into(),
            },
            r#loop: None,
            response_blocks: None,
            realtime_setup: None,
            restarts: Vec::new(),
            cold_start: None,
            checkpoint: None,
        }
    }
}

reference::state_fields!(MissionRecorder { metrics, pending } unsaved { lambda, scenario, settle_t, step_us });
