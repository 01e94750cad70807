//! The flight side's explicit model: output kinematics (J_q̂, J̇_q̂ q̇) and
//! the dynamics of Eq. (8) in the paper's coordinates. Used by the `model`
//! estimator mode every cycle, and once at start-up for the RPEM prior.

use crate::layout::{Kind, Layout, LayoutError};
use crate::linalg::Cholesky;
use crate::types::{ArmOutputs, EePose, MatN, VecN, N_BASE};
use dynamics::coords::{
    euler_rate_matrix, euler_rate_matrix_dot_times, euler_zyx_from_rot, rot_from_euler_zyx, state_from_paper,
    PaperDynamics,
};
use dynamics::spatial::ang;
use dynamics::{body_accelerations, point_acceleration, point_jacobian, point_position, BodyPoint, Data, Model};
use msgs::N_MAX;
use nalgebra::{DMatrix, Matrix3, Vector3};

#[derive(Clone, Debug)]
pub struct OutputModel {
    pub model: Model,
    pub end_effectors: Vec<BodyPoint>,
    /// The mission's outputs: the rows of q̂ this model fills.
    pub layout: Layout,
    pub dynamics: PaperDynamics,
    data: Data,
    /// The `q_p` whose link poses `data` holds, bit for bit: the damped
    /// Newton of the nominal asks for the outputs and the Jacobian at the
    /// same configuration, and one forward-kinematics pass serves both.
    posed: Option<[u64; N_MAX]>,
    jac: DMatrix<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl OutputModel {
    pub fn new(model: Model, end_effectors: Vec<BodyPoint>, layout: Layout) -> Self {
        Self {
            dynamics: PaperDynamics::new(&model),
            data: Data::new(&model),
            posed: None,
            jac: DMatrix::zeros(6, model.nv()),
            q: vec![0.0; model.nq()],
            v: vec![0.0; model.nv()],
            a: vec![0.0; model.nv()],
            model,
            end_effectors,
            layout,
        }
    }

    /// End-effector positions for a base pose and joint angles.
    pub fn ee_positions(&mut self, c0: &Vector3<f64>, euler: &Vector3<f64>, joints: &[f64]) -> Vec<Vector3<f64>> {
        self.ee_poses(c0, euler, joints).into_iter().map(|p| p.position).collect()
    }

    /// End-effector positions and link attitudes for a base pose and
    /// joint angles.
    pub fn ee_poses(&mut self, c0: &Vector3<f64>, euler: &Vector3<f64>, joints: &[f64]) -> Vec<EePose> {
        let mut qp = VecN::zeros(N_BASE + joints.len());
        qp[0..3].copy_from_slice(c0.as_slice());
        qp[3..6].copy_from_slice(euler.as_slice());
        qp[N_BASE..].copy_from_slice(joints);
        self.pose(&qp);
        let pose = |p: &BodyPoint| EePose {
            position: point_position(&self.data, p),
            euler: euler_zyx_from_rot(&self.data.x_world[p.body].rot),
        };
        self.end_effectors.iter().map(pose).collect()
    }

    /// Link poses at `q_p` in `data`, unless they are there already.
    fn pose(&mut self, qp: &[f64]) {
        let mut bits = [0u64; N_MAX];
        bits.iter_mut().zip(qp).for_each(|(b, x)| *b = x.to_bits());
        if self.posed != Some(bits) {
            state_from_paper(qp, &[0.0; N_MAX][..qp.len()], &mut self.q, &mut self.v);
            dynamics::forward_kinematics_pose(&self.model, &mut self.data, &self.q);
            self.posed = Some(bits);
        }
    }

    /// The robot's degrees of freedom, `n = 6 + joints`.
    pub fn dof(&self) -> usize {
        self.model.nv()
    }

    /// Outputs `q̂(q_p)` from the model's kinematics (`target` = target
    /// centre, inertial, for the target-relative outputs).
    pub fn outputs(&mut self, qp: &[f64], arms: ArmOutputs, target: &Vector3<f64>) -> VecN {
        let mut y = VecN::zeros(self.dof());
        for e in 0..self.layout.entries.len() {
            let r = self.layout.entries[e].row;
            match &self.layout.entries[e].kind {
                Kind::BasePosition => (0..3).for_each(|k| y[r + k] = qp[k]),
                Kind::BaseAttitude => (0..3).for_each(|k| y[r + k] = qp[3 + k]),
                Kind::BaseTargetOffset => (0..3).for_each(|k| y[r + k] = qp[k] - target[k]),
                Kind::Joint(j) => y[r] = qp[N_BASE + j],
                Kind::Arm { joints, .. } if arms == ArmOutputs::Joints => {
                    joints.iter().enumerate().for_each(|(i, j)| y[r + i] = qp[N_BASE + j])
                }
                &Kind::Arm { end_effector, pose, .. } => {
                    self.pose(qp);
                    let point = &self.end_effectors[end_effector];
                    let p = point_position(&self.data, point);
                    (0..3).for_each(|k| y[r + k] = p[k]);
                    if pose {
                        let a = euler_zyx_from_rot(&self.data.x_world[point.body].rot);
                        (0..3).for_each(|k| y[r + 3 + k] = a[k]);
                    }
                }
            }
        }
        y
    }

    /// `J_q̂` (w.r.t. q̇_p) and `J̇_q̂ q̇_p` at `(q_p, q̇_p)`.
    pub fn output_jacobian(&mut self, qp: &[f64], qdp: &[f64], arms: ArmOutputs) -> (MatN, VecN) {
        (self.jacobian(qp, arms), self.rate_term(qp, qdp, arms))
    }

    /// `J_q̂` at `q_p`: dof × dof, rows the outputs, columns `q̇_p`.
    pub fn jacobian(&mut self, qp: &[f64], arms: ArmOutputs) -> MatN {
        let mut j = MatN::zeros(self.dof());
        self.jacobian_into(qp, arms, &mut j);
        j
    }

    /// [`OutputModel::jacobian`] into `j` (dof × dof): the control
    /// period's form, no matrix copied.
    pub fn jacobian_into(&mut self, qp: &[f64], arms: ArmOutputs, j: &mut MatN) {
        assert_eq!(j.n(), self.dof(), "a {0} × {0} Jacobian for {1} degrees of freedom", j.n(), self.dof());
        j.fill(0.0);
        for e in 0..self.layout.entries.len() {
            let r = self.layout.entries[e].row;
            match &self.layout.entries[e].kind {
                Kind::BasePosition => (0..3).for_each(|k| j[(r + k, k)] = 1.0),
                Kind::BaseAttitude => (0..3).for_each(|k| j[(r + k, 3 + k)] = 1.0),
                // C0 − target: the target's velocity is constant.
                Kind::BaseTargetOffset => (0..3).for_each(|k| j[(r + k, k)] = 1.0),
                Kind::Joint(q) => j[(r, N_BASE + q)] = 1.0,
                Kind::Arm { joints, .. } if arms == ArmOutputs::Joints => {
                    joints.iter().enumerate().for_each(|(i, q)| j[(r + i, N_BASE + q)] = 1.0)
                }
                &Kind::Arm { end_effector, pose, .. } => self.end_effector_jacobian(qp, end_effector, pose, r, j),
            }
        }
    }

    /// Rows `row..row + 3` of `J_q̂`: end-effector `ee`'s linear velocity
    /// per q̇_p, `J_v T` with `T = blockdiag(Rᵀ, E, 1)`; with `pose` also
    /// rows `row + 3..row + 6`, its link's Euler rates `E(φ)⁻¹ R_eeᵀ J_ω T`
    /// (zero at the singular pitch).
    fn end_effector_jacobian(&mut self, qp: &[f64], ee: usize, pose: bool, row: usize, j: &mut MatN) {
        self.pose(qp);
        let d = Vector3::new(qp[3], qp[4], qp[5]);
        let rt: Matrix3<f64> = rot_from_euler_zyx(&d).transpose();
        let e = euler_rate_matrix(&d);
        point_jacobian(&self.model, &self.data, &self.end_effectors[ee], &mut self.jac);
        let joints = self.dof() - N_BASE;
        let mut j = j.as_view_mut();
        j.fixed_view_mut::<3, 3>(row, 0).copy_from(&(self.jac.fixed_view::<3, 3>(0, 0) * rt));
        j.fixed_view_mut::<3, 3>(row, 3).copy_from(&(self.jac.fixed_view::<3, 3>(0, 3) * e));
        j.view_mut((row, N_BASE), (3, joints)).copy_from(&self.jac.view((0, N_BASE), (3, joints)));
        if pose {
            let r = self.data.x_world[self.end_effectors[ee].body].rot;
            let e_inv = euler_rate_matrix(&euler_zyx_from_rot(&r)).try_inverse().unwrap_or_else(Matrix3::zeros);
            let left = e_inv * r.transpose();
            // The base's linear velocity turns no link: J_ω's first block is zero.
            j.fixed_view_mut::<3, 3>(row + 3, 3).copy_from(&(left * self.jac.fixed_view::<3, 3>(3, 3) * e));
            j.view_mut((row + 3, N_BASE), (3, joints)).copy_from(&(left * self.jac.view((3, N_BASE), (3, joints))));
        }
    }

    /// `J̇_q̂ q̇_p` at `(q_p, q̇_p)`: the output acceleration at `q̈_p = 0`
    /// (non-zero only on end-effector rows).
    pub fn rate_term(&mut self, qp: &[f64], qdp: &[f64], arms: ArmOutputs) -> VecN {
        let mut jdq = VecN::zeros(self.dof());
        if arms == ArmOutputs::Joints || self.layout.arm_rows.is_empty() {
            return jdq;
        }
        self.pose(qp);
        state_from_paper(qp, qdp, &mut self.q, &mut self.v);
        dynamics::body_velocities(&self.model, &mut self.data, &self.v);
        let d = Vector3::new(qp[3], qp[4], qp[5]);
        let dd = Vector3::new(qdp[3], qdp[4], qdp[5]);
        // v̇ for q̈_p = 0: Ṫ q̇ = [−ω × v_lin; Ė δ̇; 0].
        let w = Vector3::new(self.v[3], self.v[4], self.v[5]);
        let vl = Vector3::new(self.v[0], self.v[1], self.v[2]);
        let a_lin = -w.cross(&vl);
        let a_ang = euler_rate_matrix_dot_times(&d, &dd);
        self.a.fill(0.0);
        self.a[0..3].copy_from_slice(a_lin.as_slice());
        self.a[3..6].copy_from_slice(a_ang.as_slice());
        body_accelerations(&self.model, &mut self.data, &self.v, &self.a);
        for e in &self.layout.entries {
            if let Kind::Arm { end_effector, pose, .. } = e.kind {
                let point = &self.end_effectors[end_effector];
                let acc = point_acceleration(&self.data, point);
                jdq[e.row..e.row + 3].copy_from_slice(acc.as_slice());
                if pose {
                    let a = euler_acceleration(&self.data, point.body);
                    jdq[e.row + 3..e.row + 6].copy_from_slice(a.as_slice());
                }
            }
        }
        jdq
    }

    /// The layout square at `q_p`: `J_q̂` of full rank in each phase the
    /// scenario flies, else the output direction it cannot move, named by
    /// its largest entries (the left singular vector of the smallest
    /// singular value).
    pub fn check_rank(&mut self, qp: &[f64], phases: &[ArmOutputs], key: &str) -> Result<(), LayoutError> {
        for &arms in phases {
            let svd = self.jacobian(qp, arms).as_view().clone_owned().svd(true, false);
            let (Some(u), s) = (svd.u, svd.singular_values) else { continue };
            let i = s.imin();
            if s[i] > 1e-9 * s.max().max(1.0) {
                continue;
            }
            let dir = u.column(i);
            let mut big: Vec<usize> = (0..dir.len()).filter(|&r| dir[r].abs() > 0.1).collect();
            big.sort_by(|&a, &b| dir[b].abs().total_cmp(&dir[a].abs()));
            let terms: Vec<String> =
                big.iter().take(4).map(|&r| format!("{:+.2}·{}", dir[r], self.layout.row_name(r))).collect();
            let when = if arms == ArmOutputs::Joints { "" } else { " after release" };
            let message = format!("singular at home{when} along {}", terms.join(" "));
            return Err(LayoutError { key: key.to_string(), message });
        }
        Ok(())
    }

    /// `H_p`, `C_p` of Eq. (8) at `(q_p, q̇_p)` as stack matrices.
    pub fn paper_dynamics(&mut self, qp: &[f64], qdp: &[f64]) -> (MatN, VecN) {
        let mut h = MatN::zeros(self.dof());
        let c = self.paper_dynamics_into(qp, qdp, &mut h);
        (h, c)
    }

    /// [`OutputModel::paper_dynamics`] with `H_p` into `h` (dof × dof):
    /// the control period's form, no matrix copied. Returns `C_p`.
    pub fn paper_dynamics_into(&mut self, qp: &[f64], qdp: &[f64], h: &mut MatN) -> VecN {
        self.dynamics.compute(&self.model, qp, qdp);
        h.as_mut_slice().copy_from_slice(self.dynamics.h.as_slice());
        VecN::from_column_slice(self.dynamics.c.as_slice())
    }

    /// Output acceleration per unit actuator output, `J H_p⁻¹ J_Q`, at
    /// `(q_p, q̇_p)`: the input gain the RPEM prior starts from.
    pub fn input_gain(&mut self, qp: &[f64], qdp: &[f64], arms: ArmOutputs) -> MatN {
        let j = self.jacobian(qp, arms);
        let (h, _) = self.paper_dynamics(qp, qdp);
        let jq = generalized_force_map(qp);
        let hinv_jq = Cholesky::new(&h).as_ref().map(|c| c.solve_matrix(&jq)).unwrap_or_else(|| h.zeros_like());
        &j * hinv_jq
    }
}

/// The Euler angles' acceleration of `body` after
/// [`body_accelerations`]: `φ̈ = E⁻¹ (ω̇ − Ė φ̇)` with `φ̇ = E⁻¹ ω`,
/// `ω`, `ω̇` the body's angular velocity and acceleration in its own axes.
fn euler_acceleration(data: &Data, body: usize) -> Vector3<f64> {
    let phi = euler_zyx_from_rot(&data.x_world[body].rot);
    let Some(e_inv) = euler_rate_matrix(&phi).try_inverse() else { return Vector3::zeros() };
    let (w, wd) = (ang(&data.v[body]), ang(&data.a[body]));
    let phi_d = e_inv * w;
    e_inv * (wd - euler_rate_matrix_dot_times(&phi, &phi_d))
}

/// `J_Q` of Eq. (19) as a stack matrix.
pub fn generalized_force_map(qp: &[f64]) -> MatN {
    let d = Vector3::new(qp[3], qp[4], qp[5]);
    let mut jq = MatN::identity(qp.len());
    let mut v = jq.as_view_mut();
    v.fixed_view_mut::<3, 3>(0, 0).copy_from(&rot_from_euler_zyx(&d));
    v.fixed_view_mut::<3, 3>(3, 3).copy_from(&euler_rate_matrix(&d).transpose());
    jq
}

/// Actuator outputs from generalized forces: `J_Q⁻¹ Q`.
pub fn actuators_from_generalized(qp: &[f64], q: &VecN) -> VecN {
    let d = Vector3::new(qp[3], qp[4], qp[5]);
    let mut u = *q;
    let f = rot_from_euler_zyx(&d).transpose() * Vector3::new(q[0], q[1], q[2]);
    let n =
        euler_rate_matrix(&d).transpose().lu().solve(&Vector3::new(q[3], q[4], q[5])).unwrap_or_else(Vector3::zeros);
    u[0..3].copy_from_slice(f.as_slice());
    u[3..6].copy_from_slice(n.as_slice());
    u
}
