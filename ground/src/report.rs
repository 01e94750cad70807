//! Reports from recordings: the paper's figures as PNG (plotters) and its
//! tables as markdown. `ground report run.mcap …` and `sffr compare` both
//! call [`write_report`]; several recordings of the same case (CSMC and
//! RSMC, …) are drawn side by side or on one axis.

use crate::recording::Recording;
use msgs::messages::Phase;
use msgs::{N, N_BASE};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What went wrong writing a report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("cannot write '{path}': {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("plot '{file}': {why}")]
    Plot { file: String, why: String },
    #[error("nothing to report: the recordings hold no telemetry")]
    Empty,
}

/// One figure written.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct Figure {
    pub file: String,
    pub caption: String,
    pub width: u32,
    pub height: u32,
}

/// Most points per plotted series; longer series keep each bucket's min
/// and max so chattering stays visible.
pub const MAX_POINTS: usize = 3000;

pub(crate) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

pub(crate) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid; on failure text is simply not drawn.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES);
    });
}

const COLORS: [RGBColor; N] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 128),
    RGBColor(128, 0, 0),
    RGBColor(0, 128, 128),
    RGBColor(0, 0, 0),
];

/// A named line.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// Min/max decimation to at most ~`max` points.
pub fn decimate(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 4 {
        return points.to_vec();
    }
    let bucket = points.len().div_ceil(max / 2);
    let mut out = Vec::with_capacity(max + 2);
    for chunk in points.chunks(bucket) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        for &p in chunk {
            if p.1 < lo.1 {
                lo = p;
            }
            if p.1 > hi.1 {
                hi = p;
            }
        }
        if lo.0 <= hi.0 {
            out.extend([lo, hi]);
        } else {
            out.extend([hi, lo]);
        }
    }
    out
}

/// A panel's look.
struct Panel<'a> {
    x_label: &'a str,
    title: &'a str,
    y_label: &'a str,
    x_range: Option<(f64, f64)>,
    log_y: bool,
}

/// The low end of a log axis for data over `[v0, v1]`, padded by `pad`:
/// `v0 / pad`, unless the padded range holds no power of ten — a log axis
/// labels only those, so a range between two (a CIF of 1.25-3.5, errors
/// of 1.6e-5-3.7e-5) had no labels at all — then just below the power of
/// ten under `v0`.
fn log_axis_low(v0: f64, v1: f64, pad: f64) -> f64 {
    let below = 10f64.powf(v0.log10().floor());
    if below >= v0 / pad || below * 10.0 <= v1 * pad {
        v0 / pad
    } else {
        0.95 * below
    }
}

fn range(series: &[Series], x_range: Option<(f64, f64)>, log_y: bool) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(x, y) in &s.points {
            if !x.is_finite() || !y.is_finite() || (log_y && y <= 0.0) {
                continue;
            }
            if let Some((a, b)) = x_range {
                if x < a || x > b {
                    continue;
                }
            }
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if let Some(r) = x_range {
        (x0, x1) = r;
    }
    if !x0.is_finite() || x1 <= x0 {
        (x0, x1) = (0.0, 1.0);
    }
    if !y0.is_finite() {
        (y0, y1) = if log_y { (1e-9, 1.0) } else { (-1.0, 1.0) };
    }
    if log_y {
        (y0, y1) = (log_axis_low(y0, y1, 1.25), y1 * 1.25);
    } else {
        let pad = ((y1 - y0).abs() * 0.05).max(1e-12 + y1.abs() * 1e-6);
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    ((x0, x1), (y0, y1))
}

/// The legend box every figure uses, upper right.
/// Width of the legend column beside a time-series panel (px): the legend
/// sits beside the data, never over it.
const LEGEND_W: u32 = 96;

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel, series: &[Series]) -> Result<(), String> {
    let ((x0, x1), (y0, y1)) = range(series, p.x_range, p.log_y);
    let legend = series.len() <= N && !series.is_empty();
    let (plot, side) = if legend {
        area.split_horizontally(area.dim_in_pixel().0.saturating_sub(LEGEND_W))
    } else {
        area.split_horizontally(area.dim_in_pixel().0)
    };
    if legend {
        for (k, s) in series.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            let y = 44 + 17 * k as i32;
            side.draw(&PathElement::new(vec![(2, y), (20, y)], c.stroke_width(2))).map_err(|e| e.to_string())?;
            side.draw(&Text::new(s.name.clone(), (24, y - 7), (FONT, 12))).map_err(|e| e.to_string())?;
        }
    }
    let mut b = ChartBuilder::on(&plot);
    b.caption(p.title, (FONT, 20)).margin(8).x_label_area_size(40).y_label_area_size(78);
    macro_rules! body {
        ($chart:ident) => {{
            $chart
                .configure_mesh()
                .x_desc(p.x_label)
                .y_desc(p.y_label)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 15))
                .x_label_formatter(&|v| axis_tick(*v, x1 - x0))
                .y_label_formatter(&|v| if p.log_y { eng(*v) } else { axis_tick(*v, y1 - y0) })
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, s) in series.iter().enumerate() {
                let c = COLORS[k % COLORS.len()];
                let pts = decimate(&s.points, MAX_POINTS);
                let pts =
                    pts.into_iter().filter(|&(x, y)| x >= x0 && x <= x1 && y.is_finite() && (!p.log_y || y > 0.0));
                $chart.draw_series(LineSeries::new(pts, c.stroke_width(1))).map_err(|e| e.to_string())?;
            }
        }};
    }
    if p.log_y {
        let mut chart = b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|e| e.to_string())?;
        body!(chart);
    } else {
        let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?;
        body!(chart);
    }
    Ok(())
}

