//! SVG plots of simulation results (plotters, SVG backend only; no system fonts):
//! enough to draw the paper's Figures 3–11, with the fault and the declarations marked.
//!
//! | function | draws | paper |
//! |---|---|---|
//! | [`chart`] | styled lines ([`Line`]) and vertical marks ([`Mark`]) in one chart, linear or log y | the position-error comparison |
//! | [`line_chart`] | several `y(x)` series in one chart, one palette colour each | Figure 11 (rotor speeds) |
//! | [`fault_factor_chart`] | true (dashed) and estimated (solid) factors, one colour per rotor that leaves 1, the rest grey | Figures 6, 10 |
//! | [`stacked_line_charts`], [`stacked_line_charts_marked`] | panels above each other sharing the x axis | Figure 5 (x, y, z vs time) |
//! | [`path_3d`], [`path_3d_marked`] | a 3-D path against its reference, z drawn as height, points marked | Figures 3, 4, 8, 9 |
//!
//! Samples that are NaN or infinite are skipped: a line breaks there and goes on after
//! them. A series with no finite sample is left out (and out of the legend); if no
//! series of a chart or panel has a finite sample, the function returns
//! [`PlotError::NoData`] and writes no file. Every error names the file.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use thiserror::Error;

/// Width and height of every chart (px).
const SIZE: (u32, u32) = (1000, 700);
/// Height of one panel of [`stacked_line_charts`] (px).
const PANEL_HEIGHT: u32 = 260;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// The colour as SVG writes it (`#1F77B4`), to find a line in a written file.
    pub fn hex(self) -> String {
        format!("#{:02X}{:02X}{:02X}", self.0, self.1, self.2)
    }

    fn plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

impl From<Rgb> for RGBColor {
    fn from(c: Rgb) -> RGBColor {
        c.plotters()
    }
}

/// The colours of successive series: Tableau 10 (matplotlib's "tab10"), repeated after ten.
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// The light grey of the healthy rotors in [`fault_factor_chart`] (Tableau 20's light
/// grey, lighter than the palette's grey).
pub const HEALTHY_GREY: Rgb = Rgb(199, 199, 199);

/// Black, for the fault instant.
pub const BLACK_RGB: Rgb = Rgb(0, 0, 0);

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Unbroken.
    Solid,
    /// 8 px dashes, 5 px gaps.
    Dashed,
    /// 2 px dots, 4 px gaps.
    Dotted,
}

/// A marker drawn along a line (every tenth of its samples) and in its legend entry, or
/// at a point of [`path_3d_marked`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// No marker.
    None,
    /// An open circle.
    Circle,
    /// An open square.
    Square,
    /// An open triangle.
    Triangle,
    /// A diagonal cross.
    Cross,
    /// A filled circle.
    FilledCircle,
    /// A filled square.
    FilledSquare,
}

/// The markers after [`Marker::None`], in the order [`rotor_style`] uses them.
const MARKERS: [Marker; 7] = [
    Marker::None,
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Cross,
    Marker::FilledCircle,
    Marker::FilledSquare,
];

/// How many rotors [`rotor_style`] tells apart: 10 colours × 7 markers.
pub const DISTINCT_STYLES: usize = PALETTE.len() * MARKERS.len();

/// The colour and marker of the `k`-th (0-based) highlighted series: the ten palette
/// colours without marker, then again with each marker of [`Marker`] in turn, so that
/// [`DISTINCT_STYLES`] (70 ≥ 64) series all look different; after that it repeats.
pub fn rotor_style(k: usize) -> (Rgb, Marker) {
    let k = k % DISTINCT_STYLES;
    (PALETTE[k % PALETTE.len()], MARKERS[k / PALETTE.len()])
}

/// How the y axis maps values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YScale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic: values ≤ 0 are skipped like NaN, values more than
    /// [`LOG_DECADES`] below the largest drawn at that floor; whole decades are
    /// labelled with the value itself.
    Log10,
}

