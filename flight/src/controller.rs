//! The control law (docs/design/reference.md §4.2) on top of either estimator (docs/design/reference.md §4.3): one
//! call per control cycle, no allocation.

use crate::direct_model::{DirectModel, DirectModelParams};
pub use crate::input_solve::{solve_input, InputSolve};
use crate::rpem::{Orders, RpemError};
use crate::sliding::switching_gain;
use dynamics::coords::paper_from_state;
use msgs::config::{ErpVariant, EstimatorKind, GainPrior, LaunchConfig, UncertaintySource};
use msgs::timing::CyclePhase;
use msgs::Measurement;
use reference::linalg::{Cholesky, Lu};
use reference::output_model::{actuators_from_generalized, OutputModel};
use reference::outputs::{measured_outputs, tracking_errors};
use reference::plan::Plan;
use reference::state::{Reader, State, StateError, Writer};
use reference::types::{ArmOutputs, Desired, MatN, VecN, N_BASE};
use reference::Layout;
use runtime::laps::Laps;

/// Where f̂ and B̂ come from.
#[derive(Clone, Debug)]
pub enum Estimator {
    /// RPEM direct model; `release_gain` is the prior input gain for the
    /// end-effector outputs, computed once at start-up; `live` the flight
    /// model when its couplings are re-evaluated every cycle
    /// (`estimator.rpem.prior = "model-live"`).
    Rpem { model: Box<DirectModel>, release_gain: Box<MatN>, live: Option<Box<OutputModel>> },
    /// Explicit model every cycle, with the matrices it fills.
    Model(Box<OutputModel>, Box<ModelScratch>),
}

/// The model-based law's matrices, kept from cycle to cycle (the flight's
/// `Data`): filled and factored in place, so a control period copies no
/// matrix's capacity.
#[derive(Clone, Debug)]
pub struct ModelScratch {
    /// `J_q̂`, `H_p` (dof × dof).
    j: MatN,
    h: MatN,
    h_chol: Cholesky,
    j_lu: Lu,
}

impl ModelScratch {
    fn new(dof: usize) -> Self {
        let id = MatN::identity(dof);
        Self { j: id, h: id, h_chol: Cholesky::identity(dof), j_lu: Lu::new(&id) }
    }
}

/// Everything one cycle computed (telemetry and figures of merit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    pub time_s: f64,
    pub desired: Desired,
    pub y: VecN,
    pub e: VecN,
    pub s: VecN,
    pub eta: VecN,
    pub k: VecN,
    /// Commanded actuator outputs (after saturation).
    pub command: VecN,
    /// RPEM one-step prediction errors of this cycle (zero in model mode).
    pub prediction_error: VecN,
    /// Per output, the identified input gain B̂1 on its dominant input
    /// (`DirectModel::dominant`); zero in `model` mode.
    pub b1_dominant: VecN,
    /// The D_ii the sliding condition used this cycle (Eq. 29).
    pub d_diag: VecN,
    /// The sliding-condition system fell back this cycle.
    pub k_fallback: bool,
}

impl Cycle {
    /// Before the first step: the plan's start, every figure zero.
    fn at_start(desired: Desired) -> Self {
        let zero = desired.q.zeros_like();
        Self {
            time_s: 0.0,
            desired,
            y: zero,
            e: zero,
            s: zero,
            eta: zero,
            k: zero,
            command: zero,
            prediction_error: zero,
            b1_dominant: zero,
            d_diag: zero,
            k_fallback: false,
        }
    }
}

