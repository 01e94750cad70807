//! The mission as a 3D scene, in Foxglove's well-known schemas (JSON
//! encoding): what `ground record`, `launch --record`, `sim --record` and
//! `ground foxglove` add beside the four flight topics.
//!
//! Computed on the ground from what was recorded (the sensor frames and the
//! telemetry) and the mission file; the flight never computes any of it.
//!
//! | channel              | schema                     | from                                            |
//! |----------------------|----------------------------|-------------------------------------------------|
//! | `/tf`                | `foxglove.FrameTransforms` | each sensor frame: `world → base` (base pose), every URDF joint at its angle |
//! | `/scene`             | `foxglove.SceneUpdate`     | each sensor frame: target box, grasp points, end-effectors (actual, desired), antenna pointing (actual, commanded) |
//! | `/log`               | `foxglove.Log`             | each event, with its severity                   |
//! | `/robot_description` | `std_msgs/String`          | once at t = 0: the mission's URDF (`data`)      |
//!
//! Frames: `world` is the inertial frame of the sensor frames; each URDF
//! link's frame is named after the link, so Foxglove's URDF layer draws
//! the real links on these transforms. The schemas are Foxglove's
//! published files, vendored under `ground/foxglove-schemas/` (MIT).

use dynamics::kinematics::forward_kinematics_pose;
use dynamics::{point_position, BodyId, BodyPoint, Data, Model};
use msgs::messages::{Event, Phase, SensorFrame, Severity, Telemetry};
use msgs::LaunchConfig;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde_json::{json, Value};
use std::path::Path;

/// Channel names of the scene.
pub mod channel {
    pub const TF: &str = "/tf";
    pub const SCENE: &str = "/scene";
    pub const LOG: &str = "/log";
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
}

/// `(channel, schema name, JSON Schema)` of every scene channel, in the
/// order the recorder declares them.
pub const CHANNELS: [(&str, &str, &str); 4] = [
    (channel::TF, "foxglove.FrameTransforms", include_str!("../foxglove-schemas/FrameTransforms.json")),
    (channel::SCENE, "foxglove.SceneUpdate", include_str!("../foxglove-schemas/SceneUpdate.json")),
    (channel::LOG, "foxglove.Log", include_str!("../foxglove-schemas/Log.json")),
    (
        channel::ROBOT_DESCRIPTION,
        "std_msgs/String",
        r#"{"title":"std_msgs/String","type":"object","properties":{"data":{"type":"string","description":"URDF XML"}},"required":["data"]}"#,
    ),
];

/// The frame every scene entity and the base transform hang from.
pub const WORLD_FRAME: &str = "world";

/// Why the scene cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read robot file '{path}': {source}")]
    Read { path: String, source: std::io::Error },
    #[error("robot file: {0}")]
    Model(#[from] dynamics::ModelError),
    #[error("robot.{what}: link '{link}' is not in the robot file")]
    Link { what: &'static str, link: String },
    #[error("robot file: {0}")]
    Urdf(String),
    #[error("the recording's scene record does not read: {0}")]
    Spec(String),
    #[error(transparent)]
    Outputs(#[from] reference::robot::RobotError),
}

/// One visual shape of a link (URDF `<visual>`), in its body's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    pub body: BodyId,
    /// Shape frame → body frame.
    pub placement: dynamics::spatial::Pose,
    pub shape: Shape,
    /// RGBA in 0..1 (the URDF material's colour; grey without one).
    pub rgba: [f64; 4],
}

/// A URDF geometry (meshes are not drawn).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Full edge lengths (m).
    Box([f64; 3]),
    /// Along the shape frame's z axis (m).
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
}

