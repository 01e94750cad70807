//! `sffr bench ipc`: one-way latency of a `SensorFrame`-sized message
//! between two processes, ping-pong (one-way = round trip / 2), for
//! iceoryx2 (zero-copy loan/send), Zenoh (TCP loopback, scouting off) and a
//! plain UDP loopback socket — same payload size, same run.
//!
//! Waiting: iceoryx2 and UDP busy-poll (non-blocking receive in a spin
//! loop: the transport's own latency, no scheduler wake-up); Zenoh blocks
//! in its subscriber's channel (its delivery runs on its own threads,
//! which a spinning receiver would starve on two cores).

use ground::link::LinkConfig;
use msgs::messages::SensorFrame;
use runtime::bus::{send, Bus};
use runtime::clock::mono_ns;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Payload size of every transport (bytes).
pub const PAYLOAD: usize = std::mem::size_of::<SensorFrame>();

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Transport {
    Iceoryx2,
    Zenoh,
    Udp,
}

impl Transport {
    pub fn name(self) -> &'static str {
        match self {
            Transport::Iceoryx2 => "iceoryx2",
            Transport::Zenoh => "zenoh",
            Transport::Udp => "udp",
        }
    }
}

/// One-way latency percentiles (µs).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Latency {
    pub transport: String,
    pub payload_bytes: usize,
    pub samples: usize,
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
    pub waiting: String,
}

fn latency(t: Transport, one_way_ns: Vec<u64>) -> Latency {
    let mut us: Vec<f64> = one_way_ns.iter().map(|&n| n as f64 / 1e3).collect();
    us.sort_by(f64::total_cmp);
    let at = |p: f64| msgs::summary::quantile_sorted(&us, p);
    Latency {
        transport: t.name().into(),
        payload_bytes: PAYLOAD,
        samples: us.len(),
        p50_us: at(0.5),
        p99_us: at(0.99),
        p999_us: at(0.999),
        max_us: at(1.0),
        waiting: if t == Transport::Zenoh { "blocking receive" } else { "busy-poll" }.into(),
    }
}

fn free_udp_port() -> Result<u16, String> {
    let s = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    Ok(s.local_addr().map_err(|e| e.to_string())?.port())
}

fn free_tcp_port() -> Result<u16, String> {
    let s = std::net::TcpListener::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    Ok(s.local_addr().map_err(|e| e.to_string())?.port())
}

/// The parent side: start the echo child, ping `samples` times after
/// `warmup`, return the one-way latencies.
pub fn ping(t: Transport, samples: usize, warmup: usize) -> Result<Latency, String> {
    let instance = format!("ipc{}", std::process::id());
    let port = match t {
        Transport::Udp => free_udp_port()?,
        Transport::Zenoh => free_tcp_port()?,
        Transport::Iceoryx2 => 0,
    };
    let mut child = start_echo(t, &instance, port)?;
    let n = (samples + warmup) as u64;
    let mut out = Vec::with_capacity(samples);
    let mut keep = |i: u64, one_way_ns: u64| {
        if i as usize >= warmup {
            out.push(one_way_ns);
        }
    };
    let res = match t {
        Transport::Iceoryx2 => ping_iceoryx2(&instance, n, &mut keep),
        Transport::Udp => ping_udp(port, n, &mut keep),
        Transport::Zenoh => ping_zenoh(&instance, port, n, &mut keep),
    };
    let _ = child.kill();
    let _ = child.wait();
    res?;
    Ok(latency(t, out))
}

/// `sffr bench ipc-echo` for `t`, once it says it is ready.
fn start_echo(t: Transport, instance: &str, port: u16) -> Result<std::process::Child, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut child = Command::new(exe)
        .args(["bench", "ipc-echo", "--transport", t.name(), "--instance", instance, "--port", &port.to_string()])
        .args(["--seconds", "300"])
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start the echo process: {e}"))?;
    let mut lines = BufReader::new(child.stdout.take().ok_or("no stdout")?).lines();
    if !matches!(lines.next(), Some(Ok(l)) if l.contains("ready")) {
        let _ = child.kill();
        return Err(format!("the {} echo process did not start", t.name()));
    }
    Ok(child)
}

/// `n` pings over iceoryx2, each one-way time (half the round trip) to `keep`.
fn ping_iceoryx2(instance: &str, n: u64, keep: &mut impl FnMut(u64, u64)) -> Result<(), String> {
    let bus = Bus::new(instance, "ipc_ping").map_err(|e| e.to_string())?;
    let ping = bus.publisher::<SensorFrame>("ping").map_err(|e| e.to_string())?;
    let pong = bus.subscriber::<SensorFrame>("pong").map_err(|e| e.to_string())?;
    std::thread::sleep(Duration::from_millis(200));
    let mut f = SensorFrame::default();
    for i in 0..n {
        f.header.sequence = i;
        let t0 = mono_ns();
        send(&ping, f).map_err(|e| e.to_string())?;
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            if let Ok(Some(s)) = pong.receive() {
                if s.header.sequence == i {
                    break;
                }
            }
            if Instant::now() > deadline {
                return Err(format!("iceoryx2: no echo of {i}"));
            }
            std::hint::spin_loop();
        }
        keep(i, (mono_ns() - t0) / 2);
    }
    Ok(())
}

