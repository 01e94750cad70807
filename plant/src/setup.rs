//! From a mission file to the truth of a run: the true robot, the initial
//! state, actuators, target, and the nominal motion's energy (CIF's
//! denominator). Only the plant side builds this.

use crate::actuators::{ActuatorBank, OnOffParams};
use crate::thrusters::{least_thrust_n, Cluster};
use dynamics::coords::state_from_paper;
use dynamics::{BodyPoint, Model, State};
pub use flight::flight_model::RobotError as SetupError;
use flight::flight_model::{end_effectors, robot_from_config};
use flight::nominal::{nominal, Nominal};
use flight::output_model::OutputModel;
use flight::plan::{InitialState, Plan};
use msgs::config::{BaseActuators, LaunchConfig, Scenario};
use nalgebra::Vector3;
use std::path::Path;

/// The truth of a run, built once.
pub struct Setup {
    pub truth_model: Model,
    pub end_effectors: [BodyPoint; 2],
    pub initial: State,
    pub nominal: Nominal,
    pub actuators: ActuatorBank,
    /// On-off amplitudes per base axis (zero for servo bases; with a
    /// thruster cluster, the most it makes per axis).
    pub onoff_amplitude: [f64; 6],
    /// The fuel figure along the plan (N·s): Σ over base force axes of
    /// ∫|F| dt, or with a cluster the least thrust that flies the plan's
    /// wrench, integrated ([`crate::thrusters::least_thrust_n`]).
    pub nominal_impulse_ns: f64,
    pub target: crate::Target,
    /// The flight's own model as the mission declares it (description +
    /// mass error): what the truth side needs to rebuild the flight's
    /// reference when it scores tracking ([`crate::score`]).
    pub flight_model: OutputModel,
}

/// Initial plant state: `capture` starts at rest, level, at the origin,
/// joints at home; `sine` starts on its trajectory (position and rate).
pub fn initial_state(cfg: &LaunchConfig, model: &Model) -> State {
    let mut s = State::at_rest(model, &cfg.robot.home_rad);
    if cfg.mission.scenario == Scenario::Sine {
        let plan = Plan::new(cfg, &at_rest_initial(), |_, _, _| [Vector3::zeros(); 2]);
        let d = plan.desired(0.0);
        let (qp, qdp): ([f64; 14], [f64; 14]) = (d.q.into(), d.qd.into());
        state_from_paper(&qp, &qdp, s.q.as_mut_slice(), s.v.as_mut_slice());
    }
    s
}

fn at_rest_initial() -> InitialState {
    InitialState {
        base_position_m: Vector3::zeros(),
        base_quat_xyzw: [0.0, 0.0, 0.0, 1.0],
        target_rel_m: Vector3::zeros(),
        target_velocity_mps: Vector3::zeros(),
    }
}

impl Setup {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SetupError> {
        let truth_model = robot_from_config(cfg, base_dir)?;
        let end_effectors = end_effectors(cfg, &truth_model)?;
        let initial = initial_state(cfg, &truth_model);
        let c0 = Vector3::new(initial.q[0], initial.q[1], initial.q[2]);
        let target = crate::Target::from_config(&cfg.target, c0);

        // The nominal inputs need the plan as the flight side will make it
        // (from exact initial readings) and the true model.
        let init = InitialState {
            base_position_m: c0,
            base_quat_xyzw: [initial.q[3], initial.q[4], initial.q[5], initial.q[6]],
            target_rel_m: target.position_m - c0,
            target_velocity_mps: target.velocity_mps,
        };
        let mut om = OutputModel::new(truth_model.clone(), end_effectors);
        let plan = Plan::new(cfg, &init, |c, e, j| om.ee_positions(c, e, j));
        let mut qp0 = [0.0; 14];
        let mut qdp0 = [0.0; 14];
        dynamics::coords::paper_from_state(initial.q.as_slice(), initial.v.as_slice(), &mut qp0, &mut qdp0);
        let nominal = nominal(&mut om, &plan, cfg.mission.scenario, qp0, cfg.mission.duration(), cfg.control_period());

        let a = &cfg.actuators;
        let mut onoff_amplitude = [0.0; 6];
        let mut nominal_impulse_ns = nominal.impulse_ns();
        let actuators = match cfg.mission.base_actuators {
            BaseActuators::Servo => ActuatorBank::servo(a.base_force, a.base_moment, a.joint, 8),
            BaseActuators::Onoff if a.onoff.cluster.is_on() => {
                let (o, c) = (&a.onoff, &a.onoff.cluster);
                let cluster = Cluster::new(c.arm_m, o.valve(c.thrust_n));
                onoff_amplitude = cluster.axis_capacity();
                // Mean least thrust × duration, as `Nominal::impulse_ns`.
                let least: f64 = nominal.base_wrench.iter().map(|w| least_thrust_n(w, c.arm_m)).sum();
                nominal_impulse_ns = least / nominal.base_wrench.len().max(1) as f64 * nominal.duration_s;
                ActuatorBank::cluster_base(cluster, a.joint, 8)
            }
            BaseActuators::Onoff => {
                let o = &a.onoff;
                let params: [OnOffParams; 6] = std::array::from_fn(|k| {
                    let amp = match o.rated() {
                        Some(rated) => rated[k],
                        None => (o.amplitude_scale * nominal.mean_abs_u[k]).max(o.amplitude_min),
                    };
                    onoff_amplitude[k] = amp;
                    o.valve(amp)
                });
                ActuatorBank::onoff_base(params, a.joint, 8)
            }
        };
        let flight_model = flight::flight_model::load(cfg, base_dir)?;
        Ok(Self {
            truth_model,
            end_effectors,
            initial,
            nominal,
            actuators,
            onoff_amplitude,
            nominal_impulse_ns,
            target,
            flight_model,
        })
    }
}
