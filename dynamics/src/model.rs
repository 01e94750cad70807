//! The constant description of a floating-base kinematic tree (Pinocchio's
//! `Model`): bodies, joints, inertias. Built from a URDF by [`crate::urdf`].
//!
//! Body 0 is the floating base (the URDF root). Every other body hangs from
//! its parent by one revolute joint; links attached by fixed joints are
//! lumped into their parent body and kept as [`Frame`]s.
//!
//! Coordinates (docs/design/reference.md §2): configuration `q = [p (3), quat xyzw (4), θ (n)]`,
//! velocity `v = [v_lin (3), w_ang (3), θ̇ (n)]` with the base twist in the
//! base frame at the base-frame origin.

use crate::spatial::{Pose, RigidInertia};
use nalgebra::{Matrix3, Matrix6, Rotation3, Unit, Vector3};

/// Index of a body in [`Model::bodies`]; 0 is the floating base.
pub type BodyId = usize;

/// One rigid body and the joint that connects it to its parent.
#[derive(Clone, Debug)]
pub struct Body {
    /// URDF link name.
    pub name: String,
    /// URDF name of the joint to the parent (empty for the base).
    pub joint_name: String,
    /// Parent body (`None` for the floating base).
    pub parent: Option<BodyId>,
    /// Joint frame in the parent body frame at zero joint angle.
    pub placement: Pose,
    /// Unit rotation axis in the joint (= body) frame; zero for the base.
    pub axis: Vector3<f64>,
    /// Mass properties in the body frame, fixed-joint children lumped in.
    pub inertia: RigidInertia,
    /// `inertia` as a 6×6 spatial inertia about the body origin.
    pub inertia6: Matrix6<f64>,
}

/// A named frame rigidly attached to a body (a lumped fixed-joint link).
#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    pub body: BodyId,
    /// Frame pose in the body frame.
    pub placement: Pose,
}

/// A point rigidly attached to a body, e.g. an end-effector tip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPoint {
    pub body: BodyId,
    /// Point in body coordinates (m).
    pub point_body: Vector3<f64>,
}

/// Constant description of the robot.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    /// Bodies in topological order: a parent always precedes its children.
    pub bodies: Vec<Body>,
    pub frames: Vec<Frame>,
    /// Total mass (kg).
    pub total_mass: f64,
}

impl Model {
    /// Number of revolute joints.
    pub fn n_joints(&self) -> usize {
        self.bodies.len() - 1
    }
    /// Configuration size `7 + n_joints`.
    pub fn nq(&self) -> usize {
        7 + self.n_joints()
    }
    /// Velocity (and generalized force) size `6 + n_joints`.
    pub fn nv(&self) -> usize {
        6 + self.n_joints()
    }
    /// Velocity index of body `b`'s joint (`b ≥ 1`).
    #[inline]
    pub fn v_index(b: BodyId) -> usize {
        5 + b
    }
    /// Body of a link or lumped-frame name.
    pub fn body_id(&self, link: &str) -> Option<BodyId> {
        self.bodies
            .iter()
            .position(|b| b.name == link)
            .or_else(|| self.frames.iter().find(|f| f.name == link).map(|f| f.body))
    }
    /// A point given in a link's (or lumped frame's) coordinates, as a
    /// [`BodyPoint`] on the body that carries it.
    pub fn body_point(&self, link: &str, point_link: Vector3<f64>) -> Option<BodyPoint> {
        if let Some(body) = self.bodies.iter().position(|b| b.name == link) {
            return Some(BodyPoint { body, point_body: point_link });
        }
        let f = self.frames.iter().find(|f| f.name == link)?;
        Some(BodyPoint { body: f.body, point_body: f.placement.act_point(&point_link) })
    }
    /// Joint names in coordinate order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.bodies[1..].iter().map(|b| b.joint_name.as_str())
    }
    /// Is `ancestor` on the path from the base to `body` (inclusive)?
    pub fn supports(&self, ancestor: BodyId, body: BodyId) -> bool {
        let mut b = Some(body);
        while let Some(i) = b {
            if i == ancestor {
                return true;
            }
            b = self.bodies[i].parent;
        }
        false
    }

    /// Joint pose relative to the parent for joint angle `theta` (rad).
    #[inline]
    pub fn joint_pose(&self, b: BodyId, theta: f64) -> Pose {
        let body = &self.bodies[b];
        let r = Rotation3::from_axis_angle(&Unit::new_unchecked(body.axis), theta);
        Pose::new(body.placement.rot * r.matrix(), body.placement.trans)
    }

    /// Rigidly attach a point mass `mass_kg` at `point` (e.g. a grasped
    /// payload at an end-effector): its body's inertia, `inertia6` and the
    /// total mass change; nothing else in the tree does.
    pub fn attach_point_mass(&mut self, point: &BodyPoint, mass_kg: f64) {
        let b = &mut self.bodies[point.body];
        let payload = RigidInertia { mass: mass_kg, com: point.point_body, inertia_com: Matrix3::zeros() };
        b.inertia = b.inertia.add_attached(&payload, &Pose::identity());
        b.inertia6 = b.inertia.matrix();
        self.total_mass += mass_kg;
    }

    /// A copy with every body's mass and rotational inertia scaled by
    /// `1 + scale(b)` (the flight side's mismatched model).
    pub fn with_mass_scaling(&self, mut scale: impl FnMut(BodyId) -> (f64, f64)) -> Model {
        let mut m = self.clone();
        for (i, b) in m.bodies.iter_mut().enumerate() {
            let (dm, di) = scale(i);
            b.inertia.mass *= 1.0 + dm;
            b.inertia.inertia_com *= 1.0 + di;
            b.inertia6 = b.inertia.matrix();
        }
        m.total_mass = m.bodies.iter().map(|b| b.inertia.mass).sum();
        m
    }
}

/// Check that a rotational inertia about the CoM is physical: symmetric,
/// positive definite, principal moments obeying the triangle inequality.
pub fn check_inertia(i: &Matrix3<f64>) -> Result<(), &'static str> {
    if !i.iter().all(|x| x.is_finite()) {
        return Err("inertia is not finite");
    }
    if (i - i.transpose()).norm() > 1e-12 * (1.0 + i.norm()) {
        return Err("inertia is not symmetric");
    }
    let eig = i.symmetric_eigenvalues();
    if eig.iter().any(|&e| e <= 0.0) {
        return Err("inertia is not positive definite");
    }
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let tol = 1e-9 * (a + b + c);
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err("principal moments break the triangle inequality");
    }
    Ok(())
}
