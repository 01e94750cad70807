//! Composite-rigid-body algorithm: the joint-space mass matrix `H(q)`.

use crate::data::Data;
use crate::kinematics::forward_kinematics_pose;
use crate::model::Model;
use crate::spatial::ang;
use nalgebra::DMatrix;

/// Mass matrix in the twist coordinates of docs/design/reference.md §2 (kinetic energy
/// `½ vᵀ H v`). Writes the full symmetric `data.h` and returns it.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    forward_kinematics_pose(model, data, q);
    let nb = model.bodies.len();
    for b in 0..nb {
        data.inertia[b] = model.bodies[b].inertia6;
    }
    for b in (1..nb).rev() {
        let p = model.bodies[b].parent.unwrap_or(0);
        let ic = data.x_parent[b].inertia_to_parent(&data.inertia[b]);
        data.inertia[p] += ic;
    }
    data.h.view_mut((0, 0), (6, 6)).copy_from(&data.inertia[0]);
    for b in 1..nb {
        let i = Model::v_index(b);
        // F = I^c S: the force needed to accelerate the subtree about joint b.
        let mut f = data.inertia[b].fixed_view::<6, 3>(0, 3) * model.bodies[b].axis;
        data.h[(i, i)] = model.bodies[b].axis.dot(&ang(&f));
        let mut j = b;
        while let Some(p) = model.bodies[j].parent {
            f = data.x_parent[j].act_force(&f);
            j = p;
            if j == 0 {
                for r in 0..6 {
                    data.h[(r, i)] = f[r];
                    data.h[(i, r)] = f[r];
                }
            } else {
                let k = Model::v_index(j);
                let hij = model.bodies[j].axis.dot(&ang(&f));
                data.h[(k, i)] = hij;
                data.h[(i, k)] = hij;
            }
        }
    }
    &data.h
}
