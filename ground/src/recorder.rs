//! MCAP recording: one channel per topic, each with its JSON Schema, JSON
//! messages; log time = simulated time, publish time = the sender's
//! CLOCK_MONOTONIC (both ns). Chunks are zstd-compressed. With a
//! [`Scene`] ([`McapRecorder::with_scene`]) the recording also holds the
//! 3D scene in Foxglove's schemas (`/tf`, `/scene`, `/log`,
//! `/robot_description`, see [`crate::scene`]).

use crate::message::{Message, Topic};
use crate::scene::{Scene, CHANNELS as SCENE_CHANNELS};
use crate::schema::json_schema;
use msgs::messages::{ActuatorCommand, Event, SensorFrame, Telemetry};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// What went wrong writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("cannot create recording '{path}': {source}")]
    Create { path: PathBuf, source: std::io::Error },
    #[error("MCAP write failed: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("cannot encode a {topic} message as JSON: {source}")]
    Encode { topic: &'static str, source: serde_json::Error },
}

/// Where recorded messages go: an MCAP file, or memory (`sffr compare`).
pub trait RecordSink {
    fn sensor(&mut self, m: &SensorFrame) -> Result<(), RecordError>;
    fn command(&mut self, m: &ActuatorCommand) -> Result<(), RecordError>;
    fn telemetry(&mut self, m: &Telemetry) -> Result<(), RecordError>;
    fn event(&mut self, m: &Event) -> Result<(), RecordError>;
    /// A named string map (MCAP metadata record), e.g. the summary.
    fn metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<(), RecordError>;
}

/// Counts of a finished recording.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecordStats {
    /// Messages per topic, [`Topic::ALL`] order.
    pub messages: [u64; 4],
    /// JSON bytes written (before compression), scene channels included.
    pub json_bytes: u64,
    /// Messages on the scene channels (`/tf`, `/scene`, `/log`, `/robot_description`).
    pub scene_messages: u64,
    /// Sensor frames the scene did not draw: they named another robot
    /// than the scene's (the recorder's mission file is not the running one).
    pub scene_frames_of_another_robot: u64,
}

/// The scene's channels in a recording.
struct SceneChannels {
    /// Channel ids in [`SCENE_CHANNELS`] order, and their message counts.
    ids: [u16; 4],
    counts: [u32; 4],
}

/// The scene, the `name` of its `/log` messages (the mission instance) and its channels.
type SceneState = (Scene, String, SceneChannels);

/// MCAP writer with the four channels declared up front.
pub struct McapRecorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    channels: [u16; 4],
    stats: RecordStats,
    buf: Vec<u8>,
    scene: Option<SceneState>,
    meta: BTreeMap<String, String>,
}

impl McapRecorder<BufWriter<File>> {
    /// Create `path` (overwrites). `meta` goes on every channel and into a
    /// `sffr` metadata record (instance, scenario, controller, ...).
    pub fn create(path: &Path, meta: &BTreeMap<String, String>) -> Result<Self, RecordError> {
        let f = File::create(path).map_err(|source| RecordError::Create { path: path.to_path_buf(), source })?;
        Self::new(BufWriter::with_capacity(1 << 20, f), meta)
    }

    /// [`McapRecorder::create`] with the mission's 3D scene, and its URDF
    /// beside the recording (`run.mcap` → `run.urdf`) for viewers that
    /// load the robot from a file.
    pub fn create_with_scene(path: &Path, meta: &BTreeMap<String, String>, scene: Scene) -> Result<Self, RecordError> {
        let urdf = path.with_extension("urdf");
        std::fs::write(&urdf, scene.urdf()).map_err(|source| RecordError::Create { path: urdf, source })?;
        Self::create(path, meta)?.with_scene(scene)
    }
}

