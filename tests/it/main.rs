//! The workspace's cross-process and end-to-end tests, one binary: each
//! module is one concern, and every module shares [`common`]'s helpers
//! (the real binaries started with their own service-name prefix, and
//! cleaned up after when killed). One binary links the stack once, not
//! once a file.

mod common;

mod allocations;
mod bad_config;
mod bench_smoke;
mod docs;
mod faults;
mod ground_segment;
mod logging;
mod processes;
mod restart;
mod results;
mod robots;
mod rsmc_vs_csmc;
mod safe_state;
mod sim_cli;
mod telecommands;
mod timing;
mod warm_restart;
