//! Ground segment: what a flight engineer watches and keeps.
//!
//! Pure library code (no iceoryx2 ports here; the process shell, the
//! `ground` binary in `src/bin/ground/`, wires it to the bus and the link):
//! - [`message`]: the recorded and linked message types, one trait.
//! - [`schema`]: JSON Schema of each message, derived from its serde form.
//! - [`recorder`]: MCAP writer, one channel per topic (JSON messages).
//! - [`recording`]: MCAP reader back into typed series.
//! - [`monitor`]: the live monitor's state, its terminal view (ratatui)
//!   and its headless status line.
//! - [`link`]: the Zenoh off-board link (session config, mutual TLS, payload codec, telecommands).
//! - [`plot`]: the plotting kit (panels, fronts, quantile curves, the font)
//!   every figure is drawn with, the batch tools' plots included.
//! - [`report`]: the paper's figures (plotters PNG) and tables (markdown).
//! - [`animation`]: the mission drawn in perspective (animated GIF, PNG stills).
//! - [`foxglove_ws`]: the live Foxglove WebSocket server (bounded per-client queues).
//! - [`progress`]: progress bars on a terminal, log lines otherwise.
//! - [`command`]: telecommands from the operator's words.
//! - [`scene`]: the mission as a 3D scene in Foxglove's schemas (transforms, entities, logs, URDF).

pub mod animation;
pub mod command;
pub mod foxglove_ws;
pub mod link;
pub mod message;
pub mod monitor;
pub mod plot;
pub mod progress;
pub mod recorder;
pub mod recording;
pub mod report;
pub mod scene;
pub mod schema;

pub use message::{Message, Topic};
/// The terminal UI crate the monitor draws with (for the process shell).
pub use ratatui;
pub use recorder::{McapRecorder, RecordError, RecordSink};
pub use recording::{Recording, RecordingError};
