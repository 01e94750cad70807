//! The Zenoh off-board link: telemetry and events leave the vehicle as
//! postcard payloads (the msgs types, header included) on
//! `sffr/<instance>/telemetry` and `sffr/<instance>/events`; telecommands
//! come up on `sffr/<instance>/telecommand` and their acks go down on
//! `sffr/<instance>/command_ack` — only over mutual TLS, unless the mission
//! file says `link.allow_insecure`.
//!
//! Sessions are configured explicitly: multicast and gossip scouting off,
//! the endpoints given by the user (`tcp/HOST:PORT` or `tls/HOST:PORT`),
//! nothing else. Plain TCP is refused on a non-loopback address unless
//! `link.allow_insecure` ([`secured`]).

use crate::message::Message;
use msgs::messages::{Event, Header, Telemetry, SCHEMA_VERSION};
use msgs::telecommand::{CommandAck, Telecommand};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Duration;
use zenoh::Wait;

/// What went wrong on the link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("endpoint '{0}': expected tcp/HOST:PORT or tls/HOST:PORT")]
    Endpoint(String),
    #[error("no endpoint: give --listen or --zenoh tcp/HOST:PORT")]
    NoEndpoint,
    /// The mission's `[link]` rules refuse this link.
    #[error("{0}")]
    Security(String),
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
    #[error("arrays not of the sizes of {robot}, the robot its header names")]
    Shape { robot: msgs::messages::RobotId },
}

/// Session role: `Peer` listens (the vehicle's bridge), `Client`
/// connects (a ground station).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Peer,
    Client,
}

/// One end's TLS files (PEM): the CA both ends' certificates come from,
/// this end's certificate and its private key.
#[derive(Clone, Debug, PartialEq)]
pub struct TlsFiles {
    pub ca: PathBuf,
    pub cert: PathBuf,
    pub key: PathBuf,
}

/// Explicit session configuration.
#[derive(Clone, Debug)]
pub struct LinkConfig {
    pub mode: Mode,
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    /// Mutual TLS (every endpoint is `tls/`), or None (plain TCP).
    pub tls: Option<TlsFiles>,
    /// Telecommands may cross this link: mutual TLS, or the mission's
    /// `link.allow_insecure`.
    pub commands: bool,
    /// How long a client tries to connect before opening fails (ms); -1 = forever.
    pub connect_timeout_ms: i64,
}

/// `tcp/HOST:PORT` or `tls/HOST:PORT` with a numeric port; returns (scheme, host).
pub fn check_endpoint(e: &str) -> Result<(&str, &str), LinkError> {
    let bad = || LinkError::Endpoint(e.to_string());
    let (scheme, rest) = e.split_once('/').ok_or_else(bad)?;
    if scheme != "tcp" && scheme != "tls" {
        return Err(bad());
    }
    let (host, port) = rest.rsplit_once(':').ok_or_else(bad)?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(bad());
    }
    Ok((scheme, host))
}

/// `localhost`, 127.0.0.0/8 or ::1.
fn is_loopback(host: &str) -> bool {
    let h = host.trim_start_matches('[').trim_end_matches(']');
    h == "localhost" || h.parse::<std::net::IpAddr>().is_ok_and(|a| a.is_loopback())
}

