//! The plant's truth stepping: actuators, then the disturbances, then RK4
//! with the generalized force held, then energy bookkeeping. Shared by the plant process and the in-process
//! simulator.

use dynamics::aba::DynamicsError;
use crate::actuators::ActuatorBank;
use crate::disturbance::Disturbance;
use crate::energy::EnergyMeter;
use dynamics::integrator::{Rk4, State};
use dynamics::model::Model;
use crate::target::Target;
use nalgebra::DVector;

#[derive(Clone, Debug)]
pub struct Truth {
    pub model: Model,
    pub state: State,
    pub actuators: ActuatorBank,
    pub energy: EnergyMeter,
    pub target: Target,
    /// Simulated time (s).
    pub time_s: f64,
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
        assert_eq!(actuators.channels.len(), nv, "one actuator channel per velocity coordinate");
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
        }
    }

    /// One step of `dt` (s) under `commands` (actuator order). Returns the
    /// outputs really applied. On a dynamics failure the state is unchanged.
    pub fn step(&mut self, commands: &[f64], dt: f64) -> Result<&DVector<f64>, DynamicsError> {
        self.actuators.apply(commands, dt, self.applied.as_mut_slice());
        self.backup.q.copy_from(&self.state.q);
        self.backup.v.copy_from(&self.state.v);
        match &mut self.disturbance {
            None => {
                self.delivered.copy_from(&self.applied);
                self.tau.copy_from(&self.applied);
            }
            Some(d) => {
                if d.at_step(self.time_s, &mut self.model, &mut self.state, &self.target) {
                    tracing::info!(time_s = self.time_s, payload_kg = d.params().payload_kg, "grasp: payload attached to the end-effectors");
                }
                d.forces(self.applied.as_slice(), self.state.v.as_slice(), self.delivered.as_mut_slice(), self.tau.as_mut_slice());
            }
        }
        if let Err(e) = self.rk4.step(&self.model, &mut self.state, self.tau.as_slice(), dt) {
            self.state.q.copy_from(&self.backup.q);
            self.state.v.copy_from(&self.backup.v);
            return Err(e);
        }
        self.energy.account(self.delivered.as_slice(), &self.rk4, dt);
        self.time_s += dt;
        Ok(&self.applied)
    }

    /// On-off valve events per base channel (zeros for servos).
    pub fn switches(&self) -> [u64; 6] {
        std::array::from_fn(|k| self.actuators.channels[k].switches())
    }
}
