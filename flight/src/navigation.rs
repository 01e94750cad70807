//! The navigation filter: what the law sees of the vehicle, from the
//! sensor frames alone. Each position-like reading is fused with the rate
//! measured beside it by a complementary filter,
//!
//! ```text
//! x⁻ = x̂(t−T) + T·(ẋ_m(t−T) + ẋ_m(t))/2      (trapezoidal: exact for a constant jerk up to T³/12 ẍ̇)
//! x̂(t) = x⁻ + α·(x_m(t) − x⁻),  α = 1 − e^(−T/τ)
//! ```
//!
//! so the position's noise is averaged over τ while the motion comes, with
//! no lag, from the rate. With white noise σ_x on the position and σ_ẋ on
//! the rate the error variance is about `(σ_ẋ²T² + α²σ_x²) / 2α`, least at
//! `α ≈ σ_ẋT / σ_x`, i.e. `τ ≈ σ_x / σ_ẋ`, where the position error is
//! `≈ √(σ_x σ_ẋ T)`. Channels: base position (rate `R v_body`),
//! end-effector and target-relative positions (inertial velocities), base
//! attitude (the same on SO(3): body rates integrated on the quaternion,
//! the rotation to the star tracker's reading scaled by α), the attitudes
//! of the end-effectors an output reads (`pose`; the same, the turn
//! applied on the left as their rates are inertial) and the joint angles. Rates pass through as measured. τ = 0 leaves a channel raw.
//!
//! From its first frame the filter uses `α_k = max(α, 1/(k+1))` at the
//! k-th frame: the running mean of the predictions while fewer than τ/T
//! frames have come (what a Kalman filter started from an uninformative
//! prior does), so the first frame's noise is averaged away at once
//! instead of decaying over τ — a decaying start error is what the target
//! fit before release would read as a velocity.

use msgs::config::Navigation as NavigationParams;
use msgs::{Measurement, EE_MAX};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// A frame further than this from the last one restarts the filter (a gap, not a period).
const MAX_STEP_S: f64 = 1.0;

#[derive(Clone, Debug)]
pub struct Navigation {
    pub params: NavigationParams,
    /// The end-effectors whose attitude an output reads (`pose`): only
    /// theirs are filtered, the others passed on as measured.
    ee_attitudes: [bool; EE_MAX],
    /// The last frame as the law saw it (filtered positions, raw rates);
    /// `None` before the first frame and after a gap.
    last: Option<Measurement>,
    /// Frames fused since the start or the last reset.
    frames: u64,
}

/// α of a channel at its k-th frame (k ≥ 1), `None` when the channel is raw.
fn gain(dt: f64, tau: f64, k: u64) -> Option<f64> {
    (tau > 0.0).then(|| (1.0 - (-dt / tau).exp()).max(1.0 / (k as f64 + 1.0)))
}

/// The prediction `pred` moved the fraction `a` of the way to the
/// measured attitude `meas` (a unit quaternion `[x, y, z, w]`).
fn toward(pred: UnitQuaternion<f64>, meas: &[f64; 4], a: f64) -> [f64; 4] {
    let to_meas = (pred.inverse() * unit_quat(meas)).scaled_axis();
    let q = pred * UnitQuaternion::from_scaled_axis(to_meas * a);
    [q.i, q.j, q.k, q.w]
}

/// One complementary step of a 3-vector.
fn fuse3(prev: &[f64; 3], rate_prev: &Vector3<f64>, rate: &Vector3<f64>, meas: &[f64; 3], dt: f64, a: f64) -> [f64; 3] {
    std::array::from_fn(|k| {
        let pred = prev[k] + dt * 0.5 * (rate_prev[k] + rate[k]);
        pred + a * (meas[k] - pred)
    })
}

fn v3(x: &[f64]) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

fn unit_quat(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
}

impl Navigation {
    /// Filtering the attitudes of the end-effectors `posed` (those an
    /// output reads; see [`reference::Layout::posed_arms`]).
    pub fn new(params: NavigationParams, posed: impl IntoIterator<Item = usize>) -> Self {
        let mut ee_attitudes = [false; EE_MAX];
        posed.into_iter().for_each(|e| ee_attitudes[e] = true);
        Self { params, ee_attitudes, last: None, frames: 0 }
    }

    /// Any channel filtered.
    pub fn enabled(&self) -> bool {
        let p = &self.params;
        p.position_tau_s > 0.0 || p.attitude_tau_s > 0.0 || p.joint_tau_s > 0.0
    }

    /// Forget the estimate: the next frame is taken as it is (after a gap).
    pub fn reset(&mut self) {
        self.last = None;
        self.frames = 0;
    }

    /// The frame the law uses for `m`: its positions and attitude filtered,
    /// everything else as measured. The first frame (and the first after a
    /// gap or a step of more than 1 s) is passed through and starts the filter.
    pub fn filter(&mut self, m: &Measurement) -> Measurement {
        let mut out = *m;
        if let Some(prev) = &self.last {
            let dt = m.time_s - prev.time_s;
            if dt > 0.0 && dt <= MAX_STEP_S {
                self.step(prev, m, dt, &mut out);
            } else {
                self.frames = 0;
            }
        }
        // An estimate that is not finite is never carried on.
        self.last = out.is_finite().then_some(out);
        self.frames = if self.last.is_some() { self.frames + 1 } else { 0 };
        out
    }

