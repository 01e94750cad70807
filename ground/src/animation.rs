//! The mission drawn: a perspective view of the robot (its URDF visuals at
//! the recorded base pose and joint angles), the target box, the grasp
//! points, the end-effectors (actual and desired) and the antenna's
//! pointing, with time and phase written on each frame. An animated GIF of
//! a recording (`ground report --animate`) and PNG stills.
//!
//! A small software renderer (plotters' bitmap backend; no GPU): convex
//! shapes as shaded polygons, back faces culled, painter's order.

use crate::plot::{register_font, ReportError, FONT};
use crate::recording::Recording;
use crate::scene::{Scene, SceneSpec, Shape};
use msgs::messages::{Phase, SensorFrame, Telemetry};
use nalgebra::{Matrix3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// How an animation is drawn. Defaults: 480 × 360 px, a frame every 100
/// sensor frames (0.4 s of a 250 Hz mission), 80 ms a frame (5 × real
/// time at those defaults).
#[derive(Clone, Copy, Debug)]
pub struct AnimationOptions {
    pub size: (u32, u32),
    /// One frame per this many sensor frames (≥ 1).
    pub every: usize,
    /// Display time of each frame (ms; GIF stores 10 ms steps).
    pub frame_ms: u32,
}

impl Default for AnimationOptions {
    fn default() -> Self {
        Self { size: (480, 360), every: 100, frame_ms: 80 }
    }
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    pub frames: usize,
    /// Indices (into the recording's sensor frames) of the frames drawn.
    pub first: usize,
    pub last: usize,
}

/// A pinhole camera looking at `target` from `eye`, z up.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    eye: Vector3<f64>,
    /// Rows: right, up, forward (world → camera).
    rot: Matrix3<f64>,
    focal_px: f64,
    centre_px: (f64, f64),
}

impl Camera {
    pub fn look_at(eye: Vector3<f64>, target: Vector3<f64>, size: (u32, u32), fov_deg: f64) -> Self {
        let fwd = (target - eye).normalize();
        let right = fwd.cross(&Vector3::z()).normalize();
        let up = right.cross(&fwd);
        let rot = Matrix3::from_rows(&[right.transpose(), up.transpose(), fwd.transpose()]);
        let focal_px = 0.5 * size.1 as f64 / (0.5 * fov_deg.to_radians()).tan();
        Self { eye, rot, focal_px, centre_px: (size.0 as f64 / 2.0, size.1 as f64 / 2.0) }
    }

    /// One fixed view of a whole recording: from the front-left and above,
    /// far enough that the base's path, the target's and the arms' reach fit.
    pub fn for_recording(frames: &[SensorFrame], size: (u32, u32)) -> Self {
        let mut pts: Vec<Vector3<f64>> = Vec::new();
        for f in frames.iter().filter(|f| f.measurement.is_finite()) {
            let b = Vector3::from(f.measurement.base_position_m);
            pts.push(b);
            pts.push(b + Vector3::from(f.measurement.target_rel_position_m));
        }
        if pts.is_empty() {
            pts.push(Vector3::zeros());
        }
        let centre = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
        // 1.6 m: the arms' reach about the base.
        let radius = pts.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max) + 1.0;
        let dir = Vector3::new(-0.45, -1.0, 0.55).normalize();
        let fov = 40.0;
        let dist = radius / (0.5 * f64::to_radians(fov)).tan();
        Self::look_at(centre + dir * dist, centre, size, fov)
    }

    /// Pixel position and depth (m along the view) of a world point;
    /// `None` behind the camera.
    pub fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64, f64)> {
        let c = self.rot * (p - self.eye);
        (c.z > 0.05)
            .then(|| (self.centre_px.0 + self.focal_px * c.x / c.z, self.centre_px.1 - self.focal_px * c.y / c.z, c.z))
    }

    fn facing(&self, centre: &Vector3<f64>, normal: &Vector3<f64>) -> bool {
        normal.dot(&(self.eye - centre)) > 0.0
    }
}

/// Something to draw, ordered far to near.
enum Item {
    Polygon { depth: f64, pts: Vec<(i32, i32)>, color: RGBAColor },
    Disc { depth: f64, at: (i32, i32), r: i32, color: RGBAColor, filled: bool },
    Line { depth: f64, a: (i32, i32), b: (i32, i32), color: RGBAColor, width: u32 },
}

impl Item {
    fn depth(&self) -> f64 {
        match self {
            Item::Polygon { depth, .. } | Item::Disc { depth, .. } | Item::Line { depth, .. } => *depth,
        }
    }
}