/// Height of the caption under a figure (px): two lines.
pub const FOOTER_H: u32 = 46;

/// The caption along the bottom of `root`, its lines split at " | "; the
/// area above is returned for the panels.
fn with_footer<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    footer: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    let h = root.dim_in_pixel().1;
    let (top, bottom) = root.split_vertically(h.saturating_sub(FOOTER_H));
    bottom
        .draw(&PathElement::new(vec![(8, 1), (bottom.dim_in_pixel().0 as i32 - 8, 1)], BLACK.mix(0.3).stroke_width(1)))
        .map_err(|e| e.to_string())?;
    for (k, line) in footer.split(" | ").take(2).enumerate() {
        bottom.draw(&Text::new(line.to_string(), (10, 6 + 19 * k as i32), (FONT, 14))).map_err(|e| e.to_string())?;
    }
    Ok(top)
}

/// A figure of `rows × cols` panels with the caption "`caption` — `case`"
/// under them (a " | " in `case` starts its second line) (the case, the laws, the sensors: what a reader needs
/// to know what the curves are, away from the markdown).
fn figure(
    dir: &Path,
    file: &str,
    caption: &str,
    case: &str,
    size: (u32, u32),
    grid: (usize, usize),
    panels: &[(Panel, Vec<Series>)],
) -> Result<Figure, ReportError> {
    register_font();
    let path = dir.join(file);
    let err = |why: String| ReportError::Plot { file: file.to_string(), why };
    {
        let root = BitMapBackend::new(&path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let areas = with_footer(&root, &format!("{caption} — {case}")).map_err(err)?.split_evenly(grid);
        for ((p, s), a) in panels.iter().zip(areas.iter()) {
            draw_panel(a, p, s).map_err(err)?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(Figure { file: file.to_string(), caption: caption.to_string(), width: size.0, height: size.1 })
}

/// A tick label in plain engineering notation: three significant digits,
/// no trailing zeros, an exponent only outside 0.01 … 10 000 and then a
/// multiple of three (`2.5e-3`, `12`, `450e-6`).
pub fn eng(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let trim = |s: String| if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    let a = v.abs();
    if (0.01..10_000.0).contains(&a) {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        return trim(format!("{v:.decimals$}"));
    }
    let e3 = (a.log10().floor() as i32).div_euclid(3) * 3;
    let m = v / 10f64.powi(e3);
    let decimals = (2 - m.abs().log10().floor() as i32).max(0) as usize;
    format!("{}e{e3}", trim(format!("{m:.decimals$}")))
}

/// A linear axis's tick label: [`eng`], with a tick that is zero but for
/// rounding (|v| ≤ 1e-9 of the axis span, e.g. `-1.36e-20`) written `0`.
pub fn axis_tick(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span.abs() {
        "0".into()
    } else {
        eng(v)
    }
}

/// One series of a front plot: `(x, y, non-dominated)` in knob order.
pub struct FrontSeries {
    pub name: String,
    pub points: Vec<(f64, f64, bool)>,
}

/// One log-log panel of a front plot.
pub struct FrontPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<FrontSeries>,
}

fn draw_front<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &FrontPanel) -> Result<(), String> {
    let pts = || {
        p.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|q| q.0 > 0.0 && q.1 > 0.0 && q.0.is_finite() && q.1.is_finite())
    };
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for q in pts() {
        (x0, x1, y0, y1) = (x0.min(q.0), x1.max(q.0), y0.min(q.1), y1.max(q.1));
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (1e-6, 1.0, 0.5, 2.0);
    }
    let (x0, x1, y0, y1) = (x0 / 1.5, x1 * 1.5, log_axis_low(y0, y1, 1.25), y1 * 1.25);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 18))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .x_label_formatter(&|v| eng(*v))
        .y_label_formatter(&|v| eng(*v))
        // Log axes' minor lines crowd into grey bands.
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, s) in p.series.iter().enumerate() {
        let c = COLORS[k % COLORS.len()];
        // The line is the law's own front: its points by x, each lower than
        // every point to its left.
        let mut line: Vec<(f64, f64)> =
            s.points.iter().filter(|q| q.0 > 0.0 && q.1 > 0.0).map(|q| (q.0, q.1)).collect();
        line.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        let mut lowest = f64::INFINITY;
        line.retain(|q| {
            let keep = q.1 < lowest;
            lowest = lowest.min(q.1);
            keep
        });
        chart.draw_series(LineSeries::new(line, c.mix(0.5).stroke_width(1))).map_err(|e| e.to_string())?;
        chart
            .draw_series(s.points.iter().filter(|q| q.0 > 0.0 && q.1 > 0.0).map(|&(x, y, front)| {
                if front {
                    Circle::new((x, y), 5, c.filled())
                } else {
                    Circle::new((x, y), 4, c.stroke_width(1))
                }
            }))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The laws' key of a front figure, once, in its own column beside the
/// panels (every panel has the same laws in the same colours).
fn draw_front_key<DB: DrawingBackend>(side: &DrawingArea<DB, Shift>, names: &[&str]) -> Result<(), String> {
    for (k, name) in names.iter().enumerate() {
        let y = 40 + 20 * k as i32;
        side.draw(&Circle::new((10, y), 5, COLORS[k % COLORS.len()].filled())).map_err(|e| e.to_string())?;
        side.draw(&Text::new(name.to_string(), (22, y - 7), (FONT, 13))).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Front plots: `grid = (cols, rows)` of log-log panels, each law's
/// knob settings as markers and its own front as a line; points on the
/// common front filled.
pub fn front_figure(
    dir: &Path,
    file: &str,
    caption: &str,
    grid: (usize, usize),
    panels: &[FrontPanel],
) -> Result<Figure, ReportError> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.into(), source })?;
    let size = (560 * grid.0 as u32 + LEGEND_W, 460 * grid.1 as u32);
    let path = dir.join(file);
    let err = |why: String| ReportError::Plot { file: file.to_string(), why };
    {
        let root = BitMapBackend::new(&path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let top = with_footer(&root, caption).map_err(err)?;
        let (plots, side) = top.split_horizontally(size.0.saturating_sub(LEGEND_W));
        let names: Vec<&str> =
            panels.first().map(|p| p.series.iter().map(|s| s.name.as_str()).collect()).unwrap_or_default();
        draw_front_key(&side, &names).map_err(err)?;
        for (p, a) in panels.iter().zip(plots.split_evenly((grid.1, grid.0)).iter()) {
            draw_front(a, p).map_err(err)?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(Figure { file: file.to_string(), caption: caption.to_string(), width: size.0, height: size.1 })
}

/// The metadata record of identified / true gains an in-process run
/// writes (`sffr sim --record`, `sffr compare`).
pub const TRUTH_GAINS: &str = "truth_gains";

/// Identified over true gain per output, sampled over the mission.
#[derive(serde::Deserialize)]
struct TruthGains {
    time_s: Vec<f64>,
    ratio: Vec<[f64; N]>,
}

impl TruthGains {
    fn of(r: &Recording) -> Option<Self> {
        serde_json::from_str(r.metadata.get(TRUTH_GAINS)?.get("json")?).ok()
    }
}

fn tel_series(
    r: &Recording,
    idx: impl IntoIterator<Item = usize>,
    names: &[&str],
    f: impl Fn(&msgs::messages::Telemetry, usize) -> f64,
) -> Vec<Series> {
    idx.into_iter()
        .map(|i| Series {
            name: names[i].to_string(),
            points: r.telemetry.iter().map(|t| (t.header.sim_time_s, f(t, i))).collect(),
        })
        .collect()
}

fn output_names(r: &Recording) -> &'static [&'static str; N] {
    if is_sine(r) {
        &crate::monitor::SINE_OUTPUTS
    } else {
        &crate::monitor::CAPTURE_OUTPUTS
    }
}

fn is_sine(r: &Recording) -> bool {
    r.telemetry.first().is_some_and(|t| t.phase == Phase::Track.code())
}

fn is_onoff(r: &Recording) -> bool {
    r.meta("sffr", "base_actuators") == Some("onoff")
}

fn uses_rpem(r: &Recording) -> bool {
    r.telemetry.first().is_some_and(|t| t.estimator == 0)
}

/// The caption line of a run's figures: case, estimator, sensors, seed
/// and the laws in panel order, from the recording's metadata.
fn case_line(first: &Recording, runs: &[&Recording]) -> String {
    let m = |k: &str| first.meta("sffr", k).unwrap_or("?").to_string();
    let laws: Vec<String> = runs.iter().map(|r| r.label()).collect();
    let sensors = first.meta("sffr", "sensors").map(|s| format!("sensors {s}")).unwrap_or_default();
    format!(
        "{}/{}, estimator {}, seed {}; {} | {sensors}",
        m("scenario"),
        m("base_actuators"),
        m("estimator"),
        m("seed"),
        laws.join(", ")
    )
}

fn end_time(r: &Recording) -> f64 {
    r.telemetry.last().map(|t| t.header.sim_time_s).unwrap_or(1.0)
}

/// One panel of quantile curves (x: quantile 0-1, y log scale): the
/// distribution of a figure of merit per controller over a campaign.
/// `case` (the campaign) goes in the caption line under it.
pub fn quantile_figure(
    dir: &Path,
    file: &str,
    title: &str,
    case: &str,
    y_label: &str,
    series: Vec<Series>,
) -> Result<Figure, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.into(), source })?;
    let p = Panel { x_label: "quantile over the runs (-)", title, y_label, x_range: Some((0.0, 1.0)), log_y: true };
    figure(dir, file, title, case, (1400, 700), (1, 1), &[(p, series)])
}