/// Why a plot could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// A series has different numbers of x and y samples.
    #[error("{}: series \"{label}\" has {x} x samples but {y} y samples", path.display())]
    LengthMismatch {
        /// The file that was to be written.
        path: PathBuf,
        /// The series label.
        label: String,
        /// Number of x samples.
        x: usize,
        /// Number of y samples.
        y: usize,
    },
    /// Nothing to draw: no series, or no finite sample in any series (of one panel).
    #[error("{}: nothing to plot in \"{chart}\" (no series with a finite sample)", path.display())]
    NoData {
        /// The file that was to be written.
        path: PathBuf,
        /// The chart or panel title.
        chart: String,
    },
    /// plotters failed (for example the file could not be created).
    #[error("{}: cannot draw the chart: {message}", path.display())]
    Draw {
        /// The file that was to be written.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
}

/// One line: `y[i]` against `x[i]`, with a legend label.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates (same length as `x`).
    pub y: &'a [f64],
}

/// One styled line of [`chart`].
#[derive(Debug, Clone)]
pub struct Line<'a> {
    /// Legend label; `None` draws the line without a legend entry.
    pub label: Option<String>,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates (same length as `x`).
    pub y: &'a [f64],
    /// Stroke colour.
    pub colour: Rgb,
    /// Stroke pattern.
    pub dash: Dash,
    /// Marker along the line.
    pub marker: Marker,
    /// Stroke width, px.
    pub width: u32,
}

impl<'a> Line<'a> {
    /// A solid 2 px line without marker, in the legend as `label`.
    pub fn solid(label: &str, x: &'a [f64], y: &'a [f64], colour: Rgb) -> Line<'a> {
        Line { label: Some(label.to_string()), x, y, colour, dash: Dash::Solid, marker: Marker::None, width: 2 }
    }
}

/// A vertical line across a chart at `x` (an event in time: the fault, a declaration),
/// with a legend entry; on a 3-D path ([`point_marks`]) the symbol `symbol`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Where, in the chart's x unit.
    pub x: f64,
    /// Legend label.
    pub label: String,
    /// Colour.
    pub colour: Rgb,
    /// Stroke pattern.
    pub dash: Dash,
    /// The symbol where the event is drawn on a path.
    pub symbol: Marker,
}

impl Mark {
    /// The fault instant: black, dotted, a cross on the path, labelled
    /// "fault: rotor {rotor} → α = {alpha} at {time} s" (`rotor` 1-based).
    pub fn fault(time: f64, rotor: usize, alpha: f64) -> Mark {
        Mark {
            x: time,
            label: format!("fault: rotor {rotor} → α = {alpha} at {time:.2} s"),
            colour: BLACK_RGB,
            dash: Dash::Dotted,
            symbol: Marker::Cross,
        }
    }

    /// A declaration by decision `who` (e.g. "paper", "glr", or "" for the run's own):
    /// dashed in `colour`, a filled circle on the path, labelled
    /// "{who} declares rotor {rotor} at {time} s" (`rotor` 1-based).
    pub fn declaration(time: f64, rotor: usize, who: &str, colour: Rgb) -> Mark {
        let who = if who.is_empty() { "declared".to_string() } else { format!("{who} declares") };
        Mark {
            x: time,
            label: format!("{who} rotor {rotor} at {time:.2} s"),
            colour,
            dash: Dash::Dashed,
            symbol: Marker::FilledCircle,
        }
    }
}

/// The `marks` as symbols on a path: each at the point of `points` whose time in `t`
/// (ascending, same length) is the first at or after the mark's `x`; marks after the
/// last sample (a run that stopped earlier) are left out.
pub fn point_marks(marks: &[Mark], t: &[f64], points: &[[f64; 3]]) -> Vec<PointMark> {
    marks
        .iter()
        .filter_map(|m| {
            let k = t.iter().position(|&ti| ti >= m.x)?;
            Some(PointMark { point: *points.get(k)?, label: m.label.clone(), colour: m.colour, marker: m.symbol })
        })
        .collect()
}

/// A point of a 3-D path marked with a symbol and a legend entry ([`path_3d_marked`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PointMark {
    /// The point, in the frame of the path's points.
    pub point: [f64; 3],
    /// Legend label.
    pub label: String,
    /// Colour.
    pub colour: Rgb,
    /// Symbol ([`Marker::None`] draws a filled circle).
    pub marker: Marker,
}

/// One chart for [`chart`].
#[derive(Debug, Clone)]
pub struct Chart<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// x axis description.
    pub x_label: &'a str,
    /// y axis description.
    pub y_label: &'a str,
    /// y axis mapping.
    pub y_scale: YScale,
    /// The lines, drawn in order (later on top).
    pub lines: Vec<Line<'a>>,
    /// Vertical marks, drawn over the lines.
    pub marks: Vec<Mark>,
}