/// Light from over the camera's left shoulder.
fn shade(rgba: [f64; 4], normal: &Vector3<f64>, cam: &Camera) -> RGBAColor {
    let towards_light = (cam.rot.transpose() * Vector3::new(-0.5, 0.7, -1.0)).normalize();
    let k = 0.45 + 0.6 * normal.dot(&towards_light).max(0.0);
    let c = |x: f64| (x * k * 255.0).clamp(0.0, 255.0) as u8;
    RGBAColor(c(rgba[0]), c(rgba[1]), c(rgba[2]), rgba[3])
}

/// A convex solid's faces (world points, outward normals) into `items`.
fn faces(items: &mut Vec<Item>, cam: &Camera, faces: &[(Vec<Vector3<f64>>, Vector3<f64>)], rgba: [f64; 4]) {
    for (pts, n) in faces {
        let centre = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
        if !cam.facing(&centre, n) {
            continue;
        }
        let proj: Option<Vec<_>> = pts.iter().map(|p| cam.project(p)).collect();
        let Some(proj) = proj else { continue };
        let depth = cam.project(&centre).map(|p| p.2).unwrap_or(0.0);
        items.push(Item::Polygon {
            depth,
            pts: proj.iter().map(|p| (p.0 as i32, p.1 as i32)).collect(),
            color: shade(rgba, n, cam),
        });
    }
}

/// Faces of a box (edges `e`) at `rot`, `centre`.
fn box_faces(rot: &Matrix3<f64>, centre: &Vector3<f64>, e: [f64; 3]) -> Vec<(Vec<Vector3<f64>>, Vector3<f64>)> {
    let h = Vector3::new(e[0], e[1], e[2]) / 2.0;
    let corner = |sx: f64, sy: f64, sz: f64| centre + rot * Vector3::new(sx * h.x, sy * h.y, sz * h.z);
    let mut out = Vec::with_capacity(6);
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut pts = Vec::with_capacity(4);
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut s = [0.0; 3];
                s[axis] = sign;
                s[u] = a;
                s[v] = b;
                pts.push(corner(s[0], s[1], s[2]));
            }
            let mut n = Vector3::zeros();
            n[axis] = sign;
            out.push((pts, rot * n));
        }
    }
    out
}

/// Faces of a cylinder along the local z axis, 16 sides.
fn cylinder_faces(
    rot: &Matrix3<f64>,
    centre: &Vector3<f64>,
    radius: f64,
    length: f64,
) -> Vec<(Vec<Vector3<f64>>, Vector3<f64>)> {
    const N: usize = 16;
    let ring = |z: f64| -> Vec<Vector3<f64>> {
        (0..N)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / N as f64;
                centre + rot * Vector3::new(radius * a.cos(), radius * a.sin(), z)
            })
            .collect()
    };
    let (bottom, top) = (ring(-length / 2.0), ring(length / 2.0));
    let axis = rot * Vector3::z();
    let mut out = Vec::with_capacity(N + 2);
    for i in 0..N {
        let j = (i + 1) % N;
        let mid = (bottom[i] + bottom[j]) / 2.0 - (centre - axis * (length / 2.0));
        out.push((vec![bottom[i], bottom[j], top[j], top[i]], mid.normalize()));
    }
    out.push((top.clone(), axis));
    out.push((bottom.into_iter().rev().collect(), -axis));
    out
}

fn color(rgb: [f64; 4]) -> RGBAColor {
    RGBAColor((rgb[0] * 255.0) as u8, (rgb[1] * 255.0) as u8, (rgb[2] * 255.0) as u8, rgb[3])
}