/// Grid of `n` side-by-side panels: one row up to two, then two columns.
fn side_by_side(n: usize) -> (usize, usize) {
    if n <= 2 {
        (1, n.max(1))
    } else {
        (n.div_ceil(2), 2)
    }
}

/// What every figure of a report shares.
struct Figures<'a> {
    runs: &'a [&'a Recording],
    /// The first run with telemetry: its case and output names.
    first: &'a Recording,
    dir: &'a Path,
    prefix: &'a str,
    names: &'static [&'static str; N],
    case: String,
}

impl Figures<'_> {
    fn name(&self, s: &str) -> String {
        format!("{}{s}", self.prefix)
    }
}

/// Every figure the recordings support, into `dir`; `prefix` starts each
/// file name.
pub fn figures(runs: &[&Recording], dir: &Path, prefix: &str) -> Result<Vec<Figure>, ReportError> {
    let Some(first) = runs.iter().find(|r| !r.telemetry.is_empty()) else { return Err(ReportError::Empty) };
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.into(), source })?;
    let c = Figures { runs, first, dir, prefix, names: output_names(first), case: case_line(first, runs) };
    let mut out = vec![fig05_desired(&c)?, fig06_sliding(&c)?];
    out.extend(fig07_08_commands(&c)?);
    out.extend(fig09_rpem(&c)?);
    out.extend(fig10_ee_error(&c)?);
    out.push(fig13_energy(&c)?);
    out.extend(fig16_onoff(&c)?);
    Ok(out)
}

