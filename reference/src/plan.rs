//! Mission planning (docs/design/reference.md §4.4): the desired outputs `q̂_des(t)` and their
//! first two derivatives, analytic (no numerical differentiation).

use crate::layout::{Kind, Layout};
use crate::quintic::Quintic;
use crate::types::{ArmOutputs, Desired, EePose, VecN};
use dynamics::coords::{euler_rate_matrix, euler_rate_matrix_dot_times, euler_zyx_from_quat, rot_from_euler_zyx};
use msgs::config::{LaunchConfig, Scenario};
use nalgebra::{Matrix3, Vector3};

/// `sine`: every output a sinusoid about home.
#[derive(Clone, Debug)]
pub struct SinePlan {
    pub home: VecN,
    pub amplitude: VecN,
    /// rad/s
    pub omega: VecN,
    pub phase: VecN,
}

impl SinePlan {
    pub fn desired(&self, t: f64) -> Desired {
        let mut d = Desired { q: self.home, qd: self.home.zeros_like(), qdd: self.home.zeros_like() };
        for i in 0..self.home.len() {
            let (s, c) = (self.omega[i] * t + self.phase[i]).sin_cos();
            let (a, w) = (self.amplitude[i], self.omega[i]);
            d.q[i] += a * s;
            d.qd[i] = a * w * c;
            d.qdd[i] = -a * w * w * s;
        }
        d
    }
}

/// `capture`: approach and stand-off on the moving target, then reach.
#[derive(Clone, Debug)]
pub struct CapturePlan {
    pub t_release_s: f64,
    pub approach: Quintic,
    pub antenna_blend: Quintic,
    pub reach: Quintic,
    /// Base Euler angles at start and goal (roll, pitch, yaw).
    pub euler0: Vector3<f64>,
    pub euler_goal: Vector3<f64>,
    /// C0 − target at start and goal (m).
    pub rel0: Vector3<f64>,
    pub rel_goal: Vector3<f64>,
    /// Joint angles at home (rad), joint order.
    pub home: Vec<f64>,
    /// Target centre at t = 0 and its velocity, inertial.
    pub target0: Vector3<f64>,
    pub target_velocity: Vector3<f64>,
    /// The grasp points from the target centre, base axes at the goal
    /// attitude, one per end-effector (m).
    pub grasp_points_m: Vec<Vector3<f64>>,
    /// Planned end-effector positions at release and the offset to the
    /// grasp points then (m), one per end-effector.
    pub ee_start: Vec<Vector3<f64>>,
    pub ee_offset: Vec<Vector3<f64>>,
    /// Planned end-effector attitudes at release and the turn to their
    /// attitudes at grasp (ZYX Euler angles, rad; wrapped), one per
    /// end-effector: what `pose` arms fly.
    pub ee_attitude_start: Vec<Vector3<f64>>,
    pub ee_attitude_offset: Vec<Vector3<f64>>,
    /// Inertial pointing direction of the antenna (unit).
    pub antenna_dir: Vector3<f64>,
    /// The outputs the plan fills.
    pub layout: Layout,
}

/// Azimuth (z) – elevation (y) joint angles that point the dish z axis
/// along `d` (base axes, unit), with their rates and accelerations for the
/// direction's `dd`, `ddd`. The branch with negative elevation keeps the
/// azimuth near 0 for a direction behind the base (the default mission's).
pub fn pointing_angles(d: &Vector3<f64>, dd: &Vector3<f64>, ddd: &Vector3<f64>) -> [(f64, f64, f64); 2] {
    let (x, y, z) = (d.x, d.y, d.z);
    let (xd, yd, zd) = (dd.x, dd.y, dd.z);
    let (xdd, ydd, zdd) = (ddd.x, ddd.y, ddd.z);
    let rho2 = (x * x + y * y).max(1e-12);
    let az = (-y).atan2(-x);
    let n = x * yd - y * xd;
    let m = x * xd + y * yd;
    let az_d = n / rho2;
    let az_dd = (x * ydd - y * xdd) / rho2 - 2.0 * n * m / (rho2 * rho2);
    let zc = z.clamp(-1.0 + 1e-12, 1.0 - 1e-12);
    let r = (1.0 - zc * zc).sqrt();
    let el = -zc.acos();
    let el_d = zd / r;
    let el_dd = zdd / r + zc * zd * zd / (r * r * r);
    [(az, az_d, az_dd), (el, el_d, el_dd)]
}

