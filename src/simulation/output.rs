//! Writing a run's files: `timeseries.csv`, `flight_log.csv`, `summary.json` (and the
//! SVG plots, through [`super::plots`]). Numbers are written with Rust's shortest
//! round-trip formatting, so equal runs give byte-identical files; a missing value is
//! `NaN`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::plots::{self, Panel, PlotError, Series, ZAxis};
use super::record::Record;
use super::scenario::Scenario;

/// Why an output file could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A file or the directory could not be created or written.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The path.
        path: String,
        /// The system's error.
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The summary could not be serialised.
    #[error("{path}: cannot serialise the summary: {source}")]
    Json {
        /// The path.
        path: String,
        /// Why.
        source: serde_json::Error,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io { path: path.display().to_string(), source }
}

/// Write `columns` and the row-major `data` as CSV to `path`.
pub fn write_csv(path: &Path, columns: &[String], data: &[f64]) -> Result<(), OutputError> {
    let mut w = BufWriter::with_capacity(1 << 20, File::create(path).map_err(io(path))?);
    writeln!(w, "{}", columns.join(",")).map_err(io(path))?;
    for row in data.chunks_exact(columns.len()) {
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                w.write_all(b",").map_err(io(path))?;
            }
            write!(w, "{v}").map_err(io(path))?;
        }
        w.write_all(b"\n").map_err(io(path))?;
    }
    w.flush().map_err(io(path))
}

/// Write `timeseries.csv`, `flight_log.csv` (if recorded) and `summary.json` into
/// `dir` (created if needed); returns the paths written.
pub fn write_record(dir: &Path, record: &Record) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut written = Vec::new();
    let ts = dir.join("timeseries.csv");
    write_csv(&ts, &record.timeseries_columns, &record.timeseries)?;
    written.push(ts);
    if !record.flight_log.is_empty() {
        let fl = dir.join("flight_log.csv");
        write_csv(&fl, &record.flight_log_columns, &record.flight_log)?;
        written.push(fl);
    }
    let summary = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&record.summary)
        .map_err(|source| OutputError::Json { path: summary.display().to_string(), source })?;
    std::fs::write(&summary, text + "\n").map_err(io(&summary))?;
    written.push(summary);
    Ok(written)
}

/// Write the SVG plots into `dir` and return the paths written:
///
/// - `path_3d.svg`: the 3-D path against the reference, height up (Figures 3, 4, 8, 9);
/// - `position.svg`: x, y, z against time with the reference (Figure 5);
/// - `fault_factors.svg`: the true `α_i` and, when a fault-tolerance loop provides them,
///   the estimates `α̂_i` (Figures 6, 10);
/// - `rotor_speeds.svg`: the actual rotor speeds (Figure 11).
pub fn write_plots(dir: &Path, record: &Record, scenario: &Scenario) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let col = |name: &str| record.timeseries_column(name).unwrap_or_default();
    let n = scenario.airframe.rotor_count();
    let t = col("t");
    let xyz = |a: &str, b: &str, c: &str| -> Vec<[f64; 3]> {
        let (x, y, z) = (col(a), col(b), col(c));
        x.iter().zip(&y).zip(&z).map(|((x, y), z)| [*x, *y, *z]).collect()
    };
    let name = &scenario.name;
    let mut written = Vec::new();

    let p = dir.join("path_3d.svg");
    plots::path_3d(
        &p,
        &format!("{name}: 3-D path"),
        &xyz("x", "y", "z"),
        &xyz("x_ref", "y_ref", "z_ref"),
        ZAxis::Down,
    )?;
    written.push(p);

    let p = dir.join("position.svg");
    let axes = [("x", "x_ref", "x (m)"), ("y", "y_ref", "y (m)"), ("z", "z_ref", "z (m, down)")];
    let data: Vec<(Vec<f64>, Vec<f64>)> = axes.iter().map(|(a, r, _)| (col(a), col(r))).collect();
    let series: Vec<[Series; 2]> = data
        .iter()
        .map(|(a, r)| [Series { label: "actual", x: &t, y: a }, Series { label: "reference", x: &t, y: r }])
        .collect();
    let panels: Vec<Panel> =
        axes.iter().zip(&series).map(|((title, _, label), s)| Panel { title, y_label: label, series: s }).collect();
    plots::stacked_line_charts(&p, &format!("{name}: position"), "t (s)", &panels)?;
    written.push(p);

    let p = dir.join("fault_factors.svg");
    let truth: Vec<Vec<f64>> = (1..=n).map(|i| col(&format!("alpha_{i}"))).collect();
    let estimates: Vec<Vec<f64>> = (1..=n).map(|i| col(&format!("alpha_hat_{i}"))).collect();
    let labels: Vec<(String, String)> =
        (1..=n).map(|i| (format!("alpha_{i} (true)"), format!("alpha_hat_{i}"))).collect();
    let mut series: Vec<Series> = Vec::new();
    for i in 0..n {
        series.push(Series { label: &labels[i].0, x: &t, y: &truth[i] });
        if estimates[i].iter().any(|v| v.is_finite()) {
            series.push(Series { label: &labels[i].1, x: &t, y: &estimates[i] });
        }
    }
    plots::line_chart(&p, &format!("{name}: fault factors"), "t (s)", "fault factor", &series)?;
    written.push(p);

    let p = dir.join("rotor_speeds.svg");
    let speeds: Vec<Vec<f64>> = (1..=n).map(|i| col(&format!("speed_{i}"))).collect();
    let labels: Vec<String> = (1..=n).map(|i| format!("rotor {i}")).collect();
    let series: Vec<Series> = (0..n).map(|i| Series { label: &labels[i], x: &t, y: &speeds[i] }).collect();
    plots::line_chart(&p, &format!("{name}: rotor speeds"), "t (s)", "rotor speed (rad/s)", &series)?;
    written.push(p);
    Ok(written)
}
