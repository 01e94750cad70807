//! The Zenoh off-board link: telemetry and events leave the vehicle as
//! postcard payloads (the msgs types, header included) on
//! `sffr/<instance>/telemetry` and `sffr/<instance>/events`. Downlink only:
//! there is no command uplink.
//!
//! Sessions are configured explicitly: multicast and gossip scouting off,
//! TCP endpoints given by the user (`tcp/HOST:PORT`), nothing else.

use crate::message::Message;
use msgs::messages::{Event, Telemetry, SCHEMA_VERSION};
use std::time::Duration;
use zenoh::Wait;

/// What went wrong on the link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("endpoint '{0}': expected tcp/HOST:PORT (only TCP is built in)")]
    Endpoint(String),
    #[error("no endpoint: give --listen or --zenoh tcp/HOST:PORT")]
    NoEndpoint,
    #[error("zenoh configuration: {0}")]
    Config(String),
    #[error("zenoh session: {0}")]
    Session(String),
    #[error("zenoh key '{key}': {why}")]
    Key { key: String, why: String },
}

/// A payload that is not one of our messages.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("not a postcard {0}: {1}")]
    Postcard(&'static str, String),
    #[error("{extra} bytes after the message")]
    Trailing { extra: usize },
    #[error("schema version {found}, this build speaks {SCHEMA_VERSION}")]
    Schema { found: u32 },
}

/// Session role: `Peer` listens (the vehicle's bridge), `Client`
/// connects (a ground station).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Peer,
    Client,
}

/// Explicit session configuration.
#[derive(Clone, Debug)]
pub struct LinkConfig {
    pub mode: Mode,
    pub listen: Vec<String>,
    pub connect: Vec<String>,
}

/// `tcp/HOST:PORT` with a numeric port.
pub fn check_endpoint(e: &str) -> Result<(), LinkError> {
    let bad = || LinkError::Endpoint(e.to_string());
    let rest = e.strip_prefix("tcp/").ok_or_else(bad)?;
    let (host, port) = rest.rsplit_once(':').ok_or_else(bad)?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(bad());
    }
    Ok(())
}

impl LinkConfig {
    /// The vehicle side: a peer listening on `listen`.
    pub fn bridge(listen: &str) -> Self {
        Self { mode: Mode::Peer, listen: vec![listen.to_string()], connect: vec![] }
    }

    /// A ground station connecting to the bridge at `connect`.
    pub fn station(connect: &str) -> Self {
        Self { mode: Mode::Client, listen: vec![], connect: vec![connect.to_string()] }
    }

    /// The zenoh configuration: our endpoints, no scouting.
    pub fn zenoh_config(&self) -> Result<zenoh::Config, LinkError> {
        if self.listen.is_empty() && self.connect.is_empty() {
            return Err(LinkError::NoEndpoint);
        }
        for e in self.listen.iter().chain(&self.connect) {
            check_endpoint(e)?;
        }
        let list = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        let mode = match self.mode {
            Mode::Peer => "peer",
            Mode::Client => "client",
        };
        let text = format!(
            r#"{{
                mode: "{mode}",
                listen: {{ endpoints: {} }},
                connect: {{ endpoints: {}, timeout_ms: -1, exit_on_failure: false }},
                scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }},
            }}"#,
            list(&self.listen),
            list(&self.connect)
        );
        zenoh::Config::from_json5(&text).map_err(|e| LinkError::Config(e.to_string()))
    }

    pub fn open(&self) -> Result<zenoh::Session, LinkError> {
        zenoh::open(self.zenoh_config()?).wait().map_err(|e| LinkError::Session(e.to_string()))
    }
}

/// The key of `topic` for `instance`.
pub fn key(instance: &str, topic: &str) -> String {
    msgs::messages::service_name(instance, topic)
}

/// The telemetry and events keys of `instance`.
fn keys(instance: &str) -> (String, String) {
    (key(instance, msgs::messages::topic::TELEMETRY), key(instance, msgs::messages::topic::EVENTS))
}

/// `m` as a postcard payload into `out` (cleared first).
pub fn encode<T: Message>(m: &T, out: &mut Vec<u8>) -> Result<(), DecodeError> {
    out.clear();
    let bytes = postcard::to_extend(m, std::mem::take(out)).map_err(|e| DecodeError::Postcard(T::TYPE_NAME, e.to_string()))?;
    *out = bytes;
    Ok(())
}

/// A payload back into `T`: the whole payload, our schema version.
pub fn decode<T: Message>(bytes: &[u8]) -> Result<T, DecodeError> {
    let (m, rest) = postcard::take_from_bytes::<T>(bytes).map_err(|e| DecodeError::Postcard(T::TYPE_NAME, e.to_string()))?;
    if !rest.is_empty() {
        return Err(DecodeError::Trailing { extra: rest.len() });
    }
    if m.header().schema_version != SCHEMA_VERSION {
        return Err(DecodeError::Schema { found: m.header().schema_version });
    }
    Ok(m)
}