/// Fig. 5: desired trajectories.
fn fig05_desired(c: &Figures) -> Result<Figure, ReportError> {
    let groups: Vec<(std::ops::Range<usize>, &str)> = if is_sine(c.first) {
        vec![
            (0..3, "base position (m)"),
            (3..6, "base attitude (rad)"),
            (6..10, "joints 1-4 (rad)"),
            (10..14, "joints 5-8 (rad)"),
        ]
    } else {
        vec![
            (0..3, "base attitude (rad)"),
            (3..6, "C0 relative to target (m)"),
            (6..12, "end-effector positions (m)"),
            (12..14, "antenna angles (rad)"),
        ]
    };
    let panels: Vec<(Panel, Vec<Series>)> = groups
        .iter()
        .map(|(r, label)| {
            (
                Panel { x_label: "time (s)", title: label, y_label: label, x_range: None, log_y: false },
                tel_series(c.first, r.clone(), c.names, |t, i| t.desired[i]),
            )
        })
        .collect();
    figure(
        c.dir,
        &c.name("fig05_desired.png"),
        "Desired trajectories of the outputs (Fig. 5)",
        &c.case,
        (1600, 1000),
        (2, 2),
        &panels,
    )
}

/// Fig. 6: sliding distances, whole mission and a magnified window.
fn fig06_sliding(c: &Figures) -> Result<Figure, ReportError> {
    let t_end = end_time(c.first);
    let w0 = (t_end * 0.5).max(0.0);
    let window = (w0, w0 + (t_end * 0.01).clamp(0.2, 2.0));
    // One y scale per unit: the angle outputs' s in rad/s, the position
    // outputs' in m/s, each whole and magnified.
    let phase = c.first.telemetry.first().map_or(0, |t| t.phase);
    let (angles, positions): (Vec<usize>, Vec<usize>) = (0..N).partition(|&i| crate::monitor::unit(phase, i) == "rad");
    let groups = [(&angles, "angle outputs", "s (rad/s)"), (&positions, "position outputs", "s (m/s)")];
    let titles: Vec<[String; 4]> = c
        .runs
        .iter()
        .map(|r| {
            groups.map(|(_, g, _)| {
                [
                    format!("{}: s(t), {g}", r.label()),
                    format!("{}: s(t), {g}, {:.1}-{:.1} s", r.label(), window.0, window.1),
                ]
            })
        })
        .map(|[[a, b], [c, d]]| [a, b, c, d])
        .collect();
    let mut panels = Vec::new();
    for (r, t) in c.runs.iter().zip(&titles) {
        for (k, (idx, _, unit)) in groups.iter().enumerate() {
            panels.push((
                Panel { x_label: "time (s)", title: &t[2 * k], y_label: unit, x_range: None, log_y: false },
                tel_series(r, idx.iter().copied(), c.names, |t, i| t.s[i]),
            ));
            panels.push((
                Panel { x_label: "time (s)", title: &t[2 * k + 1], y_label: unit, x_range: Some(window), log_y: false },
                tel_series(r, idx.iter().copied(), c.names, |t, i| t.s[i]),
            ));
        }
    }
    figure(
        c.dir,
        &c.name("fig06_sliding.png"),
        "Sliding distances, whole mission and magnified (Fig. 6)",
        &c.case,
        (1600, 840 * c.runs.len() as u32),
        (2 * c.runs.len(), 2),
        &panels,
    )
}

