//! The multi-process runtime (SPEC §5): thin process shells around the
//! same library code `sffr sim` runs — `plant`, `flight`, `ground` — talking
//! over iceoryx2, and `launch`, which starts and supervises them.

pub mod transport;
pub mod clock;
pub mod stats;
pub mod plant_proc;
pub mod flight_proc;
pub mod ground_proc;
pub mod launch;
pub mod hil;
pub mod bench_loop;
pub mod soak;
pub mod bench_all;
pub mod ipc_bench;