/// Vehicle side: publishes telemetry and events.
pub struct Uplink {
    _session: zenoh::Session,
    telemetry: zenoh::pubsub::Publisher<'static>,
    events: zenoh::pubsub::Publisher<'static>,
    pub sent: u64,
}

fn zerr(key: &str) -> impl Fn(zenoh::Error) -> LinkError + '_ {
    move |e| LinkError::Key { key: key.to_string(), why: e.to_string() }
}

impl Uplink {
    pub fn new(cfg: &LinkConfig, instance: &str) -> Result<Self, LinkError> {
        let session = cfg.open()?;
        let (kt, ke) = keys(instance);
        let telemetry = session.declare_publisher(kt.clone()).wait().map_err(zerr(&kt))?;
        let events = session.declare_publisher(ke.clone()).wait().map_err(zerr(&ke))?;
        Ok(Self { _session: session, telemetry, events, sent: 0 })
    }

    fn put<T: Message>(&mut self, m: &T) -> Result<(), LinkError> {
        // Zenoh takes the payload by value: one buffer per message.
        let mut buf = Vec::new();
        encode(m, &mut buf).map_err(|e| LinkError::Session(e.to_string()))?;
        let p = if T::TOPIC == crate::Topic::Events { &self.events } else { &self.telemetry };
        p.put(buf).wait().map_err(|e| LinkError::Session(e.to_string()))?;
        self.sent += 1;
        Ok(())
    }

    pub fn telemetry(&mut self, t: &Telemetry) -> Result<(), LinkError> {
        self.put(t)
    }

    pub fn event(&mut self, e: &Event) -> Result<(), LinkError> {
        self.put(e)
    }
}

/// Link health seen by a ground station.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DownlinkCounters {
    pub telemetry: u64,
    pub events: u64,
    /// Payloads that were not our messages (counted, skipped).
    pub decode_errors: u64,
    /// Sender-to-receipt latency of telemetry (µs, CLOCK_MONOTONIC, same
    /// machine only): last and max.
    pub last_latency_us: f64,
    pub max_latency_us: f64,
}

/// A message a ground station received.
#[derive(Clone, Copy, Debug)]
pub enum Received {
    Telemetry(Telemetry),
    Event(Event),
}

/// Ground side: subscribes telemetry and events.
pub struct Downlink {
    _session: zenoh::Session,
    telemetry: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    events: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    pub counters: DownlinkCounters,
    pub last_error: Option<DecodeError>,
}

impl Downlink {
    pub fn new(cfg: &LinkConfig, instance: &str) -> Result<Self, LinkError> {
        let session = cfg.open()?;
        let (kt, ke) = keys(instance);
        let telemetry = session.declare_subscriber(kt.clone()).wait().map_err(zerr(&kt))?;
        let events = session.declare_subscriber(ke.clone()).wait().map_err(zerr(&ke))?;
        Ok(Self { _session: session, telemetry, events, counters: DownlinkCounters::default(), last_error: None })
    }

    /// Hand every waiting message to the callbacks (waits up to `timeout`
    /// for the first telemetry); returns how many were good.
    pub fn poll(&mut self, timeout: Duration, mut on_tel: impl FnMut(Telemetry), mut on_ev: impl FnMut(Event), now_mono_ns: impl Fn() -> u64) -> Result<u64, LinkError> {
        let mut good = 0;
        let mut first = self.telemetry.recv_timeout(timeout).map_err(|e| LinkError::Session(e.to_string()))?;
        loop {
            let sample = match first.take() {
                Some(s) => s,
                None => match self.telemetry.try_recv().map_err(|e| LinkError::Session(e.to_string()))? {
                    Some(s) => s,
                    None => break,
                },
            };
            match decode::<Telemetry>(&sample.payload().to_bytes()) {
                Ok(t) => {
                    let lat = now_mono_ns().saturating_sub(t.header.sender_mono_ns) as f64 / 1e3;
                    self.counters.last_latency_us = lat;
                    self.counters.max_latency_us = self.counters.max_latency_us.max(lat);
                    self.counters.telemetry += 1;
                    good += 1;
                    on_tel(t)
                }
                Err(e) => self.reject(e),
            }
        }
        while let Some(sample) = self.events.try_recv().map_err(|e| LinkError::Session(e.to_string()))? {
            match decode::<Event>(&sample.payload().to_bytes()) {
                Ok(e) => {
                    self.counters.events += 1;
                    good += 1;
                    on_ev(e)
                }
                Err(e) => self.reject(e),
            }
        }
        Ok(good)
    }

