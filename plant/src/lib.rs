//! `plant`: the truth side of the SFFR flight stack.
//!
//! Pure algorithm code, no I/O: a floating-base rigid-body tree loaded from
//! URDF ([`Model`], constant) with a per-evaluation workspace ([`Data`]),
//! one rigid-body algorithm a module, the paper's coordinates, RK4, the
//! actuator models, the target and the energy bookkeeping.
//!
//! Conventions (SPEC §2): configuration `q = [p, quat xyzw, θ]`, velocity
//! `v = [v_lin, w, θ̇]` with the base twist in **base axes** at the base
//! origin (= base CoM C0), generalized forces `τ = [f, n, τ_joints]` with
//! the base wrench in base axes about C0. `H v̇ + b = τ`.

pub mod spatial;
pub mod model;
pub mod urdf;
pub mod data;
pub mod kinematics;
pub mod crba;
pub mod rnea;
pub mod aba;
pub mod jacobian;
pub mod centroidal;
pub mod coords;
pub mod integrator;
pub mod actuators;
pub mod energy;
pub mod target;
pub mod truth;
pub mod dyn_eval;
pub mod sensors;
pub mod samples;

pub use aba::{aba, DynamicsError};
pub use actuators::{ActuatorBank, Channel, OnOff, OnOffParams, Servo, ServoParams};
pub use centroidal::{kinetic_energy, momentum, Momentum};
pub use coords::PaperDynamics;
pub use crba::crba;
pub use data::Data;
pub use energy::EnergyMeter;
pub use integrator::{Rk4, State};
pub use jacobian::point_jacobian;
pub use kinematics::{
    body_accelerations, forward_kinematics, forward_kinematics_pose, point_acceleration, point_position, point_velocity,
};
pub use model::{Body, BodyId, BodyPoint, Model};
pub use rnea::{bias, rnea};
pub use sensors::SensorModel;
pub use target::Target;
pub use truth::Truth;
pub use urdf::{ModelError, SFFR14_URDF};

/// Reference home configuration of `sffr14` (rad), SPEC §2.
pub const SFFR14_HOME: [f64; 8] = [0.0, 1.0, -2.0, 0.0, 1.0, -2.0, 0.0, 0.5];

/// End-effector points of `sffr14`: (link, point in link frame [m]).
pub const SFFR14_END_EFFECTORS: [(&str, [f64; 3]); 2] = [("fore_1", [0.75, 0.0, 0.0]), ("fore_2", [0.75, 0.0, 0.0])];
