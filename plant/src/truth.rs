//! The plant's truth stepping: actuators, then the disturbances, then RK4
//! with the generalized force held, then energy bookkeeping. Shared by the
//! plant process and the in-process simulator. [`Truth::step`] is one
//! actuator tick (the realtime plant); [`Truth::advance`] a control period
//! whose commands are known (lockstep), integrated in as few RK4 steps as
//! the actuators' outputs allow.

use crate::actuators::ActuatorBank;
use crate::disturbance::Disturbance;
use crate::energy::EnergyMeter;
use crate::target::Target;
use dynamics::aba::DynamicsError;
use dynamics::integrator::{Rk4, State};
use dynamics::model::Model;
use nalgebra::DVector;

#[derive(Clone, Debug)]
pub struct Truth {
    pub model: Model,
    pub state: State,
    pub actuators: ActuatorBank,
    pub energy: EnergyMeter,
    pub target: Target,
    /// Simulated time (s): `ticks × dt`, not a running sum, so that a
    /// phase switch at a whole time lands on the same cycle at any plant
    /// rate (1 000 sums of 1 ms are not 1 s).
    pub time_s: f64,
    /// Actuator ticks of `dt` so far.
    pub ticks: u64,
    /// Outputs applied over the last step, actuator order.
    pub applied: DVector<f64>,
    /// What the actuators deliver to the robot (`applied` through the
    /// thrust misalignment); the energy is this force's work.
    pub delivered: DVector<f64>,
    /// Unmodelled disturbances (off unless the mission sets them).
    pub disturbance: Option<Disturbance>,
    pub rk4: Rk4,
    tau: DVector<f64>,
    backup: State,
}

impl Truth {
    pub fn new(model: Model, state: State, actuators: ActuatorBank, target: Target) -> Self {
        let nv = model.nv();
        assert_eq!(actuators.outputs(), nv, "one actuator output per velocity coordinate");
        Self {
            rk4: Rk4::new(&model),
            backup: state.clone(),
            energy: EnergyMeter::new(nv),
            applied: DVector::zeros(nv),
            delivered: DVector::zeros(nv),
            disturbance: None,
            tau: DVector::zeros(nv),
            model,
            state,
            actuators,
            target,
            time_s: 0.0,
            ticks: 0,
        }
    }

    /// One step of `dt` (s) under `commands` (actuator order). Returns the
    /// outputs really applied. On a dynamics failure the state is unchanged.
    pub fn step(&mut self, commands: &[f64], dt: f64) -> Result<&DVector<f64>, DynamicsError> {
        self.actuators.apply(commands, dt, self.applied.as_mut_slice());
        self.save_state();
        match &mut self.disturbance {
            None => self.hold_applied(),
            Some(d) => {
                if d.at_step(self.time_s, &mut self.model, &mut self.state, &self.target) {
                    tracing::info!(
                        time_s = self.time_s,
                        payload_kg = d.params().payload_kg,
                        "grasp: payload attached to the end-effectors"
                    );
                }
                d.forces(
                    self.applied.as_slice(),
                    self.state.v.as_slice(),
                    self.delivered.as_mut_slice(),
                    self.tau.as_mut_slice(),
                );
            }
        }
        self.integrate(1, dt)?;
        Ok(&self.applied)
    }

    /// `ticks` actuator ticks of `dt` (s) under `commands` held, e.g. one
    /// control period; adds each tick's applied outputs to `applied_sum`.
    ///
    /// The actuators are updated every tick, as [`Truth::step`] does; what
    /// changes is the integration. Without disturbances the generalized
    /// force is the applied outputs, which depend on the commands and the
    /// actuators' own state only, so a run of ticks with equal outputs is
    /// one interval of constant force: it is integrated as RK4 steps of at
    /// most `max_step_s` instead of one step a tick. An on-off valve that
    /// switches mid-period (its minimum on-time ends) or a servo lag ends
    /// the run, so steps still break exactly where the force changes.
    /// With disturbances (velocity-dependent friction, the grasp event)
    /// every tick is its own step. On a dynamics failure the state is that
    /// after the last good step. `dt` must be the same on every call.
    pub fn advance(
        &mut self,
        commands: &[f64],
        dt: f64,
        ticks: usize,
        max_step_s: f64,
        applied_sum: &mut [f64],
    ) -> Result<(), DynamicsError> {
        // Whole ticks per RK4 step; a margin so that 4 ms / 1 ms is 4.
        let per_step = ((max_step_s / dt) * (1.0 + 1e-9)).floor().max(1.0) as usize;
        if self.disturbance.is_some() || per_step == 1 {
            for _ in 0..ticks {
                let a = self.step(commands, dt)?;
                applied_sum.iter_mut().zip(a.iter()).for_each(|(s, a)| *s += a);
            }
            return Ok(());
        }
        // `tau` holds the run's outputs (no disturbance: tau = applied).
        let mut run = 0;
        for _ in 0..ticks {
            self.actuators.apply(commands, dt, self.applied.as_mut_slice());
            applied_sum.iter_mut().zip(self.applied.iter()).for_each(|(s, a)| *s += a);
            if run > 0 && (run == per_step || self.applied != self.tau) {
                self.save_state();
                self.integrate(run, dt)?;
                run = 0;
            }
            if run == 0 {
                self.hold_applied();
            }
            run += 1;
        }
        if run > 0 {
            self.save_state();
            self.integrate(run, dt)?;
        }
        Ok(())
    }

    /// No disturbance: the robot gets exactly the applied outputs.
    fn hold_applied(&mut self) {
        self.delivered.copy_from(&self.applied);
        self.tau.copy_from(&self.applied);
    }