impl CapturePlan {
    /// Desired base attitude `(δ, δ̇, δ̈)`.
    pub fn attitude(&self, t: f64) -> Attitude {
        let (s, sd, sdd) = self.approach.eval(t);
        let dl = self.euler_goal - self.euler0;
        (self.euler0 + dl * s, dl * sd, dl * sdd)
    }

    pub fn target(&self, t: f64) -> Vector3<f64> {
        self.target0 + self.target_velocity * t
    }

    /// Re-aim the reach at a new estimate of the target's motion (centre at
    /// t = 0 and velocity, inertial), before release. The approach is over
    /// by then (its outputs are target-relative and at their goal), so only
    /// the arms' plan moves: the planned end-effector start translates with
    /// the target at release (the base is at the stand-off, the arms at
    /// home), and the reach ends on the new grasp points.
    pub fn refit_target(&mut self, target0: Vector3<f64>, velocity: Vector3<f64>) {
        let tr = self.t_release_s;
        let shift = (target0 + velocity * tr) - self.target(tr);
        self.target0 = target0;
        self.target_velocity = velocity;
        for i in 0..self.ee_start.len() {
            self.ee_start[i] += shift;
            self.ee_offset[i] = self.grasp_point(i, tr) - self.ee_start[i];
        }
    }

    /// Per end-effector the turn from its attitude at release to its
    /// attitude at grasp (`grasp_attitudes_rad` in the base axes at the goal
    /// attitude; none given: no turn), each angle wrapped.
    fn attitude_turns(&self, grasp_attitudes_rad: &[[f64; 3]]) -> Vec<Vector3<f64>> {
        let goal = rot_from_euler_zyx(&self.euler_goal);
        let turn = |(i, start): (usize, &Vector3<f64>)| match grasp_attitudes_rad.get(i) {
            Some(a) => {
                let want = dynamics::coords::euler_zyx_from_rot(&(goal * rot_from_euler_zyx(&Vector3::from(*a))));
                (want - start).map(crate::outputs::wrap_angle)
            }
            None => Vector3::zeros(),
        };
        self.ee_attitude_start.iter().enumerate().map(turn).collect()
    }

    /// Grasp point `i` at time `t`, inertial (its offset turned by the
    /// goal attitude).
    pub fn grasp_point(&self, i: usize, t: f64) -> Vector3<f64> {
        self.target(t) + rot_from_euler_zyx(&self.euler_goal) * self.grasp_points_m[i]
    }

    pub fn desired(&self, t: f64) -> Desired {
        let mut d = Desired::zeros(self.layout.dof);
        let (e, ed, edd) = self.attitude(t);
        for entry in &self.layout.entries {
            let r = entry.row;
            match &entry.kind {
                Kind::BaseAttitude => (0..3).for_each(|k| d.set(r + k, (e[k], ed[k], edd[k]))),
                Kind::BaseTargetOffset => self.base_offset(t, r, &mut d),
                // Validated away: capture has no inertial base position.
                Kind::BasePosition => {}
                &Kind::Joint(j) if !self.layout.is_antenna(j) => d.q[r] = self.home[j],
                Kind::Joint(_) => {}
                Kind::Arm { joints, .. } if t < self.t_release_s => {
                    joints.iter().enumerate().for_each(|(i, &j)| d.q[r + i] = self.home[j])
                }
                &Kind::Arm { end_effector, pose, .. } => {
                    self.reach(t, end_effector, r, &mut d);
                    if pose {
                        self.turn(t, end_effector, r + 3, &mut d);
                    }
                }
            }
        }
        if let Some(antenna) = self.layout.antenna {
            self.point_antenna(t, (e, ed, edd), antenna.joints, &mut d);
        }
        d
    }

    /// C0 − target: the base starts at rest in inertial space and blends
    /// onto the stand-off point that moves with the target,
    /// C0_des = C0(0) + σ (target(t) + rel_goal − C0(0)).
    fn base_offset(&self, t: f64, row: usize, d: &mut Desired) {
        let (s, sd, sdd) = self.approach.eval(t);
        let v = self.target_velocity;
        let g = self.target(t) + self.rel_goal - (self.target0 + self.rel0);
        let c0 = self.target0 + self.rel0 + g * s;
        let c0_d = g * sd + v * s;
        let c0_dd = g * sdd + v * (2.0 * sd);
        let rel = c0 - self.target(t);
        let rel_d = c0_d - v;
        (0..3).for_each(|k| d.set(row + k, (rel[k], rel_d[k], c0_dd[k])));
    }

