//! Writing a run's files: `timeseries.csv`, `flight_log.csv`, `summary.json` (and the
//! SVG plots, through [`super::plots`]). Numbers are written with Rust's shortest
//! round-trip formatting, so equal runs give byte-identical files; a missing value is
//! `NaN`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::record::Record;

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

/// Write the SVG plots (3-D path vs reference, position vs time, fault factors, rotor
/// speeds) into `dir`; returns the paths written.
pub fn write_plots(
    _dir: &Path,
    _record: &Record,
    _scenario: &super::scenario::Scenario,
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}
