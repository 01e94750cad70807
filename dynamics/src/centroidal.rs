//! Whole-system quantities: centre of mass, momenta, kinetic energy.

use crate::data::Data;
use crate::model::Model;
use crate::spatial::{ang, lin};
use nalgebra::Vector3;

/// System centre of mass and momenta, inertial axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Momentum {
    /// System CoM in the inertial frame (m).
    pub com: Vector3<f64>,
    /// Total linear momentum (kg·m/s).
    pub linear: Vector3<f64>,
    /// Total angular momentum about the system CoM (kg·m²/s).
    pub angular_com: Vector3<f64>,
}

/// After [`crate::kinematics::forward_kinematics`].
pub fn momentum(model: &Model, data: &Data) -> Momentum {
    let mut mc = Vector3::zeros();
    let mut linear = Vector3::zeros();
    let mut angular_o = Vector3::zeros(); // about the inertial origin
    for (b, body) in model.bodies.iter().enumerate() {
        let x = &data.x_world[b];
        let v = &data.v[b];
        let i = &body.inertia;
        let c_w = x.act_point(&i.com);
        let vc_w = x.rot * (lin(v) + ang(v).cross(&i.com));
        let p = i.mass * vc_w;
        mc += i.mass * c_w;
        linear += p;
        angular_o += x.rot * (i.inertia_com * ang(v)) + c_w.cross(&p);
    }
    let com = mc / model.total_mass;
    Momentum { com, linear, angular_com: angular_o - com.cross(&linear) }
}

/// Kinetic energy `½ vᵀ H v` (J), after [`crate::kinematics::forward_kinematics`].
pub fn kinetic_energy(model: &Model, data: &Data) -> f64 {
    model.bodies.iter().enumerate().map(|(b, body)| 0.5 * data.v[b].dot(&body.inertia.momentum(&data.v[b]))).sum()
}