/// One panel of [`stacked_line_charts`]: its own y axis and series.
#[derive(Debug, Clone, Copy)]
pub struct Panel<'a> {
    /// The panel's heading, e.g. "x".
    pub title: &'a str,
    /// The y axis description, e.g. "x (m)".
    pub y_label: &'a str,
    /// The series drawn in this panel.
    pub series: &'a [Series<'a>],
}

/// How the z coordinate of the points given to [`path_3d`] points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZAxis {
    /// z points down (the world frame of eq. (1)): the plot draws height `−z`.
    Down,
    /// z already is height: the plot draws `z`.
    Up,
}

fn draw_error(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw { path: path.to_path_buf(), message: e.to_string() }
}

/// The unbroken stretches of finite samples of one series.
type Runs = Vec<Vec<(f64, f64)>>;

/// Check lengths; return the finite runs of every line (a run breaks at NaN/∞, and on a
/// log axis at values ≤ 0), y mapped to `log10 y` on a log axis.
fn finite_runs(path: &Path, lines: &[Line], y_scale: YScale) -> Result<Vec<Runs>, PlotError> {
    let mut out = Vec::with_capacity(lines.len());
    for s in lines {
        if s.x.len() != s.y.len() {
            return Err(PlotError::LengthMismatch {
                path: path.to_path_buf(),
                label: s.label.clone().unwrap_or_default(),
                x: s.x.len(),
                y: s.y.len(),
            });
        }
        let mut runs = Vec::new();
        let mut run = Vec::new();
        for (&x, &y) in s.x.iter().zip(s.y) {
            let y = match y_scale {
                YScale::Linear => y,
                YScale::Log10 if y > 0.0 => y.log10(),
                YScale::Log10 => f64::NAN,
            };
            if x.is_finite() && y.is_finite() {
                run.push((x, y));
            } else if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
        }
        if !run.is_empty() {
            runs.push(run);
        }
        out.push(runs);
    }
    Ok(out)
}

/// `[min, max]` of the values, widened by 5 % (or by 1 if they are all equal).
fn padded_range(values: impl Iterator<Item = f64>) -> Option<Range<f64>> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0_f64.max(0.05 * lo.abs()) };
    Some((lo - pad)..(hi + pad))
}

/// A range of the same length as `other` (or longer), centred where `range` is.
fn widen_to(range: Range<f64>, span: f64) -> Range<f64> {
    let own = range.end - range.start;
    if own >= span {
        return range;
    }
    let mid = 0.5 * (range.start + range.end);
    (mid - 0.5 * span)..(mid + 0.5 * span)
}

/// Tick label with as many decimals as the axis span needs, and no "-0".
fn tick_label(value: f64, span: f64) -> String {
    let decimals = (1.0 - span.log10().floor()).clamp(0.0, 6.0) as usize;
    let text = format!("{value:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// Tick label of a log axis at `log10 y = v` on an axis `span` decades long: on a
/// short axis (up to 2.5 decades) every tick as the value `10^v` to two significant
/// digits (`0.025`, `0.63`); on a longer one only whole decades (`0.001`, `1`, `100`).
pub(crate) fn log_tick_label(v: f64, span: f64) -> String {
    let decade = v.round();
    if span <= 2.5 {
        let decimals = (1.0 - v.floor()).max(0.0) as usize;
        return format!("{:.decimals$}", 10f64.powf(v));
    }
    if (v - decade).abs() > 1e-6 {
        return String::new();
    }
    let decimals = (-decade).max(0.0) as usize;
    format!("{:.decimals$}", 10f64.powf(decade))
}

/// How many decades a log axis spans at most below its largest value.
pub const LOG_DECADES: f64 = 4.0;

/// On a log axis (runs in `log10 y`): raise every value more than [`LOG_DECADES`]
/// below the largest to that floor, so a near-zero sample (an error of 10⁻⁷ m at the
/// start of a flight) sits on the bottom edge instead of stretching the axis.
fn clamp_to_decades(runs: &mut [Runs]) {
    let top = runs.iter().flatten().flatten().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let floor = top - LOG_DECADES;
    for p in runs.iter_mut().flatten().flatten() {
        p.1 = p.1.max(floor);
    }
}

fn ranges(runs: &[Runs]) -> Option<(Range<f64>, Range<f64>)> {
    let points = || runs.iter().flatten().flatten();
    Some((padded_range(points().map(|p| p.0))?, padded_range(points().map(|p| p.1))?))
}

/// The outline (a polyline in pixels around the origin) of `marker` and whether it is
/// filled.
fn marker_shape(marker: Marker) -> (Vec<(i32, i32)>, bool) {
    let s = 5;
    let circle = || -> Vec<(i32, i32)> {
        (0..=12)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 12.0;
                ((s as f64 * a.cos()).round() as i32, (s as f64 * a.sin()).round() as i32)
            })
            .collect()
    };
    let square = vec![(-s, -s), (s, -s), (s, s), (-s, s), (-s, -s)];
    match marker {
        Marker::None => (Vec::new(), false),
        Marker::Circle => (circle(), false),
        Marker::FilledCircle => (circle(), true),
        Marker::Square => (square, false),
        Marker::FilledSquare => (square, true),
        Marker::Triangle => (vec![(0, -s - 1), (s, s), (-s, s), (0, -s - 1)], false),
        Marker::Cross => (vec![(-s, -s), (s, s), (0, 0), (s, -s), (-s, s)], false),
    }
}

