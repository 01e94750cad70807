//! `plant`: the truth side of the SFFR flight stack, and the `plant`
//! process (`src/bin/plant/`: `plant run | hil | rig-emulator | dyn-eval`).
//!
//! Pure simulation code, no I/O: the rigid-body dynamics come from
//! [`dynamics`]; this crate adds what only the truth has.
//!
//! * [`actuators`]: servo (saturation, dead zone, quantization, lag) and
//!   on-off thrusters (3-level Schmitt trigger, minimum on- and off-times,
//!   valve delay).
//! * [`thrusters`]: a cluster of twelve on-off thrusters and the
//!   least-propellant allocation of the base wrench to them.
//! * [`energy`]: Σ∫|u_k ẋ_k| dt with the RK4 stage weights, impulses.
//! * [`target`]: the drifting object and its grasp points.
//! * [`disturbance`]: what the flight model does not know — joint friction,
//!   thrust misalignment, the payload and contact impulse at grasp.
//! * [`truth`]: actuators → disturbances → RK4 → energy: one tick, or a
//!   control period with one RK4 step over each run of held outputs.
//! * [`sensors`]: the sensor frame's readings (seeded noise).
//! * [`setup`]: a mission file → the truth of a run (true robot, initial
//!   state, actuators, target, nominal energy of the planned motion).
//! * [`score`]: tracking scored on the truth against the flight's reference.
//! * [`sim_plant`]: the simulated plant behind any transport (in process,
//!   iceoryx2, the HIL rig emulator): frames, command admission, report.
//! * [`link_faults`]: a faulty datagram link (loss, delay, jitter,
//!   duplication, reordering) for the HIL rig emulator.

pub mod actuators;
pub mod disturbance;
pub mod energy;
pub mod link_faults;
pub mod score;
pub mod sensors;
pub mod setup;
pub mod sim_plant;
pub mod target;
pub mod thrusters;
pub mod truth;

pub use actuators::{ActuatorBank, Base, Channel, OnOff, OnOffParams, Servo, ServoParams};
pub use energy::EnergyMeter;
pub use sensors::SensorModel;
pub use setup::{Setup, SetupError};
pub use sim_plant::{DynamicsFailure, SimPlant};
pub use target::Target;
pub use truth::Truth;