/// Figs. 7-8 / 11-12: base moments and joint torques, side by side.
fn fig07_08_commands(c: &Figures) -> Result<Vec<Figure>, ReportError> {
    let mut out = Vec::new();
    let cmd = |r: &Recording, idx: std::ops::Range<usize>, labels: &[&str]| -> Vec<Series> {
        idx.enumerate()
            .map(|(k, i)| Series {
                name: labels[k].to_string(),
                points: r.command.iter().map(|c| (c.header.sim_time_s, c.command[i])).collect(),
            })
            .collect()
    };
    let titles: Vec<String> = c.runs.iter().map(|r| format!("{}: base moments", r.label())).collect();
    let panels: Vec<(Panel, Vec<Series>)> = c
        .runs
        .iter()
        .zip(&titles)
        .map(|(r, t)| {
            (
                Panel { x_label: "time (s)", title: t, y_label: "moment (N·m)", x_range: None, log_y: false },
                cmd(r, 3..6, &["Mx", "My", "Mz"]),
            )
        })
        .collect();
    let (rows, cols) = side_by_side(c.runs.len());
    out.push(figure(
        c.dir,
        &c.name("fig07_base_moments.png"),
        "Commanded base moments (Figs. 7, 11)",
        &c.case,
        (800 * cols as u32, 600 * rows as u32),
        (rows, cols),
        &panels,
    )?);
    let titles: Vec<String> = c.runs.iter().map(|r| format!("{}: joint torques", r.label())).collect();
    let joints = ["τ1", "τ2", "τ3", "τ4", "τ5", "τ6", "τ7", "τ8"];
    let panels: Vec<(Panel, Vec<Series>)> = c
        .runs
        .iter()
        .zip(&titles)
        .map(|(r, t)| {
            (
                Panel { x_label: "time (s)", title: t, y_label: "torque (N·m)", x_range: None, log_y: false },
                cmd(r, N_BASE..N, &joints),
            )
        })
        .collect();
    out.push(figure(
        c.dir,
        &c.name("fig08_joint_torques.png"),
        "Commanded joint torques (Figs. 8, 12)",
        &c.case,
        (800 * cols as u32, 600 * rows as u32),
        (rows, cols),
        &panels,
    )?);

    Ok(out)
}