/// The link to `endpoint` under the mission's `[link]` rules (paths
/// relative to `base_dir`): `tls/` needs the CA, certificate and key (each
/// file readable); plain `tcp/` on a non-loopback address is refused
/// unless `allow_insecure` (then a warning). Telecommands cross only a TLS
/// link, or a plain one with `allow_insecure`.
pub fn secured(
    mode: Mode,
    endpoint: &str,
    link: &msgs::config::Link,
    base_dir: &Path,
) -> Result<LinkConfig, LinkError> {
    let (scheme, host) = check_endpoint(endpoint)?;
    let tls = if scheme == "tls" {
        if !link.has_tls() {
            return Err(LinkError::Security(format!(
                "{endpoint}: a tls/ endpoint needs [link] ca_cert, cert and key in the mission file"
            )));
        }
        let file = |key: &str, p: &str| -> Result<PathBuf, LinkError> {
            let path = base_dir.join(p);
            std::fs::metadata(&path)
                .map_err(|e| LinkError::Security(format!("link.{key} = {}: {e}", path.display())))?;
            Ok(path)
        };
        Some(TlsFiles {
            ca: file("ca_cert", &link.ca_cert)?,
            cert: file("cert", &link.cert)?,
            key: file("key", &link.key)?,
        })
    } else {
        if !is_loopback(host) {
            if !link.allow_insecure {
                return Err(LinkError::Security(format!(
                    "{endpoint}: plain TCP on a non-loopback address lets anyone who reaches it read the telemetry; use tls/ with [link] certificates, or set link.allow_insecure = true"
                )));
            }
            tracing::warn!(endpoint, "plain TCP on a non-loopback address (link.allow_insecure = true): the link is neither encrypted nor authenticated");
        }
        None
    };
    let commands = tls.is_some() || link.allow_insecure;
    let (listen, connect) = match mode {
        Mode::Peer => (vec![endpoint.to_string()], vec![]),
        Mode::Client => (vec![], vec![endpoint.to_string()]),
    };
    Ok(LinkConfig { mode, listen, connect, tls, commands, connect_timeout_ms: -1 })
}

impl LinkConfig {
    /// The vehicle side: a peer listening on plain `listen` (no telecommands).
    pub fn bridge(listen: &str) -> Self {
        Self {
            mode: Mode::Peer,
            listen: vec![listen.to_string()],
            connect: vec![],
            tls: None,
            commands: false,
            connect_timeout_ms: -1,
        }
    }

    /// A ground station connecting to the bridge at plain `connect`.
    pub fn station(connect: &str) -> Self {
        Self {
            mode: Mode::Client,
            listen: vec![],
            connect: vec![connect.to_string()],
            tls: None,
            commands: false,
            connect_timeout_ms: -1,
        }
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
        let tls = match &self.tls {
            None => String::new(),
            Some(t) => {
                let q = |p: &Path| serde_json::to_string(&p.to_string_lossy()).unwrap_or_default();
                // Mutual: the listener asks for the client's certificate,
                // the client checks the listener's name against its certificate.
                format!(
                    r#"transport: {{ link: {{ tls: {{ root_ca_certificate: {ca}, listen_private_key: {key}, listen_certificate: {cert},
                        connect_private_key: {key}, connect_certificate: {cert}, enable_mtls: true, verify_name_on_connect: true,
                        close_link_on_expiration: true }} }} }},"#,
                    ca = q(&t.ca),
                    key = q(&t.key),
                    cert = q(&t.cert)
                )
            }
        };
        let text = format!(
            r#"{{
                mode: "{mode}",
                listen: {{ endpoints: {} }},
                connect: {{ endpoints: {}, timeout_ms: {timeout}, exit_on_failure: {exit} }},
                scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }},
                {tls}
            }}"#,
            list(&self.listen),
            list(&self.connect),
            timeout = self.connect_timeout_ms,
            exit = self.connect_timeout_ms >= 0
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

/// Why a link refuses telecommands (the station and the CLI say the same).
pub const NO_COMMANDS: &str = "telecommands cross only a mutual-TLS link (tls/HOST:PORT with [link] ca_cert, cert and key) or one the mission file marks link.allow_insecure = true";

/// `m` postcard-encoded onto `p` (Zenoh takes the payload by value: one buffer per message).
fn publish<T: Wire>(p: &zenoh::pubsub::Publisher<'static>, m: &T) -> Result<(), LinkError> {
    let mut buf = Vec::new();
    encode(m, &mut buf).map_err(|e| LinkError::Session(e.to_string()))?;
    p.put(buf).wait().map_err(|e| LinkError::Session(e.to_string()))
}

