//! The plotting kit every figure of the stack is drawn with (plotters):
//! panels of time series and log axes, Pareto fronts, quantile curves,
//! the embedded font and the figure record (`Figure`). The paper's
//! figures (`report`), the batch tools' plots (`sffr sweep`, `pareto`) and
//! the animation use it.

use plotters::coord::Shift;
use plotters::prelude::*;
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
    #[error("the recording names no outputs (its `sffr` metadata has no `outputs`): record it again with this build")]
    NoOutputs,
    #[error("the recording's {topic} are of {found} entries, its outputs metadata names {names} outputs")]
    Shape { topic: &'static str, found: usize, names: usize },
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

/// A palette of 14 (a legend of more repeats its colours).
const COLORS: [RGBColor; 14] = [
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
pub(crate) struct Panel<'a> {
    pub(crate) x_label: &'a str,
    pub(crate) title: &'a str,
    pub(crate) y_label: &'a str,
    pub(crate) x_range: Option<(f64, f64)>,
    pub(crate) log_y: bool,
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
    let legend = series.len() <= COLORS.len() && !series.is_empty();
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
pub(crate) fn figure(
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

/// One panel of time series on a linear y axis (a count per minute, for
/// one), `case` in the caption line under it.
pub fn series_figure(
    dir: &Path,
    file: &str,
    title: &str,
    case: &str,
    (x_label, y_label): (&str, &str),
    series: Vec<Series>,
) -> Result<Figure, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.into(), source })?;
    let p = Panel { x_label, title, y_label, x_range: None, log_y: false };
    figure(dir, file, title, case, (1400, 600), (1, 1), &[(p, series)])
}

/// Grid of `n` side-by-side panels: one row up to two, then two columns.
pub(crate) fn side_by_side(n: usize) -> (usize, usize) {
    if n <= 2 {
        (1, n.max(1))
    } else {
        (n.div_ceil(2), 2)
    }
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
