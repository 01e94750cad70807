//! `dynamics`: floating-base rigid-body dynamics of the SFFR robot, shared
//! by the truth simulator (`plant`) and the flight algorithms (`flight`).
//!
//! Pure algorithm code, no I/O: a rigid-body tree loaded from URDF
//! ([`Model`], constant) with a per-evaluation workspace ([`Data`]), one
//! rigid-body algorithm a module (Featherstone, *Rigid Body Dynamics
//! Algorithms*, 2008; each module names its table), the paper's
//! coordinates and RK4.
//!
//! Conventions: configuration `q = [p, quat xyzw, θ]` (15), velocity
//! `v = [v_lin, w, θ̇]` (14) with the base twist in **base axes** at the
//! base origin (= base CoM C0), generalized forces `τ = [f, n, τ_joints]`
//! with the base wrench in base axes about C0. `H(q) v̇ + b(q, v) = τ`.
//!
//! * [`spatial`]: 6D motion/force vectors, Plücker transforms, spatial inertia.
//! * [`model`], [`urdf`]: the constant tree (bodies, joints, inertias) and its URDF loader.
//! * [`data`]: the per-evaluation workspace (no allocation in the hot path).
//! * [`kinematics`]: poses, body velocities/accelerations, point kinematics.
//! * [`crba`](mod@crba): joint-space inertia H (Featherstone Table 6.2).
//! * [`rnea`](mod@rnea): inverse dynamics and the bias b (Table 5.1).
//! * [`aba`](mod@aba): forward dynamics (Table 7.1).
//! * [`jacobian`]: point Jacobians.
//! * [`centroidal`]: CoM, momenta, kinetic energy.
//! * [`coords`]: the paper's coordinates (R_C0, roll-pitch-yaw, θ) and H_p, C_p.
//! * [`integrator`]: RK4 on the configuration manifold.
//! * [`dyn_eval`]: JSON evaluation of all of the above (`plant dyn-eval`).

// Safe code only, but for the one call of a function compiled for FMA
// behind the CPU's own check (`coords::product_into`).
#![deny(unsafe_code)]

pub mod aba;
pub mod centroidal;
pub mod coords;
pub mod crba;
pub mod data;
pub mod dyn_eval;
pub mod integrator;
pub mod jacobian;
pub mod kinematics;
pub mod model;
pub mod rnea;
pub mod samples;
pub mod spatial;
pub mod urdf;

pub use aba::{aba, DynamicsError};
pub use centroidal::{kinetic_energy, momentum, Momentum};
pub use coords::PaperDynamics;
pub use crba::crba;
pub use data::Data;
pub use integrator::{Rk4, State};
pub use jacobian::point_jacobian;
pub use kinematics::{
    body_accelerations, body_velocities, forward_kinematics, forward_kinematics_pose, point_acceleration,
    point_position, point_velocity,
};
pub use model::{Body, BodyId, BodyPoint, Model};
pub use rnea::{bias, rnea};
pub use urdf::{ModelError, SFFR14_URDF};

/// Reference home configuration of `sffr14` (rad).
pub const SFFR14_HOME: [f64; 8] = [0.0, 1.0, -2.0, 0.0, 1.0, -2.0, 0.0, 0.5];

/// End-effector points of `sffr14`: (link, point in link frame, m).
pub const SFFR14_END_EFFECTORS: [(&str, [f64; 3]); 2] = [("fore_1", [0.75, 0.0, 0.0]), ("fore_2", [0.75, 0.0, 0.0])];
