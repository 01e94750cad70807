//! `sffr`: the launcher and the batch tools of the SFFR flight stack.
//!
//! * [`sim`]: plant and flight application in one process, lockstep (the
//!   same library code the `plant` and `flight` binaries run).
//! * [`summary`]: joining the flight's and the plant's halves of a mission.
//! * [`compare`]: CSMC vs RSMC (and the baselines) on the paper's cases.
//! * [`sweep`]: the Monte-Carlo robustness campaign.
//! * [`pareto`]: each law's knob swept, fronts of energy against tracking.
//! * [`launch`]: starts and supervises the sibling binaries `plant`,
//!   `flight` and `ground`.
//! * [`bench`](mod@bench): the benchmarks that start processes or fly missions.
//! * [`doctor`]: the host's real-time readiness, each item with its remedy.
//! * [`results`]: the experiments the docs quote, and their pages rendered from the committed data.

pub mod bench;
pub mod compare;
pub mod doctor;
pub mod launch;
pub mod pareto;
pub mod results;
pub mod sim;
pub mod summary;
pub mod sweep;
