//! A live Foxglove WebSocket server (protocol `foxglove.websocket.v1`,
//! JSON channels): what `ground foxglove --listen ADDR` serves while a
//! mission runs, the same channels a recording holds.
//!
//! Protocol (the parts a viewer needs): on connect the server sends
//! `serverInfo` and `advertise` (every channel with its schema); the client
//! sends `subscribe` / `unsubscribe` (its own subscription ids); each message
//! then goes to each subscriber as a binary frame `[0x01, subscription id
//! u32 LE, timestamp u64 LE (ns, simulated time), payload]`. Latched
//! channels (the robot description) are sent to each new subscriber.
//!
//! Never slows its source: [`Server::publish`] only `try_send`s into each
//! client's bounded queue ([`CLIENT_QUEUE`] messages) and counts what a full
//! queue drops; each client has its own thread doing the socket I/O.

use crate::message::{Message, Topic};
use crate::scene::Scene;
use crate::schema::json_schema;
use msgs::messages::{ActuatorCommand, Event, SensorFrame, Telemetry};
use std::collections::HashMap;
use std::io;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;
use tungstenite::handshake::server::{ErrorResponse, Request as HttpRequest, Response as HttpResponse};
use tungstenite::{Message as WsMessage, WebSocket};

/// The WebSocket subprotocol of Foxglove's live protocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// Messages queued per client before newer ones are dropped.
pub const CLIENT_QUEUE: usize = 1024;

/// A client whose socket accepts nothing for this long is disconnected.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

/// Binary opcode of a message frame.
const MESSAGE_DATA: u8 = 0x01;

/// One advertised channel.
#[derive(Clone, Debug)]
pub struct Channel {
    pub id: u32,
    pub topic: String,
    pub schema_name: String,
    /// JSON Schema text.
    pub schema: String,
}

/// Server counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ServerStats {
    /// Clients that completed the handshake, in all.
    pub clients: u64,
    /// Message frames queued for clients.
    pub queued: u64,
    /// Message frames dropped because a client's queue was full.
    pub dropped: u64,
    /// Client requests that were not valid protocol (ignored).
    pub bad_requests: u64,
}

#[derive(Default)]
struct Counters {
    clients: AtomicU64,
    queued: AtomicU64,
    dropped: AtomicU64,
    bad_requests: AtomicU64,
}

/// A message to one client: channel, time, the shared payload.
type Frame = (u32, u64, Arc<[u8]>);

/// A connected client as the publisher sees it.
struct Client {
    tx: SyncSender<Frame>,
    /// channel id → the client's subscription id.
    subscriptions: Arc<Mutex<HashMap<u32, u32>>>,
    alive: Arc<AtomicBool>,
}

/// The latest message of each latched channel: (log time ns, payload).
type Latched = HashMap<u32, (u64, Arc<[u8]>)>;

struct Shared {
    name: String,
    channels: Vec<Channel>,
    clients: Mutex<Vec<Client>>,
    latched: Mutex<Latched>,
    counters: Counters,
    stop: AtomicBool,
}

/// The server: an accept thread and one thread per client.
pub struct Server {
    shared: Arc<Shared>,
    addr: SocketAddr,
    accept: Option<JoinHandle<()>>,
}