    /// The state [`Truth::integrate`] falls back to on a failure.
    fn save_state(&mut self) {
        self.backup.q.copy_from(&self.state.q);
        self.backup.v.copy_from(&self.state.v);
    }

    /// One RK4 step of `ticks × dt` under `tau` held, the energy of
    /// `delivered` over it; on a failure the saved state is restored.
    fn integrate(&mut self, ticks: usize, dt: f64) -> Result<(), DynamicsError> {
        let h = ticks as f64 * dt;
        if let Err(e) = self.rk4.step(&self.model, &mut self.state, self.tau.as_slice(), h) {
            self.state.q.copy_from(&self.backup.q);
            self.state.v.copy_from(&self.backup.v);
            return Err(e);
        }
        self.energy.account(self.delivered.as_slice(), &self.rk4, h);
        self.ticks += ticks as u64;
        self.time_s = self.ticks as f64 * dt;
        Ok(())
    }

    /// The fuel figure (N·s): with a thruster cluster, Σ thrust × time open
    /// over its valves; otherwise Σ over the base force axes of ∫|F| dt.
    pub fn thruster_impulse_ns(&self) -> f64 {
        self.actuators.propellant_ns().unwrap_or_else(|| self.energy.thruster_impulse_ns())
    }

    /// On-off valve events per base channel (zeros for servos).
    pub fn switches(&self) -> [u64; 6] {
        self.actuators.switches()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuators::{OnOffParams, ServoParams};
    use dynamics::integrator::State;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;
    /// sffr14's joints.
    const N_JOINTS: usize = 8;
    use proptest::prelude::*;

    const SERVO: ServoParams = ServoParams { limit: 10.0, threshold: 0.0, resolution: 0.0, lag_s: 0.0 };

    fn truth(onoff: bool) -> Truth {
        let m = Model::sffr14();
        let s = State::at_rest(&m, &[0.3, -0.6, 0.2, 0.5, -0.4, 0.7, 0.1, -0.2]);
        let valve = OnOffParams {
            amplitude: 0.5,
            on_fraction: 0.5,
            off_fraction: 0.25,
            min_on_s: 0.011,
            min_off_s: 0.0,
            delay_s: 0.0,
        };
        let bank = if onoff {
            ActuatorBank::onoff_base([valve; 6], SERVO, N_JOINTS)
        } else {
            ActuatorBank::servo(SERVO, SERVO, SERVO, N_JOINTS)
        };
        let target = Target {
            position_m: nalgebra::Vector3::zeros(),
            velocity_mps: nalgebra::Vector3::zeros(),
            grasp_points_m: [[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]].into(),
        };
        Truth::new(m, s, bank, target)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Integrating a period of held outputs as one RK4 step (or as
        /// steps broken where a valve switches) agrees with one step a
        /// tick to RK4 accuracy, on the same ticks, time, valve events and
        /// impulses; the mean applied outputs are identical.
        #[test]
        fn held_outputs_in_one_step_match_a_step_a_tick(
            cmds in proptest::collection::vec(proptest::collection::vec(-0.6f64..0.6, N), 12),
            onoff in any::<bool>(),
        ) {
            let (dt, ticks) = (1e-3, 4);
            let (mut tick, mut held) = (truth(onoff), truth(onoff));
            for c in &cmds {
                let (mut a, mut b) = ([0.0; N], [0.0; N]);
                tick.advance(c, dt, ticks, dt, &mut a).unwrap();
                held.advance(c, dt, ticks, 4e-3, &mut b).unwrap();
                prop_assert_eq!(a, b);
            }
            prop_assert_eq!(tick.ticks, held.ticks);
            prop_assert_eq!(tick.time_s, held.time_s);
            prop_assert_eq!(tick.switches(), held.switches());
            for (x, y) in tick.state.v.iter().zip(held.state.v.iter()) {
                prop_assert!((x - y).abs() <= 1e-9, "velocity {} vs {}", x, y);
            }
            for (x, y) in tick.state.q.iter().zip(held.state.q.iter()) {
                prop_assert!((x - y).abs() <= 1e-10, "configuration {} vs {}", x, y);
            }
            // Σ∫|u v| dt has a kink where an actuator's velocity reverses;
            // Simpson over 4 ms resolves it less well than over 1 ms. From
            // rest under commands flipping every period (reversals in most
            // periods) that is usually ~0.5 %, and 2.4 % on a case with
            // few actuators commanded (the regression file keeps it); on
            // the missions 1e-8 (tests/it/sim_cli.rs). Accounting a step with
            // the wrong length would be off by 4 ×.
            let (e1, e2) = (tick.energy.total_j(), held.energy.total_j());
            prop_assert!((e1 - e2).abs() <= 5e-2 * e1, "energy {} vs {}", e1, e2);
            for k in 0..3 {
                prop_assert!((tick.energy.impulse_ns[k] - held.energy.impulse_ns[k]).abs() <= 1e-12, "impulse");
            }
        }
    }

    /// The time is ticks × dt: a switch at 40 s falls on the 40 000th 1 ms
    /// tick, as on the 10 000th 4 ms one (a running sum read 39.99999999999748).
    #[test]
    fn time_is_a_whole_number_of_ticks() {
        let mut t = truth(false);
        let mut sum = [0.0; N];
        t.advance(&[0.0; N], 1e-3, 40_000, 4e-3, &mut sum).unwrap();
        assert_eq!(t.time_s, 40.0);
        assert_eq!(t.ticks, 40_000);
    }
}
