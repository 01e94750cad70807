//! Energy bookkeeping on the truth (docs/design/reference.md §4.5): per actuator
//! `E_k = ∫ |u_k · ẋ_k| dt`, with `ẋ_k` the actuator's own velocity (base
//! force axes: base-origin velocity in base axes; base moments: body angular
//! rate; joints: joint rate), and the base impulses `∫ |u_k| dt`.

use dynamics::integrator::Rk4;

#[derive(Clone, Debug, PartialEq)]
pub struct EnergyMeter {
    /// Energy per actuator (J).
    pub per_actuator_j: Vec<f64>,
    /// ∫|F_k| dt per base force axis (N·s).
    pub impulse_ns: [f64; 3],
    /// ∫|n_k| dt per base moment axis (N·m·s).
    pub angular_impulse_nms: [f64; 3],
}

impl EnergyMeter {
    pub fn new(n_actuators: usize) -> Self {
        Self { per_actuator_j: vec![0.0; n_actuators], impulse_ns: [0.0; 3], angular_impulse_nms: [0.0; 3] }
    }

    /// Account one RK4 step of length `dt` with `applied` held: the power
    /// `|u_k v_k|` is integrated with the step's own stage velocities
    /// (Simpson weights), so it is as accurate as the state.
    pub fn account(&mut self, applied: &[f64], rk4: &Rk4, dt: f64) {
        for (k, (e, u)) in self.per_actuator_j.iter_mut().zip(applied).enumerate() {
            let s = rk4.stage_v[0][k].abs()
                + 2.0 * rk4.stage_v[1][k].abs()
                + 2.0 * rk4.stage_v[2][k].abs()
                + rk4.stage_v[3][k].abs();
            *e += u.abs() * s * dt / 6.0;
        }
        for k in 0..3 {
            self.impulse_ns[k] += applied[k].abs() * dt;
            self.angular_impulse_nms[k] += applied[3 + k].abs() * dt;
        }
    }

    /// Total energy (J).
    pub fn total_j(&self) -> f64 {
        self.per_actuator_j.iter().sum()
    }

    /// Total thruster impulse Σ_k ∫|F_k| dt (N·s).
    pub fn thruster_impulse_ns(&self) -> f64 {
        self.impulse_ns.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics::integrator::State;
    use dynamics::model::Model;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;
    /// sffr14's joints.
    const N_JOINTS: usize = 8;

    /// Pushing the robot from rest with a constant base force: the meter's
    /// energy equals the kinetic energy gained, all on that one actuator.
    #[test]
    fn energy_of_a_known_signal() {
        let m = Model::sffr14();
        let mut rk4 = Rk4::new(&m);
        let mut s = State::at_rest(&m, &[0.0; N_JOINTS]);
        let mut meter = EnergyMeter::new(N);
        let mut u = [0.0; N];
        u[0] = 2.0; // 2 N along base x: straight-line push of the whole robot
        let dt = 1e-3;
        for _ in 0..1000 {
            rk4.step(&m, &mut s, &u, dt).unwrap();
            meter.account(&u, &rk4, dt);
        }
        // Work = kinetic energy gained; all of it through actuator 0.
        let mut data = dynamics::data::Data::new(&m);
        dynamics::kinematics::forward_kinematics(&m, &mut data, s.q.as_slice(), s.v.as_slice());
        let ke = dynamics::centroidal::kinetic_energy(&m, &data);
        assert!((meter.per_actuator_j[0] - ke).abs() < 1e-9 * ke, "{} vs {}", meter.per_actuator_j[0], ke);
        assert!(meter.per_actuator_j[1..].iter().all(|&e| e.abs() < 1e-12));
        assert!((meter.impulse_ns[0] - 2.0).abs() < 1e-12);
        assert!((meter.thruster_impulse_ns() - 2.0).abs() < 1e-12);
    }
}