impl<W: Write + Seek> McapRecorder<W> {
    pub fn new(w: W, meta: &BTreeMap<String, String>) -> Result<Self, RecordError> {
        let opts = mcap::WriteOptions::new()
            .profile("")
            .library(concat!("sffr-ground ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd));
        let mut writer = opts.create(w)?;
        let mut channels = [0u16; 4];
        fn declare<T: Message, W: Write + Seek>(
            w: &mut mcap::Writer<W>,
            meta: &BTreeMap<String, String>,
        ) -> Result<u16, RecordError> {
            let schema = serde_json::to_vec(&json_schema::<T>())
                .map_err(|source| RecordError::Encode { topic: T::TOPIC.name(), source })?;
            let id = w.add_schema(T::TYPE_NAME, "jsonschema", &schema)?;
            Ok(w.add_channel(id, T::TOPIC.name(), "json", meta)?)
        }
        channels[Topic::Sensor.index()] = declare::<SensorFrame, W>(&mut writer, meta)?;
        channels[Topic::Command.index()] = declare::<ActuatorCommand, W>(&mut writer, meta)?;
        channels[Topic::Telemetry.index()] = declare::<Telemetry, W>(&mut writer, meta)?;
        channels[Topic::Events.index()] = declare::<Event, W>(&mut writer, meta)?;
        writer.write_metadata(&mcap::records::Metadata { name: "sffr".into(), metadata: meta.clone() })?;
        Ok(Self {
            writer,
            channels,
            stats: RecordStats::default(),
            buf: Vec::with_capacity(4096),
            scene: None,
            meta: meta.clone(),
        })
    }

    /// Also record the mission's 3D scene: declares the scene channels and
    /// writes the robot description once (at t = 0).
    pub fn with_scene(mut self, scene: Scene) -> Result<Self, RecordError> {
        let mut ids = [0u16; 4];
        for (i, (topic, name, schema)) in SCENE_CHANNELS.iter().enumerate() {
            let id = self.writer.add_schema(name, "jsonschema", schema.as_bytes())?;
            ids[i] = self.writer.add_channel(id, topic, "json", &self.meta)?;
        }
        let spec =
            serde_json::to_string(scene.spec()).map_err(|source| RecordError::Encode { topic: "scene", source })?;
        self.writer.write_metadata(&mcap::records::Metadata {
            name: "scene".into(),
            metadata: BTreeMap::from([("spec".to_string(), spec)]),
        })?;
        let log_name = self.meta.get("instance").cloned().unwrap_or_else(|| "sffr".into());
        let robot = scene.robot_description();
        let mut ch = SceneChannels { ids, counts: [0; 4] };
        self.write_scene(&mut ch, 3, &robot, 0, 0)?;
        self.scene = Some((scene, log_name, ch));
        Ok(self)
    }

    /// One message on scene channel `i` ([`SCENE_CHANNELS`] order).
    fn write_scene(
        &mut self,
        sc: &mut SceneChannels,
        i: usize,
        v: &serde_json::Value,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, v)
            .map_err(|source| RecordError::Encode { topic: SCENE_CHANNELS[i].0, source })?;
        let header =
            mcap::records::MessageHeader { channel_id: sc.ids[i], sequence: sc.counts[i], log_time, publish_time };
        self.writer.write_to_known_channel(&header, &self.buf)?;
        sc.counts[i] += 1;
        self.stats.scene_messages += 1;
        self.stats.json_bytes += self.buf.len() as u64;
        Ok(())
    }

    /// The scene's messages for `m` (none without a scene).
    fn scene_for<T: Message>(&mut self, m: &T, log_time: u64) -> Result<(), RecordError> {
        let Some((mut scene, log_name, mut ch)) = self.scene.take() else { return Ok(()) };
        let publish = m.header().sender_mono_ns;
        let r = scene.messages_of(m, &log_name, |i, v| self.write_scene(&mut ch, i, v, log_time, publish));
        self.stats.scene_frames_of_another_robot = scene.frames_of_another_robot();
        self.scene = Some((scene, log_name, ch));
        r
    }

    /// Record one message.
    pub fn write<T: Message>(&mut self, m: &T) -> Result<(), RecordError> {
        let i = T::TOPIC.index();
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, m)
            .map_err(|source| RecordError::Encode { topic: T::TOPIC.name(), source })?;
        let h = m.header();
        let log_time = crate::message::sim_time_ns(h.sim_time_s);
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[i],
            sequence: self.stats.messages[i] as u32,
            log_time,
            publish_time: h.sender_mono_ns,
        };
        self.writer.write_to_known_channel(&header, &self.buf)?;
        self.stats.messages[i] += 1;
        self.stats.json_bytes += self.buf.len() as u64;
        self.scene_for(m, log_time)
    }

    pub fn stats(&self) -> RecordStats {
        self.stats
    }

    /// Write the summary section and flush.
    pub fn finish(mut self) -> Result<RecordStats, RecordError> {
        self.writer.finish()?;
        Ok(self.stats)
    }
}