/// Figs. 9, 17-19: RPEM parameter histories. The gain panel shows each
/// output's identified gain on its dominant input over the true one when
/// the recording has the truth (in-process runs), else over its prior.
fn fig09_rpem(c: &Figures) -> Result<Option<Figure>, ReportError> {
    let rpem: Vec<&&Recording> = c.runs.iter().filter(|r| uses_rpem(r)).collect();
    if rpem.is_empty() {
        return Ok(None);
    }
    {
        let truth: Vec<Option<TruthGains>> = rpem.iter().map(|r| TruthGains::of(r)).collect();
        let titles: Vec<(String, String)> = rpem
            .iter()
            .zip(&truth)
            .map(|(r, t)| {
                let b = if t.is_some() {
                    "identified / true gain per output (dominant input)"
                } else {
                    "identified gain / its prior per output (dominant input)"
                };
                (format!("{}: a₁ per output (model on Δs)", r.label()), format!("{}: {b}", r.label()))
            })
            .collect();
        let mut panels = Vec::new();
        for ((r, (ta, tb)), t) in rpem.iter().zip(&titles).zip(&truth) {
            panels.push((
                Panel { x_label: "time (s)", title: ta, y_label: "a₁ (-)", x_range: None, log_y: false },
                tel_series(r, 0..N, c.names, |t, i| t.rpem_a1[i]),
            ));
            let series = match t {
                Some(g) => (0..N)
                    .map(|i| Series {
                        name: c.names[i].to_string(),
                        points: g.time_s.iter().zip(&g.ratio).map(|(t, r)| (*t, r[i])).collect(),
                    })
                    .collect(),
                None => {
                    let b00: Vec<f64> = (0..N)
                        .map(|i| r.telemetry.first().map(|t| t.rpem_b0[i]).filter(|b| b.abs() > 0.0).unwrap_or(1.0))
                        .collect();
                    tel_series(r, 0..N, c.names, |t, i| t.rpem_b0[i] / b00[i])
                }
            };
            let y_label = if t.is_some() { "b̂ / b_true (1 = the truth)" } else { "b̂ / b̂(0)" };
            panels.push((Panel { x_label: "time (s)", title: tb, y_label, x_range: None, log_y: false }, series));
        }
        let m = rpem.len();
        figure(
            c.dir,
            &c.name("fig09_rpem_parameters.png"),
            "RPEM parameter estimates (Figs. 9, 17-19)",
            &c.case,
            (1600, 500 * m as u32),
            (m, 2),
            &panels,
        )
        .map(Some)
    }
}