impl Server {
    /// Listen on `addr` and advertise `channels` to every client.
    pub fn bind(addr: &str, name: &str, channels: Vec<Channel>) -> io::Result<Self> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let shared = Arc::new(Shared {
            name: name.to_string(),
            channels,
            clients: Mutex::new(Vec::new()),
            latched: Mutex::new(HashMap::new()),
            counters: Counters::default(),
            stop: AtomicBool::new(false),
        });
        let s = shared.clone();
        let accept =
            std::thread::Builder::new().name("foxglove-accept".into()).spawn(move || accept_loop(listener, s))?;
        Ok(Self { shared, addr, accept: Some(accept) })
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Send `payload` on `channel` to every client subscribed to it (never
    /// blocks: a full client queue drops it and counts).
    pub fn publish(&self, channel: u32, time_ns: u64, payload: &[u8]) {
        let mut clients = lock(&self.shared.clients);
        clients.retain(|c| c.alive.load(Ordering::Relaxed));
        let mut shared: Option<Arc<[u8]>> = None;
        for c in clients.iter() {
            if !lock(&c.subscriptions).contains_key(&channel) {
                continue;
            }
            let p = shared.get_or_insert_with(|| Arc::from(payload)).clone();
            match c.tx.try_send((channel, time_ns, p)) {
                Ok(()) => self.shared.counters.queued.fetch_add(1, Ordering::Relaxed),
                Err(TrySendError::Full(_)) => self.shared.counters.dropped.fetch_add(1, Ordering::Relaxed),
                Err(TrySendError::Disconnected(_)) => 0,
            };
        }
    }

    /// Keep `payload` as `channel`'s latest message: every later subscriber
    /// gets it on subscribing (and current subscribers now).
    pub fn latch(&self, channel: u32, time_ns: u64, payload: &[u8]) {
        lock(&self.shared.latched).insert(channel, (time_ns, Arc::from(payload)));
        self.publish(channel, time_ns, payload);
    }

    pub fn stats(&self) -> ServerStats {
        let c = &self.shared.counters;
        ServerStats {
            clients: c.clients.load(Ordering::Relaxed),
            queued: c.queued.load(Ordering::Relaxed),
            dropped: c.dropped.load(Ordering::Relaxed),
            bad_requests: c.bad_requests.load(Ordering::Relaxed),
        }
    }

    /// Clients connected now.
    pub fn connected(&self) -> usize {
        lock(&self.shared.clients).iter().filter(|c| c.alive.load(Ordering::Relaxed)).count()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(a) = self.accept.take() {
            let _ = a.join();
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A client thread that panicked cannot leave the maps half-written
    // (single inserts/removes): keep serving.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    let mut workers: Vec<JoinHandle<()>> = Vec::new();
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, peer)) => {
                let s = shared.clone();
                match std::thread::Builder::new().name("foxglove-client".into()).spawn(move || serve(stream, peer, s)) {
                    Ok(h) => workers.push(h),
                    Err(e) => tracing::warn!(error = %e, "cannot start a client thread"),
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => {
                tracing::warn!(error = %e, "accept failed");
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        workers.retain(|w| !w.is_finished());
    }
    for w in workers {
        let _ = w.join();
    }
}

/// The handshake answers with our subprotocol when the client offers it
/// (Foxglove does); a client that offers none is served all the same.
fn handshake(stream: TcpStream) -> Result<WebSocket<TcpStream>, String> {
    let pick = |req: &HttpRequest, mut resp: HttpResponse| -> Result<HttpResponse, ErrorResponse> {
        let offered = req
            .headers()
            .get_all("Sec-WebSocket-Protocol")
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(','))
            .any(|p| p.trim() == SUBPROTOCOL);
        if offered {
            resp.headers_mut().insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse().expect("a valid header value"));
        }
        Ok(resp)
    };
    tungstenite::accept_hdr(stream, pick).map_err(|e| e.to_string())
}

fn serve(stream: TcpStream, peer: SocketAddr, shared: Arc<Shared>) {
    // The handshake blocks (bounded); then short read timeouts interleave
    // reading requests with writing queued messages.
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(5)));
    let _ = stream.set_nodelay(true);
    let mut ws = match handshake(stream) {
        Ok(ws) => ws,
        Err(e) => {
            shared.counters.bad_requests.fetch_add(1, Ordering::Relaxed);
            return tracing::warn!(%peer, error = %e, "WebSocket handshake failed");
        }
    };
    let _ = ws.get_mut().set_read_timeout(Some(Duration::from_millis(5)));
    // A viewer that takes nothing for this long is dropped (its thread
    // would otherwise sit in a write for ever).
    let _ = ws.get_mut().set_write_timeout(Some(WRITE_TIMEOUT));
    shared.counters.clients.fetch_add(1, Ordering::Relaxed);
    tracing::info!(%peer, "Foxglove client connected");
    let (tx, rx) = sync_channel::<Frame>(CLIENT_QUEUE);
    let subscriptions = Arc::new(Mutex::new(HashMap::new()));
    let alive = Arc::new(AtomicBool::new(true));
    lock(&shared.clients).push(Client { tx, subscriptions: subscriptions.clone(), alive: alive.clone() });
    let why = session(&mut ws, &rx, &subscriptions, &shared).err().unwrap_or_else(|| "server stopping".into());
    alive.store(false, Ordering::Relaxed);
    let _ = ws.close(None);
    let _ = ws.flush();
    tracing::info!(%peer, reason = %why, "Foxglove client gone");
}