/// The first `T` on `sub` within `timeout` that `want` takes (payloads
/// that do not decode are skipped); None when none came.
fn first_within<T: Wire>(sub: &Fifo, timeout: Duration, want: impl Fn(&T) -> bool) -> Result<Option<T>, LinkError> {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < timeout {
        let Some(s) =
            sub.recv_timeout(timeout.saturating_sub(t0.elapsed())).map_err(|e| LinkError::Session(e.to_string()))?
        else {
            break;
        };
        if let Ok(m) = decode::<T>(&s.payload().to_bytes()) {
            if want(&m) {
                return Ok(Some(m));
            }
        }
    }
    Ok(None)
}

/// The telecommand and ack keys of `instance`.
fn command_keys(instance: &str) -> (String, String) {
    (key(instance, msgs::messages::topic::TELECOMMAND), key(instance, msgs::messages::topic::COMMAND_ACK))
}

/// A ground station's command path: the newest telemetry for "now",
/// telecommands up, acks down (`ground command --zenoh`).
pub struct CommandStation {
    _session: zenoh::Session,
    telemetry: Fifo,
    acks: Fifo,
    commands: zenoh::pubsub::Publisher<'static>,
}

impl CommandStation {
    /// Connects within `timeout` or fails (a station whose certificate the
    /// bridge refuses never connects).
    pub fn new(cfg: &LinkConfig, instance: &str, timeout: Duration) -> Result<Self, LinkError> {
        let cfg = &LinkConfig { connect_timeout_ms: timeout.as_millis() as i64, ..cfg.clone() };
        if !cfg.commands {
            return Err(LinkError::Security(NO_COMMANDS.into()));
        }
        let session = cfg.open()?;
        let (kt, _, _) = keys(instance);
        let (kc, ka) = command_keys(instance);
        let telemetry = session.declare_subscriber(kt.clone()).wait().map_err(zerr(&kt))?;
        let acks = session.declare_subscriber(ka.clone()).wait().map_err(zerr(&ka))?;
        let commands = session.declare_publisher(kc.clone()).wait().map_err(zerr(&kc))?;
        Ok(Self { _session: session, telemetry, acks, commands })
    }

    /// Mission time of the next telemetry within `timeout` (None: none came).
    pub fn now(&self, timeout: Duration) -> Result<Option<f64>, LinkError> {
        Ok(first_within::<Telemetry>(&self.telemetry, timeout, |_| true)?.map(|t| t.header.sim_time_s))
    }

    pub fn send(&self, c: &Telecommand) -> Result<(), LinkError> {
        publish(&self.commands, c)
    }

    /// The ack of (`sender`, `sequence`) within `timeout`.
    pub fn ack(&self, sender: &[u8; 16], sequence: u64, timeout: Duration) -> Result<Option<CommandAck>, LinkError> {
        first_within::<CommandAck>(&self.acks, timeout, |a| a.sender == *sender && a.command_sequence == sequence)
    }
}

/// The telemetry, events and mission keys of `instance`.
fn keys(instance: &str) -> (String, String, String) {
    use msgs::messages::topic;
    (key(instance, topic::TELEMETRY), key(instance, topic::EVENTS), key(instance, topic::MISSION))
}

/// A message that crosses the link: postcard with our header.
pub trait Wire: Serialize + DeserializeOwned {
    const TYPE_NAME: &'static str;
    fn wire_header(&self) -> &Header;
    /// Its arrays of its robot's sizes (a message without any: true).
    fn wire_shape_ok(&self) -> bool {
        true
    }
}

impl<T: Message> Wire for T {
    const TYPE_NAME: &'static str = <T as Message>::TYPE_NAME;
    fn wire_header(&self) -> &Header {
        self.header()
    }
    fn wire_shape_ok(&self) -> bool {
        self.has_shape()
    }
}

impl Wire for Telecommand {
    const TYPE_NAME: &'static str = "sffr.Telecommand.v4";
    fn wire_header(&self) -> &Header {
        &self.header
    }
}

impl Wire for msgs::MissionInfo {
    const TYPE_NAME: &'static str = "sffr.MissionInfo.v4";
    fn wire_header(&self) -> &Header {
        &self.header
    }
    fn wire_shape_ok(&self) -> bool {
        self.has_shape()
    }
}