/// Gains and bounds, from the mission file.
#[derive(Clone, Debug)]
pub struct Gains {
    pub erp: ErpVariant,
    pub lambda: VecN,
    pub eta0: VecN,
    pub s_act: VecN,
    pub f_bound: VecN,
    pub d: MatN,
    pub f_sigmas: f64,
    /// Where D and F come from (`control.uncertainty`), with its σ count,
    /// D_ii ceiling and the known couplings' relative error.
    pub uncertainty: UncertaintySource,
    pub d_sigmas: f64,
    pub d_max: f64,
    pub coupling_rel: f64,
    pub regularization: f64,
    /// `(M⁻¹)` of the sliding-condition system `M K = r`, `M = diag(1 − D_ii)
    /// − offdiag(D)`: D is constant, so it is factored once. `None` when M
    /// has no inverse with a non-negative solution map (every cycle falls back).
    pub switching_inverse: Option<MatN>,
}

impl Gains {
    pub fn from_config(cfg: &LaunchConfig) -> Self {
        let c = &cfg.control;
        let mut d = MatN::from_element(c.lambda.len(), c.d_offdiag);
        for i in 0..d.n() {
            d[(i, i)] = c.d_diag;
        }
        Self {
            erp: c.erp,
            lambda: VecN::from_column_slice(&c.lambda),
            eta0: VecN::from_column_slice(&c.eta0),
            s_act: VecN::from_column_slice(&c.s_act),
            f_bound: VecN::from_column_slice(&c.f_bound),
            d,
            f_sigmas: c.f_sigmas,
            uncertainty: c.uncertainty,
            d_sigmas: c.d_sigmas,
            d_max: c.d_max,
            coupling_rel: cfg.estimator.model.mass_error,
            regularization: c.regularization,
            switching_inverse: crate::sliding::switching_inverse(&d),
        }
    }
}