    /// End-effector `ee` after release: p = p_start + v (t − t_r) + σ Δ,
    /// continuous in rate at release (the base then moves with the target).
    fn reach(&self, t: f64, ee: usize, row: usize, d: &mut Desired) {
        let (s, sd, sdd) = self.reach.eval(t);
        let dt = t - self.t_release_s;
        let p = self.ee_start[ee] + self.target_velocity * dt + self.ee_offset[ee] * s;
        let pd = self.target_velocity + self.ee_offset[ee] * sd;
        let pdd = self.ee_offset[ee] * sdd;
        (0..3).for_each(|k| d.set(row + k, (p[k], pd[k], pdd[k])));
    }

    /// End-effector `ee`'s attitude after release: δ = δ_start + σ Δδ, at
    /// rest at release and at grasp (the target does not turn).
    fn turn(&self, t: f64, ee: usize, row: usize, d: &mut Desired) {
        let (s, sd, sdd) = self.reach.eval(t);
        let (a, da) = (self.ee_attitude_start[ee], self.ee_attitude_offset[ee]);
        (0..3).for_each(|k| d.set(row + k, (a[k] + da[k] * s, da[k] * sd, da[k] * sdd)));
    }

    /// The antenna's joints point it along the inertial direction for the
    /// planned attitude `(δ, δ̇, δ̈)`, blended in from home.
    fn point_antenna(&self, t: f64, att: Attitude, joints: [(usize, usize); 2], d: &mut Desired) {
        let (e, ed, edd) = att;
        let r: Matrix3<f64> = rot_from_euler_zyx(&e);
        let w = euler_rate_matrix(&e) * ed;
        let wd = euler_rate_matrix(&e) * edd + euler_rate_matrix_dot_times(&e, &ed);
        let db = r.transpose() * self.antenna_dir;
        let dbd = -w.cross(&db);
        let dbdd = -wd.cross(&db) - w.cross(&dbd);
        let angles = pointing_angles(&db, &dbd, &dbdd);
        let (b, bd, bdd) = self.antenna_blend.eval(t);
        for ((p, pd, pdd), (row, joint)) in angles.into_iter().zip(joints) {
            let h = self.home[joint];
            d.set(row, (h + b * (p - h), bd * (p - h) + b * pd, bdd * (p - h) + 2.0 * bd * pd + b * pdd));
        }
    }
}

/// An attitude and its first two derivatives.
type Attitude = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

impl Desired {
    /// Output `row`'s value, rate and acceleration.
    fn set(&mut self, row: usize, (q, qd, qdd): (f64, f64, f64)) {
        self.q[row] = q;
        self.qd[row] = qd;
        self.qdd[row] = qdd;
    }
}

/// The mission plan.
#[derive(Clone, Debug)]
// One plan a mission, built at start and never moved in the loop: the
// sine variant's four vectors at capacity cost memory, not time.
#[allow(clippy::large_enum_variant)]
pub enum Plan {
    Sine(SinePlan),
    Capture(CapturePlan),
}

/// Where the mission starts, as the flight side knows it.
#[derive(Clone, Copy, Debug)]
pub struct InitialState {
    pub base_position_m: Vector3<f64>,
    pub base_quat_xyzw: [f64; 4],
    /// Target centre relative to C0 and its inertial velocity.
    pub target_rel_m: Vector3<f64>,
    pub target_velocity_mps: Vector3<f64>,
}

impl InitialState {
    /// At rest, level, at the origin, the target on C0.
    pub fn at_rest() -> Self {
        Self {
            base_position_m: Vector3::zeros(),
            base_quat_xyzw: [0.0, 0.0, 0.0, 1.0],
            target_rel_m: Vector3::zeros(),
            target_velocity_mps: Vector3::zeros(),
        }
    }

    pub fn from_measurement(m: &msgs::Measurement) -> Self {
        let q = m.base_quat_xyzw;
        let r = dynamics::kinematics::base_pose(&[0.0, 0.0, 0.0, q[0], q[1], q[2], q[3]]).rot;
        let c0_dot = r * Vector3::new(m.base_twist[0], m.base_twist[1], m.base_twist[2]);
        Self {
            base_position_m: Vector3::from(m.base_position_m),
            base_quat_xyzw: q,
            target_rel_m: Vector3::from(m.target_rel_position_m),
            target_velocity_mps: Vector3::from(m.target_rel_velocity_mps) + c0_dot,
        }
    }
}

