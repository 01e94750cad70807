//! Spatial algebra in the `[linear; angular]` ordering used throughout the
//! stack (docs/design/reference.md §2: base twist `[v_lin, w_ang]`).
//!
//! A motion vector `m = [v; w]` is the velocity `v` of the point at the frame
//! origin plus the angular velocity `w`, both in the frame's axes. A force
//! vector `f = [f; n]` is a force `f` and the moment `n` about the frame
//! origin. Frames are right-handed; a [`Pose`] maps child coordinates to
//! parent coordinates.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Motion vector `[v_lin; w_ang]` (m/s, rad/s) or its derivative.
pub type Motion = Vector6<f64>;
/// Force vector `[force; moment about origin]` (N, N·m).
pub type Force = Vector6<f64>;

/// Linear part of a spatial vector.
#[inline]
pub fn lin(m: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(m[0], m[1], m[2])
}

/// Angular part of a spatial vector.
#[inline]
pub fn ang(m: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(m[3], m[4], m[5])
}

/// Stack a linear and an angular part.
#[inline]
pub fn spatial(l: Vector3<f64>, a: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(l[0], l[1], l[2], a[0], a[1], a[2])
}

/// Skew-symmetric matrix with `skew(a) * b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// Motion cross product `m × x` (derivative of `x` in a frame moving with `m`).
#[inline]
pub fn cross_motion(m: &Motion, x: &Motion) -> Motion {
    let (v, w) = (lin(m), ang(m));
    let (xv, xw) = (lin(x), ang(x));
    spatial(w.cross(&xv) + v.cross(&xw), w.cross(&xw))
}

/// Force cross product `m ×* f`.
#[inline]
pub fn cross_force(m: &Motion, f: &Force) -> Force {
    let (v, w) = (lin(m), ang(m));
    let (ff, fn_) = (lin(f), ang(f));
    spatial(w.cross(&ff), w.cross(&fn_) + v.cross(&ff))
}

/// Rigid transform: child coordinates to parent coordinates,
/// `x_parent = rot * x_child + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation child → parent.
    pub rot: Matrix3<f64>,
    /// Child origin in parent coordinates (m).
    pub trans: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    pub fn identity() -> Self {
        Self { rot: Matrix3::identity(), trans: Vector3::zeros() }
    }

    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }

    /// `self * other`: first `other` (grandchild → child), then `self`.
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose { rot: self.rot * other.rot, trans: self.rot * other.trans + self.trans }
    }

    #[inline]
    pub fn inverse(&self) -> Pose {
        let rt = self.rot.transpose();
        Pose { rot: rt, trans: -(rt * self.trans) }
    }

    /// Point from child to parent coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }

    /// Motion vector from child to parent coordinates.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rot * ang(m);
        spatial(self.rot * lin(m) + self.trans.cross(&w), w)
    }

    /// Motion vector from parent to child coordinates.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        let (v, w) = (lin(m), ang(m));
        let rt = self.rot.transpose();
        spatial(rt * (v - self.trans.cross(&w)), rt * w)
    }

    /// Force vector from child to parent coordinates.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let ff = self.rot * lin(f);
        spatial(ff, self.rot * ang(f) + self.trans.cross(&ff))
    }

    /// Force vector from parent to child coordinates.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        let (ff, n) = (lin(f), ang(f));
        let rt = self.rot.transpose();
        spatial(rt * ff, rt * (n - self.trans.cross(&ff)))
    }

    /// 6×6 matrix of [`Pose::inv_act_motion`] (parent → child motion
    /// transform, Featherstone's `X`). Its transpose maps child forces to the
    /// parent.
    pub fn inv_motion_matrix(&self) -> Matrix6<f64> {
        let rt = self.rot.transpose();
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-(rt * skew(&self.trans))));
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
        x
    }

    /// Congruence `Xᵀ I X` with `X = self.inv_motion_matrix()`: a symmetric
    /// spatial inertia given in child coordinates, expressed in parent
    /// coordinates. Written on 3×3 blocks using the symmetry
    /// `I = [[A, B], [Bᵀ, D]]`: 9 block products instead of two 6×6 ones.
    pub fn inertia_to_parent(&self, i: &Matrix6<f64>) -> Matrix6<f64> {
        let r = &self.rot;
        let rt = r.transpose();
        // Rotate: blockdiag(R) I blockdiag(Rᵀ).
        let a = r * i.fixed_view::<3, 3>(0, 0) * rt;
        let b = r * i.fixed_view::<3, 3>(0, 3) * rt;
        let d = r * i.fixed_view::<3, 3>(3, 3) * rt;
        // Shift the reference point by p, P = skew(p): with M = B − A P,
        // Xᵀ I X = [[A, M], [Mᵀ, D + P M − Bᵀ P]].
        let p = skew(&self.trans);
        let m = b - a * p;
        let lower = d + p * m - b.transpose() * p;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&m);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&m.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&lower);
        out
    }
}