/// The visuals of every link of `urdf` (lumped links onto their bodies).
fn visuals(urdf: &str, model: &Model) -> Result<Vec<Visual>, SceneError> {
    let robot = urdf_rs::read_from_string(urdf).map_err(|e| SceneError::Urdf(e.to_string()))?;
    let mut out = Vec::new();
    for link in &robot.links {
        // A link is a body, or a frame lumped onto one.
        let (body, frame) = match model.bodies.iter().position(|b| b.name == link.name) {
            Some(b) => (b, dynamics::spatial::Pose::identity()),
            None => match model.frames.iter().find(|f| f.name == link.name) {
                Some(f) => (f.body, f.placement),
                None => continue,
            },
        };
        for v in &link.visual {
            let shape = match &v.geometry {
                urdf_rs::Geometry::Box { size } => Shape::Box(size.0),
                urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder { radius: *radius, length: *length },
                urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
                _ => continue,
            };
            let [r, p, y] = v.origin.rpy.0;
            let local = dynamics::spatial::Pose::new(
                Rotation3::from_euler_angles(r, p, y).into_inner(),
                Vector3::from(v.origin.xyz.0),
            );
            let rgba =
                v.material.as_ref().and_then(|m| m.color.as_ref()).map(|c| c.rgba.0).unwrap_or([0.7, 0.7, 0.7, 1.0]);
            out.push(Visual { body, placement: frame.compose(&local), shape, rgba });
        }
    }
    Ok(out)
}

/// A mission's scene: the robot (model + FK workspace) and what the
/// mission file says about the target, the grasp and the antenna.
pub struct Scene {
    model: Model,
    data: Data,
    q: Vec<f64>,
    spec: SceneSpec,
    visuals: Vec<Visual>,
    ee: Vec<BodyPoint>,
    /// The antenna dish, if the robot has one.
    antenna: Option<BodyId>,
    capture: bool,
    /// The capture's goal attitude (base → inertial), from the mission's
    /// initial line of sight: the target box is drawn in it and the grasp
    /// points are given in its axes.
    goal: UnitQuaternion<f64>,
    goal_rot: Matrix3<f64>,
    antenna_goal: Vector3<f64>,
    /// Desired end-effector positions (inertial, m) from the newest
    /// telemetry, once the reach has begun (empty before).
    desired_ee: Vec<[f64; 3]>,
    /// Sensor frames not drawn: they named another robot than the spec's.
    other_robot_frames: u64,
}

/// What a scene is built from: the robot and the mission's geometry. Kept
/// in a recording's `scene` metadata record (key `spec`, JSON), so a
/// recording alone can be drawn again (`ground report --animate`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneSpec {
    /// The URDF text.
    pub urdf: String,
    /// End-effector points: (link, point in link frame, m).
    pub end_effectors: Vec<(String, [f64; 3])>,
    /// The antenna dish link (its z axis points; empty: no antenna).
    pub antenna_link: String,
    /// `true` for the capture scenario (target, grasp, antenna goal drawn).
    pub capture: bool,
    /// The target relative to C0 at t = 0, inertial (m): the line of
    /// sight that fixes the capture's goal attitude.
    pub line_of_sight_m: [f64; 3],
    /// One grasp point per end-effector from the target centre, in the
    /// goal attitude's axes (m): `target.grasp_points()`.
    pub grasp_points_m: Vec<[f64; 3]>,
    /// Commanded antenna direction, inertial (normalized on use).
    pub antenna_direction: [f64; 3],
    /// Per end-effector, the telemetry row of its desired position's x
    /// (capture; `OutputLabels::end_effector_rows`).
    pub desired_ee_rows: Vec<usize>,
    /// The robots (`header.robot`: size, tree and output layout) whose
    /// frames are drawn: the mission file's robot with the outputs of each
    /// scenario it can fly (capture's and sine's lists differ); a frame
    /// naming another is not drawn ([`Scene::frames_of_another_robot`]).
    /// Empty (a recording's spec without it): every frame is drawn.
    #[serde(default)]
    pub robots: Vec<msgs::messages::RobotId>,
}