/// One frame's items: the robot after `scene.sensor(frame)`, the target,
/// grasp points, end-effectors and antenna arrows.
fn items(scene: &Scene, cam: &Camera, frame: &SensorFrame) -> Vec<Item> {
    let mut items = Vec::new();
    let poses = scene.link_poses();
    for v in scene.visuals() {
        let x = poses[v.body].compose(&v.placement);
        match v.shape {
            Shape::Box(e) => faces(&mut items, cam, &box_faces(&x.rot, &x.trans, e), v.rgba),
            Shape::Cylinder { radius, length } => {
                faces(&mut items, cam, &cylinder_faces(&x.rot, &x.trans, radius, length), v.rgba)
            }
            Shape::Sphere { radius } => {
                if let Some(p) = cam.project(&x.trans) {
                    items.push(Item::Disc {
                        depth: p.2,
                        at: (p.0 as i32, p.1 as i32),
                        r: (cam.focal_px * radius / p.2) as i32,
                        color: color(v.rgba),
                        filled: true,
                    });
                }
            }
        }
    }
    let (centre, grasp) = scene.target_and_grasp(frame);
    let edge = scene.target_edge_m();
    let goal = scene.goal_attitude().to_rotation_matrix().into_inner();
    if scene.spec().capture {
        faces(&mut items, cam, &box_faces(&goal, &centre, [edge; 3]), [0.85, 0.35, 0.25, 1.0]);
        for g in &grasp {
            disc(&mut items, cam, g, 0.04, [1.0, 0.8, 0.0, 1.0], true, -0.2);
        }
    }
    for e in scene.end_effectors() {
        disc(&mut items, cam, &e, 0.05, [0.1, 0.45, 1.0, 1.0], true, -0.1);
    }
    for p in scene.desired_end_effectors() {
        disc(&mut items, cam, &Vector3::from(*p), 0.07, [0.1, 0.7, 0.2, 1.0], false, -0.3);
    }
    if let Some((origin, z)) = scene.antenna() {
        arrow(&mut items, cam, &origin, &z, [0.3, 0.3, 0.3, 1.0]);
        if let Some(g) = scene.antenna_goal() {
            arrow(&mut items, cam, &origin, &g, [0.1, 0.7, 0.2, 1.0]);
        }
    }
    items
}

fn disc(items: &mut Vec<Item>, cam: &Camera, p: &Vector3<f64>, radius: f64, rgba: [f64; 4], filled: bool, bias: f64) {
    if let Some(q) = cam.project(p) {
        // `bias` (m) draws markers over the surface they sit on.
        items.push(Item::Disc {
            depth: q.2 + bias,
            at: (q.0 as i32, q.1 as i32),
            r: ((cam.focal_px * radius / q.2) as i32).max(3),
            color: color(rgba),
            filled,
        });
    }
}

fn arrow(items: &mut Vec<Item>, cam: &Camera, from: &Vector3<f64>, dir: &Vector3<f64>, rgba: [f64; 4]) {
    let to = from + dir * 0.7;
    if let (Some(a), Some(b)) = (cam.project(from), cam.project(&to)) {
        items.push(Item::Line {
            depth: b.2.min(a.2) - 0.3,
            a: (a.0 as i32, a.1 as i32),
            b: (b.0 as i32, b.1 as i32),
            color: color(rgba),
            width: 3,
        });
    }
}

/// Draw one frame on `area` (cleared first).
fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &Scene,
    cam: &Camera,
    frame: &SensorFrame,
    caption: &str,
    phase: &str,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    area.fill(&RGBColor(250, 250, 252)).map_err(e)?;
    // A reference grid in the inertial z = −1 m plane, 1 m squares.
    for i in -3..=6 {
        for (a, b) in [((i as f64, -3.0), (i as f64, 3.0)), ((-3.0, (i as f64).min(3.0)), (6.0, (i as f64).min(3.0)))] {
            if let (Some(p), Some(q)) =
                (cam.project(&Vector3::new(a.0, a.1, -1.0)), cam.project(&Vector3::new(b.0, b.1, -1.0)))
            {
                area.draw(&PathElement::new(
                    vec![(p.0 as i32, p.1 as i32), (q.0 as i32, q.1 as i32)],
                    RGBColor(220, 222, 230),
                ))
                .map_err(e)?;
            }
        }
    }
    let mut items = items(scene, cam, frame);
    items.sort_by(|a, b| b.depth().total_cmp(&a.depth()));
    for it in &items {
        match it {
            Item::Polygon { pts, color, .. } => {
                area.draw(&Polygon::new(pts.clone(), color.filled())).map_err(e)?;
                let mut ring = pts.clone();
                ring.push(pts[0]);
                area.draw(&PathElement::new(ring, RGBAColor(40, 40, 50, 0.25))).map_err(e)?;
            }
            Item::Disc { at, r, color, filled, .. } => {
                let style = if *filled { color.filled() } else { color.stroke_width(2) };
                area.draw(&Circle::new(*at, *r, style)).map_err(e)?;
            }
            Item::Line { a, b, color, width, .. } => {
                area.draw(&PathElement::new(vec![*a, *b], color.stroke_width(*width))).map_err(e)?
            }
        }
    }
    let t = frame.header.sim_time_s;
    let font = (FONT, 16).into_font().color(&BLACK);
    area.draw(&Text::new(format!("t = {t:5.1} s   {phase}"), (10, 8), font.clone())).map_err(e)?;
    area.draw(&Text::new(caption.to_string(), (10, 28), (FONT, 13).into_font().color(&RGBColor(90, 90, 100))))
        .map_err(e)?;
    Ok(())
}