/// Invisible (SVG writes nothing for a fully transparent stroke or fill).
const INVISIBLE: RGBAColor = RGBAColor(0, 0, 0, 0.0);

/// The outline stroke and the fill of `marker` in `colour` (invisible where it has none).
fn marker_styles(marker: Marker, colour: RGBColor) -> (ShapeStyle, ShapeStyle) {
    let (outline, filled) = marker_shape(marker);
    let stroke = if outline.is_empty() { INVISIBLE.stroke_width(0) } else { colour.stroke_width(2) };
    (stroke, if filled { colour.filled() } else { INVISIBLE.filled() })
}

/// A marker symbol at a point: its outline and its fill, in pixels around the point.
type MarkerElement<C, DB> = plotters::element::ComposedElement<C, DB, PathElement<(i32, i32)>, Polygon<(i32, i32)>>;

/// The symbol of `marker` at `at` (any coordinate: 2-D or 3-D data).
fn marker_element<DB: DrawingBackend, C>(at: C, marker: Marker, colour: RGBColor) -> MarkerElement<C, DB> {
    let (outline, _) = marker_shape(marker);
    let (stroke, fill) = marker_styles(marker, colour);
    EmptyElement::at(at) + PathElement::new(outline.clone(), stroke) + Polygon::new(outline, fill)
}

/// The stroke of `dash` as (dash, gap) lengths in px, `None` for solid.
fn dash_pattern(dash: Dash) -> Option<(u32, u32)> {
    match dash {
        Dash::Solid => None,
        Dash::Dashed => Some((8, 5)),
        Dash::Dotted => Some((2, 4)),
    }
}

/// Length of a legend sample, px.
const LEGEND_SAMPLE: i32 = 24;

/// A legend sample of a line at pixel `at`: the stroke (broken as `dash`: at most four
/// pieces in 24 px) and, in its middle, the marker.
fn legend_sample<'b, DB: DrawingBackend + 'b>(
    at: (i32, i32),
    colour: RGBColor,
    dash: Dash,
    marker: Marker,
    width: u32,
) -> impl IntoDynElement<'b, DB, (i32, i32)> {
    let (on, step) =
        dash_pattern(dash).map_or((LEGEND_SAMPLE, LEGEND_SAMPLE), |(on, off)| (on as i32, (on + off) as i32));
    let piece = |k: i32| {
        let a = k * step;
        let style = if a < LEGEND_SAMPLE && width > 0 { colour.stroke_width(width) } else { INVISIBLE.stroke_width(0) };
        PathElement::new(vec![(a, 0), ((a + on).min(LEGEND_SAMPLE), 0)], style)
    };
    let (outline, _) = marker_shape(marker);
    let outline: Vec<(i32, i32)> = outline.iter().map(|&(x, y)| (x + LEGEND_SAMPLE / 2, y)).collect();
    let (stroke, fill) = marker_styles(marker, colour);
    EmptyElement::at(at)
        + piece(0)
        + piece(1)
        + piece(2)
        + piece(3)
        + PathElement::new(outline.clone(), stroke)
        + Polygon::new(outline, fill)
}

