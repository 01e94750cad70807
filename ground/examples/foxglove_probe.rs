//! A viewer-side probe of `ground foxglove`: connects as Foxglove does,
//! subscribes to every advertised channel and, when the server closes (or
//! after `SECONDS`), prints one JSON line of messages and bytes per topic.
//!
//! `cargo run --release -p ground --example foxglove_probe -- ws://127.0.0.1:8765 [SECONDS]`

use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let url = args.next().ok_or("usage: foxglove_probe ws://HOST:PORT [SECONDS]")?;
    let seconds: f64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(3600.0);
    let mut req = url.as_str().into_client_request()?;
    req.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.websocket.v1".parse()?);
    let host = req.uri().authority().ok_or("no host in the URL")?.to_string();
    let stream = std::net::TcpStream::connect(&host)?;
    stream.set_read_timeout(Some(Duration::from_millis(200)))?;
    let (mut ws, _) = tungstenite::client(req, stream).map_err(|e| e.to_string())?;
    let mut topics: BTreeMap<u64, String> = BTreeMap::new();
    let mut counts: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < seconds {
        match ws.read() {
            Ok(Message::Text(t)) => {
                let v: serde_json::Value = serde_json::from_str(t.as_str())?;
                if v["op"] == "advertise" {
                    let mut subs = Vec::new();
                    for c in v["channels"].as_array().into_iter().flatten() {
                        let id = c["id"].as_u64().ok_or("channel without id")?;
                        topics.insert(id, c["topic"].as_str().unwrap_or("?").to_string());
                        subs.push(serde_json::json!({ "id": id, "channelId": id }));
                    }
                    ws.send(Message::text(
                        serde_json::json!({ "op": "subscribe", "subscriptions": subs }).to_string(),
                    ))?;
                }
            }
            Ok(Message::Binary(b)) if b.len() >= 13 && b[0] == 1 => {
                let sub = u32::from_le_bytes(b[1..5].try_into()?) as u64;
                let e = counts.entry(topics.get(&sub).cloned().unwrap_or_else(|| sub.to_string())).or_default();
                e.0 += 1;
                e.1 += (b.len() - 13) as u64;
            }
            Ok(Message::Close(_)) => break,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {}
            Err(_) => break, // the server went away
        }
    }
    let out: BTreeMap<_, _> =
        counts.into_iter().map(|(t, (n, b))| (t, serde_json::json!({ "messages": n, "bytes": b }))).collect();
    println!("{}", serde_json::to_string(&out)?);
    Ok(())
}