/// Phase name at time `t` from the newest telemetry at or before it.
fn phase_at(telemetry: &[Telemetry], t: f64) -> (&str, Option<&Telemetry>) {
    let i = telemetry.partition_point(|m| m.header.sim_time_s <= t);
    match i.checked_sub(1).map(|i| &telemetry[i]) {
        Some(m) => (Phase::try_from(m.phase).map(|p| p.name()).unwrap_or("?"), Some(m)),
        None => ("", None),
    }
}

fn caption(rec: &Recording) -> String {
    let m = |k: &str| rec.meta("sffr", k).unwrap_or("?").to_string();
    format!("{} · {} · {} base · {}", m("scenario"), m("controller").to_uppercase(), m("base_actuators"), m("instance"))
}

fn scene_of(rec: &Recording) -> Result<Scene, ReportError> {
    let spec = SceneSpec::from_recording(rec)
        .map_err(|e| ReportError::Plot { file: "animation".into(), why: e.to_string() })?
        .ok_or_else(|| ReportError::Plot {
            file: "animation".into(),
            why: "the recording has no scene record (recorded with --no-scene?)".into(),
        })?;
    Scene::from_spec(spec).map_err(|e| ReportError::Plot { file: "animation".into(), why: e.to_string() })
}

/// Bring `scene` to sensor frame `f` of `rec` (the newest telemetry at or
/// before it, then its forward kinematics); the phase name, or `None` for
/// a frame that cannot be drawn (non-finite).
fn pose_at<'a>(scene: &mut Scene, rec: &'a Recording, f: &SensorFrame) -> Option<&'a str> {
    let (phase, tel) = phase_at(&rec.telemetry, f.header.sim_time_s);
    if let Some(t) = tel {
        scene.observe(t);
    }
    scene.sensor(f).map(|_| phase)
}

/// An animated GIF of `rec` at `path`: one frame per `opts.every` sensor
/// frames, the first and the last frame always included.
pub fn animate(rec: &Recording, path: &Path, opts: AnimationOptions) -> Result<Animation, ReportError> {
    register_font();
    let file = path.display().to_string();
    let err = |why: String| ReportError::Plot { file: file.clone(), why };
    let mut scene = scene_of(rec)?;
    let frames = &rec.sensor;
    if frames.is_empty() {
        return Err(err("the recording has no sensor frames".into()));
    }
    let cam = Camera::for_recording(frames, opts.size);
    let caption = caption(rec);
    let mut picked: Vec<usize> = (0..frames.len()).step_by(opts.every.max(1)).collect();
    if picked.last() != Some(&(frames.len() - 1)) {
        picked.push(frames.len() - 1);
    }
    let root = BitMapBackend::gif(path, opts.size, opts.frame_ms).map_err(|e| err(e.to_string()))?.into_drawing_area();
    let mut drawn = Vec::with_capacity(picked.len());
    for &i in &picked {
        let f = &frames[i];
        let Some(phase) = pose_at(&mut scene, rec, f) else { continue };
        draw(&root, &scene, &cam, f, &caption, phase).map_err(&err)?;
        root.present().map_err(|e| err(e.to_string()))?;
        drawn.push(i);
    }
    match (drawn.first(), drawn.last()) {
        (Some(&first), Some(&last)) => Ok(Animation { frames: drawn.len(), first, last }),
        _ => Err(err("no sensor frame could be drawn".into())),
    }
}

/// A PNG still of sensor frame `index` of `rec` (same view as [`animate`]).
pub fn still(rec: &Recording, index: usize, path: &Path, size: (u32, u32)) -> Result<(), ReportError> {
    register_font();
    let file = path.display().to_string();
    let err = |why: String| ReportError::Plot { file: file.clone(), why };
    let mut scene = scene_of(rec)?;
    let f = rec.sensor.get(index).ok_or_else(|| err(format!("no sensor frame {index}")))?;
    let phase = pose_at(&mut scene, rec, f).ok_or_else(|| err("the frame cannot be drawn (non-finite)".into()))?;
    let cam = Camera::for_recording(&rec.sensor, size);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    draw(&root, &scene, &cam, f, &caption(rec), phase).map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))
}

/// Index of the first sensor frame at or after `t_s`.
pub fn frame_at(rec: &Recording, t_s: f64) -> usize {
    rec.sensor.partition_point(|f| f.header.sim_time_s < t_s).min(rec.sensor.len().saturating_sub(1))
}