/// Rigid-body inertia: mass, centre of mass and rotational inertia about the
/// centre of mass, all in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// kg
    pub mass: f64,
    /// Centre of mass in body coordinates (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the CoM, body axes (kg·m²).
    pub inertia_com: Matrix3<f64>,
}

impl RigidInertia {
    pub fn zero() -> Self {
        Self { mass: 0.0, com: Vector3::zeros(), inertia_com: Matrix3::zeros() }
    }

    /// Momentum `I m` of the body moving with motion `m` (body coordinates).
    #[inline]
    pub fn momentum(&self, m: &Motion) -> Force {
        let (v, w) = (lin(m), ang(m));
        let vc = v + w.cross(&self.com); // velocity of the CoM
        let p = self.mass * vc;
        spatial(p, self.inertia_com * w + self.com.cross(&p))
    }

    /// 6×6 spatial inertia in `[lin; ang]` ordering about the body origin.
    pub fn matrix(&self) -> Matrix6<f64> {
        let c = skew(&self.com);
        let m = self.mass;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m * c));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(m * c));
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&(self.inertia_com - m * c * c));
        out
    }

    /// This inertia, rigidly attached at `pose` (its frame in ours), added to
    /// ours: used to lump fixed-joint links into their parent.
    pub fn add_attached(&self, other: &RigidInertia, pose: &Pose) -> RigidInertia {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return *self;
        }
        let c_other = pose.act_point(&other.com);
        let com = (self.mass * self.com + other.mass * c_other) / m;
        // Parallel-axis theorem about the new CoM.
        let shift = |mass: f64, d: Vector3<f64>| mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
        let i_other = pose.rot * other.inertia_com * pose.rot.transpose();
        let inertia_com =
            self.inertia_com + shift(self.mass, self.com - com) + i_other + shift(other.mass, c_other - com);
        RigidInertia { mass: m, com, inertia_com }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn pose() -> Pose {
        let r = Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        Pose::new(r, Vector3::new(0.4, -0.2, 0.9))
    }

    #[test]
    fn transforms_match_matrices() {
        let x = pose();
        let m = Motion::new(0.1, 0.2, -0.3, 0.5, -0.4, 0.7);
        let f = Force::new(1.0, -2.0, 0.5, 0.3, 0.2, -0.1);
        let xm = x.inv_motion_matrix();
        assert!((xm * m - x.inv_act_motion(&m)).norm() < 1e-12);
        assert!((xm.transpose() * f - x.act_force(&f)).norm() < 1e-12);
        assert!((x.act_motion(&x.inv_act_motion(&m)) - m).norm() < 1e-12);
        assert!((x.act_force(&x.inv_act_force(&f)) - f).norm() < 1e-12);
        // Power is frame-invariant.
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-12);
    }

    #[test]
    fn inertia_congruence_matches_matrix_product() {
        let x = pose();
        let body = RigidInertia {
            mass: 3.0,
            com: Vector3::new(0.1, 0.2, -0.3),
            inertia_com: Matrix3::new(0.5, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.3),
        };
        let i = body.matrix();
        let xm = x.inv_motion_matrix();
        assert!((x.inertia_to_parent(&i) - xm.transpose() * i * xm).norm() < 1e-12);
        let m = Motion::new(0.1, 0.2, -0.3, 0.5, -0.4, 0.7);
        assert!((i * m - body.momentum(&m)).norm() < 1e-12);
        // Lumping a body into an empty one gives the same spatial inertia.
        let lumped = RigidInertia::zero().add_attached(&body, &x);
        assert!((lumped.matrix() - x.inertia_to_parent(&i)).norm() < 1e-12);
    }
}
