//! Tracking scored on the truth: the true outputs against the reference
//! the flight flew, and the true end-effectors against the real target's
//! grasp points. Only the plant side can compute this; the flight scores
//! the same figures from its (possibly noisy) sensor frames.
//!
//! The flight's reference is deterministic given the mission file, the
//! flight model the file declares and the first frame the flight was sent,
//! so the plant rebuilds it ([`Plan::new`] with the flight model's forward
//! kinematics) instead of being told it, and re-aims it at release with
//! the same target fit over the frames it sent (`reference::target_fit`; in
//! lockstep exactly the frames the flight stepped on, in realtime a
//! superset, which moves the fit by the noise's share of the extra frames).

use crate::sensors::SensorModel;
use crate::truth::Truth;
use msgs::config::{LaunchConfig, Scenario, Sensors};
use msgs::summary::TruthTracking;
use msgs::Measurement;
use reference::metrics::Metrics;
use reference::output_model::OutputModel;
use reference::outputs::{measured_outputs, tracking_errors};
use reference::plan::{InitialState, Plan};
use reference::VecN;

/// Divergence limit on any true output (m or rad), as on the flight side.
const DIVERGENCE_LIMIT: f64 = 1.0;

pub struct TruthScore {
    settle_t: f64,
    /// The flight's model, for its plan's end-effector kinematics.
    flight_model: OutputModel,
    /// Noise-free readings of the truth; None when the sensors are noise
    /// free already (the frame's measurement is then the truth).
    exact: Option<SensorModel>,
    plan: Option<Plan>,
    /// The flight's target fit, run on the same frames (see
    /// `reference::target_fit`), so the reference is the one the flight flew.
    target: Option<reference::target_fit::TargetTracker>,
    /// Base y axis of the planned capture attitude (inertial, unit).
    /// Base axes at the goal attitude → inertial (the grasp points' frame).
    grasp_frame: nalgebra::Matrix3<f64>,
    metrics: Metrics,
    /// The last frame's tracking error, committed once the flight acted on
    /// it (the flight scores every frame it stepped on, not the last).
    pending: Option<VecN>,
    cfg: LaunchConfig,
}

impl TruthScore {
    pub fn new(cfg: &LaunchConfig, flight_model: OutputModel, truth: &Truth, sensor: &SensorModel) -> Self {
        let noisy = !cfg.plant.sensors.is_noise_free();
        let posed = flight_model.layout.posed_arms().count();
        Self {
            settle_t: cfg.capture.settled_s(),
            flight_model,
            exact: noisy.then(|| SensorModel::new(truth, Sensors::NOISE_FREE, sensor.end_effectors.clone(), 0)),
            plan: None,
            target: reference::target_fit::TargetTracker::for_mission(cfg),
            grasp_frame: nalgebra::Matrix3::identity(),
            metrics: Metrics::new(cfg.control.lambda.len(), cfg.robot.end_effectors.len(), DIVERGENCE_LIMIT)
                .with_attitudes(posed),
            pending: None,
            cfg: cfg.clone(),
        }
    }

    /// Score the truth at the instant of a frame whose readings are `sent`.
    pub fn frame(&mut self, truth: &Truth, sent: &Measurement) {
        let exact;
        let m = match &mut self.exact {
            Some(s) => {
                exact = s.measure(truth, &sent.applied);
                &exact
            }
            None => sent,
        };
        if self.plan.is_none() {
            // The flight plans from the first frame it receives: `sent`.
            let init = InitialState::from_measurement(sent);
            let om = &mut self.flight_model;
            let layout = om.layout.clone();
            let plan = Plan::new(&self.cfg, &layout, &init, |c, e, j| om.ee_poses(c, e, j));
            if let Plan::Capture(p) = &plan {
                self.grasp_frame = dynamics::coords::rot_from_euler_zyx(&p.euler_goal);
            }
            self.plan = Some(plan);
        }
        if let (Some(tr), Some(plan)) = (self.target.as_mut(), self.plan.as_mut()) {
            // The flight re-aims on the frames it is sent: `sent`.
            tr.on_frame(plan, sent);
        }
        let plan = self.plan.as_ref().expect("planned above");
        let t = m.time_s;
        let layout = &self.flight_model.layout;
        let (y, yd) = measured_outputs(m, layout, plan.arm_outputs(t));
        let desired = plan.desired(t);
        let (e, _) = tracking_errors(&y, &yd, &desired, layout);
        self.pending = Some(e);
        if matches!(plan.release_time(), Some(tr) if t >= tr) {
            let mut err = [0.0; msgs::EE_MAX];
            for (i, e) in err.iter_mut().enumerate().take(m.ee_position_m.len()) {
                let p = nalgebra::Vector3::from(m.ee_position_m[i]);
                *e = (p - truth.target.grasp_point(i, t, &self.grasp_frame)).norm();
            }
            self.metrics.record_ee(&err[..m.ee_position_m.len()], t >= self.settle_t);
            let mut att = [0.0; msgs::EE_MAX];
            for (a, (ee, row)) in att.iter_mut().zip(layout.posed_arms()) {
                *a = attitude_error(&m.ee_quat_xyzw[ee], &desired.q.as_slice()[row..row + 3]);
            }
            self.metrics.record_ee_attitude(&att);
        }
    }

    /// The flight acted on the last frame (the plant advances a period).
    pub fn commit(&mut self) {
        if let Some(e) = self.pending.take() {
            self.metrics.record_tracking(&e);
        }
    }

    pub fn report(&self) -> TruthTracking {
        TruthTracking {
            tracking: self.metrics.tracking(self.cfg.mission.scenario == Scenario::Capture),
            diverged: self.metrics.diverged,
        }
    }
}

/// The angle of the rotation from the ZYX Euler angles `want` to the
/// attitude `quat_xyzw` (rad).
fn attitude_error(quat_xyzw: &[f64; 4], want: &[f64]) -> f64 {
    let have = dynamics::coords::rot_from_quat(quat_xyzw);
    let want = dynamics::coords::rot_from_euler_zyx(&nalgebra::Vector3::new(want[0], want[1], want[2]));
    nalgebra::Rotation3::from_matrix_unchecked(want.transpose() * have).angle()
}

/// The true one-step input gain in the direct model's units, at the true
/// state: `B_ij = T (1 + λ_i T / 2) (J H⁻¹ J_Q)_ij` — the coefficient of
/// u_j(t) in s_i(t+1) for an input held over one period T (s = ė + λe).
pub struct TrueGain {
    model: OutputModel,
    factor: VecN,
}

impl TrueGain {
    pub fn new(cfg: &LaunchConfig, truth_model: dynamics::Model) -> Result<Self, reference::RobotError> {
        let t = cfg.control_period();
        Ok(Self {
            model: reference::robot::output_model(cfg, truth_model)?,
            factor: VecN::from_fn(cfg.control.lambda.len(), |i| t * (1.0 + cfg.control.lambda[i] * t / 2.0)),
        })
    }

    /// The gain matrix now, for the arms' current output meaning.
    pub fn at(&mut self, truth: &Truth, arms: reference::ArmOutputs) -> reference::MatN {
        let n = self.model.dof();
        let (mut qp, mut qdp) = (VecN::zeros(n), VecN::zeros(n));
        dynamics::coords::paper_from_state(truth.state.q.as_slice(), truth.state.v.as_slice(), &mut qp, &mut qdp);
        let g = self.model.input_gain(&qp, &qdp, arms);
        reference::MatN::from_fn(n, |i, j| self.factor[i] * g[(i, j)])
    }
}