    fn step(&self, prev: &Measurement, m: &Measurement, dt: f64, out: &mut Measurement) {
        let (p, k) = (&self.params, self.frames);
        if let Some(a) = gain(dt, p.attitude_tau_s, k) {
            let w = 0.5 * (v3(&prev.base_twist[3..]) + v3(&m.base_twist[3..]));
            let pred = unit_quat(&prev.base_quat_xyzw) * UnitQuaternion::from_scaled_axis(w * dt);
            out.base_quat_xyzw = toward(pred, &m.base_quat_xyzw, a);
            for e in (0..m.ee_quat_xyzw.len()).filter(|&e| self.ee_attitudes[e]) {
                // The end-effectors' rates are inertial: the turn is applied on the left.
                let w = 0.5 * (v3(&prev.ee_rate_radps[e]) + v3(&m.ee_rate_radps[e]));
                let pred = UnitQuaternion::from_scaled_axis(w * dt) * unit_quat(&prev.ee_quat_xyzw[e]);
                out.ee_quat_xyzw[e] = toward(pred, &m.ee_quat_xyzw[e], a);
            }
        }
        if let Some(a) = gain(dt, p.position_tau_s, k) {
            // C0's inertial velocity from the body one, each with its own (filtered) attitude.
            let rate = |f: &Measurement| unit_quat(&f.base_quat_xyzw) * v3(&f.base_twist[..3]);
            out.base_position_m = fuse3(&prev.base_position_m, &rate(prev), &rate(out), &m.base_position_m, dt, a);
            for e in 0..m.ee_position_m.len() {
                out.ee_position_m[e] = fuse3(
                    &prev.ee_position_m[e],
                    &v3(&prev.ee_velocity_mps[e]),
                    &v3(&m.ee_velocity_mps[e]),
                    &m.ee_position_m[e],
                    dt,
                    a,
                );
            }
            out.target_rel_position_m = fuse3(
                &prev.target_rel_position_m,
                &v3(&prev.target_rel_velocity_mps),
                &v3(&m.target_rel_velocity_mps),
                &m.target_rel_position_m,
                dt,
                a,
            );
        }
        if let Some(a) = gain(dt, p.joint_tau_s, k) {
            for k in 0..m.joint_angle_rad.len() {
                let pred = prev.joint_angle_rad[k] + dt * 0.5 * (prev.joint_rate_radps[k] + m.joint_rate_radps[k]);
                out.joint_angle_rad[k] = pred + a * (m.joint_angle_rad[k] - pred);
            }
        }
    }
}

reference::state_fields!(Navigation { last, frames } unsaved { params, ee_attitudes });

#[cfg(test)]
mod tests {
    use super::*;
    /// sffr14's joints.
    const N_JOINTS: usize = 8;
    use msgs::Bounded;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const T: f64 = 0.004;

    fn on() -> Navigation {
        Navigation::new(NavigationParams { position_tau_s: 10.0, attitude_tau_s: 4.0, joint_tau_s: 0.04 }, [1])
    }

    /// A frame of a motion with constant acceleration `acc` (target, end-effectors,
    /// joints) and constant body rate `w` (base), plus noise of σ `sx` on positions and `sv` on rates.
    fn frame(t: f64, acc: f64, w: [f64; 3], sx: f64, sv: f64, rng: &mut ChaCha8Rng) -> Measurement {
        let mut n = |s: f64| if s > 0.0 { s * (rng.random::<f64>() - 0.5) * 12f64.sqrt() } else { 0.0 };
        let x = 0.1 + 0.01 * t + 0.5 * acc * t * t;
        let v = 0.01 + acc * t;
        let q = UnitQuaternion::from_scaled_axis(Vector3::from(w) * t);
        let mut m = Measurement { time_s: t, ..Measurement::zeroed(msgs::Dims::new(N_JOINTS, 2).unwrap()) };
        m.base_quat_xyzw = [q.i, q.j, q.k, q.w];
        // The hands turn with the base: their inertial rate is its.
        for e in 0..2 {
            m.ee_quat_xyzw[e] = m.base_quat_xyzw;
            m.ee_rate_radps[e] = (q * Vector3::from(w)).into();
        }
        for k in 0..3 {
            m.base_twist[3 + k] = w[k] + n(sv);
            m.target_rel_position_m[k] = x + n(sx);
            m.target_rel_velocity_mps[k] = v + n(sv);
            m.ee_position_m[0][k] = -x + n(sx);
            m.ee_velocity_mps[0][k] = -v + n(sv);
        }
        for k in 0..N_JOINTS {
            m.joint_angle_rad[k] = x + n(sx);
            m.joint_rate_radps[k] = v + n(sv);
        }
        if sx > 0.0 {
            let d = Vector3::new(n(sx), n(sx), n(sx));
            let qn = q * UnitQuaternion::from_scaled_axis(d);
            m.base_quat_xyzw = [qn.i, qn.j, qn.k, qn.w];
        }
        m
    }