impl<W: Write + Seek> RecordSink for McapRecorder<W> {
    fn sensor(&mut self, m: &SensorFrame) -> Result<(), RecordError> {
        self.write(m)
    }
    fn command(&mut self, m: &ActuatorCommand) -> Result<(), RecordError> {
        self.write(m)
    }
    fn telemetry(&mut self, m: &Telemetry) -> Result<(), RecordError> {
        self.write(m)
    }
    fn event(&mut self, m: &Event) -> Result<(), RecordError> {
        self.write(m)
    }
    fn metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<(), RecordError> {
        self.writer.write_metadata(&mcap::records::Metadata { name: name.into(), metadata: entries })?;
        Ok(())
    }
}

/// Metadata of a recording from the mission file; `outputs`: the names,
/// units and panels of its outputs (`reference::robot::output_labels`),
/// which the reports draw with.
pub fn recording_metadata(
    cfg: &msgs::LaunchConfig,
    source: &str,
    outputs: &reference::layout::OutputLabels,
) -> std::collections::BTreeMap<String, String> {
    let mut m = std::collections::BTreeMap::new();
    m.insert("outputs".into(), serde_json::to_string(outputs).unwrap_or_default());
    m.insert("instance".into(), cfg.mission.instance.clone());
    m.insert("scenario".into(), cfg.mission.scenario.name().to_string());
    m.insert("controller".into(), cfg.mission.controller.name().to_string());
    m.insert("estimator".into(), cfg.mission.estimator.name().to_string());
    m.insert("base_actuators".into(), cfg.mission.base_actuators.name().to_string());
    m.insert("seed".into(), cfg.mission.seed.to_string());
    m.insert("sensors".into(), cfg.plant.sensors.to_string());
    m.insert("source".into(), source.to_string());
    m
}

/// Sequence-gap accounting per topic. Every publisher numbers from 0, so
/// messages before the first one received are lost too (a recorder that
/// attached late, or missed the start).
#[derive(Clone, Debug, Default)]
pub struct Gaps {
    next: [u64; 4],
    /// Samples lost per topic, [`Topic::ALL`] order.
    pub lost: [u64; 4],
}

impl Gaps {
    pub fn see<T: Message>(&mut self, m: &T) {
        let i = T::TOPIC.index();
        let s = m.header().sequence;
        if s > self.next[i] {
            self.lost[i] += s - self.next[i];
        }
        self.next[i] = s + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::Gaps;
    use msgs::messages::{Header, Telemetry};

    fn tel(sequence: u64) -> Telemetry {
        Telemetry { header: Header { sequence, ..Default::default() }, ..Default::default() }
    }

    #[test]
    fn losses_before_the_first_message_and_in_gaps_are_counted() {
        let mut g = Gaps::default();
        for s in [3, 4, 7] {
            g.see(&tel(s));
        }
        // 0, 1, 2 before the first; 5, 6 in the gap; other topics untouched.
        let mut want = [0u64; 4];
        want[crate::Topic::Telemetry.index()] = 5;
        assert_eq!(g.lost, want);
    }
}
