//! The benchmarks that are not criterion micro-benchmarks: they start
//! processes, hold a loop at its rate or fly whole missions.
//!
//! * [`all`]: the whole performance report in one run (`sffr bench all`).
//! * [`checkpoint`]: what the warm-restart checkpoint costs a cycle.
//! * [`looptiming`]: a loop at a fixed rate, cyclictest-style.
//! * [`ipc`]: one-way latency between two processes (iceoryx2, Zenoh, UDP).
//! * [`phase_cost`]: what timing the cycle's phases costs.
//! * [`robots`]: how the cost grows with the robot, one row a mission file.
//! * [`restart`]: the flight process killed mid-mission, restarted warm (`sffr bench restart`).
//! * [`soak`]: one long realtime mission as separate processes.

pub mod all;
pub mod checkpoint;
pub mod evt;
pub mod ipc;
pub mod looptiming;
pub mod phase_cost;
pub mod restart;
pub mod robots;
pub mod soak;