fn server_info(shared: &Shared) -> String {
    serde_json::json!({
        "op": "serverInfo",
        "name": shared.name,
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
    })
    .to_string()
}

fn advertise(shared: &Shared) -> String {
    let channels: Vec<_> = shared
        .channels
        .iter()
        .map(|c| serde_json::json!({ "id": c.id, "topic": c.topic, "encoding": "json", "schemaName": c.schema_name, "schema": c.schema, "schemaEncoding": "jsonschema" }))
        .collect();
    serde_json::json!({ "op": "advertise", "channels": channels }).to_string()
}

/// A message frame: opcode, subscription id, timestamp, payload.
pub fn message_frame(subscription: u32, time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(13 + payload.len());
    b.push(MESSAGE_DATA);
    b.extend_from_slice(&subscription.to_le_bytes());
    b.extend_from_slice(&time_ns.to_le_bytes());
    b.extend_from_slice(payload);
    b
}

/// A client request, parsed.
#[derive(Debug, PartialEq)]
pub enum ClientRequest {
    /// (subscription id, channel id) pairs.
    Subscribe(Vec<(u32, u32)>),
    Unsubscribe(Vec<u32>),
    /// Valid JSON with an op we do not serve (ignored).
    Other,
}

/// Parse a client's text message; `Err` for anything malformed.
pub fn parse_request(text: &str) -> Result<ClientRequest, String> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let u32_of = |v: &serde_json::Value, what: &str| {
        v.as_u64().and_then(|x| u32::try_from(x).ok()).ok_or_else(|| format!("{what} is not a u32"))
    };
    match v["op"].as_str() {
        Some("subscribe") => {
            let subs = v["subscriptions"].as_array().ok_or("subscribe without subscriptions")?;
            subs.iter()
                .map(|s| Ok((u32_of(&s["id"], "id")?, u32_of(&s["channelId"], "channelId")?)))
                .collect::<Result<_, String>>()
                .map(ClientRequest::Subscribe)
        }
        Some("unsubscribe") => {
            let ids = v["subscriptionIds"].as_array().ok_or("unsubscribe without subscriptionIds")?;
            ids.iter()
                .map(|i| u32_of(i, "subscription id"))
                .collect::<Result<_, String>>()
                .map(ClientRequest::Unsubscribe)
        }
        Some(_) => Ok(ClientRequest::Other),
        None => Err("no op".into()),
    }
}

