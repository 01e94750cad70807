//! `runtime`: what every SFFR process shell shares, and nothing a pure
//! algorithm library needs.
//!
//! * [`bus`]: typed iceoryx2 services under `sffr/<instance>/<topic>`.
//! * [`child`]: waiting for child processes on their pidfds.
//! * [`clock`]: CLOCK_MONOTONIC, the absolute-deadline `timerfd` tick,
//!   the phase lock to a sender's frames, signals.
//! * [`realtime`]: a process's real-time setup (SCHED_FIFO, mlockall,
//!   affinity, the CPU idle-latency request), held for its lifetime.
//! * [`laps`]: a cycle's phases timed back to back.
//! * [`stats`]: rate-group accounting (deadline misses, skipped periods,
//!   HDR histograms) and the one percentile function of the tree.
//! * [`logging`]: `tracing` to stderr (non-blocking), `RUST_LOG`, JSON.
//! * [`error`]: the typed error of the runtime (bus, clock, protocol).
//! * [`exit`]: the exit-code table of every binary, and the trait their errors implement.
//! * [`cli`]: the options every process takes.

pub mod bus;
pub mod child;
pub mod cli;
pub mod clock;
pub mod error;
pub mod exit;
pub mod laps;
pub mod logging;
pub mod realtime;
pub mod stats;

pub use bus::{Bus, BusError};
pub use cli::{ConfigArgs, LogArgs};
pub use error::RuntimeError;
pub use exit::{Exit, ExitError};
pub use stats::LoopCounters;
