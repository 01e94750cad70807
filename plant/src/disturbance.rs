//! Disturbances of the truth that the flight model does not know
//! (`[plant.disturbance]`, all off by default): joint friction, a
//! misaligned and offset thrust line, and at grasp the captured target's
//! mass on the end-effectors with its contact impulse. They are the cases
//! in which a reaching gain earns its energy (issue 14's fronts).
//!
//! Generalized forces are in the dynamics' order and axes (`[f, n, τ]`,
//! base wrench in base axes about C0).

use crate::target::Target;
use dynamics::{crba, forward_kinematics_pose, point_jacobian, BodyPoint, Data, Model, State};
use msgs::config::Disturbance as Params;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};

/// The disturbances of one run.
#[derive(Clone, Debug)]
pub struct Disturbance {
    params: Params,
    /// Actuator base force → delivered base force (base axes).
    thrust_rotation: Matrix3<f64>,
    /// Grasp time (s) and end-effector points; `None` when nothing happens at grasp.
    grasp: Option<(f64, Vec<BodyPoint>)>,
    grasped: bool,
}

impl Disturbance {
    /// `grasp_time_s`: when the capture's reach ends (`None` on `sine`).
    pub fn new(params: Params, grasp_time_s: Option<f64>, end_effectors: Vec<BodyPoint>) -> Self {
        let acts_at_grasp = params.payload_kg > 0.0 || params.grasp_impulse_ns != [0.0; 3];
        Self {
            thrust_rotation: *Rotation3::from_axis_angle(&Vector3::z_axis(), params.thruster_misalignment_rad).matrix(),
            grasp: grasp_time_s.filter(|_| acts_at_grasp).map(|t| (t, end_effectors)),
            grasped: false,
            params,
        }
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Has the grasp happened?
    pub fn grasped(&self) -> bool {
        self.grasped
    }

    /// The generalized force on the robot over one step: the actuators'
    /// outputs `applied` with the base force turned and offset (what the
    /// thrusters deliver, `delivered`, the energy's force) and, in `tau`,
    /// that plus joint friction at the step's start velocity `v`.
    pub fn forces(&self, applied: &[f64], v: &[f64], delivered: &mut [f64], tau: &mut [f64]) {
        delivered.copy_from_slice(applied);
        let f = self.thrust_rotation * Vector3::new(applied[0], applied[1], applied[2]);
        let n = Vector3::from(self.params.thrust_offset_m).cross(&f);
        for k in 0..3 {
            delivered[k] = f[k];
            delivered[3 + k] += n[k];
        }
        tau.copy_from_slice(delivered);
        let (c, b, vs) =
            (self.params.joint_coulomb_nm, self.params.joint_viscous_nms, self.params.friction_velocity_radps);
        for (t, w) in tau.iter_mut().zip(v).skip(6) {
            *t -= c * (w / vs).tanh() + b * w;
        }
    }

    /// Before the step that starts at `time_s`: at grasp, attach the payload
    /// to `model` and apply the plastic impact and the contact impulse to
    /// `state` (generalized momentum conserved:
    /// `H⁺ v⁺ = H v + Σ_i J_iᵀ (m_i v_target + p_i)`, `H⁺ = H + Σ_i m_i J_iᵀ J_i`).
    /// Returns whether it happened now.
    pub fn at_step(&mut self, time_s: f64, model: &mut Model, state: &mut State, target: &Target) -> bool {
        let Some((t, ee)) = &self.grasp else { return false };
        let t = *t;
        if self.grasped || time_s + 1e-12 < t {
            return false;
        }
        self.grasped = true;
        let nv = model.nv();
        let mut data = Data::new(model);
        forward_kinematics_pose(model, &mut data, state.q.as_slice());
        let mut momentum: DVector<f64> = crba(model, &mut data, state.q.as_slice()) * &state.v;
        // The payload shared among the end-effectors holding it.
        let m = self.params.payload_kg / ee.len() as f64;
        let p = m * target.velocity_mps + Vector3::from(self.params.grasp_impulse_ns);
        let mut jac = DMatrix::zeros(6, nv);
        for point in ee {
            point_jacobian(model, &data, point, &mut jac);
            momentum += jac.rows(0, 3).transpose() * p;
        }
        for point in ee {
            model.attach_point_mass(point, m);
        }
        let mut data = Data::new(model);
        forward_kinematics_pose(model, &mut data, state.q.as_slice());
        let h_new = crba(model, &mut data, state.q.as_slice()).clone();
        if let Some(v) = h_new.cholesky().map(|c| c.solve(&momentum)) {
            state.v.copy_from(&v);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics::{momentum as spatial_momentum, SFFR14_HOME, SFFR14_URDF};
    use msgs::N_BASE;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;
    use proptest::prelude::*;

    fn robot() -> (Model, Vec<BodyPoint>) {
        let m = Model::from_urdf_str(SFFR14_URDF).unwrap();
        let ee = vec![
            m.body_point("fore_1", Vector3::new(0.75, 0.0, 0.0)).unwrap(),
            m.body_point("fore_2", Vector3::new(0.75, 0.0, 0.0)).unwrap(),
        ];
        (m, ee)
    }

    fn moving_state(m: &Model, v: &[f64]) -> State {
        let mut s = State::at_rest(m, &SFFR14_HOME);
        s.v.copy_from_slice(v);
        s
    }

    /// Linear momentum of robot + payload (inertial axes).
    fn linear_momentum(m: &Model, s: &State) -> Vector3<f64> {
        let mut d = Data::new(m);
        dynamics::forward_kinematics(m, &mut d, s.q.as_slice(), s.v.as_slice());
        spatial_momentum(m, &d).linear
    }

    proptest! {
        /// The grasp is a plastic impact: the robot's linear momentum after
        /// it equals the robot's before plus the payload's (m v_target) and
        /// the contact impulses, exactly.
        #[test]
        fn the_grasp_conserves_momentum(
            v in proptest::collection::vec(-0.05f64..0.05, N),
            vt in proptest::array::uniform3(-0.02f64..0.02),
            p in proptest::array::uniform3(-0.1f64..0.1),
            kg in 0.5f64..50.0,
        ) {
            let (mut m, ee) = robot();
            let mut s = moving_state(&m, &v);
            let before = linear_momentum(&m, &s);
            let params = Params { payload_kg: kg, grasp_impulse_ns: p, ..Params::default() };
            let mut d = Disturbance::new(params, Some(1.0), ee);
            let target = Target { velocity_mps: Vector3::from(vt), ..Target::default() };
            prop_assert!(!d.at_step(0.5, &mut m, &mut s, &target));
            prop_assert!(d.at_step(1.0, &mut m, &mut s, &target));
            prop_assert!(!d.at_step(1.5, &mut m, &mut s, &target), "once only");
            let after = linear_momentum(&m, &s);
            let expected = before + kg * Vector3::from(vt) + 2.0 * Vector3::from(p);
            prop_assert!((after - expected).norm() <= 1e-9 * (1.0 + expected.norm()), "{after} vs {expected}");
            let (m0, _) = robot();
            prop_assert!((m.total_mass - m0.total_mass - kg).abs() < 1e-9);
        }

        /// Friction only ever takes power out of a joint, and the thrust
        /// error turns the force without changing its magnitude.
        #[test]
        fn friction_dissipates_and_misalignment_keeps_the_thrust(
            u in proptest::collection::vec(-1.0f64..1.0, N),
            v in proptest::collection::vec(-0.5f64..0.5, N),
            angle in -0.1f64..0.1,
            c in 0.0f64..0.5,
            b in 0.0f64..0.5,
        ) {
            let (_, ee) = robot();
            let params = Params { joint_coulomb_nm: c, joint_viscous_nms: b, thruster_misalignment_rad: angle, ..Params::default() };
            let d = Disturbance::new(params, None, ee);
            let (mut delivered, mut tau) = (vec![0.0; N], vec![0.0; N]);
            d.forces(&u, &v, &mut delivered, &mut tau);
            let norm = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>().sqrt();
            prop_assert!((norm(&delivered[..3]) - norm(&u[..3])).abs() < 1e-12);
            prop_assert_eq!(&delivered[3..], &u[3..]);
            for k in N_BASE..N {
                prop_assert!((tau[k] - delivered[k]) * v[k] <= 0.0);
            }
        }
    }

    #[test]
    fn off_by_default() {
        let (mut m, ee) = robot();
        let mut d = Disturbance::new(Params::default(), Some(0.0), ee);
        let mut s = moving_state(&m, &[0.01; N]);
        let v0 = s.v.clone();
        assert!(!d.at_step(10.0, &mut m, &mut s, &Target { velocity_mps: Vector3::x(), ..Target::default() }));
        assert_eq!(s.v, v0);
        let u: Vec<f64> = (0..N).map(|k| k as f64 * 0.1 - 0.5).collect();
        let (mut delivered, mut tau) = (vec![0.0; N], vec![0.0; N]);
        d.forces(&u, s.v.as_slice(), &mut delivered, &mut tau);
        assert_eq!(delivered, u);
        assert_eq!(tau, u);
    }
}