fn session(
    ws: &mut WebSocket<TcpStream>,
    rx: &Receiver<Frame>,
    subs: &Mutex<HashMap<u32, u32>>,
    shared: &Shared,
) -> Result<(), String> {
    let e = |e: tungstenite::Error| e.to_string();
    ws.send(WsMessage::text(server_info(shared))).map_err(e)?;
    ws.send(WsMessage::text(advertise(shared))).map_err(e)?;
    while !shared.stop.load(Ordering::Relaxed) {
        match ws.read() {
            Ok(WsMessage::Text(t)) => match parse_request(t.as_str()) {
                Ok(ClientRequest::Subscribe(list)) => {
                    for (sub, channel) in list {
                        if !shared.channels.iter().any(|c| c.id == channel) {
                            shared.counters.bad_requests.fetch_add(1, Ordering::Relaxed);
                            continue;
                        }
                        lock(subs).insert(channel, sub);
                        let latched = lock(&shared.latched).get(&channel).cloned();
                        if let Some((t, p)) = latched {
                            ws.send(WsMessage::binary(message_frame(sub, t, &p))).map_err(e)?;
                        }
                    }
                }
                Ok(ClientRequest::Unsubscribe(ids)) => lock(subs).retain(|_, s| !ids.contains(s)),
                Ok(ClientRequest::Other) => {}
                Err(why) => {
                    shared.counters.bad_requests.fetch_add(1, Ordering::Relaxed);
                    tracing::debug!(%why, "bad client request");
                }
            },
            Ok(WsMessage::Close(_)) => return Err("closed by the client".into()),
            Ok(_) => {}
            Err(tungstenite::Error::Io(io))
                if matches!(io.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {}
            Err(err) => return Err(err.to_string()),
        }
        // Everything queued, then one flush.
        let mut wrote = false;
        while let Ok((channel, t, p)) = rx.try_recv() {
            let Some(&sub) = lock(subs).get(&channel) else { continue };
            ws.write(WsMessage::binary(message_frame(sub, t, &p))).map_err(e)?;
            wrote = true;
        }
        if wrote {
            ws.flush().map_err(e)?;
        }
    }
    Ok(())
}

/// Channel id of a flight topic (1-4, [`Topic::ALL`] order) and of scene
/// channel `i` (5-8, [`crate::scene::CHANNELS`] order).
pub fn topic_channel(t: Topic) -> u32 {
    1 + t.index() as u32
}
pub fn scene_channel(i: usize) -> u32 {
    5 + i as u32
}

/// The channels of a mission: the four flight topics with their JSON
/// Schemas, then (with a scene) the scene's four, as a recording has them.
pub fn mission_channels(with_scene: bool) -> Vec<Channel> {
    fn flight<T: Message>() -> Channel {
        Channel {
            id: topic_channel(T::TOPIC),
            topic: T::TOPIC.name().to_string(),
            schema_name: T::TYPE_NAME.to_string(),
            schema: json_schema::<T>().to_string(),
        }
    }
    let mut c = vec![flight::<SensorFrame>(), flight::<ActuatorCommand>(), flight::<Telemetry>(), flight::<Event>()];
    if with_scene {
        for (i, (topic, name, schema)) in crate::scene::CHANNELS.iter().enumerate() {
            c.push(Channel {
                id: scene_channel(i),
                topic: topic.to_string(),
                schema_name: name.to_string(),
                schema: schema.to_string(),
            });
        }
    }
    c
}

/// A mission served live: each flight message on its channel and, with a
/// scene, the scene's messages it makes (the robot description latched).
pub struct Live {
    server: Server,
    scene: Option<Scene>,
    log_name: String,
    buf: Vec<u8>,
    /// Least simulated time between two drawn sensor frames (s).
    scene_period_s: f64,
    last_drawn_s: f64,
}

impl Live {
    /// `scene_hz`: most sensor frames a second turned into `/tf` and
    /// `/scene` (a viewer draws at display rate; every frame at the
    /// control rate costs CPU the flight's machine may need). 0: every frame.
    pub fn new(server: Server, scene: Option<Scene>, log_name: &str, scene_hz: f64) -> Self {
        if let Some(s) = &scene {
            server.latch(scene_channel(3), 0, s.robot_description().to_string().as_bytes());
        }
        let scene_period_s = if scene_hz > 0.0 { 1.0 / scene_hz } else { 0.0 };
        Self {
            server,
            scene,
            log_name: log_name.to_string(),
            buf: Vec::with_capacity(4096),
            scene_period_s,
            last_drawn_s: f64::NEG_INFINITY,
        }
    }

    pub fn server(&self) -> &Server {
        &self.server
    }

    /// Sensor frames the scene left undrawn: they named another robot
    /// than this station's mission file (0 without a scene).
    pub fn frames_of_another_robot(&self) -> u64 {
        self.scene.as_ref().map_or(0, Scene::frames_of_another_robot)
    }

    /// Serve `m` (and its scene messages) to the subscribed clients.
    pub fn message<T: Message>(&mut self, m: &T) {
        let h = m.header();
        let t = crate::message::sim_time_ns(h.sim_time_s);
        self.buf.clear();
        if serde_json::to_writer(&mut self.buf, m).is_ok() {
            self.server.publish(topic_channel(T::TOPIC), t, &self.buf);
        }
        if let Some(scene) = self.scene.as_mut() {
            if let crate::message::MessageRef::Sensor(_) = m.as_ref() {
                // Small tolerance: frames at exactly the period are not skipped by rounding.
                if h.sim_time_s - self.last_drawn_s < self.scene_period_s * 0.999 {
                    return;
                }
                self.last_drawn_s = h.sim_time_s;
            }
            let server = &self.server;
            let _ = scene.messages_of(m, &self.log_name, |i, v| {
                server.publish(scene_channel(i), t, v.to_string().as_bytes());
                Ok::<(), ()>(())
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_parse_and_garbage_is_an_error() {
        assert_eq!(
            parse_request(r#"{"op":"subscribe","subscriptions":[{"id":7,"channelId":2}]}"#),
            Ok(ClientRequest::Subscribe(vec![(7, 2)]))
        );
        assert_eq!(
            parse_request(r#"{"op":"unsubscribe","subscriptionIds":[7]}"#),
            Ok(ClientRequest::Unsubscribe(vec![7]))
        );
        assert_eq!(parse_request(r#"{"op":"getParameters"}"#), Ok(ClientRequest::Other));
        for bad in [
            "",
            "{",
            "[]",
            r#"{"op":"subscribe"}"#,
            r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":2}]}"#,
            r#"{"op":"unsubscribe","subscriptionIds":["x"]}"#,
        ] {
            assert!(parse_request(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn message_frames_have_the_protocol_layout() {
        let f = message_frame(0x0102_0304, 5_000_000_001, b"{}");
        assert_eq!(f[0], 1);
        assert_eq!(&f[1..5], &[4, 3, 2, 1]);
        assert_eq!(u64::from_le_bytes(f[5..13].try_into().unwrap()), 5_000_000_001);
        assert_eq!(&f[13..], b"{}");
    }

    /// A client that subscribes and then never reads: the publisher is
    /// never blocked, its queue fills and the rest is counted as dropped.
    #[test]
    fn a_client_that_never_reads_never_blocks_the_publisher() {
        let ch = vec![Channel { id: 1, topic: "/x".into(), schema_name: "x".into(), schema: "{}".into() }];
        let server = Server::bind("127.0.0.1:0", "test", ch).unwrap();
        let url = format!("ws://{}", server.local_addr());
        let (mut ws, _) = tungstenite::connect(url.as_str()).unwrap();
        for _ in 0..2 {
            let _ = ws.read().unwrap(); // serverInfo, advertise
        }
        ws.send(WsMessage::text(r#"{"op":"subscribe","subscriptions":[{"id":9,"channelId":1}]}"#)).unwrap();
        // Wait until the server has the subscription, then flood.
        let t0 = std::time::Instant::now();
        while server.stats().queued == 0 && t0.elapsed() < Duration::from_secs(5) {
            server.publish(1, 0, b"{}");
            std::thread::sleep(Duration::from_millis(5));
        }
        let payload = vec![b' '; 64 * 1024];
        let t = std::time::Instant::now();
        for _ in 0..20_000 {
            server.publish(1, 0, &payload);
        }
        // 1.3 GB offered to a client that reads nothing: it took no time
        // (bounded by memory copies, not the socket) and most was dropped.
        assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
        let s = server.stats();
        assert!(s.dropped > 10_000, "{s:?}");
        // The first message of the flood reaches the client intact.
        let m = loop {
            match ws.read().unwrap() {
                WsMessage::Binary(b) => break b,
                _ => continue,
            }
        };
        assert_eq!(&m[1..5], &9u32.to_le_bytes());
    }
}
