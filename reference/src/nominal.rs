//! The nominal inputs along the plan (docs/design/reference.md §4.5): inverse kinematics of the
//! planned outputs (damped Newton on all 14), the configuration rates and
//! accelerations from `J q̇ = q̂̇_des − ∂q̂/∂t` and its derivative, then
//! inverse dynamics with the true model, and the nominal energy
//! `E_nom = ∫ Σ|u_k ẋ_k| dt`.

use crate::linalg::{gram_into, transpose_times, Cholesky, Lu};
use crate::output_model::OutputModel;
use crate::outputs::wrap_angle;
use crate::plan::Plan;
use crate::types::{MatN, VecN, N_BASE};
use dynamics::coords::{euler_rate_matrix, euler_rate_matrix_dot_times, state_from_paper};
use dynamics::{rnea, Data};
use nalgebra::Vector3;

#[derive(Clone, Debug, PartialEq)]
pub struct Nominal {
    /// Nominal energy (J).
    pub energy_j: f64,
    /// Mean |u_k| along the plan, actuator order (N, N·m).
    pub mean_abs_u: VecN,
    /// Largest |u_k| along the plan.
    pub max_abs_u: VecN,
    /// Worst IK residual (output units).
    pub max_ik_residual: f64,
    pub samples: usize,
    /// The base wrench along the plan, one sample a period (force N,
    /// moment N·m, base axes): the thruster cluster's nominal propellant.
    pub base_wrench: Vec<[f64; 6]>,
    /// Mission duration the means are over (s).
    pub duration_s: f64,
}

impl Nominal {
    /// Σ over the base force axes of ∫|F_k| dt along the plan (N·s).
    pub fn impulse_ns(&self) -> f64 {
        self.mean_abs_u[0..3].iter().fold(0.0, |s, &x| s + x) * self.duration_s
    }
}

/// The inverse kinematics' matrices, filled and factored in place from
/// sample to sample: a matrix moved by value copies its capacity.
pub struct IkScratch {
    j: MatN,
    a: MatN,
    chol: Cholesky,
}

impl IkScratch {
    /// For a robot of `dof` degrees of freedom.
    pub fn new(dof: usize) -> Self {
        let id = MatN::identity(dof);
        Self { j: id, a: id, chol: Cholesky::identity(dof) }
    }
}

/// Inverse kinematics of `y_des` from the guess `qp` (updated in place).
/// Returns the final residual (∞-norm).
pub fn inverse_kinematics(
    om: &mut OutputModel,
    plan: &Plan,
    t: f64,
    y_des: &VecN,
    qp: &mut VecN,
    scratch: &mut IkScratch,
) -> f64 {
    let arms = plan.arm_outputs(t);
    let target = match plan {
        Plan::Capture(p) => p.target(t),
        Plan::Sine(_) => Vector3::zeros(),
    };
    let mut res = f64::INFINITY;
    let angles: Vec<usize> = om.layout.angle_rows().collect();
    let IkScratch { j, a, chol } = scratch;
    for _ in 0..30 {
        let y = om.outputs(qp, arms, &target);
        let mut r = y_des - y;
        for &k in &angles {
            r[k] = wrap_angle(r[k]);
        }
        res = r.amax();
        if res < 1e-12 {
            break;
        }
        om.jacobian_into(qp, arms, j);
        let mu = 1e-9;
        gram_into(j, a);
        for i in 0..a.n() {
            a[(i, i)] += mu;
        }
        if !chol.refactor(a) {
            break;
        }
        let dq = chol.solve(&transpose_times(j, &r));
        for (q, d) in qp.iter_mut().zip(dq.iter()) {
            *q += d;
        }
    }
    res
}

/// Sample the plan every `dt` over `[0, duration]` with the true model in
/// `om`, starting the IK from `qp0`.
pub fn nominal(om: &mut OutputModel, plan: &Plan, qp0: VecN, duration: f64, dt: f64) -> Nominal {
    let steps = (duration / dt).round() as usize;
    let mut data = Data::new(&om.model);
    let mut qp = qp0;
    let n = om.dof();
    let (mut q, mut v, mut vd) = (vec![0.0; om.model.nq()], vec![0.0; n], vec![0.0; n]);
    let mut energy = 0.0;
    let mut last_power = 0.0;
    let mut sum_abs = VecN::zeros(n);
    let mut max_abs = VecN::zeros(n);
    let mut max_res: f64 = 0.0;
    let explicit = plan.explicit_output_rate();
    let mut base_wrench = Vec::with_capacity(steps + 1);
    let mut j = MatN::identity(n);
    let mut lu = Lu::new(&j);
    let mut ik = IkScratch::new(n);
    for k in 0..=steps {
        let t = k as f64 * dt;
        let des = plan.desired(t);
        max_res = max_res.max(inverse_kinematics(om, plan, t, &des.q, &mut qp, &mut ik));
        let arms = plan.arm_outputs(t);
        om.jacobian_into(&qp, arms, &mut j);
        lu.refactor(&j);
        // J q̇ = q̂̇_des − ∂q̂/∂t: the target-relative outputs move with the
        // target as well as with the configuration (without this term the
        // nominal base flew at the *relative* velocity).
        let qdp = lu.solve(&(des.qd - explicit)).unwrap_or_else(|| VecN::zeros(n));
        let jdq = om.rate_term(&qp, &qdp, arms);
        let qddp = lu.solve(&(des.qdd - jdq)).unwrap_or_else(|| VecN::zeros(n));
        state_from_paper(&qp, &qdp, &mut q, &mut v);
        // v̇ = T q̈ + Ṫ q̇.
        let d = Vector3::new(qp[3], qp[4], qp[5]);
        let dd = Vector3::new(qdp[3], qdp[4], qdp[5]);
        let rt = dynamics::coords::rot_from_euler_zyx(&d).transpose();
        let w = Vector3::new(v[3], v[4], v[5]);
        let vl = Vector3::new(v[0], v[1], v[2]);
        let a_lin = rt * Vector3::new(qddp[0], qddp[1], qddp[2]) - w.cross(&vl);
        let a_ang =
            euler_rate_matrix(&d) * Vector3::new(qddp[3], qddp[4], qddp[5]) + euler_rate_matrix_dot_times(&d, &dd);
        vd[0..3].copy_from_slice(a_lin.as_slice());
        vd[3..6].copy_from_slice(a_ang.as_slice());
        vd[N_BASE..].copy_from_slice(&qddp[N_BASE..]);
        let u = rnea(&om.model, &mut data, &q, &v, &vd);
        let power: f64 = (0..n).map(|i| (u[i] * v[i]).abs()).sum();
        if k > 0 {
            energy += 0.5 * (power + last_power) * dt;
        }
        last_power = power;
        base_wrench.push([u[0], u[1], u[2], u[3], u[4], u[5]]);
        for i in 0..n {
            sum_abs[i] += u[i].abs();
            max_abs[i] = max_abs[i].max(u[i].abs());
        }
    }
    Nominal {
        energy_j: energy,
        mean_abs_u: sum_abs / (steps + 1) as f64,
        max_abs_u: max_abs,
        max_ik_residual: max_res,
        samples: steps + 1,
        base_wrench,
        duration_s: steps as f64 * dt,
    }
}