impl SceneSpec {
    /// The spec of the mission `cfg` (its URDF relative to `base_dir`).
    pub fn from_config(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SceneError> {
        let model = reference::robot::described(cfg, base_dir)?;
        let layout = reference::Layout::new(cfg, &model).map_err(reference::RobotError::from)?;
        let other = match cfg.mission.scenario {
            msgs::config::Scenario::Capture => msgs::config::Scenario::Sine,
            msgs::config::Scenario::Sine => msgs::config::Scenario::Capture,
        };
        let mut flown_other = cfg.clone();
        flown_other.mission.scenario = other;
        // The other scenario's list may not be valid for this robot: then only this one's.
        let robots = std::iter::once(layout.robot)
            .chain(reference::Layout::new(&flown_other, &model).ok().map(|l| l.robot))
            .collect();
        let urdf = if cfg.robot.urdf.is_empty() {
            dynamics::SFFR14_URDF.to_string()
        } else {
            let path = base_dir.join(&cfg.robot.urdf);
            std::fs::read_to_string(&path)
                .map_err(|source| SceneError::Read { path: path.display().to_string(), source })?
        };
        Ok(Self {
            urdf,
            end_effectors: cfg.robot.end_effectors.iter().map(|e| (e.link.clone(), e.point_m)).collect(),
            antenna_link: cfg.robot.antenna_link.clone(),
            capture: cfg.mission.scenario == msgs::config::Scenario::Capture,
            line_of_sight_m: cfg.target.position_m,
            grasp_points_m: cfg.target.grasp_points(),
            antenna_direction: cfg.target.antenna_direction,
            desired_ee_rows: layout.labels().end_effector_rows,
            robots,
        })
    }

    /// The spec a recording carries (`None`: recorded without a scene).
    pub fn from_recording(rec: &crate::Recording) -> Result<Option<Self>, SceneError> {
        match rec.meta("scene", "spec") {
            None => Ok(None),
            Some(j) => serde_json::from_str(j).map(Some).map_err(|e| SceneError::Spec(e.to_string())),
        }
    }
}

impl Scene {
    /// The scene of the mission `cfg` (its URDF relative to `base_dir`).
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, SceneError> {
        Self::from_spec(SceneSpec::from_config(cfg, base_dir)?)
    }

    pub fn from_spec(spec: SceneSpec) -> Result<Self, SceneError> {
        let model = Model::from_urdf_str(&spec.urdf)?;
        let point = |(link, p): &(String, [f64; 3])| {
            model
                .body_point(link, Vector3::from(*p))
                .ok_or_else(|| SceneError::Link { what: "end_effectors", link: link.clone() })
        };
        let ee = spec.end_effectors.iter().map(point).collect::<Result<_, _>>()?;
        let link = &spec.antenna_link;
        let antenna = match link.is_empty() {
            true => None,
            false => {
                Some(model.body_id(link).ok_or_else(|| SceneError::Link { what: "antenna_link", link: link.clone() })?)
            }
        };
        let los = Vector3::from(spec.line_of_sight_m);
        let goal_rot = dynamics::coords::rot_from_euler_zyx(&dynamics::coords::line_of_sight_euler(&los));
        let dir = Vector3::from(spec.antenna_direction);
        let antenna_goal = if dir.norm() > 0.0 { dir.normalize() } else { Vector3::z() };
        let visuals = visuals(&spec.urdf, &model)?;
        let mut q = vec![0.0; model.nq()];
        q[6] = 1.0;
        Ok(Self {
            data: Data::new(&model),
            q,
            model,
            ee,
            antenna,
            capture: spec.capture,
            goal: rot_quat(&goal_rot),
            goal_rot,
            antenna_goal,
            desired_ee: Vec::new(),
            other_robot_frames: 0,
            visuals,
            spec,
        })
    }

    /// What the scene was built from (for the recording's metadata).
    pub fn spec(&self) -> &SceneSpec {
        &self.spec
    }

    /// The links' visual shapes from the URDF, for a renderer.
    pub fn visuals(&self) -> &[Visual] {
        &self.visuals
    }

    /// The capture's goal attitude (the target box is drawn in it).
    pub fn goal_attitude(&self) -> &UnitQuaternion<f64> {
        &self.goal
    }