    /// The next good message, waiting asynchronously on both subscribers
    /// (payloads that do not decode are counted and skipped). Cancel-safe:
    /// nothing is taken out of a subscriber unless it is returned.
    pub async fn next(&mut self, now_mono_ns: impl Fn() -> u64) -> Result<Received, LinkError> {
        loop {
            let (telemetry, sample) = tokio::select! {
                s = self.telemetry.recv_async() => (true, s),
                s = self.events.recv_async() => (false, s),
            };
            let sample = sample.map_err(|e| LinkError::Session(e.to_string()))?;
            let bytes = sample.payload().to_bytes();
            if telemetry {
                match decode::<Telemetry>(&bytes) {
                    Ok(t) => {
                        let lat = now_mono_ns().saturating_sub(t.header.sender_mono_ns) as f64 / 1e3;
                        self.counters.last_latency_us = lat;
                        self.counters.max_latency_us = self.counters.max_latency_us.max(lat);
                        self.counters.telemetry += 1;
                        return Ok(Received::Telemetry(t));
                    }
                    Err(e) => self.reject(e),
                }
            } else {
                match decode::<Event>(&bytes) {
                    Ok(e) => {
                        self.counters.events += 1;
                        return Ok(Received::Event(e));
                    }
                    Err(e) => self.reject(e),
                }
            }
        }
    }

    fn reject(&mut self, e: DecodeError) {
        self.counters.decode_errors += 1;
        self.last_error = Some(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn endpoints_are_tcp_with_a_port() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        for bad in ["udp/127.0.0.1:7447", "tcp/127.0.0.1", "tcp/:7447", "tcp/127.0.0.1:99999", "127.0.0.1:7447"] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
        assert!(matches!(LinkConfig { mode: Mode::Peer, listen: vec![], connect: vec![] }.zenoh_config(), Err(LinkError::NoEndpoint)));
    }

    #[test]
    fn the_config_has_scouting_off() {
        for cfg in [LinkConfig::bridge("tcp/127.0.0.1:7447"), LinkConfig::station("tcp/127.0.0.1:7447")] {
            let c = cfg.zenoh_config().unwrap();
            assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
            assert_eq!(c.get_json("scouting/gossip/enabled").unwrap(), "false");
        }
        let c = LinkConfig::bridge("tcp/127.0.0.1:7447").zenoh_config().unwrap();
        assert!(c.get_json("listen/endpoints").unwrap().contains("tcp/127.0.0.1:7447"));
    }

    #[test]
    fn telemetry_round_trips_and_schema_is_checked() {
        let mut t = Telemetry::default();
        t.header.schema_version = SCHEMA_VERSION;
        t.cif = 1.35;
        t.s[3] = -2e-4;
        let mut buf = Vec::new();
        encode(&t, &mut buf).unwrap();
        assert_eq!(decode::<Telemetry>(&buf).unwrap(), t);
        let mut longer = buf.clone();
        longer.push(0);
        assert_eq!(decode::<Telemetry>(&longer), Err(DecodeError::Trailing { extra: 1 }));
        t.header.schema_version = SCHEMA_VERSION + 1;
        encode(&t, &mut buf).unwrap();
        assert!(matches!(decode::<Telemetry>(&buf), Err(DecodeError::Schema { .. })));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// Any bytes: an error or a message, never a panic.
        #[test]
        fn any_payload_decodes_or_errs(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
            let _ = decode::<Telemetry>(&bytes);
            let _ = decode::<Event>(&bytes);
        }

        /// A good payload with 1-8 bytes overwritten: the decoder is
        /// reached past the framing, and whatever it accepts is of our
        /// schema with nothing left over — never a panic.
        #[test]
        fn mutated_good_payloads_decode_or_err(cif in -1e3f64..1e3, seq in any::<u64>(), flips in proptest::collection::vec((any::<u16>(), any::<u8>()), 1..8)) {
            let mut t = Telemetry::default();
            t.header.schema_version = SCHEMA_VERSION;
            t.header.sequence = seq;
            t.cif = cif;
            let mut buf = Vec::new();
            encode(&t, &mut buf).unwrap();
            for (at, b) in flips {
                let i = at as usize % buf.len();
                buf[i] = b;
            }
            if let Ok(m) = decode::<Telemetry>(&buf) {
                prop_assert_eq!(m.header.schema_version, SCHEMA_VERSION);
            }
            let mut e = Vec::new();
            encode(&Event::new(t.header, msgs::messages::EventKind::SafeEntered, "stale_sensors"), &mut e).unwrap();
            let i = (seq as usize) % e.len();
            e[i] ^= 0x5a;
            let _ = decode::<Event>(&e);
        }

        /// Every truncation of a good payload is rejected.
        #[test]
        fn truncated_payloads_are_rejected(cut in 0usize..400, cif in -1e3f64..1e3) {
            let mut t = Telemetry::default();
            t.header.schema_version = SCHEMA_VERSION;
            t.cif = cif;
            let mut buf = Vec::new();
            encode(&t, &mut buf).unwrap();
            let n = cut.min(buf.len() - 1);
            prop_assert!(decode::<Telemetry>(&buf[..n]).is_err());
        }
    }
}
