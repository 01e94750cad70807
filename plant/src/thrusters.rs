//! A cluster of twelve on-off thrusters on the base, with the allocation of
//! the commanded base force and moment to them (`actuators.onoff.cluster`).
//!
//! **Layout** (base axes, the decoupled four-per-axis cluster): the
//! thrusters firing along base axis i sit at ±d along axis j = i + 1
//! (mod 3), two pushing +e_i and two −e_i. The thruster at r = σ_o d e_j
//! pushing σ_d e_i gives, per newton, the force σ_d e_i and the moment
//! r × σ_d e_i = −σ_o σ_d d e_k (k = i + 2 mod 3). So the x thrusters serve
//! (Fx, Mz), the y thrusters (Fy, Mx) and the z thrusters (Fz, My); the two
//! thrusters at the same place push opposite ways, and firing both is pure
//! waste, so each such *pair* is one three-level valve channel: +1 opens
//! the one pushing +e_i, −1 the one pushing −e_i.
//!
//! **Allocation** (least propellant): for force f along i and moment m
//! about k, pair σ_o is asked for n_σ = f/2 − σ_o m/(2d) (N, signed). The
//! pairs' sum is f and −d times their difference is m, and the thrust
//! spent, |n₊| + |n₋| = max(|f|, |m|/d), is the least any allocation can
//! spend: a newton of thrust gives at most 1 N along i and d N·m about k.
//!
//! **Valves**: each pair is an [`OnOff`] channel of amplitude = the rated
//! thrust, with its Schmitt trigger, minimum on- and off-times and delay.
//! The propellant figure is Σ thrust × time open over the twelve valves
//! (N·s), which, unlike the net base impulse, counts the firings that
//! make moments.

use crate::actuators::{OnOff, OnOffParams};

/// Base force axis i's moment axis: (i + 2) mod 3.
const fn moment_axis(i: usize) -> usize {
    (i + 2) % 3
}

/// Offset sign of pair `p` (0 → +d, 1 → −d).
const SIGMA_O: [f64; 2] = [1.0, -1.0];

/// Signed thrust demands (N) of the two pairs serving force `f_n` along a
/// base axis and moment `m_nm` about its moment axis, lever arm `arm_m`:
/// the least-propellant allocation of the module doc.
pub fn pair_demands(f_n: f64, m_nm: f64, arm_m: f64) -> [f64; 2] {
    SIGMA_O.map(|s| 0.5 * f_n - s * 0.5 * m_nm / arm_m)
}

/// The least thrust (N) that makes the base wrench `w` (force N, moment
/// N·m, base axes) with throttleable thrusters of this layout: Σ_i
/// max(|F_i|, |M_k|/d). Integrated along the plan it is the propellant
/// figure's nominal.
pub fn least_thrust_n(w: &[f64; 6], arm_m: f64) -> f64 {
    (0..3).map(|i| w[i].abs().max(w[3 + moment_axis(i)].abs() / arm_m)).sum()
}

/// The twelve thrusters as placed: position (m) and unit direction, base
/// axes, pair by pair (pair 2i + p holds the +e_i thruster, then the −e_i
/// one). For checks and the 3-D view; the cluster itself runs on the pair
/// map above.
pub fn layout(arm_m: f64) -> [([f64; 3], [f64; 3]); 12] {
    std::array::from_fn(|t| {
        let (pair, minus) = (t / 2, t % 2);
        let (i, p) = (pair / 2, pair % 2);
        let mut r = [0.0; 3];
        r[(i + 1) % 3] = SIGMA_O[p] * arm_m;
        let mut d = [0.0; 3];
        d[i] = if minus == 0 { 1.0 } else { -1.0 };
        (r, d)
    })
}

/// Twelve thrusters in six valve pairs.
#[derive(Clone, Debug)]
pub struct Cluster {
    /// Lever arm d (m).
    pub arm_m: f64,
    /// Rated thrust of each thruster (N).
    pub thrust_n: f64,
    /// Pair 2i + p: axis i, offset sign SIGMA_O[p].
    pairs: [OnOff; 6],
    /// Σ thrust × time open over the twelve valves (N·s).
    pub propellant_ns: f64,
}

impl Cluster {
    /// Each thruster's valve is `valve` (Schmitt levels, minimum times,
    /// delay); its amplitude is the rated thrust (N).
    pub fn new(arm_m: f64, valve: OnOffParams) -> Self {
        Self { arm_m, thrust_n: valve.amplitude, pairs: std::array::from_fn(|_| OnOff::new(valve)), propellant_ns: 0.0 }
    }

    /// The largest force (N) and moment (N·m) per base axis: two thrusters.
    pub fn axis_capacity(&self) -> [f64; 6] {
        msgs::config::ClusterConfig { thrust_n: self.thrust_n, arm_m: self.arm_m }.axis_capacity()
    }

