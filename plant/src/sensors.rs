//! Sensor models: what the plant reports of its truth, with seeded white
//! Gaussian noise (docs/design/reference.md §1: the plant reports what sensors would measure).

use crate::truth::Truth;
use dynamics::data::Data;
use dynamics::kinematics::{forward_kinematics, point_position, point_velocity};
use dynamics::model::BodyPoint;
use msgs::config::Sensors;
use msgs::{Measurement, N_BASE};
use nalgebra::{UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};

type EePoints = msgs::Bounded<[f64; 3], { msgs::EE_MAX }>;
type EeQuats = msgs::Bounded<[f64; 4], { msgs::EE_MAX }>;

/// Standard normal sample (Box-Muller).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Debug)]
pub struct SensorModel {
    pub noise: Sensors,
    pub end_effectors: Vec<BodyPoint>,
    rng: ChaCha8Rng,
    /// The end-effectors' attitude sensor draws from its own stream: the
    /// other readings' noise is the same with or without it.
    rng_attitude: ChaCha8Rng,
    data: Data,
}

impl SensorModel {
    pub fn new(truth: &Truth, noise: Sensors, end_effectors: Vec<BodyPoint>, seed: u64) -> Self {
        Self {
            noise,
            end_effectors,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5E50_5E50),
            rng_attitude: ChaCha8Rng::seed_from_u64(seed ^ 0xEE0A_77D0),
            data: Data::new(&truth.model),
        }
    }

    /// Standard normal sample (Box-Muller).
    fn normal(&mut self) -> f64 {
        standard_normal(&mut self.rng)
    }

    /// Each end-effector's link attitude (unit quaternion, link → inertial)
    /// and angular velocity (inertial), with the base attitude's and
    /// rate's noise, in `robot.end_effectors` order.
    fn ee_attitudes(&mut self) -> (EeQuats, EePoints) {
        let n = self.end_effectors.len();
        let capacity = "end-effectors within the capacity";
        let (mut quats, mut rates) = (EeQuats::zeroed(n).expect(capacity), EePoints::zeroed(n).expect(capacity));
        for (i, p) in self.end_effectors.iter().enumerate() {
            let rot = self.data.x_world[p.body].rot;
            let mut q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(rot));
            let mut w = rot * dynamics::spatial::ang(&self.data.v[p.body]);
            let rng = &mut self.rng_attitude;
            if self.noise.angle_rad > 0.0 {
                let d = Vector3::from_fn(|_, _| standard_normal(rng)) * self.noise.angle_rad;
                q *= UnitQuaternion::from_scaled_axis(d);
            }
            w += Vector3::from_fn(|_, _| standard_normal(rng)) * self.noise.rate_radps;
            (quats[i], rates[i]) = ([q.i, q.j, q.k, q.w], w.into());
        }
        (quats, rates)
    }

    fn noisy<const K: usize>(&mut self, x: [f64; K], sigma: f64) -> [f64; K] {
        if sigma == 0.0 {
            return x;
        }
        x.map(|v| v + sigma * self.normal())
    }

    /// `x` with noise of σ = `sigma` on each entry, in order, in place.
    fn noisy_in_place(&mut self, x: &mut [f64], sigma: f64) {
        if sigma != 0.0 {
            x.iter_mut().for_each(|v| *v += sigma * self.normal());
        }
    }

    /// Each end-effector's `at` (position or velocity, inertial) with noise
    /// of σ = `sigma`, in `robot.end_effectors` order.
    fn ee_points(&mut self, at: fn(&Data, &BodyPoint) -> Vector3<f64>, sigma: f64) -> EePoints {
        let mut out = EePoints::zeroed(self.end_effectors.len()).expect("end-effectors within the capacity");
        for (i, o) in out.iter_mut().enumerate() {
            let p = at(&self.data, &self.end_effectors[i]);
            *o = self.noisy(p.into(), sigma);
        }
        out
    }

    /// Read the sensors. `applied_mean` is the mean applied output over the
    /// last control period.
    pub fn measure(&mut self, truth: &Truth, applied_mean: &[f64]) -> Measurement {
        let (q, v) = (truth.state.q.as_slice(), truth.state.v.as_slice());
        forward_kinematics(&truth.model, &mut self.data, q, v);
        let n = self.noise;
        let t = truth.time_s;
        let c0 = Vector3::new(q[0], q[1], q[2]);
        let c0_dot = self.data.x_world[0].rot * Vector3::new(v[0], v[1], v[2]);
        let rel_p = truth.target.position(t) - c0;
        let rel_v = truth.target.velocity_mps - c0_dot;
        // Attitude noise as a small rotation about each axis.
        let quat = if n.angle_rad > 0.0 {
            let d = Vector3::new(self.normal(), self.normal(), self.normal()) * n.angle_rad;
            let qt = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
            let qn = qt * UnitQuaternion::from_scaled_axis(d);
            [qn.i, qn.j, qn.k, qn.w]
        } else {
            [q[3], q[4], q[5], q[6]]
        };
        let mut twist = [0.0; 6];
        twist[..3].copy_from_slice(&self.noisy([v[0], v[1], v[2]], n.velocity_mps));
        twist[3..].copy_from_slice(&self.noisy([v[3], v[4], v[5]], n.rate_radps));
        // Noise drawn in the frame's field order: base position, joints, …
        let base_position_m = self.noisy(c0.into(), n.position_m);
        let capacity = "the robot's size is within the capacity";
        let mut theta = msgs::Bounded::from_slice(&q[N_BASE + 1..]).expect(capacity);
        self.noisy_in_place(&mut theta, n.joint_angle_rad);
        let mut theta_dot = msgs::Bounded::from_slice(&v[N_BASE..]).expect(capacity);
        self.noisy_in_place(&mut theta_dot, n.joint_rate_radps);
        let (ee_quat_xyzw, ee_rate_radps) = self.ee_attitudes();
        Measurement {
            time_s: t,
            base_position_m,
            base_quat_xyzw: quat,
            base_twist: twist,
            joint_angle_rad: theta,
            joint_rate_radps: theta_dot,
            ee_position_m: self.ee_points(point_position, n.position_m),
            ee_velocity_mps: self.ee_points(point_velocity, n.velocity_mps),
            ee_quat_xyzw,
            ee_rate_radps,
            target_rel_position_m: self.noisy(rel_p.into(), n.position_m),
            target_rel_velocity_mps: self.noisy(rel_v.into(), n.velocity_mps),
            applied: msgs::Bounded::from_slice(applied_mean).expect(capacity),
            energy_j: truth.energy.total_j(),
            thruster_impulse_ns: truth.thruster_impulse_ns(),
            switches: truth.switches(),
        }
    }
}
