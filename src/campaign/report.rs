//! A campaign's report from its statistics: `summary.json` (every number of
//! [`CampaignStats`]), `report.md` (tables for people, the figures by relative link) and
//! per FTC group the SVG figures `accuracy_G.svg` (isolation accuracy per rotor × α, a
//! heat map), `latency_G.svg` and `alpha_error_G.svg` (histograms), `G` the group's
//! number in the report. Every file is written under a temporary name and renamed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::files::{write_atomically, FilesError};
use super::run::RunRow;
use super::stats::{self, CampaignStats, Distribution, GroupStats, Rate};
use crate::simulation::output::plots::{log_tick_label, PALETTE};

fn plot_error(path: &Path, e: impl std::fmt::Display) -> FilesError {
    FilesError::Io { path: path.display().to_string(), message: format!("cannot draw: {e}") }
}

/// Render an SVG in memory with `draw`, then write it atomically.
fn svg(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), FilesError> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
        draw(&root).map_err(|e| plot_error(path, e))?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    write_atomically(path, text.as_bytes())
}

/// Colour of an accuracy `rate` in `[0, 1]`: red (0) through yellow to green (1).
fn rate_colour(rate: f64) -> RGBColor {
    let r = rate.clamp(0.0, 1.0);
    let (lo, mid, hi) = ((215.0, 48.0, 39.0), (254.0, 224.0, 139.0), (26.0, 152.0, 80.0));
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        RGBColor((a.0 + t * (b.0 - a.0)) as u8, (a.1 + t * (b.1 - a.1)) as u8, (a.2 + t * (b.2 - a.2)) as u8)
    };
    if r < 0.5 {
        mix(lo, mid, 2.0 * r)
    } else {
        mix(mid, hi, 2.0 * r - 1.0)
    }
}

/// The cell of lowest accuracy (the first of equals, in the group's rotor-major order);
/// cells without runs are passed over.
fn worst_cell(g: &GroupStats) -> Option<&stats::AccuracyCell> {
    g.accuracy.iter().filter(|c| c.correct.rate.is_some()).fold(None, |worst, c| match worst {
        Some(w) if w.correct.rate <= c.correct.rate => Some(w),
        _ => Some(c),
    })
}

/// The heat map's title: the group and its worst cell's figure.
fn heat_map_title(g: &GroupStats) -> String {
    match worst_cell(g) {
        Some(c) => format!(
            "{}: isolation accuracy (worst: rotor {}, α = {}: {}/{} = {:.0} %)",
            g.scenario,
            c.rotor + 1,
            c.alpha,
            c.correct.count,
            c.correct.runs,
            100.0 * c.correct.rate.unwrap_or(0.0)
        ),
        None => format!("{}: isolation accuracy per rotor and fault factor", g.scenario),
    }
}

/// Width of the colour scale beside the heat map (bar, ticks, labels), px.
const SCALE_WIDTH: u32 = 110;

/// The heat map's size in px for `na` fault factors and `nr` rotors: 160 px and 110 px a
/// factor wide, or wider for the title (about 9 px a character at 16 px, and 40 px),
/// plus the colour scale's [`SCALE_WIDTH`]; 150 px and 60 px a rotor high.
fn heat_map_size(na: usize, nr: usize, title: &str) -> (u32, u32) {
    let cells = 160 + 110 * na as u32;
    let width = cells.max(9 * title.chars().count() as u32 + 40) + SCALE_WIDTH;
    (width, 150 + 60 * nr as u32)
}