    /// The target box's edge (m): it spans the grasp points.
    pub fn target_edge_m(&self) -> f64 {
        2.0 * self.spec.grasp_points_m.iter().map(|p| Vector3::from(*p).norm()).fold(0.0, f64::max)
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The mission's URDF text (also written once on `/robot_description`).
    pub fn urdf(&self) -> &str {
        &self.spec.urdf
    }

    /// The `/robot_description` message.
    pub fn robot_description(&self) -> Value {
        json!({ "data": self.spec.urdf })
    }

    /// Keep what the scene draws from telemetry (the desired end-effector
    /// positions: their rows of the outputs after release).
    pub fn observe(&mut self, t: &Telemetry) {
        let reaching = self.capture && matches!(Phase::try_from(t.phase), Ok(Phase::Reach | Phase::Hold));
        let row = |&r: &usize| Some([*t.desired.get(r)?, *t.desired.get(r + 1)?, *t.desired.get(r + 2)?]);
        self.desired_ee.clear();
        if reaching {
            let rows = self.spec.desired_ee_rows.iter().map(row);
            self.desired_ee = rows.collect::<Option<_>>().unwrap_or_default();
        }
    }

    /// Forward kinematics of a sensor frame into the workspace; `false`
    /// (nothing drawn) for a frame of another robot, with a non-finite
    /// number or a quaternion far from unit.
    fn pose(&mut self, m: &SensorFrame) -> bool {
        let robots = &self.spec.robots;
        if !robots.is_empty() && !robots.contains(&m.header.robot) {
            if self.other_robot_frames == 0 {
                tracing::warn!(frames = %m.header.robot, scene = %robots[0],
                    "sensor frames of another robot than this station's mission file: not drawn");
            }
            self.other_robot_frames += 1;
            return false;
        }
        let s = &m.measurement;
        let n = s.base_quat_xyzw.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !s.is_finite() || !(0.5..2.0).contains(&n) {
            return false;
        }
        self.q[0..3].copy_from_slice(&s.base_position_m);
        self.q[3..7].copy_from_slice(&s.base_quat_xyzw);
        let nj = self.model.n_joints().min(s.joint_angle_rad.len());
        self.q[7..7 + nj].copy_from_slice(&s.joint_angle_rad[..nj]);
        forward_kinematics_pose(&self.model, &mut self.data, &self.q);
        true
    }

    /// Sensor frames not drawn because they name another robot or output
    /// layout than the scene's: the running mission is not this station's.
    pub fn frames_of_another_robot(&self) -> u64 {
        self.other_robot_frames
    }

    /// Link poses (body → inertial) after the last [`Scene::sensor`] call.
    pub fn link_poses(&self) -> &[dynamics::spatial::Pose] {
        &self.data.x_world
    }

    /// End-effector positions (inertial, m) from the last frame's FK.
    pub fn end_effectors(&self) -> Vec<Vector3<f64>> {
        self.ee.iter().map(|p| point_position(&self.data, p)).collect()
    }

    /// Target centre and the grasp points (inertial, m) of a frame.
    pub fn target_and_grasp(&self, m: &SensorFrame) -> (Vector3<f64>, Vec<Vector3<f64>>) {
        let c = Vector3::from(m.measurement.base_position_m) + Vector3::from(m.measurement.target_rel_position_m);
        (c, self.spec.grasp_points_m.iter().map(|p| c + self.goal_rot * Vector3::from(*p)).collect())
    }

    /// The antenna dish origin and its z axis (inertial) from the last FK;
    /// `None` for a robot without one.
    pub fn antenna(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let x = &self.data.x_world[self.antenna?];
        Some((x.trans, x.rot.column(2).into_owned()))
    }

    /// The commanded pointing direction (capture with an antenna) — `None`
    /// on sine, whose antenna follows joint sines.
    pub fn antenna_goal(&self) -> Option<Vector3<f64>> {
        (self.capture && self.antenna.is_some()).then_some(self.antenna_goal)
    }

    /// Empty until the reach begins.
    pub fn desired_end_effectors(&self) -> &[[f64; 3]] {
        &self.desired_ee
    }

    /// The `/tf` and `/scene` messages of one sensor frame (`None` for a
    /// frame that cannot be drawn).
    pub fn sensor(&mut self, m: &SensorFrame) -> Option<(Value, Value)> {
        if !self.pose(m) {
            return None;
        }
        let ts = time(m.header.sim_time_s);
        Some((self.frame_transforms(&ts), self.scene_update(m, &ts)))
    }

    fn frame_transforms(&self, ts: &Value) -> Value {
        let mut tf = Vec::with_capacity(self.model.bodies.len() + self.model.frames.len());
        tf.push(transform(ts, WORLD_FRAME, &self.model.bodies[0].name, &self.data.x_world[0]));
        for (b, body) in self.model.bodies.iter().enumerate().skip(1) {
            let parent = &self.model.bodies[body.parent.unwrap_or(0)].name;
            tf.push(transform(ts, parent, &body.name, &self.data.x_parent[b]));
        }
        // Links lumped by fixed joints keep their own frames for the URDF layer.
        for f in &self.model.frames {
            tf.push(transform(ts, &self.model.bodies[f.body].name, &f.name, &f.placement));
        }
        json!({ "transforms": tf })
    }

    fn scene_update(&self, m: &SensorFrame, ts: &Value) -> Value {
        let (centre, grasp) = self.target_and_grasp(m);
        let edge = self.target_edge_m();
        let mut entities = vec![
            entity(ts, "target", json!({ "cubes": [cube(&centre, &self.goal, edge, [0.8, 0.3, 0.2, 0.8])] })),
            entity(
                ts,
                "grasp_points",
                json!({ "spheres": grasp.iter().map(|p| sphere(p, 0.04, [1.0, 0.85, 0.0, 1.0])).collect::<Vec<_>>() }),
            ),
            entity(
                ts,
                "end_effectors",
                json!({ "spheres": self.end_effectors().iter().map(|p| sphere(p, 0.05, [0.1, 0.6, 1.0, 1.0])).collect::<Vec<_>>() }),
            ),
        ];
        if !self.desired_ee.is_empty() {
            entities.push(entity(ts, "desired_end_effectors", json!({ "spheres": self.desired_ee.iter().map(|p| sphere(&Vector3::from(*p), 0.03, [0.2, 1.0, 0.3, 0.6])).collect::<Vec<_>>() })));
        }
        if let Some((origin, z)) = self.antenna() {
            let mut arrows = vec![arrow(&origin, &z, [0.9, 0.9, 0.9, 1.0])];
            if let Some(g) = self.antenna_goal() {
                arrows.push(arrow(&origin, &g, [0.2, 1.0, 0.3, 0.7]));
            }
            entities.push(entity(ts, "antenna_pointing", json!({ "arrows": arrows })));
        }
        json!({ "deletions": [], "entities": entities })
    }

    /// What `m` adds to the scene: calls `out(i, message)` with `i` the
    /// scene channel ([`CHANNELS`] order) for each scene message it makes
    /// (a sensor frame: `/tf` and `/scene`; an event: `/log`); telemetry
    /// only updates what is drawn. `log_name`: the `name` of `/log` messages.
    pub fn messages_of<T: crate::Message, E>(
        &mut self,
        m: &T,
        log_name: &str,
        mut out: impl FnMut(usize, &Value) -> Result<(), E>,
    ) -> Result<(), E> {
        match m.as_ref() {
            crate::message::MessageRef::Sensor(f) => {
                if let Some((tf, update)) = self.sensor(f) {
                    out(0, &tf)?;
                    out(1, &update)?;
                }
            }
            crate::message::MessageRef::Telemetry(t) => self.observe(t),
            crate::message::MessageRef::Event(e) => out(2, &Self::log(e, log_name))?,
            crate::message::MessageRef::Command(_) => {}
        }
        Ok(())
    }

    /// The `/log` message of an event (`name`: the process it came from).
    pub fn log(e: &Event, name: &str) -> Value {
        let level = match e.kind().map(|k| k.severity()) {
            Some(Severity::Activity) => 2,
            Some(Severity::Warning) => 3,
            None => 0,
        };
        json!({
            "timestamp": time(e.header.sim_time_s),
            "level": level,
            "message": e.describe(),
            "name": name,
            "file": "",
            "line": 0,
        })
    }
}

/// `{sec, nsec}` of a simulated time (negative or non-finite → 0).
pub fn time(t_s: f64) -> Value {
    let ns = crate::message::sim_time_ns(t_s);
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn vec3(v: &Vector3<f64>) -> Value {
    json!({ "x": v.x, "y": v.y, "z": v.z })
}

fn quat(q: &UnitQuaternion<f64>) -> Value {
    json!({ "x": q.i, "y": q.j, "z": q.k, "w": q.w })
}

fn rot_quat(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r))
}

fn transform(ts: &Value, parent: &str, child: &str, x: &dynamics::spatial::Pose) -> Value {
    json!({
        "timestamp": ts,
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": vec3(&x.trans),
        "rotation": quat(&rot_quat(&x.rot)),
    })
}

fn pose(p: &Vector3<f64>, q: &UnitQuaternion<f64>) -> Value {
    json!({ "position": vec3(p), "orientation": quat(q) })
}

fn color(c: [f64; 4]) -> Value {
    json!({ "r": c[0], "g": c[1], "b": c[2], "a": c[3] })
}

fn cube(p: &Vector3<f64>, q: &UnitQuaternion<f64>, edge: f64, c: [f64; 4]) -> Value {
    json!({ "pose": pose(p, q), "size": vec3(&Vector3::repeat(edge)), "color": color(c) })
}

fn sphere(p: &Vector3<f64>, d: f64, c: [f64; 4]) -> Value {
    json!({ "pose": pose(p, &UnitQuaternion::identity()), "size": vec3(&Vector3::repeat(d)), "color": color(c) })
}

/// An arrow from `from` along `dir` (Foxglove's arrows point along their
/// pose's +x).
fn arrow(from: &Vector3<f64>, dir: &Vector3<f64>, c: [f64; 4]) -> Value {
    let q = UnitQuaternion::rotation_between(&Vector3::x(), dir)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
    json!({ "pose": pose(from, &q), "shaft_length": 0.6, "shaft_diameter": 0.02, "head_length": 0.1, "head_diameter": 0.05, "color": color(c) })
}

/// A scene entity in the world frame with every field the schema lists;
/// `parts` fills some of its primitive arrays.
fn entity(ts: &Value, id: &str, parts: Value) -> Value {
    let mut e = json!({
        "timestamp": ts,
        "frame_id": WORLD_FRAME,
        "id": id,
        "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": false,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [], "triangles": [], "texts": [], "models": [],
    });
    if let (Some(e), Value::Object(p)) = (e.as_object_mut(), parts) {
        e.extend(p);
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics::spatial::Pose;
    use nalgebra::{Quaternion, UnitQuaternion};
    use proptest::prelude::*;
    use std::collections::HashMap;

    /// sffr14's joints.
    const N_JOINTS: usize = 8;

    /// A frame of `scene`'s robot.
    fn frame(scene: &Scene, p: [f64; 3], quat: [f64; 4], joints: [f64; N_JOINTS]) -> SensorFrame {
        let mut f = SensorFrame::zeroed(msgs::Dims::new(8, 2).unwrap());
        f.header.robot = scene.spec().robots[0];
        f.header.sim_time_s = 1.25;
        f.measurement.base_position_m = p;
        f.measurement.base_quat_xyzw = quat;
        f.measurement.joint_angle_rad = joints.into();
        f.measurement.target_rel_position_m = [2.0, 0.3, -0.1];
        f
    }

    fn pose_of(t: &Value) -> (String, String, Pose) {
        let v = |o: &Value| Vector3::new(o["x"].as_f64().unwrap(), o["y"].as_f64().unwrap(), o["z"].as_f64().unwrap());
        let r = &t["rotation"];
        let q = UnitQuaternion::from_quaternion(Quaternion::new(
            r["w"].as_f64().unwrap(),
            r["x"].as_f64().unwrap(),
            r["y"].as_f64().unwrap(),
            r["z"].as_f64().unwrap(),
        ));
        (
            t["parent_frame_id"].as_str().unwrap().to_string(),
            t["child_frame_id"].as_str().unwrap().to_string(),
            Pose::new(q.to_rotation_matrix().into_inner(), v(&t["translation"])),
        )
    }

    proptest! {
        /// The end-effectors from the published transform chain (world →
        /// base → ... → fore_i, composed as a viewer does) agree with the
        /// dynamics library's point positions to 1e-9 m.
        #[test]
        fn transform_chain_gives_the_dynamics_end_effectors(
            p in prop::array::uniform3(-5.0f64..5.0),
            axis in prop::array::uniform3(-1.0f64..1.0),
            angle in -3.0f64..3.0,
            joints in prop::array::uniform8(-3.0f64..3.0),
        ) {
            let cfg = LaunchConfig::default();
            let mut scene = Scene::new(&cfg, Path::new(".")).unwrap();
            let ax = Vector3::from(axis);
            prop_assume!(ax.norm() > 1e-3);
            let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(ax), angle);
            let f = frame(&scene, p, [q.i, q.j, q.k, q.w], joints);
            let (tf, _) = scene.sensor(&f).unwrap();
            let mut parent: HashMap<String, (String, Pose)> = HashMap::new();
            for t in tf["transforms"].as_array().unwrap() {
                let (pa, ch, x) = pose_of(t);
                parent.insert(ch, (pa, x));
            }
            // Independent truth: the dynamics library's FK on the same state.
            let model = Model::sffr14();
            let mut data = Data::new(&model);
            let mut qv = vec![0.0; model.nq()];
            qv[0..3].copy_from_slice(&p);
            qv[3..7].copy_from_slice(&[q.i, q.j, q.k, q.w]);
            qv[7..].copy_from_slice(&joints);
            forward_kinematics_pose(&model, &mut data, &qv);
            for e in &cfg.robot.end_effectors {
                let mut x = Pose::identity();
                let mut link = e.link.clone();
                while link != WORLD_FRAME {
                    let (pa, xp) = parent.get(&link).cloned().unwrap();
                    x = xp.compose(&x);
                    link = pa;
                }
                let from_chain = x.act_point(&Vector3::from(e.point_m));
                let bp = model.body_point(&e.link, Vector3::from(e.point_m)).unwrap();
                let truth = point_position(&data, &bp);
                prop_assert!((from_chain - truth).norm() < 1e-9, "{} {} vs {}", e.link, from_chain, truth);
            }
        }
    }

    /// A station on another mission file than the running one's draws
    /// nothing of its frames (its robot would be posed with another's
    /// joint angles), and counts them.
    #[test]
    fn frames_of_another_robot_are_counted_and_not_drawn() {
        let mut scene = Scene::new(&LaunchConfig::default(), Path::new(".")).unwrap();
        let mut f = frame(&scene, [1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], dynamics::SFFR14_HOME);
        assert!(scene.sensor(&f).is_some());
        // The same file's robot flying its other scenario (sine's outputs) is drawn.
        let mut sine = LaunchConfig::default();
        sine.mission.scenario = msgs::config::Scenario::Sine;
        f.header.robot = reference::robot::flight_model(&sine, Path::new(".")).unwrap().layout.robot;
        assert_ne!(f.header.robot, scene.spec().robots[0]);
        assert!(scene.sensor(&f).is_some(), "the sine layout of the same robot");
        f.header.robot.layout_crc ^= 1;
        assert!(scene.sensor(&f).is_none(), "another output layout");
        f.header.robot = msgs::messages::RobotId::new(msgs::Dims::new(7, 1).unwrap(), 0);
        assert!(scene.sensor(&f).is_none(), "another robot");
        assert_eq!(scene.frames_of_another_robot(), 2);
    }

    #[test]
    fn entities_hold_the_target_grasp_points_and_antenna() {
        let mut cfg = LaunchConfig::default();
        cfg.target.grasp_half_span_m = 0.2;
        let mut scene = Scene::new(&cfg, Path::new(".")).unwrap();
        let f = frame(&scene, [1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], dynamics::SFFR14_HOME);
        let (_, su) = scene.sensor(&f).unwrap();
        let ids: Vec<&str> = su["entities"].as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap()).collect();
        assert_eq!(ids, ["target", "grasp_points", "end_effectors", "antenna_pointing"]);
        let g = &su["entities"][1]["spheres"];
        let gp = |i: usize| {
            Vector3::new(
                g[i]["pose"]["position"]["x"].as_f64().unwrap(),
                g[i]["pose"]["position"]["y"].as_f64().unwrap(),
                g[i]["pose"]["position"]["z"].as_f64().unwrap(),
            )
        };
        // The grasp points straddle the target centre (3, 0.3, -0.1) by 2 × 0.2 m.
        assert!(((gp(0) - gp(1)).norm() - 0.4).abs() < 1e-12);
        assert!((((gp(0) + gp(1)) / 2.0) - Vector3::new(3.0, 0.3, -0.1)).norm() < 1e-12);
        // Capture draws the commanded antenna direction too; after release the desired end-effectors.
        assert_eq!(su["entities"][3]["arrows"].as_array().unwrap().len(), 2);
        let mut t = Telemetry { phase: Phase::Reach as u32, ..Telemetry::zeroed(msgs::Dims::new(8, 2).unwrap()) };
        t.desired[6] = 7.0;
        scene.observe(&t);
        let (_, su) = scene.sensor(&f).unwrap();
        assert_eq!(su["entities"][3]["id"], "desired_end_effectors");
        assert_eq!(su["entities"][3]["spheres"][0]["pose"]["position"]["x"], 7.0);
        // A frame with a NaN is not drawn.
        let mut bad = f;
        bad.measurement.joint_angle_rad[2] = f64::NAN;
        assert!(scene.sensor(&bad).is_none());
    }