impl Plan {
    /// Plan the mission of `cfg` from `initial`. `ee_at` gives the
    /// end-effector poses for a base pose (C0, Euler angles) and joint
    /// angles — forward kinematics of the flight's model.
    pub fn new(
        cfg: &LaunchConfig,
        layout: &Layout,
        initial: &InitialState,
        mut ee_at: impl FnMut(&Vector3<f64>, &Vector3<f64>, &[f64]) -> Vec<EePose>,
    ) -> Plan {
        let home = cfg.robot.home_rad.clone();
        match cfg.mission.scenario {
            Scenario::Sine => {
                // q̂ is configuration coordinates: the base's are zero at home.
                let mut h = VecN::zeros(layout.dof);
                for entry in &layout.entries {
                    for (i, j) in entry.joints().enumerate() {
                        h[entry.row + i] = home[j];
                    }
                }
                let s = &cfg.sine;
                Plan::Sine(SinePlan {
                    home: h,
                    amplitude: VecN::from_column_slice(&s.amplitude),
                    omega: VecN::from_column_slice(&s.frequency_hz) * std::f64::consts::TAU,
                    phase: VecN::from_column_slice(&s.phase_rad),
                })
            }
            Scenario::Capture => {
                let c = &cfg.capture;
                let los = initial.target_rel_m;
                let euler_goal = dynamics::coords::line_of_sight_euler(&los);
                let x_goal = rot_from_euler_zyx(&euler_goal).column(0).into_owned();
                let rel_goal = -x_goal * cfg.target.standoff_m;
                let target0 = initial.base_position_m + initial.target_rel_m;
                let mut plan = CapturePlan {
                    t_release_s: c.t_release_s,
                    approach: Quintic::new(0.0, c.approach_s),
                    antenna_blend: Quintic::new(0.0, c.antenna_blend_s),
                    reach: Quintic::new(c.t_release_s, c.reach_s),
                    euler0: euler_zyx_from_quat(&initial.base_quat_xyzw),
                    euler_goal,
                    rel0: -initial.target_rel_m,
                    rel_goal,
                    home: home.clone(),
                    target0,
                    target_velocity: initial.target_velocity_mps,
                    grasp_points_m: cfg.target.grasp_points().into_iter().map(Vector3::from).collect(),
                    ee_start: Vec::new(),
                    ee_offset: Vec::new(),
                    ee_attitude_start: Vec::new(),
                    ee_attitude_offset: Vec::new(),
                    antenna_dir: Vector3::from(cfg.target.antenna_direction).normalize(),
                    layout: layout.clone(),
                };
                let tr = c.t_release_s;
                let c0_release = plan.target(tr) + rel_goal;
                let at_release = ee_at(&c0_release, &euler_goal, &home);
                plan.ee_start = at_release.iter().map(|p| p.position).collect();
                plan.ee_offset = plan.ee_start.iter().enumerate().map(|(i, e)| plan.grasp_point(i, tr) - e).collect();
                plan.ee_attitude_start = at_release.iter().map(|p| p.euler).collect();
                plan.ee_attitude_offset = plan.attitude_turns(&cfg.target.grasp_attitudes_rad);
                Plan::Capture(plan)
            }
        }
    }

    /// Outputs the plan fills: the robot's degrees of freedom.
    pub fn dof(&self) -> usize {
        match self {
            Plan::Sine(p) => p.home.len(),
            Plan::Capture(p) => p.layout.dof,
        }
    }

    pub fn desired(&self, t: f64) -> Desired {
        match self {
            Plan::Sine(p) => p.desired(t),
            Plan::Capture(p) => p.desired(t),
        }
    }

    /// What the arms' outputs are at time `t`.
    pub fn arm_outputs(&self, t: f64) -> ArmOutputs {
        match self {
            Plan::Capture(p) if t >= p.t_release_s => ArmOutputs::EndEffectors,
            _ => ArmOutputs::Joints,
        }
    }

    /// `∂q̂/∂t` at fixed configuration: the outputs' own time dependence.
    /// Capture's position outputs are `C0 − target(t)`, so a configuration
    /// rate `q̇` gives `q̂̇ = J q̇ + ∂q̂/∂t` with `∂q̂/∂t = −v_target` on
    /// outputs 4-6 (the target's velocity is constant, so there is no
    /// second-order term). Zero on `sine`, whose outputs are configuration
    /// coordinates.
    pub fn explicit_output_rate(&self) -> VecN {
        let mut r = VecN::zeros(self.dof());
        if let Plan::Capture(p) = self {
            for (k, row) in p.layout.target_offset.clone().unwrap_or_default().enumerate() {
                r[row] = -p.target_velocity[k];
            }
        }
        r
    }

    pub fn release_time(&self) -> Option<f64> {
        match self {
            Plan::Capture(p) => Some(p.t_release_s),
            Plan::Sine(_) => None,
        }
    }
}