impl Wire for CommandAck {
    const TYPE_NAME: &'static str = "sffr.CommandAck.v4";
    fn wire_header(&self) -> &Header {
        &self.header
    }
}

/// `m` as a postcard payload into `out` (cleared first).
pub fn encode<T: Wire>(m: &T, out: &mut Vec<u8>) -> Result<(), DecodeError> {
    out.clear();
    let bytes =
        postcard::to_extend(m, std::mem::take(out)).map_err(|e| DecodeError::Postcard(T::TYPE_NAME, e.to_string()))?;
    *out = bytes;
    Ok(())
}

/// A payload back into `T`: the whole payload, our schema version.
pub fn decode<T: Wire>(bytes: &[u8]) -> Result<T, DecodeError> {
    let (m, rest) =
        postcard::take_from_bytes::<T>(bytes).map_err(|e| DecodeError::Postcard(T::TYPE_NAME, e.to_string()))?;
    if !rest.is_empty() {
        return Err(DecodeError::Trailing { extra: rest.len() });
    }
    if m.wire_header().schema_version != SCHEMA_VERSION {
        return Err(DecodeError::Schema { found: m.wire_header().schema_version });
    }
    if !m.wire_shape_ok() {
        return Err(DecodeError::Shape { robot: m.wire_header().robot });
    }
    Ok(m)
}

/// Vehicle side: publishes telemetry and events; with telecommands
/// allowed ([`LinkConfig::commands`]) also takes telecommands in and sends
/// their acks out.
pub struct Uplink {
    _session: zenoh::Session,
    telemetry: zenoh::pubsub::Publisher<'static>,
    events: zenoh::pubsub::Publisher<'static>,
    mission: zenoh::pubsub::Publisher<'static>,
    commands: Option<(Fifo, zenoh::pubsub::Publisher<'static>)>,
    pub sent: u64,
    /// Telecommand payloads that did not decode (counted, dropped).
    pub command_decode_errors: u64,
}

type Fifo = zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

fn zerr(key: &str) -> impl Fn(zenoh::Error) -> LinkError + '_ {
    move |e| LinkError::Key { key: key.to_string(), why: e.to_string() }
}

impl Uplink {
    pub fn new(cfg: &LinkConfig, instance: &str) -> Result<Self, LinkError> {
        let session = cfg.open()?;
        let (kt, ke, km) = keys(instance);
        let telemetry = session.declare_publisher(kt.clone()).wait().map_err(zerr(&kt))?;
        let events = session.declare_publisher(ke.clone()).wait().map_err(zerr(&ke))?;
        let mission = session.declare_publisher(km.clone()).wait().map_err(zerr(&km))?;
        let commands = if cfg.commands {
            let (kc, ka) = command_keys(instance);
            let sub = session.declare_subscriber(kc.clone()).wait().map_err(zerr(&kc))?;
            let ack = session.declare_publisher(ka.clone()).wait().map_err(zerr(&ka))?;
            Some((sub, ack))
        } else {
            None
        };
        Ok(Self { _session: session, telemetry, events, mission, commands, sent: 0, command_decode_errors: 0 })
    }

    /// The next well-formed telecommand from the link (malformed payloads
    /// are counted and skipped); pending forever when telecommands are off.
    pub async fn next_command(&mut self) -> Result<Telecommand, LinkError> {
        let Some((sub, _)) = &self.commands else {
            return std::future::pending().await;
        };
        loop {
            let sample = sub.recv_async().await.map_err(|e| LinkError::Session(e.to_string()))?;
            match decode::<Telecommand>(&sample.payload().to_bytes()) {
                Ok(c) => return Ok(c),
                Err(e) => {
                    self.command_decode_errors += 1;
                    tracing::warn!(error = %e, "telecommand payload dropped");
                }
            }
        }
    }

    /// An ack down the link (dropped when telecommands are off).
    pub fn ack(&mut self, a: &CommandAck) -> Result<(), LinkError> {
        match &self.commands {
            Some((_, p)) => publish(p, a),
            None => Ok(()),
        }
    }