    #[test]
    fn events_become_logs_with_their_severity() {
        let e = Event::new(
            msgs::messages::Header { sim_time_s: 2.5, ..Default::default() },
            msgs::messages::EventKind::SafeEntered,
            "stale_sensors",
        );
        let l = Scene::log(&e, "flight");
        assert_eq!(l["level"], 3);
        assert_eq!(l["timestamp"], json!({ "sec": 2, "nsec": 500_000_000 }));
        assert!(l["message"].as_str().unwrap().contains("SAFE entered (stale_sensors)"), "{l}");
    }
    /// The layout under docs/ names only channels the recorder writes and
    /// telemetry fields that exist, so it cannot drift from the messages.
    #[test]
    fn the_foxglove_layout_names_real_channels_and_fields() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/foxglove-layout.json");
        let layout: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let telemetry = serde_json::to_value(Telemetry::zeroed(msgs::Dims::new(8, 2).unwrap())).unwrap();
        let mut plotted = 0;
        for (id, panel) in layout["configById"].as_object().unwrap() {
            for p in panel["paths"].as_array().into_iter().flatten() {
                let v = p["value"].as_str().unwrap();
                let rest = v.strip_prefix("/telemetry.").unwrap_or_else(|| panic!("{id}: {v} is not a telemetry path"));
                let mut at = &telemetry;
                for part in rest.split('.') {
                    at = match part.split_once('[') {
                        Some((field, idx)) => &at[field][idx.trim_end_matches(']').parse::<usize>().unwrap()],
                        None => &at[part],
                    };
                }
                assert!(at.is_number(), "{id}: {v} is not a telemetry number");
                plotted += 1;
            }
        }
        assert_eq!(plotted, 14 + 5);
        let cfg = &layout["configById"]["3D!sffr"];
        assert_eq!(cfg["layers"]["sffr14"]["topic"], channel::ROBOT_DESCRIPTION);
        assert!(cfg["topics"][channel::SCENE]["visible"].as_bool().unwrap());
        assert_eq!(layout["configById"]["Log!events"]["topicToRender"], channel::LOG);
    }
}
