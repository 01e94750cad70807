//! `flight`: the SFFR flight algorithms. Pure code, no I/O, no allocation
//! per control cycle; shared by the flight process and the in-process
//! simulator.

pub mod types;
pub mod quintic;
pub mod rpem;