/// Figs. 10, 15: end-effector errors (capture), log scale.
fn fig10_ee_error(c: &Figures) -> Result<Option<Figure>, ReportError> {
    if is_sine(c.first) {
        return Ok(None);
    }
    {
        let mut series = Vec::new();
        for r in c.runs {
            for arm in 0..2 {
                series.push(Series {
                    name: format!("{} EE{}", r.label(), arm + 1),
                    points: r
                        .telemetry
                        .iter()
                        .filter(|t| t.ee_error_m[arm] > 0.0)
                        .map(|t| (t.header.sim_time_s, t.ee_error_m[arm]))
                        .collect(),
                });
            }
        }
        let p = Panel {
            x_label: "time (s)",
            title: "end-effector distance to its grasp point",
            y_label: "distance (m)",
            x_range: None,
            log_y: true,
        };
        figure(
            c.dir,
            &c.name("fig10_ee_error.png"),
            "End-effector tracking errors (Figs. 10, 15)",
            &c.case,
            (1400, 700),
            (1, 1),
            &[(p, series)],
        )
        .map(Some)
    }
}

/// Fig. 13: energy over time.
fn fig13_energy(c: &Figures) -> Result<Figure, ReportError> {
    let series: Vec<Series> = c
        .runs
        .iter()
        .map(|r| Series {
            name: r.label(),
            points: r.telemetry.iter().map(|t| (t.header.sim_time_s, t.energy_j)).collect(),
        })
        .collect();
    let p = Panel { x_label: "time (s)", title: "energy consumed", y_label: "energy (J)", x_range: None, log_y: false };
    figure(
        c.dir,
        &c.name("fig13_energy.png"),
        "Energy consumed over time (Fig. 13)",
        &c.case,
        (1400, 700),
        (1, 1),
        &[(p, series)],
    )
}

/// Fig. 16: on-off base thrust really applied.
fn fig16_onoff(c: &Figures) -> Result<Option<Figure>, ReportError> {
    let onoff: Vec<&&Recording> = c.runs.iter().filter(|r| is_onoff(r)).collect();
    if onoff.is_empty() {
        return Ok(None);
    }
    {
        let titles: Vec<String> = onoff.iter().map(|r| format!("{}: applied base force", r.label())).collect();
        let panels: Vec<(Panel, Vec<Series>)> = onoff
            .iter()
            .zip(&titles)
            .map(|(r, t)| {
                let s = (0..3)
                    .map(|i| Series {
                        name: ["Fx", "Fy", "Fz"][i].into(),
                        points: r.sensor.iter().map(|f| (f.header.sim_time_s, f.measurement.applied[i])).collect(),
                    })
                    .collect();
                (Panel { x_label: "time (s)", title: t, y_label: "force (N)", x_range: None, log_y: false }, s)
            })
            .collect();
        let (rows, cols) = side_by_side(onoff.len());
        figure(
            c.dir,
            &c.name("fig16_onoff_base.png"),
            "On-off base thrusters, applied force (Fig. 16)",
            &c.case,
            (800 * cols as u32, 600 * rows as u32),
            (rows, cols),
            &panels,
        )
        .map(Some)
    }
}

fn summary_json(r: &Recording) -> Option<serde_json::Value> {
    serde_json::from_str(r.meta("summary", "json")?).ok()
}

