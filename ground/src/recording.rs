//! A recording back in memory: the four topics as typed series, plus the
//! metadata records. Read from an MCAP file (`ground report`) or filled
//! directly as a [`RecordSink`] (`sffr compare`).

use crate::message::{Message, Topic};
use crate::recorder::{RecordError, RecordSink};
use crate::schema::{conforms, json_schema};
use msgs::messages::{ActuatorCommand, Event, SensorFrame, Telemetry};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What went wrong reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("cannot read '{path}': {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("'{path}' is not a readable MCAP file: {source}")]
    Mcap { path: PathBuf, source: mcap::McapError },
    #[error("'{path}': channel '{topic}' has schema '{found}', this build reads '{expected}'")]
    Schema { path: PathBuf, topic: String, found: String, expected: &'static str },
    #[error("'{path}': message {index} on '{topic}' does not match its schema: {why}")]
    Message { path: PathBuf, topic: String, index: u64, why: String },
}

/// The recorded series, in recording order.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Metadata records by name (e.g. `sffr`: instance, scenario,
    /// controller; `summary`: the mission summary JSON).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub sensor: Vec<SensorFrame>,
    pub command: Vec<ActuatorCommand>,
    pub telemetry: Vec<Telemetry>,
    pub events: Vec<Event>,
    /// Messages on channels of unknown topics (skipped).
    pub unknown: u64,
    /// Messages whose arrays are not their header's robot's sizes, as the
    /// bus carried them (recorded, skipped here: the flight and the plant
    /// dropped them too).
    pub malformed: u64,
    /// The file's channels (from its summary section).
    pub channels: Vec<ChannelInfo>,
}

/// A channel as the MCAP file declares it.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelInfo {
    pub topic: String,
    pub message_encoding: String,
    /// Schema name and encoding (`None`: the channel has no schema).
    pub schema: Option<(String, String)>,
    /// Messages on the channel per the file's statistics.
    pub message_count: Option<u64>,
}

impl Recording {
    /// A metadata value (`record`.`key`).
    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record)?.get(key).map(String::as_str)
    }

    /// A label for plots: controller (and actuation) from the metadata.
    pub fn label(&self) -> String {
        self.meta("sffr", "controller").unwrap_or("run").to_uppercase()
    }

    pub fn count(&self, t: Topic) -> usize {
        match t {
            Topic::Sensor => self.sensor.len(),
            Topic::Command => self.command.len(),
            Topic::Telemetry => self.telemetry.len(),
            Topic::Events => self.events.len(),
        }
    }

    /// Read an MCAP file written by [`crate::McapRecorder`] (or any MCAP
    /// file with our channels: others are counted in `unknown`).
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let buf = std::fs::read(path).map_err(|source| RecordingError::Io { path: path.into(), source })?;
        Self::from_bytes(&buf, path)
    }

    pub fn from_bytes(buf: &[u8], path: &Path) -> Result<Self, RecordingError> {
        let mcap_err = |source| RecordingError::Mcap { path: path.into(), source };
        let mut rec = Recording::default();
        for r in mcap::read::LinearReader::new(buf).map_err(mcap_err)? {
            if let mcap::records::Record::Metadata(m) = r.map_err(mcap_err)? {
                rec.metadata.insert(m.name, m.metadata);
            }
        }
        if let Some(summary) = mcap::Summary::read(buf).map_err(mcap_err)? {
            let counts = summary.stats.as_ref().map(|s| s.channel_message_counts.clone()).unwrap_or_default();
            let mut chans: Vec<_> = summary.channels.values().collect();
            chans.sort_by_key(|c| c.id);
            for c in chans {
                rec.channels.push(ChannelInfo {
                    topic: c.topic.clone(),
                    message_encoding: c.message_encoding.clone(),
                    schema: c.schema.as_ref().map(|s| (s.name.clone(), s.encoding.clone())),
                    message_count: counts.get(&c.id).copied(),
                });
            }
        }
        let mut checked = std::collections::HashSet::new();
        for m in mcap::MessageStream::new(buf).map_err(mcap_err)? {
            let m = m.map_err(mcap_err)?;
            let topic = m.channel.topic.clone();
            let expected = match topic.as_str() {
                t if t == Topic::Sensor.name() => SensorFrame::TYPE_NAME,
                t if t == Topic::Command.name() => ActuatorCommand::TYPE_NAME,
                t if t == Topic::Telemetry.name() => Telemetry::TYPE_NAME,
                t if t == Topic::Events.name() => Event::TYPE_NAME,
                _ => {
                    rec.unknown += 1;
                    continue;
                }
            };
            if checked.insert(m.channel.id) {
                let found = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
                if found != expected {
                    return Err(RecordingError::Schema { path: path.into(), topic, found, expected });
                }
            }
            let index = m.sequence as u64;
            let bad = |why: String| RecordingError::Message { path: path.into(), topic: topic.clone(), index, why };
            match expected {
                SensorFrame::TYPE_NAME => rec.keep(decode(&m.data).map_err(bad)?, |r| &mut r.sensor),
                ActuatorCommand::TYPE_NAME => rec.keep(decode(&m.data).map_err(bad)?, |r| &mut r.command),
                Telemetry::TYPE_NAME => rec.keep(decode(&m.data).map_err(bad)?, |r| &mut r.telemetry),
                _ => rec.keep(decode(&m.data).map_err(bad)?, |r| &mut r.events),
            }
        }
        Ok(rec)
    }
}

impl Recording {
    /// `m` into its list, or counted in `malformed`.
    fn keep<T: Message>(&mut self, m: T, list: impl FnOnce(&mut Self) -> &mut Vec<T>) {
        if m.has_shape() {
            list(self).push(m);
        } else {
            self.malformed += 1;
        }
    }
}

/// JSON message → `T`. Non-finite numbers were written as `null` (JSON
/// has no NaN) and come back as NaN: such a message (rare: a fault being
/// recorded) is re-read with JSON5, which has NaN.
fn decode<T: Message>(data: &[u8]) -> Result<T, String> {
    let v: serde_json::Value = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    if !conforms(&json_schema::<T>(), &v) {
        return Err("fields or array lengths differ from the schema".into());
    }
    match serde_json::from_value(v) {
        Ok(t) => Ok(t),
        Err(_) => {
            // Every null in our messages is a number (no strings, no options).
            let text = std::str::from_utf8(data).map_err(|e| e.to_string())?.replace("null", "NaN");
            json5::from_str(&text).map_err(|e| e.to_string())
        }
    }
}

impl RecordSink for Recording {
    fn sensor(&mut self, m: &SensorFrame) -> Result<(), RecordError> {
        self.sensor.push(*m);
        Ok(())
    }
    fn command(&mut self, m: &ActuatorCommand) -> Result<(), RecordError> {
        self.command.push(*m);
        Ok(())
    }
    fn telemetry(&mut self, m: &Telemetry) -> Result<(), RecordError> {
        self.telemetry.push(*m);
        Ok(())
    }
    fn event(&mut self, m: &Event) -> Result<(), RecordError> {
        self.events.push(*m);
        Ok(())
    }
    fn metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<(), RecordError> {
        self.metadata.insert(name.into(), entries);
        Ok(())
    }
}