/// Draw one 2-D chart of `lines` and `marks` into `area`; marks get legend entries only
/// when `mark_legend`.
fn draw_panel<'s>(
    path: &Path,
    area: &DrawingArea<SVGBackend<'s>, Shift>,
    chart: &Chart,
    mark_legend: bool,
) -> Result<(), PlotError> {
    let mut runs = finite_runs(path, &chart.lines, chart.y_scale)?;
    if chart.y_scale == YScale::Log10 {
        clamp_to_decades(&mut runs);
    }
    let (x_range, y_range) =
        ranges(&runs).ok_or_else(|| PlotError::NoData { path: path.to_path_buf(), chart: chart.title.to_string() })?;
    let mut plot = ChartBuilder::on(area)
        .caption(chart.title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.clone(), y_range.clone())
        .map_err(|e| draw_error(path, e))?;
    let (x_span, y_span) = (x_range.end - x_range.start, y_range.end - y_range.start);
    let x_format = move |v: &f64| tick_label(*v, x_span);
    let y_scale = chart.y_scale;
    let y_format = move |v: &f64| match y_scale {
        YScale::Linear => tick_label(*v, y_span),
        YScale::Log10 => log_tick_label(*v, y_span),
    };
    plot.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| draw_error(path, e))?;
    for (line, runs) in chart.lines.iter().zip(&runs) {
        let colour = line.colour.plotters();
        let style = colour.stroke_width(line.width);
        let (dash, marker, width) = (line.dash, line.marker, line.width);
        for (k, run) in runs.iter().enumerate() {
            let drawn = match dash_pattern(line.dash) {
                None => plot.draw_series(LineSeries::new(run.iter().copied(), style)),
                Some((on, off)) => plot.draw_series(DashedLineSeries::new(run.iter().copied(), on, off, style)),
            }
            .map_err(|e| draw_error(path, e))?;
            if k == 0 {
                if let Some(label) = &line.label {
                    drawn.label(label.as_str()).legend(move |at| legend_sample(at, colour, dash, marker, width));
                }
            }
            if marker != Marker::None {
                let every = (run.len() / 10).max(1);
                plot.draw_series(run.iter().step_by(every).map(|&p| marker_element(p, marker, colour)))
                    .map_err(|e| draw_error(path, e))?;
            }
        }
    }
    for mark in &chart.marks {
        if !(x_range.contains(&mark.x)) {
            continue;
        }
        let colour = mark.colour.plotters();
        let style = colour.stroke_width(2);
        let ends = [(mark.x, y_range.start), (mark.x, y_range.end)];
        let drawn = match dash_pattern(mark.dash) {
            None => plot.draw_series(LineSeries::new(ends, style)),
            Some((on, off)) => plot.draw_series(DashedLineSeries::new(ends, on, off, style)),
        }
        .map_err(|e| draw_error(path, e))?;
        if mark_legend {
            let dash = mark.dash;
            drawn.label(mark.label.as_str()).legend(move |at| legend_sample(at, colour, dash, Marker::None, 2));
        }
    }
    plot.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|e| draw_error(path, e))?;
    Ok(())
}

/// One chart of styled lines and vertical marks written to `path` as SVG (e.g. the
/// position error of several flights with the fault instant and each declaration).
///
/// NaN samples are skipped; see the module docs for empty input.
pub fn chart(path: &Path, chart: &Chart) -> Result<(), PlotError> {
    // Validate before creating the file, so a bad call leaves nothing behind.
    let runs = finite_runs(path, &chart.lines, chart.y_scale)?;
    if ranges(&runs).is_none() {
        return Err(PlotError::NoData { path: path.to_path_buf(), chart: chart.title.to_string() });
    }
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    draw_panel(path, &root, chart, true)?;
    root.present().map_err(|e| draw_error(path, e))
}

/// `series` as solid lines in the palette's colours, in order.
fn palette_lines<'a>(series: &[Series<'a>]) -> Vec<Line<'a>> {
    series.iter().enumerate().map(|(i, s)| Line::solid(s.label, s.x, s.y, PALETTE[i % PALETTE.len()])).collect()
}

