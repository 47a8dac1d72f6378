//! SVG plots of simulation results (plotters, SVG backend only; no system fonts):
//! enough to draw the paper's Figures 3–11.
//!
//! | function | draws | paper |
//! |---|---|---|
//! | [`line_chart`] | several `y(x)` series in one chart | Figures 6, 10 (fault factors), 11 (rotor speeds) |
//! | [`stacked_line_charts`] | panels above each other sharing the x axis | Figure 5 (x, y, z vs time) |
//! | [`path_3d`] | a 3-D path against its reference, z drawn as height | Figures 3, 4, 8, 9 |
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

/// The colours of successive series (the "tab10" palette), repeated after ten.
const PALETTE: [RGBColor; 10] = [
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
];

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

/// Check lengths; return the finite runs of every series (a run breaks at NaN/∞).
/// The unbroken stretches of finite samples of one series.
type Runs = Vec<Vec<(f64, f64)>>;

fn finite_runs(path: &Path, series: &[Series]) -> Result<Vec<Runs>, PlotError> {
    let mut out = Vec::with_capacity(series.len());
    for s in series {
        if s.x.len() != s.y.len() {
            return Err(PlotError::LengthMismatch {
                path: path.to_path_buf(),
                label: s.label.to_string(),
                x: s.x.len(),
                y: s.y.len(),
            });
        }
        let mut runs = Vec::new();
        let mut run = Vec::new();
        for (&x, &y) in s.x.iter().zip(s.y) {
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

fn ranges(runs: &[Runs]) -> Option<(Range<f64>, Range<f64>)> {
    let points = || runs.iter().flatten().flatten();
    Some((padded_range(points().map(|p| p.0))?, padded_range(points().map(|p| p.1))?))
}

/// Draw one 2-D chart of `series` into `area`.
fn draw_panel(
    path: &Path,
    area: &DrawingArea<SVGBackend, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    let runs = finite_runs(path, series)?;
    let (x_range, y_range) =
        ranges(&runs).ok_or_else(|| PlotError::NoData { path: path.to_path_buf(), chart: title.to_string() })?;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.clone(), y_range.clone())
        .map_err(|e| draw_error(path, e))?;
    let (x_span, y_span) = (x_range.end - x_range.start, y_range.end - y_range.start);
    let x_format = move |v: &f64| tick_label(*v, x_span);
    let y_format = move |v: &f64| tick_label(*v, y_span);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| draw_error(path, e))?;
    for (i, (s, runs)) in series.iter().zip(&runs).enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let style = color.stroke_width(2);
        for (k, run) in runs.iter().enumerate() {
            let drawn =
                chart.draw_series(LineSeries::new(run.iter().copied(), style)).map_err(|e| draw_error(path, e))?;
            if k == 0 {
                drawn
                    .label(s.label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|e| draw_error(path, e))?;
    Ok(())
}

/// One chart of several series `y(x)` written to `path` as SVG, e.g. the fault factors
/// of every rotor against time (Figures 6 and 10) or the rotor speeds (Figure 11).
///
/// NaN samples are skipped; see the module docs for empty input.
pub fn line_chart(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<(), PlotError> {
    // Validate before creating the file, so a bad call leaves nothing behind.
    let runs = finite_runs(path, series)?;
    if ranges(&runs).is_none() {
        return Err(PlotError::NoData { path: path.to_path_buf(), chart: title.to_string() });
    }
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    draw_panel(path, &root, title, x_label, y_label, series)?;
    root.present().map_err(|e| draw_error(path, e))
}

/// Panels stacked top to bottom sharing `x_label`, under an overall `title`: e.g. x, y
/// and z against time with the reference (Figure 5), or one panel per rotor.
///
/// Every panel must have a finite sample ([`PlotError::NoData`] names the panel);
/// no panels at all is [`PlotError::NoData`] too.
pub fn stacked_line_charts(path: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::NoData { path: path.to_path_buf(), chart: title.to_string() });
    }
    for panel in panels {
        let runs = finite_runs(path, panel.series)?;
        if ranges(&runs).is_none() {
            return Err(PlotError::NoData { path: path.to_path_buf(), chart: panel.title.to_string() });
        }
    }
    let height = 50 + PANEL_HEIGHT * panels.len() as u32;
    let root = SVGBackend::new(path, (SIZE.0, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
    let body = root.titled(title, ("sans-serif", 24)).map_err(|e| draw_error(path, e))?;
    let areas = body.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(path, area, panel.title, x_label, panel.y_label, panel.series)?;
    }
    root.present().map_err(|e| draw_error(path, e))
}

/// A 3-D path (`actual`, solid) against its reference (dashed), written to `path` as SVG
/// (Figures 3, 4, 8 and 9). With [`ZAxis::Down`] the points are in the world frame of
/// eq. (1) and the vertical axis shows height `−z`. Either slice may be empty (not
/// drawn) but not both; non-finite points are skipped.
///
/// x and y share one scale (a circle looks round); the vertical axis spans at least a
/// quarter of the horizontal span. The box is drawn as seen from above and from the
/// side of `+x, +y` in the world frame itself (north-east-down with height up: from
/// above, `+y` is clockwise of `+x`), so the picture is not mirrored. A plot of
/// `(x, y, height)` in a right-handed plotting box (as MATLAB's `plot3` would draw the
/// paper's figures) is the mirror image of this one.
pub fn path_3d(
    path: &Path,
    title: &str,
    actual: &[[f64; 3]],
    reference: &[[f64; 3]],
    z_axis: ZAxis,
) -> Result<(), PlotError> {
    let height = |p: &[f64; 3]| match z_axis {
        ZAxis::Down => -p[2],
        ZAxis::Up => p[2],
    };
    // plotters' 3-D charts draw their second coordinate vertically: (x, height, y).
    let to_plot = |pts: &[[f64; 3]]| -> Vec<Vec<(f64, f64, f64)>> {
        let mut runs = Vec::new();
        let mut run = Vec::new();
        for p in pts {
            if p.iter().all(|v| v.is_finite()) {
                run.push((p[0], height(p), p[1]));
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
    let reference_color = RGBColor(214, 39, 40);
    let actual_color = RGBColor(31, 119, 180);
    for (k, run) in reference_runs.iter().enumerate() {
        let drawn = chart
            .draw_series(DashedLineSeries::new(run.iter().copied(), 8, 5, reference_color.stroke_width(2)))
            .map_err(|e| draw_error(path, e))?;
        if k == 0 {
            drawn
                .label("reference")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], reference_color.stroke_width(2)));
        }
    }
    for (k, run) in actual_runs.iter().enumerate() {
        let drawn = chart
            .draw_series(LineSeries::new(run.iter().copied(), actual_color.stroke_width(2)))
            .map_err(|e| draw_error(path, e))?;
        if k == 0 {
            drawn
                .label("actual")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], actual_color.stroke_width(2)));
        }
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