/// The heat map of isolation accuracy: one cell per rotor × α, coloured by the share of
/// correct isolations and labelled `correct/runs`, a colour scale (0–100 %) beside it,
/// the worst cell's figure in the title.
pub fn accuracy_heat_map(path: &Path, g: &GroupStats) -> Result<(), FilesError> {
    let mut rotors: Vec<usize> = g.accuracy.iter().map(|c| c.rotor).collect();
    rotors.dedup();
    let mut alphas: Vec<f64> = g.accuracy.iter().map(|c| c.alpha).collect();
    alphas.sort_by(f64::total_cmp);
    alphas.dedup();
    let (na, nr) = (alphas.len().max(1), rotors.len().max(1));
    let title = heat_map_title(g);
    let (width, height) = heat_map_size(na, nr, &title);
    svg(path, (width, height), |root| {
        let (cells, scale) = root.split_horizontally(width - SCALE_WIDTH);
        let mut chart = ChartBuilder::on(&cells)
            .caption(&title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..na as f64, 0.0..nr as f64)
            .map_err(|e| e.to_string())?;
        let alpha_label = |v: &f64| {
            let i = v.floor() as usize;
            if (v - i as f64 - 0.5).abs() < 1e-9 && i < alphas.len() {
                format!("α = {}", alphas[i])
            } else {
                String::new()
            }
        };
        let rotor_label = |v: &f64| {
            let i = v.floor() as usize;
            if (v - i as f64 - 0.5).abs() < 1e-9 && i < rotors.len() {
                format!("rotor {}", rotors[i] + 1)
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(2 * na + 1)
            .y_labels(2 * nr + 1)
            .x_label_formatter(&alpha_label)
            .y_label_formatter(&rotor_label)
            .x_desc("fault factor α (1 = healthy)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
        for c in &g.accuracy {
            let (Some(i), Some(j)) =
                (alphas.iter().position(|&a| a == c.alpha), rotors.iter().position(|&r| r == c.rotor))
            else {
                continue;
            };
            let rate = c.correct.rate.unwrap_or(0.0);
            let (x, y) = (i as f64, j as f64);
            chart
                .draw_series([Rectangle::new([(x + 0.03, y + 0.05), (x + 0.97, y + 0.95)], rate_colour(rate).filled())])
                .map_err(|e| e.to_string())?;
            let label = format!("{}/{}", c.correct.count, c.correct.runs);
            chart
                .draw_series([Text::new(label, (x + 0.38, y + 0.6), ("sans-serif", 15).into_font().color(&BLACK))])
                .map_err(|e| e.to_string())?;
        }
        colour_scale(&scale)
    })
}

/// The colour scale of [`rate_colour`]: a vertical bar from 0 % (bottom) to 100 % (top)
/// in 50 steps, ticked every 25 %.
fn colour_scale(area: &DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<(), String> {
    let mut bar = ChartBuilder::on(area)
        .margin_top(50)
        .margin_bottom(57)
        .margin_right(45)
        .y_label_area_size(0)
        .right_y_label_area_size(40)
        .build_cartesian_2d(0.0..1.0, 0.0..100.0)
        .map_err(|e| e.to_string())?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(5)
        .y_label_formatter(&|v: &f64| format!("{v:.0} %"))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 50;
    bar.draw_series((0..steps).map(|k| {
        let (lo, hi) = (100.0 * k as f64 / steps as f64, 100.0 * (k + 1) as f64 / steps as f64);
        Rectangle::new([(0.0, lo), (1.0, hi)], rate_colour(0.5 * (lo + hi) / 100.0).filled())
    }))
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// The common bins of [`histograms`]: on a `log10` axis when `log`, from `lo` to `hi` in
/// bins of `width` (in the axis' units), the count of each set in each bin, and the
/// axis' top (1.1 times the largest count, at least 1.1).
#[derive(Debug, Clone, PartialEq)]
struct Bins {
    log: bool,
    lo: f64,
    hi: f64,
    width: f64,
    counts: Vec<Vec<usize>>,
    top: f64,
}

/// Bin the finite values of `sets` in `bins` equal bins (at least one) spanning them:
/// equal in `log10` when every value is positive and they span more than a factor of 20;
/// half a unit either side of a single value; `0..1` without any. The largest value
/// falls in the last bin.
fn bin(sets: &[(String, Vec<f64>)], bins: usize) -> Bins {
    let all = || sets.iter().flat_map(|(_, v)| v.iter().copied()).filter(|x| x.is_finite());
    let (lo, hi) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let log = lo > 0.0 && hi > 20.0 * lo;
    let map = |x: f64| if log { x.log10() } else { x };
    let (lo, hi) = if !lo.is_finite() {
        (0.0, 1.0)
    } else if map(hi) > map(lo) {
        (map(lo), map(hi))
    } else {
        (map(lo) - 0.5, map(hi) + 0.5)
    };
    let bins = bins.max(1);
    let width = (hi - lo) / bins as f64;
    let counts: Vec<Vec<usize>> = sets
        .iter()
        .map(|(_, v)| {
            let mut counts = vec![0usize; bins];
            for x in v.iter().copied().filter(|x| x.is_finite()) {
                counts[(((map(x) - lo) / width) as usize).min(bins - 1)] += 1;
            }
            counts
        })
        .collect();
    let top = counts.iter().flatten().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    Bins { log, lo, hi, width, counts, top }
}

/// A histogram of `values` (finite ones) in `bins` equal bins.
pub fn histogram(path: &Path, title: &str, x_label: &str, values: &[f64], bins: usize) -> Result<(), FilesError> {
    histograms(path, title, x_label, &[(String::new(), values.to_vec())], bins)
}

/// Histograms of several labelled sets of values (finite ones) on common bins, the sets'
/// bars side by side in each bin in the palette's colours, with a legend when there is
/// more than one set. When every value is positive and they span more than a factor of
/// 20 (latencies of detectors tens of times apart), the bins are equal in `log10` and
/// the axis is logarithmic.
pub fn histograms(
    path: &Path,
    title: &str,
    x_label: &str,
    sets: &[(String, Vec<f64>)],
    bins: usize,
) -> Result<(), FilesError> {
    let Bins { log, lo, hi, width, counts, top } = bin(sets, bins);
    let x_label = if log { format!("{x_label}, log scale") } else { x_label.to_string() };
    svg(path, (800, 450), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(|e| e.to_string())?;
        let x_format = |v: &f64| if log { log_tick_label(*v, hi - lo) } else { format!("{v:.3}") };
        chart
            .configure_mesh()
            .x_desc(&x_label)
            .y_desc("runs")
            .x_label_formatter(&x_format)
            .y_label_formatter(&|v: &f64| format!("{v:.0}"))
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        let share = width / sets.len().max(1) as f64;
        for (s, ((label, _), counts)) in sets.iter().zip(&counts).enumerate() {
            let colour: RGBColor = PALETTE[s % PALETTE.len()].into();
            let bars = counts.iter().enumerate().map(|(k, &c)| {
                let x0 = lo + k as f64 * width + s as f64 * share;
                Rectangle::new([(x0, 0.0), (x0 + share, c as f64)], colour.filled())
            });
            let drawn = chart.draw_series(bars).map_err(|e| e.to_string())?;
            if sets.len() > 1 {
                drawn
                    .label(label.as_str())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], colour.filled()));
            }
        }
        if sets.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

/// The `ftc.detector=NAME` entry of a settings label (`key=value;…`), if any.
fn detector_setting(settings: &str) -> Option<&str> {
    settings
        .split(';')
        .find_map(|kv| kv.split_once('=').filter(|(k, _)| k.trim() == "ftc.detector").map(|(_, v)| v.trim()))
}

/// A settings label without its `ftc.detector` entry: the groups that differ only in
/// the decision share it.
fn without_detector(settings: &str) -> String {
    settings
        .split(';')
        .filter(|kv| !kv.is_empty() && kv.split_once('=').is_none_or(|(k, _)| k.trim() != "ftc.detector"))
        .collect::<Vec<_>>()
        .join(";")
}

/// The decision a group flew: its `ftc.detector` setting, else the built-in scenario's
/// (`DetectorKind::name`), else "the scenario's own" (a scenario file).
fn decision_name(g: &GroupStats) -> String {
    if let Some(name) = detector_setting(&g.settings) {
        return name.to_string();
    }
    match crate::simulation::scenario::Scenario::load(&g.scenario) {
        Ok(s) => format!("{} (the scenario's)", s.ftc.detector.name()),
        Err(_) => "the scenario's own".to_string(),
    }
}

fn rate(r: &Rate) -> String {
    match r.rate {
        Some(x) => format!("{:.1} % ({}/{})", 100.0 * x, r.count, r.runs),
        None => "—".into(),
    }
}

fn dist(d: &Option<Distribution>, unit: &str, digits: usize) -> String {
    match d {
        Some(d) => format!(
            "median {:.digits$}{unit}, 95th percentile {:.digits$}{unit}, max {:.digits$}{unit} (n = {})",
            d.median, d.p95, d.max, d.count
        ),
        None => "— (none)".into(),
    }
}

fn loss(x: Option<f64>) -> String {
    x.map_or("—".into(), |l| format!("{:.0} % (α = {})", 100.0 * l, round(1.0 - l)))
}

fn round(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// The markdown report of `stats` (figures named by `figures`, one entry per group).
pub fn markdown(stats: &CampaignStats, figures: &[Vec<String>], sources: &[String]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Fault campaign report\n");
    let _ = writeln!(md, "{} runs from {}.\n", stats.runs, sources.join(", "));
    for (k, g) in stats.groups.iter().enumerate() {
        let settings = if g.settings.is_empty() { "scenario as is".to_string() } else { format!("`{}`", g.settings) };
        let _ = writeln!(
            md,
            "## Group {}: {}, {}, FTC {}\n",
            k + 1,
            g.scenario,
            settings,
            if g.ftc { "on" } else { "off" }
        );
        let fa = &g.false_alarms;
        let _ = writeln!(md, "| | |\n|---|---|");
        let _ =
            writeln!(md, "| runs (faulty + fault-free) | {} ({} + {}) |", g.runs, g.faulty_runs, fa.fault_free_runs);
        let _ = writeln!(
            md,
            "| correct isolation (first declaration names the faulty rotor, none before the onset) | {} |",
            rate(&g.detection)
        );
        let _ = writeln!(md, "| detection latency | {} |", dist(&g.latency_s, " s", 3));
        let _ = writeln!(md, "| α̂ − α (installed factor, correct isolations) | {} |", dist(&g.alpha_error, "", 4));
        let _ = writeln!(md, "| \\|α̂ − α\\| | {} |", dist(&g.alpha_abs_error, "", 4));
        let _ =
            writeln!(md, "| \\|α̂ − α\\|, runs that did not diverge | {} |", dist(&g.alpha_abs_error_survived, "", 4));
        let _ = writeln!(
            md,
            "| false alarms in fault-free flight | {} declarations in {} runs, {:.3} flight hours ({:.3} h with the loop able to declare): {} per flight hour, 95 % upper bound {} per hour |",
            fa.declarations,
            fa.fault_free_runs,
            fa.fault_free_flight_h,
            fa.monitored_h,
            fa.per_flight_hour.map_or("—".into(), |x| format!("{x:.3}")),
            fa.upper_95_per_flight_hour.map_or("—".into(), |x| format!("{x:.2}")),
        );
        let _ = writeln!(
            md,
            "| faulty runs with a declaration before the onset | {} |",
            fa.faulty_runs_with_early_declaration
        );
        let _ = writeln!(
            md,
            "| wrong-rotor declarations | {} (in {} runs) |",
            g.wrong_declarations, g.runs_with_wrong_declarations
        );
        let _ = writeln!(md, "| survival (no divergence) among faulty runs | {} |", rate(&g.survival));
        let _ = writeln!(
            md,
            "| smallest loss detected in every run / in some run | {} / {} |",
            loss(g.smallest_loss_always_detected),
            loss(g.smallest_loss_ever_detected)
        );
        let _ = writeln!(md, "| largest loss survived in every run | {} |", loss(g.largest_loss_always_survived));
        if g.failures > 0 {
            let _ = writeln!(md, "| runs stopped for another reason (see `failure` in runs.csv) | {} |", g.failures);
        }
        let _ = writeln!(md, "\n| α | correct isolation | survival |\n|---|---|---|");
        for (d, s) in g.detection_by_alpha.iter().zip(&g.survival_by_alpha) {
            let _ = writeln!(md, "| {} | {} | {} |", d.alpha, rate(&d.share), rate(&s.share));
        }
        if let Some(f) = figures.get(k) {
            let _ = writeln!(md);
            for name in f {
                let _ = writeln!(md, "![{name}]({name})\n");
            }
        }
    }
    if !stats.comparisons.is_empty() {
        let _ = writeln!(md, "## Survival with and without FTC\n");
        for c in &stats.comparisons {
            let settings = if c.settings.is_empty() { String::new() } else { format!(", `{}`", c.settings) };
            let _ = writeln!(
                md,
                "{}{}: with FTC {}, without {}.\n",
                c.scenario,
                settings,
                rate(&c.with_ftc),
                rate(&c.without_ftc)
            );
            let _ = writeln!(md, "| α | with FTC | without FTC |\n|---|---|---|");
            for (a, w, o) in &c.by_alpha {
                let _ = writeln!(md, "| {a} | {} | {} |", rate(w), rate(o));
            }
            let _ = writeln!(md);
        }
    }
    let _ = writeln!(
        md,
        "Definitions: `src/campaign/stats.rs` (percentiles nearest-rank; the false-alarm bound is the exact Poisson one, `proofs/campaign_poisson_upper_bound.md`)."
    );
    md
}

/// What the histograms of an FTC group show.
#[derive(Debug, Clone, PartialEq)]
struct FigureData {
    /// "…: detection latency", "… by decision" when there is more than one set.
    latency_title: String,
    /// The latencies of the group and of every FTC group with faulty runs that differs
    /// from it only in the decision (same scenario, settings but for `ftc.detector`), the
    /// group first, each labelled with its decision ([`decision_name`]).
    latency: Vec<(String, Vec<f64>)>,
    /// `α̂ − α` of the group's correct isolations ([`stats::correct`]).
    alpha_errors: Vec<f64>,
}

/// The data of `g`'s histograms from the `rows` of `stats`.
fn figure_data(stats: &CampaignStats, rows: &[RunRow], g: &GroupStats) -> FigureData {
    let of = |r: &&RunRow, f: &GroupStats| r.ftc == f.ftc && r.scenario == f.scenario && r.settings == f.settings;
    let family = std::iter::once(g).chain(stats.groups.iter().filter(|o| {
        !std::ptr::eq(*o, g)
            && o.ftc
            && o.scenario == g.scenario
            && without_detector(&o.settings) == without_detector(&g.settings)
            && o.faulty_runs > 0
    }));
    let latency: Vec<(String, Vec<f64>)> = family
        .map(|f| (decision_name(f), rows.iter().filter(|r| of(r, f)).filter_map(|r| r.verdict.latency_s).collect()))
        .collect();
    let latency_title = if latency.len() > 1 {
        format!("{}: detection latency by decision", g.scenario)
    } else {
        format!("{}: detection latency", g.scenario)
    };
    let alpha_errors = rows
        .iter()
        .filter(|r| of(r, g) && stats::correct(r))
        .filter_map(|r| Some(r.verdict.alpha_hat? - r.fault?.alpha))
        .collect();
    FigureData { latency_title, latency, alpha_errors }
}

/// Compute the statistics of `rows` and write `summary.json`, `report.md` and the
/// figures into `out`; returns the statistics and the files written. `sources` names
/// where the rows came from (for the report).
///
/// Every name is recorded in `dir`'s manifest before its file is renamed into place
/// ([`crate::files::OutputDir::claim`]), so the folder stays one rotor-ftc may write into.
pub fn write_report(
    dir: &mut crate::files::OutputDir,
    rows: &[RunRow],
    sources: &[String],
) -> Result<(CampaignStats, Vec<PathBuf>), FilesError> {
    let out = dir.path().to_path_buf();
    let mut claim = |name: &str| {
        dir.claim(name)
            .map_err(|e| FilesError::Io { path: out.join(name).display().to_string(), message: e.to_string() })
    };
    let stats = stats::statistics(rows);
    let mut written = Vec::new();
    let mut figures = Vec::new();
    for (k, g) in stats.groups.iter().enumerate() {
        let mut names = Vec::new();
        if g.faulty_runs == 0 {
            figures.push(names);
            continue;
        }
        let n = k + 1;
        if g.ftc {
            let data = figure_data(&stats, rows, g);
            let name = format!("accuracy_{n}.svg");
            accuracy_heat_map(&claim(&name)?, g)?;
            names.push(name);
            let name = format!("latency_{n}.svg");
            histograms(&claim(&name)?, &data.latency_title, "latency (s)", &data.latency, 20)?;
            names.push(name);
            let name = format!("alpha_error_{n}.svg");
            let title = format!("{}: installed factor error", g.scenario);
            histogram(&claim(&name)?, &title, "α̂ − α", &data.alpha_errors, 20)?;
            names.push(name);
        }
        written.extend(names.iter().map(|n| out.join(n)));
        figures.push(names);
    }
    let json = serde_json::to_string_pretty(&stats).unwrap_or_default() + "\n";
    let p = claim("summary.json")?;
    write_atomically(&p, json.as_bytes())?;
    written.push(p);
    let p = claim("report.md")?;
    write_atomically(&p, markdown(&stats, &figures, sources).as_bytes())?;
    written.push(p);
    Ok((stats, written))
}

#[cfg(test)]
mod mutation_tests;
