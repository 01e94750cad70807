//! `ground foxglove`: the mission live over Foxglove's WebSocket protocol.

use crate::feed::{describe, pump, Feed, Incoming, Topics};
use ground::link::LinkConfig;
use ground::recorder::Gaps;
use msgs::config::LaunchConfig;
use runtime::bus::RECORDER_BUFFER;
use runtime::RuntimeError;
use std::time::{Duration, Instant};

/// What `ground foxglove` served.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct FoxgloveReport {
    /// Messages taken off the source per topic (sensor, command, telemetry, events).
    pub messages: [u64; 4],
    /// Sequence gaps per topic (the server's feed fell behind, or started late).
    pub lost: [u64; 4],
    pub server: ground::foxglove_ws::ServerStats,
    /// Sensor frames left out of the scene: they named another robot
    /// than this station's mission file.
    pub scene_frames_of_another_robot: u64,
    pub wall_s: f64,
}

/// `ground foxglove`: the mission live over Foxglove's WebSocket protocol on
/// `listen` (with the 3D scene unless `scene` is None) until it ends.
pub fn foxglove(
    cfg: &LaunchConfig,
    listen: &str,
    zenoh: Option<&LinkConfig>,
    scene: Option<ground::scene::Scene>,
    scene_hz: f64,
    max_seconds: f64,
    ready: impl FnOnce(std::net::SocketAddr),
) -> Result<FoxgloveReport, RuntimeError> {
    use ground::foxglove_ws::{mission_channels, Live, Server};
    let start = Instant::now();
    let server = Server::bind(
        listen,
        &format!("sffr/{} ({})", cfg.mission.instance, describe(cfg, zenoh)),
        mission_channels(scene.is_some()),
    )
    .map_err(|e| RuntimeError::Link { endpoint: listen.to_string(), message: format!("cannot listen: {e}") })?;
    let addr = server.local_addr();
    let mut live = Live::new(server, scene, &cfg.mission.instance, scene_hz);
    let mut feed = Feed::open(cfg, zenoh, "ground_foxglove", Topics::All, RECORDER_BUFFER)?;
    ready(addr);
    let mut rep = FoxgloveReport::default();
    let mut gaps = Gaps::default();
    let served = pump(&mut feed, max_seconds, |m| {
        fn serve<T: ground::Message>(live: &mut Live, gaps: &mut Gaps, rep: &mut FoxgloveReport, m: &T) {
            gaps.see(m);
            live.message(m);
            rep.messages[T::TOPIC.index()] += 1;
        }
        match m {
            Incoming::Sensor(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Command(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Telemetry(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Event(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Ack(_) | Incoming::Mission(_) => {}
        }
        Ok(())
    })?;
    let f = feed.finish();
    served?;
    f?;
    // Let the client threads write what is queued before the server goes.
    std::thread::sleep(Duration::from_millis(200));
    rep.server = live.server().stats();
    rep.scene_frames_of_another_robot = live.frames_of_another_robot();
    rep.lost = gaps.lost;
    rep.wall_s = start.elapsed().as_secs_f64();
    Ok(rep)
}