    /// Allocate the commanded base wrench `command` (6: force N, moment
    /// N·m, base axes) for `dt` (s) and write the wrench the open valves
    /// make into `applied` (6). A non-finite entry asks its pairs for 0.
    pub fn apply(&mut self, command: &[f64], dt: f64, applied: &mut [f64]) {
        for i in 0..3 {
            let k = moment_axis(i);
            let n = pair_demands(command[i], command[3 + k], self.arm_m);
            let y = [self.pairs[2 * i].apply(n[0], dt), self.pairs[2 * i + 1].apply(n[1], dt)];
            applied[i] = y[0] + y[1];
            applied[3 + k] = -self.arm_m * (SIGMA_O[0] * y[0] + SIGMA_O[1] * y[1]);
            self.propellant_ns += (y[0].abs() + y[1].abs()) * dt;
        }
    }

    /// Valve events of the four thrusters firing along each base axis.
    pub fn switches_per_axis(&self) -> [u64; 3] {
        std::array::from_fn(|i| self.pairs[2 * i].switches + self.pairs[2 * i + 1].switches)
    }

    /// Each pair's valve level: +1 (the +e_i thruster open), 0, −1.
    pub fn levels(&self) -> [i8; 6] {
        std::array::from_fn(|p| self.pairs[p].valve_level())
    }

    pub fn reset(&mut self) {
        self.pairs.iter_mut().for_each(OnOff::reset);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use proptest::prelude::*;

    const VALVE: OnOffParams = OnOffParams {
        amplitude: 0.0,
        on_fraction: 0.5,
        off_fraction: 0.25,
        min_on_s: 0.0,
        min_off_s: 0.0,
        delay_s: 0.0,
    };

    /// The wrench of the valves open at `levels`, summed thruster by
    /// thruster from the physical layout: Σ F (d_t; r_t × d_t).
    fn wrench_of_layout(levels: [i8; 6], thrust_n: f64, arm_m: f64) -> [f64; 6] {
        let mut w = [0.0; 6];
        for (t, (r, d)) in layout(arm_m).iter().enumerate() {
            let open = match (levels[t / 2], t % 2) {
                (1, 0) | (-1, 1) => 1.0,
                _ => 0.0,
            };
            let (r, d) = (Vector3::from(*r), Vector3::from(*d) * thrust_n * open);
            let m = r.cross(&d);
            for a in 0..3 {
                w[a] += d[a];
                w[3 + a] += m[a];
            }
        }
        w
    }

    proptest! {
        /// The allocation makes the wrench asked for, at the least thrust
        /// (the lower bound max(|f|, |m|/d) reached).
        #[test]
        fn the_allocation_makes_the_wrench_at_the_least_thrust(f in -10.0f64..10.0, m in -5.0f64..5.0, arm in 0.05f64..1.0) {
            let n = pair_demands(f, m, arm);
            prop_assert!((n[0] + n[1] - f).abs() <= 1e-12 * (1.0 + f.abs()));
            prop_assert!((-arm * (n[0] - n[1]) - m).abs() <= 1e-12 * (1.0 + m.abs() + f.abs() * arm));
            let spent = n[0].abs() + n[1].abs();
            prop_assert!((spent - f.abs().max(m.abs() / arm)).abs() <= 1e-12 * (1.0 + spent));
        }

        /// Whatever the commands, the cluster applies exactly the wrench its
        /// open thrusters make where they are placed (the pair map is the
        /// layout's), and the propellant is thrust × open time.
        #[test]
        fn the_applied_wrench_is_that_of_the_open_thrusters(commands in proptest::collection::vec(proptest::array::uniform6(-3.0f64..3.0), 1..60), arm in 0.1f64..0.6, min_on in 0usize..4) {
            let dt = 1e-3;
            let thrust = 0.8;
            let mut c = Cluster::new(arm, OnOffParams { amplitude: thrust, min_on_s: min_on as f64 * dt, ..VALVE });
            let mut applied = [0.0; 6];
            let mut open_s = 0.0;
            for u in &commands {
                c.apply(u, dt, &mut applied);
                let expect = wrench_of_layout(c.levels(), thrust, arm);
                for a in 0..6 {
                    prop_assert!((applied[a] - expect[a]).abs() < 1e-12, "axis {}: {:?} vs {:?}", a, applied, expect);
                }
                open_s += c.levels().iter().filter(|&&l| l != 0).count() as f64 * dt;
            }
            prop_assert!((c.propellant_ns - thrust * open_s).abs() < 1e-12);
        }
    }

    /// A pure moment about z opens one +x and one −x thruster at opposite
    /// offsets: no net force, moment 2 d F.
    #[test]
    fn a_pure_moment_fires_a_couple() {
        let mut c = Cluster::new(0.3, OnOffParams { amplitude: 1.0, ..VALVE });
        let mut w = [0.0; 6];
        c.apply(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.6], 1e-3, &mut w);
        assert_eq!(c.levels(), [-1, 1, 0, 0, 0, 0]);
        assert_eq!(w[0], 0.0);
        assert!((w[5] - 0.6).abs() < 1e-12, "{w:?}");
        assert!((c.propellant_ns - 2e-3).abs() < 1e-15);
        assert_eq!(c.switches_per_axis(), [2, 0, 0]);
        assert_eq!(least_thrust_n(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.6], 0.3), 2.0);
        // A non-finite command asks for nothing; the valves close.
        c.apply(&[f64::NAN; 6], 1e-3, &mut w);
        assert_eq!(w, [0.0; 6]);
    }
}