    fn put<T: Message>(&mut self, m: &T) -> Result<(), LinkError> {
        let p = if T::TOPIC == crate::Topic::Events { &self.events } else { &self.telemetry };
        publish(p, m)?;
        self.sent += 1;
        Ok(())
    }

    pub fn telemetry(&mut self, t: &Telemetry) -> Result<(), LinkError> {
        self.put(t)
    }

    pub fn event(&mut self, e: &Event) -> Result<(), LinkError> {
        self.put(e)
    }

    /// The running mission, as the plant tells it (every second).
    pub fn mission(&mut self, m: &msgs::MissionInfo) -> Result<(), LinkError> {
        publish(&self.mission, m)?;
        self.sent += 1;
        Ok(())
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
// Plain `Copy` messages moved once from the link to the screen: boxing the
// large one would only add an allocation per message.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum Received {
    Telemetry(Telemetry),
    Event(Event),
    Mission(msgs::MissionInfo),
}

/// Ground side: subscribes telemetry and events.
pub struct Downlink {
    _session: zenoh::Session,
    telemetry: Fifo,
    events: Fifo,
    mission: Fifo,
    pub counters: DownlinkCounters,
    pub last_error: Option<DecodeError>,
}

impl Downlink {
    pub fn new(cfg: &LinkConfig, instance: &str) -> Result<Self, LinkError> {
        let session = cfg.open()?;
        let (kt, ke, km) = keys(instance);
        let telemetry = session.declare_subscriber(kt.clone()).wait().map_err(zerr(&kt))?;
        let events = session.declare_subscriber(ke.clone()).wait().map_err(zerr(&ke))?;
        let mission = session.declare_subscriber(km.clone()).wait().map_err(zerr(&km))?;
        let counters = DownlinkCounters::default();
        Ok(Self { _session: session, telemetry, events, mission, counters, last_error: None })
    }

    /// Hand every waiting message to the callbacks (waits up to `timeout`
    /// for the first telemetry); returns how many were good.
    pub fn poll(
        &mut self,
        timeout: Duration,
        mut on_tel: impl FnMut(Telemetry),
        mut on_ev: impl FnMut(Event),
        now_mono_ns: impl Fn() -> u64,
    ) -> Result<u64, LinkError> {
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
                s = self.mission.recv_async() => {
                    let sample = s.map_err(|e| LinkError::Session(e.to_string()))?;
                    match decode::<msgs::MissionInfo>(&sample.payload().to_bytes()) {
                        Ok(m) => return Ok(Received::Mission(m)),
                        Err(e) => self.reject(e),
                    }
                    continue;
                }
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
        assert!(matches!(
            LinkConfig {
                mode: Mode::Peer,
                listen: vec![],
                connect: vec![],
                tls: None,
                commands: false,
                connect_timeout_ms: -1
            }
            .zenoh_config(),
            Err(LinkError::NoEndpoint)
        ));
    }