/// Why the controller could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    #[error(transparent)]
    Law(#[from] crate::laws::LawError),
    #[error("estimator: {0}")]
    Rpem(#[from] RpemError),
}

/// The control law on its estimator, one mission: its state is private,
/// changed only by [`Controller::step`] and `Controller::restart_after_gap`.
pub struct Controller {
    /// The mission's outputs (the flight model's resolution of them).
    layout: Layout,
    gains: Gains,
    plan: Plan,
    estimator: Estimator,
    period_s: f64,
    /// Actuator limits (saturation), actuator order.
    limits: VecN,
    last: Cycle,
    /// Sigma-delta shaping of sub-threshold servo commands, if enabled.
    modulator: Option<crate::modulation::DeadZoneModulator>,
    /// Pulse-width pulse-frequency modulation of the base command for
    /// on-off thrusters (`[flight.pwpf]`), if enabled.
    pwpf: Option<crate::modulation::Pwpf>,
    /// The control law (`mission.controller`): η, the robust term, and in
    /// model mode the commanded output acceleration.
    law: Box<dyn crate::laws::ControlLaw>,
    /// Capture with `capture.target_estimate = "fit"`: the target's motion
    /// from the frames before release, the reach re-aimed at release.
    target: Option<reference::target_fit::TargetTracker>,
    arms: ArmOutputs,
    cycles: u64,
    /// The next step follows a gap (SAFE): restart the estimator's
    /// histories and the law's state instead of updating across the gap.
    restart: bool,
    /// Fallbacks of the control step so far, by cause.
    fallbacks: msgs::summary::Fallbacks,
    /// Between the frames and the law (`[flight.navigation]`; off = raw frames).
    navigation: crate::navigation::Navigation,
    /// The input solve's factorization (scratch, refactored every cycle).
    input_solve: InputSolve,
}

/// The estimator the law runs on: `mission.estimator`, except for a
/// model-based law (computed torque), which always runs on the model.
pub fn estimator_kind(cfg: &LaunchConfig) -> EstimatorKind {
    if crate::laws::entry(cfg.mission.controller).model_based {
        EstimatorKind::Model
    } else {
        cfg.mission.estimator
    }
}

/// The model-free prior: each prominent gain kept only as its sign and
/// power of ten, every other entry zero (no known coupling).
pub(crate) fn magnitude_guess(gain: &MatN, prominent: &[Vec<usize>]) -> MatN {
    let mut g = gain.zeros_like();
    for (i, inputs) in prominent.iter().enumerate() {
        for &j in inputs {
            let x = gain[(i, j)];
            if x != 0.0 && x.is_finite() {
                g[(i, j)] = x.signum() * 10f64.powf(x.abs().log10().round());
            }
        }
    }
    g
}

/// Actuator limits in actuator order.
pub fn actuator_limits(cfg: &LaunchConfig) -> VecN {
    VecN::from_fn(crate::laws::outputs(cfg), |i| cfg.actuators.limit(i))
}

/// The RPEM estimator with its prior input gains from the flight model,
/// once: at the initial state, and for the end-effector outputs at the
/// planned release configuration.
fn rpem_estimator(
    cfg: &LaunchConfig,
    mut flight_model: OutputModel,
    plan: &Plan,
    initial: &Measurement,
) -> Result<Estimator, ControllerError> {
    let (qp, qdp) = paper_state(initial);
    let zero = qdp.zeros_like();
    let gain0 = flight_model.input_gain(&qp, &zero, ArmOutputs::Joints);
    let release_gain = match plan {
        Plan::Capture(p) => {
            let tr = p.t_release_s;
            let mut qr = zero;
            let c0 = p.target(tr) + p.rel_goal;
            qr[0..3].copy_from_slice(c0.as_slice());
            qr[3..6].copy_from_slice(p.euler_goal.as_slice());
            qr[N_BASE..].copy_from_slice(&p.home);
            flight_model.input_gain(&qr, &zero, ArmOutputs::EndEffectors)
        }
        Plan::Sine(_) => gain0,
    };
    let r = &cfg.estimator.rpem;
    let prominent = flight_model.layout.prominent_inputs(r);
    let (gain0, release_gain) = match r.prior {
        GainPrior::Model | GainPrior::ModelLive => (gain0, release_gain),
        GainPrior::Magnitude => (magnitude_guess(&gain0, &prominent), magnitude_guess(&release_gain, &prominent)),
    };
    let params = DirectModelParams {
        orders: Orders::from_array(r.orders),
        prominent,
        r1: r.r1,
        r2: r.r2,
        p0: r.p0,
        p_cap: r.p_cap,
        variance_forgetting: r.variance_forgetting,
        period_s: cfg.control_period(),
        structure: r.structure,
        covariance_every: r.covariance_every,
    };
    let live = (r.prior == GainPrior::ModelLive).then(|| Box::new(flight_model));
    Ok(Estimator::Rpem {
        model: Box::new(DirectModel::new(params, &gain0)?),
        release_gain: Box::new(release_gain),
        live,
    })
}

/// Sigma-delta shaping of sub-threshold servo commands
/// (`control.deadzone_modulation`); none on on-off base axes.
fn deadzone_modulator(cfg: &LaunchConfig, n: usize) -> Option<crate::modulation::DeadZoneModulator> {
    cfg.control.deadzone_modulation.then(|| {
        let a = &cfg.actuators;
        let onoff = cfg.mission.base_actuators == msgs::config::BaseActuators::Onoff;
        crate::modulation::DeadZoneModulator::new(VecN::from_fn(n, |i| match i {
            0..=5 if onoff => 0.0,
            0..=2 => a.base_force.threshold,
            3..=5 => a.base_moment.threshold,
            _ => a.joint.threshold,
        }))
    })
}

impl Controller {
    /// Build the controller for `cfg`. `flight_model` is the flight side's
    /// own (mismatched) model; `initial` the first sensor frame.
    pub fn new(
        cfg: &LaunchConfig,
        mut flight_model: OutputModel,
        initial: &Measurement,
    ) -> Result<Self, ControllerError> {
        let law = crate::laws::build(cfg)?;
        let init = reference::plan::InitialState::from_measurement(initial);
        let layout = flight_model.layout.clone();
        let plan = Plan::new(cfg, &layout, &init, |c0, e, j| flight_model.ee_poses(c0, e, j));
        let estimator = match estimator_kind(cfg) {
            EstimatorKind::Model => {
                let scratch = Box::new(ModelScratch::new(flight_model.dof()));
                Estimator::Model(Box::new(flight_model), scratch)
            }
            EstimatorKind::Rpem => rpem_estimator(cfg, flight_model, &plan, initial)?,
        };
        let period_s = cfg.control_period();
        let posed = layout.posed_arms().map(|(ee, _)| ee);
        let navigation = crate::navigation::Navigation::new(cfg.flight.navigation, posed);
        Ok(Self {
            modulator: deadzone_modulator(cfg, layout.dof),
            input_solve: InputSolve::new(layout.dof),
            layout,
            gains: Gains::from_config(cfg),
            last: Cycle::at_start(plan.desired(0.0)),
            plan,
            estimator,
            period_s,
            limits: actuator_limits(cfg),
            pwpf: match cfg.actuators.onoff.rated() {
                Some(rated) if cfg.flight.pwpf.enabled => {
                    Some(crate::modulation::Pwpf::new(&cfg.flight.pwpf, rated, period_s))
                }
                _ => None,
            },
            law,
            target: reference::target_fit::TargetTracker::for_mission(cfg),
            arms: ArmOutputs::Joints,
            cycles: 0,
            fallbacks: Default::default(),
            restart: false,
            navigation,
        })
    }

    /// Control resumes after a gap (SAFE): the next step restarts the
    /// estimator's histories from that frame (its estimate kept) and the
    /// law's internal state, instead of reading the jump across the gap as
    /// one period's response to the zero commands of SAFE.
    pub(crate) fn restart_after_gap(&mut self) {
        self.restart = true;
        self.navigation.reset();
        if let Some(p) = &mut self.pwpf {
            p.reset();
        }
    }

    /// One control cycle on the newest sensor frame; returns the actuator
    /// command (actuator order, saturated).
    pub fn step(&mut self, m: &Measurement) -> VecN {
        self.step_timed(m, &mut Laps::off())
    }

    /// [`step`](Self::step), each phase lapped on `laps` (navigation,
    /// outputs, estimator, law, input solve, shape).
    pub fn step_timed(&mut self, m: &Measurement, laps: &mut Laps) -> VecN {
        let filtered;
        let m = if self.navigation.enabled() {
            filtered = self.navigation.filter(m);
            &filtered
        } else {
            m
        };
        laps.lap(CyclePhase::Navigation);
        let x = self.sliding(m);
        laps.lap(CyclePhase::Outputs);
        // This cycle's plan, outputs and sliding distance, written in place.
        let now = &self.last;
        let mut cx = LawContext {
            gains: &self.gains,
            layout: &self.layout,
            period_s: self.period_s,
            law: &mut *self.law,
            fallbacks: &mut self.fallbacks,
            input_solve: &mut self.input_solve,
            laps,
        };
        let out = match &mut self.estimator {
            Estimator::Rpem { model, release_gain, live } => {
                rpem_command(&mut cx, model, release_gain, live.as_deref_mut(), m, now, &x)
            }
            Estimator::Model(om, scratch) => model_command(&mut cx, om, scratch, m, now, &x),
        };
        let command = self.shape(&out.command);
        if out.fallback {
            self.fallbacks.k_no_positive += 1;
        }
        self.cycles += 1;
        let last = &mut self.last;
        (last.k, last.command, last.k_fallback) = (out.k, command, out.fallback);
        (last.prediction_error, last.b1_dominant, last.d_diag) = (out.prediction_error, out.b1_dominant, out.d_diag);
        laps.lap(CyclePhase::Shape);
        command
    }

    /// The plan, the outputs and the sliding distance at the frame's time
    /// (the target re-aimed first), written into this cycle's record
    /// (`self.last`: time, desired, y, e, s, η); the law's state reset
    /// where the outputs switch meaning or control resumes after a gap.
    fn sliding(&mut self, m: &Measurement) -> SlidingState {
        let t = m.time_s;
        if let Some(tr) = self.target.as_mut() {
            tr.on_frame(&mut self.plan, m);
        }
        let (g, now) = (&self.gains, &mut self.last);
        now.time_s = t;
        now.desired = self.plan.desired(t);
        let arms = self.plan.arm_outputs(t);
        let switched = arms != self.arms;
        self.arms = arms;
        let (y, yd) = measured_outputs(m, &self.layout, arms);
        let (e, ed) = tracking_errors(&y, &yd, &now.desired, &self.layout);
        now.s = ed + g.lambda.component_mul(&e);
        let law = &mut self.law;
        now.eta = VecN::from_fn(now.s.len(), |i| law.eta(g, i, now.s[i]));
        (now.y, now.e) = (y, e);
        let restart = std::mem::take(&mut self.restart);
        if switched || restart {
            law.reset();
        }
        SlidingState { arms, switched, restart, first: self.cycles == 0, ed }
    }

    /// Saturation at the actuator limits (a non-finite entry is zero), then
    /// the modulators.
    fn shape(&mut self, command: &VecN) -> VecN {
        if !command.iter().all(|x| x.is_finite()) {
            self.fallbacks.u_non_finite += 1;
        }
        let command = VecN::from_fn(command.len(), |i| {
            let x = command[i];
            if x.is_finite() {
                x.clamp(-self.limits[i], self.limits[i])
            } else {
                0.0
            }
        });
        let command = match &mut self.modulator {
            Some(m) => m.shape(&command),
            None => command,
        };
        match &mut self.pwpf {
            Some(p) => p.shape(&command),
            None => command,
        }
    }

    /// Everything the last cycle computed.
    pub fn last(&self) -> &Cycle {
        &self.last
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The estimator's state, for fault injection in tests (a forced NaN,
    /// a covariance blow-up); a mission never changes it from outside.
    pub fn estimator_mut(&mut self) -> &mut Estimator {
        &mut self.estimator
    }

    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// Fallbacks of the control step so far, by cause.
    pub fn fallbacks(&self) -> msgs::summary::Fallbacks {
        self.fallbacks
    }

    /// Runs on the flight model (no identified model).
    pub(crate) fn model_based(&self) -> bool {
        matches!(self.estimator, Estimator::Model(..))
    }

    pub fn arm_outputs(&self) -> ArmOutputs {
        self.arms
    }

    /// The mission's outputs, as the flight model resolves them.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
}

/// What a cycle knows before the estimator and the law act, beside what
/// it wrote into its record (the plan, y, e, s and η).
struct SlidingState {
    arms: ArmOutputs,
    /// The arms' outputs changed meaning this cycle (release).
    switched: bool,
    /// First cycle after a gap (SAFE).
    restart: bool,
    /// The mission's first cycle.
    first: bool,
    /// ė.
    ed: VecN,
}

/// What the law of either estimator decided, before saturation.
struct LawOutput {
    command: VecN,
    k: VecN,
    fallback: bool,
    prediction_error: VecN,
    b1_dominant: VecN,
    d_diag: VecN,
}

/// What both estimator branches work with: the settings they read, the
/// law they call and the fallback counts they keep.
struct LawContext<'a> {
    gains: &'a Gains,
    layout: &'a Layout,
    period_s: f64,
    law: &'a mut dyn crate::laws::ControlLaw,
    fallbacks: &'a mut msgs::summary::Fallbacks,
    input_solve: &'a mut InputSolve,
    laps: &'a mut Laps,
}

/// RPEM + the law (docs/design/reference.md §4.3): the direct model updated on
/// this cycle's s and the inputs applied, its one-step prediction
/// `s(t+1) = ŝ0 + B̂1 u`, the switching gain of Eq. (29) and the reaching
/// step solved for u(t).
fn rpem_command(
    cx: &mut LawContext,
    model: &mut DirectModel,
    release_gain: &MatN,
    live: Option<&mut OutputModel>,
    m: &Measurement,
    now: &Cycle,
    x: &SlidingState,
) -> LawOutput {
    let (g, s, t_c) = (cx.gains, &now.s, cx.period_s);
    let mut prediction_error = s.zeros_like();
    let u_prev = VecN::from_column_slice(&m.applied);
    if x.switched {
        model.reprior(&cx.layout.arm_rows, release_gain, s, &u_prev);
    }
    if x.restart {
        model.restart(s, &u_prev);
    } else if !x.first {
        prediction_error = model.update(s, &u_prev, !x.switched);
    }
    if let Some(om) = live {
        let (qp, qdp) = paper_state(m);
        model.set_couplings(&om.input_gain(&qp, &qdp, x.arms));
    }
    let s0 = model.predict(s);
    let b1 = model.b1();
    cx.laps.lap(CyclePhase::Estimator);
    // Equivalent output acceleration the plant needs: ν ≈ (s − ŝ0)/T.
    let nu = (s - s0) / t_c;
    // The fixed D unless this cycle estimated one.
    let mut d_diag = g.d.diagonal();
    let gain = match g.uncertainty {
        UncertaintySource::Fixed => {
            let f = VecN::from_fn(s.len(), |i| g.f_bound[i].max(g.f_sigmas * model.innovation_var[i].sqrt() / t_c));
            switching_gain(g.switching_inverse.as_ref(), &f, &g.d, &nu, &now.eta)
        }
        UncertaintySource::Estimated => {
            // Eq. (29) with this cycle's bounds: F from the innovation less
            // its sensor-noise part, D from the gains' covariance mapped
            // through B̂1⁻¹.
            let f = VecN::from_fn(s.len(), |i| g.f_bound[i].max(g.d_sigmas * model.model_error_var(i).sqrt() / t_c));
            let mut delta = b1.zeros_like();
            model.gain_bounds(b1, g.d_sigmas, g.coupling_rel, &mut delta);
            match crate::sliding::relative_uncertainty(&delta, b1, g.d_max) {
                Some(d) => {
                    d_diag = d.diagonal();
                    switching_gain(crate::sliding::switching_inverse(&d).as_ref(), &f, &d, &nu, &now.eta)
                }
                None => {
                    cx.fallbacks.d_unavailable += 1;
                    switching_gain(g.switching_inverse.as_ref(), &f, &g.d, &nu, &now.eta)
                }
            }
        }
    };
    // Reaching step of the sliding condition, solved for u(t).
    let target = s - cx.law.robust_term(s, &gain.k, t_c) * t_c;
    let rhs = target - s0;
    cx.laps.lap(CyclePhase::Law);
    let command = cx.input_solve.solve(b1, &rhs, g.regularization);
    cx.laps.lap(CyclePhase::InputSolve);
    LawOutput {
        command,
        k: gain.k,
        fallback: gain.fallback,
        prediction_error,
        b1_dominant: VecN::from_fn(s.len(), |i| b1[(i, model.dominant[i])]),
        d_diag,
    }
}

/// The explicit flight model + the law: f̂ and B̂ from J_q̂, H and C of
/// Eq. (8), the law's output acceleration mapped back through them.
fn model_command(
    cx: &mut LawContext,
    om: &mut OutputModel,
    sc: &mut ModelScratch,
    m: &Measurement,
    now: &Cycle,
    x: &SlidingState,
) -> LawOutput {
    let g = cx.gains;
    let (qp, qdp) = paper_state(m);
    om.jacobian_into(&qp, x.arms, &mut sc.j);
    let jdq = om.rate_term(&qp, &qdp, x.arms);
    let c = om.paper_dynamics_into(&qp, &qdp, &mut sc.h);
    let h_pd = sc.h_chol.refactor(&sc.h);
    sc.j_lu.refactor(&sc.j);
    if !h_pd {
        cx.fallbacks.h_not_pd += 1;
    }
    cx.laps.lap(CyclePhase::Estimator);
    let (j, h) = (&sc.j, &sc.h);
    // f̂: output acceleration with zero input.
    let qdd_free = if h_pd { -sc.h_chol.solve(&c) } else { c.zeros_like() };
    let f_hat = jdq + j * qdd_free;
    let nu = now.desired.qdd - g.lambda.component_mul(&x.ed) - f_hat;
    let gain = switching_gain(g.switching_inverse.as_ref(), &g.f_bound, &g.d, &nu, &now.eta);
    let w = cx.law.robust_term(&now.s, &gain.k, cx.period_s);
    let a_cmd = cx.law.output_acceleration(g, &now.desired, &now.e, &x.ed, &w);
    cx.laps.lap(CyclePhase::Law);
    let qdd = sc.j_lu.solve(&(a_cmd - jdq)).unwrap_or_else(|| {
        cx.fallbacks.j_singular += 1;
        c.zeros_like()
    });
    let q_gen = h * qdd + c;
    let command = actuators_from_generalized(&qp, &q_gen);
    cx.laps.lap(CyclePhase::InputSolve);
    LawOutput {
        command,
        k: gain.k,
        fallback: gain.fallback,
        prediction_error: c.zeros_like(),
        b1_dominant: c.zeros_like(),
        d_diag: g.d.diagonal(),
    }
}

/// The paper's `(q_p, q̇_p)` (Eq. 7) from a sensor frame, through the
/// plant's convention `(q, v)` (docs/design/robot.md, "Conventions").
fn paper_state(m: &Measurement) -> (VecN, VecN) {
    let joints = m.joint_angle_rad.len();
    let mut q = [0.0; msgs::N_MAX + 1];
    q[0..3].copy_from_slice(&m.base_position_m);
    q[3..7].copy_from_slice(&m.base_quat_xyzw);
    q[N_BASE + 1..N_BASE + 1 + joints].copy_from_slice(&m.joint_angle_rad);
    let mut v = VecN::zeros(N_BASE + joints);
    v[0..6].copy_from_slice(&m.base_twist);
    v[N_BASE..].copy_from_slice(&m.joint_rate_radps);
    let (mut qp, mut qdp) = (v.zeros_like(), v.zeros_like());
    paper_from_state(&q[..N_BASE + 1 + joints], &v, &mut qp, &mut qdp);
    (qp, qdp)
}

reference::state_fields!(Cycle {
    time_s,
    desired,
    y,
    e,
    s,
    eta,
    k,
    command,
    prediction_error,
    b1_dominant,
    d_diag,
    k_fallback,
});

/// What changes in a mission: the identified model (the flight model and
/// the priors come from the mission file), the law's, the modulators' and
/// the navigation filter's state, the target fit. The plan is the cold
/// one re-aimed as the fit had re-aimed it.
impl State for Controller {
    fn save(&self, w: &mut Writer) {
        if let Estimator::Rpem { model, .. } = &self.estimator {
            model.save(w);
        }
        self.last.save(w);
        self.modulator.save(w);
        self.pwpf.save(w);
        self.law.save(w);
        self.target.save(w);
        self.arms.save(w);
        self.cycles.save(w);
        self.restart.save(w);
        self.fallbacks.save(w);
        self.navigation.save(w);
    }

    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        if let Estimator::Rpem { model, .. } = &mut self.estimator {
            model.load(r)?;
        }
        self.last.load(r)?;
        self.modulator.load(r)?;
        self.pwpf.load(r)?;
        self.law.load(r)?;
        self.target.load(r)?;
        self.arms.load(r)?;
        self.cycles.load(r)?;
        self.restart.load(r)?;
        self.fallbacks.load(r)?;
        self.navigation.load(r)?;
        if let Some(t) = &self.target {
            t.reapply(&mut self.plan);
        }
        Ok(())
    }
}