/// One chart of several series `y(x)` written to `path` as SVG, one palette colour
/// each, e.g. the rotor speeds (Figure 11).
///
/// NaN samples are skipped; see the module docs for empty input.
pub fn line_chart(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<(), PlotError> {
    let lines = palette_lines(series);
    self::chart(path, &Chart { title, x_label, y_label, y_scale: YScale::Linear, lines, marks: Vec::new() })
}

/// A factor leaves 1 when it differs from 1 by more than this anywhere (the simulator's
/// healthy factors and the loop's estimates of undeclared rotors are exactly 1).
pub const LEAVES_ONE: f64 = 1e-6;

fn leaves_one(values: &[f64]) -> bool {
    values.iter().any(|v| v.is_finite() && (v - 1.0).abs() > LEAVES_ONE)
}

/// The lines of [`fault_factor_chart`]: for every rotor (0-based `i`, named `i + 1`)
/// whose true factor `truth[i]` or estimate `estimates[i]` leaves 1 ([`LEAVES_ONE`]),
/// the truth dashed and the estimate solid, both in that rotor's [`rotor_style`] (the
/// `k`-th such rotor gets style `k`), labelled "rotor i true" and "rotor i estimate";
/// every other rotor's lines thin and [`HEALTHY_GREY`], drawn first, with one legend
/// entry "healthy rotors" on the first of them. Series without a finite sample (no
/// estimate without a loop) are left out. `estimates` may be shorter than `truth`.
pub fn fault_factor_lines<'a>(t: &'a [f64], truth: &'a [Vec<f64>], estimates: &'a [Vec<f64>]) -> Vec<Line<'a>> {
    let finite = |v: &[f64]| v.iter().any(|x| x.is_finite());
    let mut grey = Vec::new();
    let mut coloured = Vec::new();
    let mut styles_used = 0;
    for (i, true_factor) in truth.iter().enumerate() {
        let estimate = estimates.get(i).filter(|e| finite(e));
        let faulty = leaves_one(true_factor) || estimate.is_some_and(|e| leaves_one(e));
        let mut pair = vec![(true_factor.as_slice(), Dash::Dashed, "true")];
        pair.extend(estimate.map(|e| (e.as_slice(), Dash::Solid, "estimate")));
        pair.retain(|(y, _, _)| finite(y));
        if faulty {
            let (colour, marker) = rotor_style(styles_used);
            styles_used += 1;
            coloured.extend(pair.into_iter().map(|(y, dash, what)| Line {
                label: Some(format!("rotor {} {what}", i + 1)),
                x: t,
                y,
                colour,
                dash,
                marker,
                width: 2,
            }));
        } else {
            grey.extend(pair.into_iter().map(|(y, _, _)| Line {
                label: None,
                x: t,
                y,
                colour: HEALTHY_GREY,
                dash: Dash::Solid,
                marker: Marker::None,
                width: 1,
            }));
        }
    }
    if let Some(first) = grey.first_mut() {
        first.label = Some("healthy rotors".to_string());
    }
    grey.extend(coloured);
    grey
}

/// The fault factors of every rotor against time (Figures 6 and 10): truth dashed,
/// estimate solid, one colour per rotor whose factor leaves 1, the other rotors one
/// grey legend entry ([`fault_factor_lines`]), `marks` (the fault, the declarations)
/// as vertical lines. Works for any number of rotors; [`DISTINCT_STYLES`] of them can be
/// coloured apart.
pub fn fault_factor_chart(
    path: &Path,
    title: &str,
    t: &[f64],
    truth: &[Vec<f64>],
    estimates: &[Vec<f64>],
    marks: &[Mark],
) -> Result<(), PlotError> {
    let lines = fault_factor_lines(t, truth, estimates);
    let chart = Chart {
        title,
        x_label: "t (s)",
        y_label: "fault factor α",
        y_scale: YScale::Linear,
        lines,
        marks: marks.to_vec(),
    };
    self::chart(path, &chart)
}

