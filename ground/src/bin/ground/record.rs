//! `ground record`: the four on-board topics (or, over Zenoh, telemetry
//! and events) into an MCAP file, with sequence-gap accounting.

use crate::feed::{endpoint, pump, Feed, Incoming, Topics};
use ground::link::LinkConfig;
use ground::recorder::Gaps;
use ground::recorder::{recording_metadata, McapRecorder, RecordSink, RecordStats};
use ground::Message;
use msgs::config::LaunchConfig;
use runtime::bus::RECORDER_BUFFER;
use runtime::RuntimeError;
use std::path::Path;
use std::time::Instant;

/// A recording error, named for its file.
fn recording_error(path: &Path, e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Recording { path: path.display().to_string(), message: e.to_string() }
}

/// What `ground record` saw.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct RecordReport {
    /// Messages written per topic: sensor, command, telemetry, events.
    pub messages: [u64; 4],
    /// Samples lost per topic (sequence gaps: the recorder fell behind).
    pub lost: [u64; 4],
    pub json_bytes: u64,
    pub file_bytes: u64,
    /// Messages on the 3D scene's channels (0 without `--scene`).
    pub scene_messages: u64,
    /// Sensor frames left out of the scene: they named another robot
    /// than this station's mission file.
    pub scene_frames_of_another_robot: u64,
    pub wall_s: f64,
    /// Zenoh payloads that were not our messages (counted, skipped).
    pub decode_errors: u64,
}

fn write_or_fail<T: Message>(
    path: &Path,
    rec: &mut McapRecorder<std::io::BufWriter<std::fs::File>>,
    gaps: &mut Gaps,
    m: &T,
) -> Result<(), RuntimeError> {
    gaps.see(m);
    rec.write(m).map_err(|e| recording_error(path, e))
}

/// The `mission` metadata record of a recording: what the plant told of
/// the running mission.
fn mission_metadata(m: &msgs::MissionInfo) -> std::collections::BTreeMap<String, String> {
    let outputs = reference::layout::OutputLabels::from_info(m);
    std::collections::BTreeMap::from([
        ("mission_hash".to_string(), format!("{:016x}", m.mission_hash)),
        ("nominal_energy_j".to_string(), m.nominal_energy_j.to_string()),
        ("duration_s".to_string(), m.duration_s.to_string()),
        ("robot".to_string(), m.header.robot.to_string()),
        ("outputs".to_string(), serde_json::to_string(&outputs).unwrap_or_default()),
    ])
}

/// `ground record`: the four on-board topics into `out` until the mission ends (or
/// `max_seconds`, or a signal). Over Zenoh only telemetry and events
/// exist. `ready` is called once the subscribers are up.
pub fn record(
    cfg: &LaunchConfig,
    out: &Path,
    zenoh: Option<&LinkConfig>,
    scene: Option<ground::scene::Scene>,
    outputs: &reference::layout::OutputLabels,
    max_seconds: f64,
    ready: impl FnOnce(),
) -> Result<RecordReport, RuntimeError> {
    let start = Instant::now();
    let source = match zenoh {
        Some(l) => format!("zenoh {}", endpoint(l)),
        None => "iceoryx2".to_string(),
    };
    let meta = recording_metadata(cfg, &source, outputs);
    let rec = match scene {
        Some(scene) => McapRecorder::create_with_scene(out, &meta, scene),
        None => McapRecorder::create(out, &meta),
    };
    let mut rec = rec.map_err(|e| recording_error(out, e))?;
    let mut feed = Feed::open(cfg, zenoh, "ground_record", Topics::All, RECORDER_BUFFER)?;
    ready();
    let mut gaps = Gaps::default();
    let mut told = false;
    let written = pump(&mut feed, max_seconds, |m| match m {
        Incoming::Sensor(m) => write_or_fail(out, &mut rec, &mut gaps, &m),
        Incoming::Command(m) => write_or_fail(out, &mut rec, &mut gaps, &m),
        Incoming::Telemetry(m) => write_or_fail(out, &mut rec, &mut gaps, &m),
        Incoming::Event(m) => write_or_fail(out, &mut rec, &mut gaps, &m),
        // The running mission, once: the reports' names and the CIF's nominal.
        Incoming::Mission(m) if !told && m.has_shape() => {
            told = true;
            rec.metadata("mission", mission_metadata(&m)).map_err(|e| recording_error(out, e))
        }
        // Command outcomes are in the events.
        Incoming::Ack(_) | Incoming::Mission(_) => Ok(()),
    })?;
    let decode_errors = feed.decode_errors();
    let f = feed.finish();
    written?;
    f?;
    let json_bytes = rec.stats().json_bytes;
    let stats: RecordStats = rec.finish().map_err(|e| recording_error(out, e))?;
    let file_bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    Ok(RecordReport {
        messages: stats.messages,
        lost: gaps.lost,
        json_bytes,
        file_bytes,
        scene_messages: stats.scene_messages,
        scene_frames_of_another_robot: stats.scene_frames_of_another_robot,
        wall_s: start.elapsed().as_secs_f64(),
        decode_errors,
    })
}
