//! From a mission file to the truth of a run: the true robot, the initial
//! state, actuators, target, and the nominal motion's energy (CIF's
//! denominator). Only the plant side builds this.

use crate::actuators::{ActuatorBank, OnOffParams};
use crate::thrusters::{least_thrust_n, Cluster};
use dynamics::{BodyPoint, Model, State};
use msgs::config::{BaseActuators, LaunchConfig};
use nalgebra::Vector3;
pub use reference::RobotError as SetupError;
use reference::{Nominal, OutputModel, PlannedMission};
use std::path::Path;

/// The truth of a run, built once.
pub struct Setup {
    pub truth_model: Model,
    pub end_effectors: Vec<BodyPoint>,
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
    /// The true robot and the mission's outputs, as headers name them.
    pub robot: msgs::messages::RobotId,
}

impl Setup {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SetupError> {
        let PlannedMission { model: truth_model, end_effectors, initial, nominal, robot, .. } =
            PlannedMission::new(cfg, base_dir)?;
        let c0 = Vector3::new(initial.q[0], initial.q[1], initial.q[2]);
        let target = crate::Target::from_config(&cfg.target, c0);

        let a = &cfg.actuators;
        let joints = truth_model.n_joints();
        let mut onoff_amplitude = [0.0; 6];
        let mut nominal_impulse_ns = nominal.impulse_ns();
        let actuators = match cfg.mission.base_actuators {
            BaseActuators::Servo => ActuatorBank::servo(a.base_force, a.base_moment, a.joint, joints),
            BaseActuators::Onoff if a.onoff.cluster.is_on() => {
                let (o, c) = (&a.onoff, &a.onoff.cluster);
                let cluster = Cluster::new(c.arm_m, o.valve(c.thrust_n));
                onoff_amplitude = cluster.axis_capacity();
                // Mean least thrust × duration, as `Nominal::impulse_ns`.
                let least: f64 = nominal.base_wrench.iter().map(|w| least_thrust_n(w, c.arm_m)).sum();
                nominal_impulse_ns = least / nominal.base_wrench.len().max(1) as f64 * nominal.duration_s;
                ActuatorBank::cluster_base(cluster, a.joint, joints)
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
                ActuatorBank::onoff_base(params, a.joint, joints)
            }
        };
        let flight_model = reference::robot::flight_model(cfg, base_dir)?;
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
            robot,
        })
    }
}