/// Panels stacked top to bottom sharing `x_label`, under an overall `title`: e.g. x, y
/// and z against time with the reference (Figure 5), or one panel per rotor.
///
/// Every panel must have a finite sample ([`PlotError::NoData`] names the panel);
/// no panels at all is [`PlotError::NoData`] too.
pub fn stacked_line_charts(path: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<(), PlotError> {
    stacked_line_charts_marked(path, title, x_label, panels, &[])
}

/// [`stacked_line_charts`] with vertical `marks` (the fault, the declarations) in every
/// panel, named in the first panel's legend.
pub fn stacked_line_charts_marked(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel],
    marks: &[Mark],
) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::NoData { path: path.to_path_buf(), chart: title.to_string() });
    }
    let charts: Vec<Chart> = panels
        .iter()
        .map(|p| Chart {
            title: p.title,
            x_label,
            y_label: p.y_label,
            y_scale: YScale::Linear,
            lines: palette_lines(p.series),
            marks: marks.to_vec(),
        })
        .collect();
    for c in &charts {
        let runs = finite_runs(path, &c.lines, c.y_scale)?;
        if ranges(&runs).is_none() {
            return Err(PlotError::NoData { path: path.to_path_buf(), chart: c.title.to_string() });
        }
    }
    let height = 50 + PANEL_HEIGHT * panels.len() as u32;
    let root = SVGBackend::new(path, (SIZE.0, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let body = root.titled(title, ("sans-serif", 24)).map_err(|e| draw_error(path, e))?;
    let areas = body.split_evenly((panels.len(), 1));
    for (k, (area, c)) in areas.iter().zip(&charts).enumerate() {
        draw_panel(path, area, c, k == 0)?;
    }
    root.present().map_err(|e| draw_error(path, e))
}
/// A 3-D path (`actual`, solid) against its reference (dashed), written to `path` as SVG
/// (Figures 3, 4, 8 and 9): [`path_3d_marked`] without marks.
pub fn path_3d(
    path: &Path,
    title: &str,
    actual: &[[f64; 3]],
    reference: &[[f64; 3]],
    z_axis: ZAxis,
) -> Result<(), PlotError> {
    path_3d_marked(path, title, actual, reference, z_axis, &[])
}

/// A 3-D path (`actual`, solid) against its reference (dashed), with `marks` (e.g. where
/// the vehicle was at the fault and at each declaration) drawn as symbols named in the
/// legend, written to `path` as SVG (Figures 3, 4, 8 and 9). With [`ZAxis::Down`] the
/// points (and marks) are in the world frame of eq. (1) and the vertical axis shows
/// height `−z`. Either slice may be empty (not drawn) but not both; non-finite points
/// and marks are skipped.
///
/// x and y share one scale (a circle looks round); the vertical axis spans at least a
/// quarter of the horizontal span. The box is drawn as seen from above and from the
/// side of `+x, +y` in the world frame itself (north-east-down with height up: from
/// above, `+y` is clockwise of `+x`), so the picture is not mirrored. A plot of
/// `(x, y, height)` in a right-handed plotting box (as MATLAB's `plot3` would draw the
/// paper's figures) is the mirror image of this one.
pub fn path_3d_marked(
    path: &Path,
    title: &str,
    actual: &[[f64; 3]],
    reference: &[[f64; 3]],
    z_axis: ZAxis,
    marks: &[PointMark],
) -> Result<(), PlotError> {
    let height = |p: &[f64; 3]| match z_axis {
        ZAxis::Down => -p[2],
        ZAxis::Up => p[2],
    };
    // plotters' 3-D charts draw their second coordinate vertically: (x, height, y).
    let plotted = |p: &[f64; 3]| (p[0], height(p), p[1]);
    let to_plot = |pts: &[[f64; 3]]| -> Vec<Vec<(f64, f64, f64)>> {
        let mut runs = Vec::new();
        let mut run = Vec::new();
        for p in pts {
            if p.iter().all(|v| v.is_finite()) {
                run.push(plotted(p));
            } else if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
        }
        if !run.is_empty() {
            runs.push(run);
        }
        runs
    };
    let actual_runs = to_plot(actual);
    let reference_runs = to_plot(reference);
    let all = || actual_runs.iter().chain(&reference_runs).flatten();
    let no_data = || PlotError::NoData { path: path.to_path_buf(), chart: title.to_string() };
    let x_range = padded_range(all().map(|p| p.0)).ok_or_else(no_data)?;
    let h_range = padded_range(all().map(|p| p.1)).ok_or_else(no_data)?;
    let y_range = padded_range(all().map(|p| p.2)).ok_or_else(no_data)?;
    // Equal scales on the ground plane (a circle looks round); the vertical axis spans
    // at least a quarter of the horizontal one, so small height errors are not blown up.
    let horizontal = (x_range.end - x_range.start).max(y_range.end - y_range.start);
    let x_range = widen_to(x_range, horizontal);
    let y_range = widen_to(y_range, horizontal);
    let h_range = widen_to(h_range, 0.25 * horizontal);
    let vertical_span = h_range.end - h_range.start;
    let (x_lo, x_mid, x_hi) = (x_range.start, 0.5 * (x_range.start + x_range.end), x_range.end);
    let (y_mid, y_hi) = (0.5 * (y_range.start + y_range.end), y_range.end);
    let (h_lo, h_hi) = (h_range.start, h_range.end);

    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(20)
        .build_cartesian_3d(x_range, h_range, y_range)
        .map_err(|e| draw_error(path, e))?;
    chart.with_projection(|mut p| {
        p.yaw = 0.7;
        p.pitch = 0.35;
        p.scale = 0.8;
        p.into_matrix()
    });
    let horizontal_format = move |v: &f64| tick_label(*v, horizontal);
    let vertical_format = move |v: &f64| tick_label(*v, vertical_span);
    chart
        .configure_axes()
        .light_grid_style(RGBColor(230, 230, 230))
        .label_style(("sans-serif", 13))
        .x_formatter(&horizontal_format)
        .y_formatter(&vertical_format)
        .z_formatter(&horizontal_format)
        .max_light_lines(3)
        .draw()
        .map_err(|e| draw_error(path, e))?;
    let axis_font = ("sans-serif", 16).into_font().color(&BLACK);
    let vertical = match z_axis {
        ZAxis::Down => "height −z (m)",
        ZAxis::Up => "z (m)",
    };
    chart
        .draw_series([
            // With the projection above, x ticks run along the edge y = y_hi, y ticks
            // along x = x_hi and height ticks up the edge (x_lo, y_hi): name each axis
            // beside the middle of its edge, outside the box.
            Text::new("x (m)", (x_mid, h_lo, y_hi + 0.2 * horizontal), axis_font.clone()),
            Text::new("y (m)", (x_hi + 0.16 * horizontal, h_lo, y_mid), axis_font.clone()),
            Text::new(vertical, (x_lo, h_hi + 0.06 * vertical_span, y_hi), axis_font),
        ])
        .map_err(|e| draw_error(path, e))?;
    let reference_colour = Rgb(214, 39, 40).plotters();
    let actual_colour = Rgb(31, 119, 180).plotters();
    for (k, run) in reference_runs.iter().enumerate() {
        let drawn = chart
            .draw_series(DashedLineSeries::new(run.iter().copied(), 8, 5, reference_colour.stroke_width(2)))
            .map_err(|e| draw_error(path, e))?;
        if k == 0 {
            drawn
                .label("reference")
                .legend(move |at| legend_sample(at, reference_colour, Dash::Dashed, Marker::None, 2));
        }
    }
    for (k, run) in actual_runs.iter().enumerate() {
        let drawn = chart
            .draw_series(LineSeries::new(run.iter().copied(), actual_colour.stroke_width(2)))
            .map_err(|e| draw_error(path, e))?;
        if k == 0 {
            drawn.label("actual").legend(move |at| legend_sample(at, actual_colour, Dash::Solid, Marker::None, 2));
        }
    }
    for mark in marks.iter().filter(|m| m.point.iter().all(|v| v.is_finite())) {
        let colour = mark.colour.plotters();
        let marker = if mark.marker == Marker::None { Marker::FilledCircle } else { mark.marker };
        // A larger symbol than along a line, on a white disc so it stands off the path.
        let at = plotted(&mark.point);
        chart
            .draw_series([EmptyElement::at(at) + Circle::new((0, 0), 9, WHITE.filled())])
            .map_err(|e| draw_error(path, e))?;
        chart
            .draw_series([marker_element(at, marker, colour)])
            .map_err(|e| draw_error(path, e))?
            .label(mark.label.as_str())
            .legend(move |at| legend_sample(at, colour, Dash::Solid, marker, 0));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|e| draw_error(path, e))?;
    root.present().map_err(|e| draw_error(path, e))
}