/// `n` pings over UDP on loopback.
fn ping_udp(port: u16, n: u64, keep: &mut impl FnMut(u64, u64)) -> Result<(), String> {
    let s = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    s.connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
    s.set_nonblocking(true).map_err(|e| e.to_string())?;
    let mut buf = vec![0u8; PAYLOAD];
    let mut rx = vec![0u8; PAYLOAD + 16];
    for i in 0..n {
        buf[..8].copy_from_slice(&i.to_le_bytes());
        let t0 = mono_ns();
        s.send(&buf).map_err(|e| e.to_string())?;
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            match s.recv(&mut rx) {
                Ok(len) if len >= 8 && rx[..8] == i.to_le_bytes() => break,
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(e.to_string()),
            }
            if Instant::now() > deadline {
                return Err(format!("udp: no echo of {i}"));
            }
            std::hint::spin_loop();
        }
        keep(i, (mono_ns() - t0) / 2);
    }
    Ok(())
}

/// `n` pings over Zenoh (TCP on loopback).
fn ping_zenoh(instance: &str, port: u16, n: u64, keep: &mut impl FnMut(u64, u64)) -> Result<(), String> {
    let ep = format!("tcp/127.0.0.1:{port}");
    let session = LinkConfig::station(&ep).open().map_err(|e| e.to_string())?;
    let ping = session.declare_publisher(format!("sffr/{instance}/ping")).wait().map_err(|e| e.to_string())?;
    let pong = session.declare_subscriber(format!("sffr/{instance}/pong")).wait().map_err(|e| e.to_string())?;
    let mut buf = vec![0u8; PAYLOAD];
    // Until the route exists, pings go nowhere: retry the first.
    let start = Instant::now();
    loop {
        buf[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        ping.put(buf.clone()).wait().map_err(|e| e.to_string())?;
        if let Ok(Some(_)) = pong.recv_timeout(Duration::from_millis(100)) {
            break;
        }
        if start.elapsed() > Duration::from_secs(10) {
            return Err("zenoh: no route to the echo process".into());
        }
    }
    for i in 0..n {
        buf[..8].copy_from_slice(&i.to_le_bytes());
        let t0 = mono_ns();
        ping.put(buf.clone()).wait().map_err(|e| e.to_string())?;
        loop {
            match pong.recv_timeout(Duration::from_secs(2)) {
                Ok(Some(s)) if s.payload().to_bytes()[..8] == i.to_le_bytes() => break,
                Ok(Some(_)) => {}
                _ => return Err(format!("zenoh: no echo of {i}")),
            }
        }
        keep(i, (mono_ns() - t0) / 2);
    }
    Ok(())
}

/// The echo side (`sffr bench ipc-echo`): send back every message.
pub fn echo(t: Transport, instance: &str, port: u16, seconds: f64) -> Result<(), String> {
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    let ready = || {
        println!("ipc echo ready");
        use std::io::Write;
        let _ = std::io::stdout().flush();
    };
    match t {
        Transport::Iceoryx2 => {
            let bus = Bus::new(instance, "ipc_echo").map_err(|e| e.to_string())?;
            let ping = bus.subscriber::<SensorFrame>("ping").map_err(|e| e.to_string())?;
            let pong = bus.publisher::<SensorFrame>("pong").map_err(|e| e.to_string())?;
            ready();
            while Instant::now() < until && !bus.terminated() {
                match ping.receive() {
                    Ok(Some(s)) => send(&pong, *s).map_err(|e| e.to_string())?,
                    Ok(None) => std::hint::spin_loop(),
                    Err(e) => return Err(format!("{e:?}")),
                }
            }
        }
        Transport::Udp => {
            let s = UdpSocket::bind(("127.0.0.1", port)).map_err(|e| e.to_string())?;
            s.set_nonblocking(true).map_err(|e| e.to_string())?;
            let mut buf = vec![0u8; PAYLOAD + 16];
            ready();
            while Instant::now() < until {
                match s.recv_from(&mut buf) {
                    Ok((len, from)) => {
                        s.send_to(&buf[..len], from).map_err(|e| e.to_string())?;
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::hint::spin_loop(),
                    Err(e) => return Err(e.to_string()),
                }
            }
        }
        Transport::Zenoh => {
            runtime::clock::catch_signals();
            let session = LinkConfig::bridge(&format!("tcp/127.0.0.1:{port}")).open().map_err(|e| e.to_string())?;
            let ping = session.declare_subscriber(format!("sffr/{instance}/ping")).wait().map_err(|e| e.to_string())?;
            let pong = session.declare_publisher(format!("sffr/{instance}/pong")).wait().map_err(|e| e.to_string())?;
            ready();
            while Instant::now() < until && !runtime::clock::signalled() {
                if let Ok(Some(s)) = ping.recv_timeout(Duration::from_millis(100)) {
                    pong.put(s.payload().to_bytes().into_owned()).wait().map_err(|e| e.to_string())?;
                }
            }
        }
    }
    Ok(())
}
