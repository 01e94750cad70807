//! The launcher and the multi-process tools: `launch` starts the sibling
//! binaries (`plant`, `flight`, `ground`) and supervises them; the
//! benchmarks and the soak measure them.

pub mod bench_all;
pub mod bench_loop;
pub mod ipc_bench;
pub mod launch;
pub mod soak;