    #[test]
    fn the_link_rules_refuse_plain_tcp_off_loopback_and_tls_without_its_files() {
        let base = Path::new(env!("CARGO_MANIFEST_DIR"));
        let plain = msgs::config::Link::default();
        for ep in ["tcp/127.0.0.1:7447", "tcp/localhost:7447", "tcp/[::1]:7447"] {
            let l = secured(Mode::Peer, ep, &plain, base).unwrap();
            assert!(l.tls.is_none() && !l.commands, "{ep}: loopback plain TCP carries no telecommands");
        }
        for ep in ["tcp/0.0.0.0:7447", "tcp/192.0.2.7:7447", "tcp/vehicle.example:7447"] {
            assert!(matches!(secured(Mode::Client, ep, &plain, base), Err(LinkError::Security(_))), "{ep}");
        }
        let insecure = msgs::config::Link { allow_insecure: true, ..Default::default() };
        assert!(secured(Mode::Peer, "tcp/0.0.0.0:7447", &insecure, base).unwrap().commands);
        assert!(
            matches!(secured(Mode::Peer, "tls/127.0.0.1:7447", &plain, base), Err(LinkError::Security(m)) if m.contains("needs [link]"))
        );
        // Any readable files pass this check; the handshake checks what they hold.
        let files = msgs::config::Link {
            ca_cert: "Cargo.toml".into(),
            cert: "Cargo.toml".into(),
            key: "Cargo.toml".into(),
            allow_insecure: false,
        };
        let l = secured(Mode::Client, "tls/127.0.0.1:7447", &files, base).unwrap();
        assert!(l.commands && l.tls.as_ref().unwrap().ca.ends_with("Cargo.toml"));
        let c = l.zenoh_config().unwrap();
        assert_eq!(c.get_json("transport/link/tls/enable_mtls").unwrap(), "true");
        assert_eq!(c.get_json("transport/link/tls/verify_name_on_connect").unwrap(), "true");
        let gone = msgs::config::Link { ca_cert: "no-such.pem".into(), ..files };
        assert!(
            matches!(secured(Mode::Client, "tls/127.0.0.1:7447", &gone, base), Err(LinkError::Security(m)) if m.contains("link.ca_cert"))
        );
    }

    #[test]
    fn telecommands_and_acks_round_trip_and_garbage_is_refused() {
        let mut c = Telecommand {
            header: Header { schema_version: SCHEMA_VERSION, sequence: 7, ..Default::default() },
            kind: 1,
            valid_until_s: 3.0,
            ..Default::default()
        };
        c.sender[..3].copy_from_slice(b"ops");
        let mut buf = Vec::new();
        encode(&c, &mut buf).unwrap();
        assert_eq!(decode::<Telecommand>(&buf).unwrap(), c);
        assert!(decode::<Telecommand>(&buf[..buf.len() - 1]).is_err());
        assert!(decode::<Telecommand>(b"garbage").is_err());
        c.header.schema_version = 1;
        encode(&c, &mut buf).unwrap();
        assert_eq!(decode::<Telecommand>(&buf), Err(DecodeError::Schema { found: 1 }));
        let a = CommandAck {
            header: Header { schema_version: SCHEMA_VERSION, ..Default::default() },
            status: 3,
            ..Default::default()
        };
        encode(&a, &mut buf).unwrap();
        assert_eq!(decode::<CommandAck>(&buf).unwrap(), a);
    }

    proptest! {
        /// Any bytes on the telecommand key: a decode error or a command, never a panic.
        #[test]
        fn the_telecommand_decoder_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = decode::<Telecommand>(&bytes);
        }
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
        let dims = msgs::Dims::new(8, 2).unwrap();
        let mut t = Telemetry::zeroed(dims);
        t.header.schema_version = SCHEMA_VERSION;
        t.header.robot = msgs::messages::RobotId::new(dims, 7);
        t.cif = 1.35;
        t.s[3] = -2e-4;
        let mut buf = Vec::new();
        encode(&t, &mut buf).unwrap();
        assert_eq!(decode::<Telemetry>(&buf).unwrap(), t);
        // An array not of the robot's size is refused, naming the robot.
        let mut short = t;
        short.k = msgs::Bounded::from_slice(&[0.0; 13]).unwrap();
        encode(&short, &mut buf).unwrap();
        let e = decode::<Telemetry>(&buf).unwrap_err();
        assert_eq!(e, DecodeError::Shape { robot: t.header.robot });
        assert!(e.to_string().contains("a 14-DOF robot (layout 00000007)"), "{e}");
        encode(&t, &mut buf).unwrap();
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
            let mut t = Telemetry::zeroed(msgs::Dims::new(8, 2).unwrap());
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
            let mut t = Telemetry::zeroed(msgs::Dims::new(8, 2).unwrap());
            t.header.schema_version = SCHEMA_VERSION;
            t.cif = cif;
            let mut buf = Vec::new();
            encode(&t, &mut buf).unwrap();
            let n = cut.min(buf.len() - 1);
            prop_assert!(decode::<Telemetry>(&buf[..n]).is_err());
        }
    }
}