    proptest! {
        /// Exact readings of a motion the trapezoid integrates exactly
        /// (constant acceleration, constant body rate) come out unchanged.
        #[test]
        fn exact_readings_pass_unchanged(acc in -1e-2f64..1e-2, w in prop::array::uniform3(-0.1f64..0.1)) {
            let mut nav = on();
            let mut rng = ChaCha8Rng::seed_from_u64(0);
            for k in 0..500 {
                let m = frame(k as f64 * T, acc, w, 0.0, 0.0, &mut rng);
                let f = nav.filter(&m);
                prop_assert!((f.target_rel_position_m[0] - m.target_rel_position_m[0]).abs() < 1e-12);
                prop_assert!((f.joint_angle_rad[3] - m.joint_angle_rad[3]).abs() < 1e-12);
                // |imaginary part| of the relative rotation: half its angle, without acos's loss near 0.
                prop_assert!((unit_quat(&f.base_quat_xyzw).inverse() * unit_quat(&m.base_quat_xyzw)).imag().norm() < 1e-12);
                prop_assert!((unit_quat(&f.ee_quat_xyzw[1]).inverse() * unit_quat(&m.ee_quat_xyzw[1])).imag().norm() < 1e-12);
            }
        }
    }

    /// White noise σ_x on positions and σ_ẋ on rates with τ = σ_x/σ_ẋ:
    /// the position error falls to about √(σ_x σ_ẋ T) (here 2e-6 of 1e-4),
    /// from the first frames on (the running-mean start).
    #[test]
    fn noise_is_averaged_from_the_start() {
        let (sx, sv) = (1e-4, 1e-5);
        let mut nav = on();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut sq_early, mut sq_late, mut n_early, mut n_late) = (0.0, 0.0, 0, 0);
        for k in 0..20_000 {
            let t = k as f64 * T;
            let m = frame(t, 1e-3, [0.01, 0.0, -0.02], sx, sv, &mut rng);
            let f = nav.filter(&m);
            let e = f.target_rel_position_m[1] - (0.1 + 0.01 * t + 0.5e-3 * t * t);
            if (250..2500).contains(&k) {
                sq_early += e * e;
                n_early += 1;
            } else if k >= 2500 {
                sq_late += e * e;
                n_late += 1;
            }
        }
        let (early, late) = ((sq_early / n_early as f64).sqrt(), (sq_late / n_late as f64).sqrt());
        assert!(late < 5e-6, "steady RMS {late:e} (raw 1e-4)");
        assert!(early < 1e-5, "RMS over 1-10 s {early:e}: the start is averaged, not left to decay over τ");
    }

    /// Only the attitudes an output reads are filtered: end-effector 1's
    /// (posed in `on`) is smoothed, end-effector 0's passes as measured.
    #[test]
    fn only_the_posed_end_effectors_attitudes_are_filtered() {
        let mut nav = on();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for k in 0..50 {
            let mut m = frame(k as f64 * T, 0.0, [0.01, 0.0, 0.0], 1e-4, 1e-5, &mut rng);
            m.ee_quat_xyzw = Bounded::from_slice(&[m.base_quat_xyzw; 2]).unwrap();
            let f = nav.filter(&m);
            assert_eq!(f.ee_quat_xyzw[0], m.ee_quat_xyzw[0], "frame {k}: no output reads end-effector 0's attitude");
            if k > 0 {
                assert_ne!(f.ee_quat_xyzw[1], m.ee_quat_xyzw[1], "frame {k}: end-effector 1's is filtered");
            }
        }
    }

    /// A gap restarts the filter on the next frame as measured; a
    /// non-finite frame is passed on but never carried into the next.
    #[test]
    fn gaps_and_bad_frames_restart_it() {
        let mut nav = on();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for k in 0..100 {
            nav.filter(&frame(k as f64 * T, 0.0, [0.0; 3], 1e-4, 1e-5, &mut rng));
        }
        let late = frame(5.0, 0.0, [0.0; 3], 1e-4, 1e-5, &mut rng);
        assert_eq!(nav.filter(&late), late, "after a 4.6 s gap the frame is taken as it is");
        let mut bad = frame(5.0 + T, 0.0, [0.0; 3], 1e-4, 1e-5, &mut rng);
        bad.target_rel_velocity_mps[0] = f64::NAN;
        assert!(!nav.filter(&bad).is_finite());
        let next = frame(5.0 + 2.0 * T, 0.0, [0.0; 3], 1e-4, 1e-5, &mut rng);
        assert_eq!(nav.filter(&next), next, "a NaN is not carried on");
        nav.reset();
        let again = frame(5.0 + 3.0 * T, 0.0, [0.0; 3], 1e-4, 1e-5, &mut rng);
        assert_eq!(nav.filter(&again), again);
    }
}