/// Markdown tables of the runs (Table 2 style; Table 1 when summaries
/// with estimator statistics are in the recordings).
pub fn tables(runs: &[&Recording]) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "| run | scenario | base actuators | energy (J) | nominal (J) | CIF | EE error at end (m) | commands | telemetry | events |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        let s = summary_json(r);
        let last = r.telemetry.last();
        let energy = s.as_ref().and_then(|s| s["energy_j"].as_f64()).or(last.map(|t| t.energy_j));
        let nominal = s.as_ref().and_then(|s| s["nominal_energy_j"].as_f64());
        let cif = s.as_ref().and_then(|s| s["cif"].as_f64()).or(last.map(|t| t.cif));
        let ee = last.map(|t| format!("{:.2e} / {:.2e}", t.ee_error_m[0], t.ee_error_m[1])).unwrap_or_default();
        let f = |x: Option<f64>, p: usize| x.map(|v| format!("{v:.p$}")).unwrap_or_else(|| "–".into());
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.label(),
            r.meta("sffr", "scenario").unwrap_or("?"),
            r.meta("sffr", "base_actuators").unwrap_or("?"),
            f(energy, 4),
            f(nominal, 4),
            f(cif, 3),
            ee,
            r.command.len(),
            r.telemetry.len(),
            r.events.len()
        );
    }
    let with_stats: Vec<(String, serde_json::Value)> = runs
        .iter()
        .filter_map(|r| summary_json(r).map(|s| (r.label(), s)))
        .filter(|(_, s)| s["estimator_error"].as_array().is_some_and(|a| !a.is_empty()))
        .collect();
    if !with_stats.is_empty() {
        let _ = writeln!(m, "\nOne-step prediction errors of the RPEM direct model (Table 1 statistics):\n");
        let _ = writeln!(m, "| run | output i | input j | mean | variance |");
        let _ = writeln!(m, "|---|---|---|---|---|");
        for (label, s) in &with_stats {
            for e in s["estimator_error"].as_array().into_iter().flatten() {
                let _ = writeln!(
                    m,
                    "| {label} | {} | {} | {:.3e} | {:.3e} |",
                    e["output"],
                    e["input"],
                    e["mean"].as_f64().unwrap_or(f64::NAN),
                    e["variance"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
    }
    m
}

/// Figures plus `report.md` into `dir`; returns the figures.
pub fn write_report(runs: &[&Recording], dir: &Path, title: &str) -> Result<Vec<Figure>, ReportError> {
    let figs = figures(runs, dir, "")?;
    let mut md = format!("# {title}\n\n");
    md.push_str(&tables(runs));
    md.push('\n');
    for f in &figs {
        let _ = writeln!(md, "## {}\n\n![{}]({})\n", f.caption, f.caption, f.file);
    }
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(|source| ReportError::Io { path, source })?;
    Ok(figs)
}

#[cfg(test)]
mod tests {
    use super::{axis_tick, eng, log_axis_low};

    /// Every log axis reaches a power of ten, so it has a labelled tick,
    /// whatever the data's range.
    #[test]
    fn a_log_axis_always_holds_a_power_of_ten() {
        use proptest::prelude::*;
        proptest!(|(lo in -12.0f64..6.0, span in 0.0f64..3.0)| {
            let (v0, v1) = (10f64.powf(lo), 10f64.powf(lo + span));
            let low = log_axis_low(v0, v1, 1.25);
            prop_assert!(low <= v0 / 1.25 && low > 0.0);
            let decade = 10f64.powf(low.log10().ceil());
            prop_assert!(decade <= v1 * 1.25, "[{}, {}] holds no power of ten", low, v1 * 1.25);
            // No lower than it needs: a range that holds one keeps its pad.
            let has = 10f64.powf((v0 / 1.25).log10().ceil()) <= v1 * 1.25;
            prop_assert!(!has || low == v0 / 1.25, "{} lowered to {}", v0, low);
        });
    }

    #[test]
    fn tick_labels_read_as_engineers_write_them() {
        assert_eq!(eng(0.0), "0");
        assert_eq!(eng(1.0), "1");
        assert_eq!(eng(12.0), "12");
        assert_eq!(eng(1.5), "1.5");
        assert_eq!(eng(-1.84), "-1.84");
        assert_eq!(eng(0.025), "0.025");
        assert_eq!(eng(2.5e-3), "2.5e-3");
        assert_eq!(eng(4.5e-4), "450e-6");
        assert_eq!(eng(1e-6), "1e-6");
        assert_eq!(eng(2.0e5), "200e3");
        // Zero as the tick generator computes it.
        assert_eq!(axis_tick(-1.36e-20, 2e-4), "0");
        assert_eq!(axis_tick(2e-5, 2e-4), "20e-6");
    }
}
