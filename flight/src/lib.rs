//! `flight`: the SFFR flight algorithms and the flight application. Pure
//! code, no I/O, no allocation per control cycle; driven by the `flight`
//! binary (`src/bin/flight/`, over iceoryx2) and by the in-process
//! simulator (`sffr sim`, in memory). It sees only its configuration, its
//! own mismatched model ([`reference::robot::flight_model`]) and sensor
//! frames. The mission reference it flies (plan, outputs, metrics) is the
//! [`reference`](mod@reference) crate's, which the truth scores against too.
//!
//! * [`navigation`]: complementary filters between the sensor frames and the law.
//! * [`rpem`]: the recursive prediction-error estimator.
//! * [`direct_model`]: the paper's direct model u → s, one RPEM per output.
//! * [`sliding`]: ERP and the switching gain.
//! * [`laws`]: the control laws behind one trait (RSMC, CSMC, boundary layer,
//!   super-twisting, computed torque, the tanh example), one file each.
//! * [`modulation`]: sigma-delta shaping of sub-threshold commands.
//! * [`input_solve`]: the input solve `B̂1 u = r` of the RPEM law (on [`reference::linalg`]).
//! * [`controller`]: the control law on either estimator.
//! * [`record`]: the flight side's half of the summary.
//! * [`telemetry`]: the telemetry message and the flight side's headers.
//! * [`mode`]: NOMINAL and SAFE(cause), the transitions in one `match` and their table.
//! * [`commanding`]: the telecommand gate (rate limit, replay, window, mode rules).
//! * [`app`]: one cycle of the rate group (link, SAFE, law, telemetry, events).
//! * [`checkpoint`]: the warm-restart checkpoint (snapshots and a journal) and its restore.

pub mod app;
pub mod checkpoint;
pub mod commanding;
pub mod controller;
pub mod direct_model;
pub mod input_solve;
pub mod laws;
pub mod mode;
pub mod modulation;
pub mod navigation;
pub mod record;
pub mod rpem;
pub mod sliding;
pub mod telemetry;

pub use app::{FlightApp, FlightPorts, Link, Outcome};
pub use controller::{Controller, Cycle, Estimator};
