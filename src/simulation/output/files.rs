//! Writing a run's files: `timeseries.csv`, `flight_log.csv`, `summary.json` (and the
//! SVG plots, through [`super::plots`]), each under a temporary name in an
//! [`OutputDir`] and renamed into place when complete ([`crate::files`]). Numbers are
//! written with Rust's shortest round-trip formatting, so equal runs give
//! byte-identical files; a missing value is `NaN`.

use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::files::{AtomicFile, FilesError, OutputDir};

use super::plots::{self, Panel, PlotError, Series, ZAxis};
use super::record::{Record, RecordSink};
use super::shortest::push_display;
use super::ulog_log::{UlogFlightLog, UlogRates};
use crate::simulation::scenario::Scenario;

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
    /// The output folder or a file in it was refused or failed (lock, foreign files,
    /// an input as output, ...).
    #[error(transparent)]
    Files(#[from] FilesError),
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

/// The names of the files a simulate run writes (all in one folder).
pub const RUN_FILES: [&str; 8] = [
    "timeseries.csv",
    "flight_log.csv",
    "summary.json",
    "path_3d.svg",
    "position.svg",
    "fault_factors.svg",
    "rotor_speeds.svg",
    "spin.svg",
];

fn write_header(w: &mut impl Write, columns: &[String]) -> std::io::Result<()> {
    writeln!(w, "{}", columns.join(","))
}

/// One CSV line of `row` appended to `line` (cleared first), each number as `{}`
/// (`Display`) writes it ([`super::shortest`], several times faster than `core::fmt`),
/// into memory: one write per line to the file instead of one per number and comma.
fn format_row(line: &mut Vec<u8>, row: &[f64], digits: &mut ryu::Buffer) {
    line.clear();
    for (i, &v) in row.iter().enumerate() {
        if i > 0 {
            line.push(b',');
        }
        push_display(line, v, digits);
    }
    line.push(b'\n');
}

/// A reusable line buffer for [`format_row`].
#[derive(Default)]
struct RowText {
    line: Vec<u8>,
    digits: ryu::Buffer,
}

impl std::fmt::Debug for RowText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RowText")
    }
}

impl RowText {
    fn write(&mut self, w: &mut impl Write, row: &[f64]) -> std::io::Result<()> {
        format_row(&mut self.line, row, &mut self.digits);
        w.write_all(&self.line)
    }
}

/// Write `columns` and the row-major `data` as CSV to `w`.
pub fn write_csv(w: &mut impl Write, columns: &[String], data: &[f64]) -> std::io::Result<()> {
    write_header(w, columns)?;
    let mut text = RowText::default();
    for row in data.chunks_exact(columns.len().max(1)) {
        text.write(w, row)?;
    }
    w.flush()
}

/// The CSV files of a run being streamed ([`super::record::stream`]): rows go to
/// temporary files in the output folder, renamed into place by [`StreamedFiles::finish`]
/// together with the summary and the plots (a killed run leaves the previous files).
#[derive(Debug)]
pub struct StreamedFiles {
    timeseries: AtomicFile,
    flight_log: Option<AtomicFile>,
    ulog: Option<UlogFlightLog<AtomicFile>>,
    text: RowText,
}

impl std::fmt::Debug for UlogFlightLog<AtomicFile> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("UlogFlightLog")
    }
}

impl StreamedFiles {
    /// Start `timeseries.csv` (and `flight_log.csv` when `flight_log` gives its
    /// columns) in `dir`, headers written.
    pub fn create(
        dir: &mut OutputDir,
        timeseries_columns: &[String],
        flight_log: Option<&[String]>,
    ) -> Result<StreamedFiles, OutputError> {
        let mut timeseries = dir.create("timeseries.csv")?;
        write_header(&mut timeseries, timeseries_columns).map_err(io(timeseries.target()))?;
        let flight_log = match flight_log {
            Some(columns) => {
                let mut f = dir.create("flight_log.csv")?;
                write_header(&mut f, columns).map_err(io(f.target()))?;
                Some(f)
            }
            None => None,
        };
        Ok(StreamedFiles { timeseries, flight_log, ulog: None, text: RowText::default() })
    }

    /// Also write the flight log as `flight_log.ulg` ([`super::ulog_log`]) at `rates`
    /// for `airframe`, the jitter seeded by `seed`.
    pub fn with_ulog(
        mut self,
        dir: &mut OutputDir,
        airframe: &crate::airframe::Airframe,
        rates: UlogRates,
        seed: u64,
        label: &str,
    ) -> Result<StreamedFiles, OutputError> {
        let f = dir.create("flight_log.ulg")?;
        let path = f.target().to_path_buf();
        self.ulog = Some(UlogFlightLog::new(f, airframe, rates, seed, label).map_err(io(&path))?);
        Ok(self)
    }

    /// Write `summary.json` and the plots from `record` (its decimated time series),
    /// then rename every file into place; returns the paths, in [`RUN_FILES`] order.
    pub fn finish(
        self,
        dir: &mut OutputDir,
        record: &Record,
        scenario: &Scenario,
    ) -> Result<Vec<PathBuf>, OutputError> {
        let mut files = vec![self.timeseries];
        files.extend(self.flight_log);
        if let Some(u) = self.ulog {
            files.push(u.finish().map_err(|source| OutputError::Io { path: "flight_log.ulg".into(), source })?);
        }
        files.push(summary_file(dir, record)?);
        files.extend(plot_files(dir, record, scenario)?);
        commit_all(dir, files)
    }
}

impl RecordSink for StreamedFiles {
    fn timeseries_row(&mut self, row: &[f64]) -> std::io::Result<()> {
        self.text.write(&mut self.timeseries, row)
    }

    fn flight_log_row(&mut self, row: &[f64]) -> std::io::Result<()> {
        if let Some(u) = &mut self.ulog {
            u.row(row)?;
        }
        match &mut self.flight_log {
            Some(f) => self.text.write(f, row),
            None => Ok(()),
        }
    }
}

fn commit_all(dir: &mut OutputDir, files: Vec<AtomicFile>) -> Result<Vec<PathBuf>, OutputError> {
    files.into_iter().map(|f| dir.commit(f).map_err(OutputError::from)).collect()
}

fn summary_file(dir: &mut OutputDir, record: &Record) -> Result<AtomicFile, OutputError> {
    let mut f = dir.create("summary.json")?;
    let text = serde_json::to_string_pretty(&record.summary)
        .map_err(|source| OutputError::Json { path: f.target().display().to_string(), source })?;
    f.write_all((text + "\n").as_bytes()).map_err(io(f.target()))?;
    Ok(f)
}

/// Write `timeseries.csv`, `flight_log.csv` (if recorded) and `summary.json` of an
/// in-memory record into `dir`, each atomically; returns the paths written.
pub fn write_record(dir: &mut OutputDir, record: &Record) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = Vec::new();
    let mut ts = dir.create("timeseries.csv")?;
    write_csv(&mut ts, &record.timeseries_columns, &record.timeseries).map_err(io(ts.target()))?;
    files.push(ts);
    if !record.flight_log.is_empty() {
        let mut fl = dir.create("flight_log.csv")?;
        write_csv(&mut fl, &record.flight_log_columns, &record.flight_log).map_err(io(fl.target()))?;
        files.push(fl);
    }
    files.push(summary_file(dir, record)?);
    commit_all(dir, files)
}

/// Write the SVG plots into `dir` (each atomically) and return the paths written:
///
/// - `path_3d.svg`: the 3-D path against the reference, height up (Figures 3, 4, 8, 9),
///   with where the vehicle was at each fault and at the first declaration;
/// - `position.svg`: x, y, z against time with the reference (Figure 5), the fault and
///   the declaration marked;
/// - `fault_factors.svg`: the true `α_i` dashed and, when a fault-tolerance loop provides
///   them, the estimates `α̂_i` solid, one colour per rotor whose factor leaves 1, the
///   rest grey (Figures 6, 10; [`plots::fault_factor_chart`]);
/// - `rotor_speeds.svg`: the actual rotor speeds (Figure 11);
/// - `spin.svg`: the body z rate `r` (the spin once yaw is given up) and the thrust axis'
///   horizontal components (world), with the faults and the declaration marked.
pub fn write_plots(dir: &mut OutputDir, record: &Record, scenario: &Scenario) -> Result<Vec<PathBuf>, OutputError> {
    let files = plot_files(dir, record, scenario)?;
    commit_all(dir, files)
}

/// The events of a run as plot marks: every injected fault and the loop's first
/// declaration (in the palette's purple).
pub fn event_marks(record: &Record, scenario: &Scenario) -> Vec<plots::Mark> {
    let mut marks: Vec<plots::Mark> =
        scenario.faults.iter().map(|f| plots::Mark::fault(f.time, f.rotor + 1, f.alpha)).collect();
    let s = &record.summary;
    if let (Some(time), Some(rotor)) = (s.detection_time_s, s.isolated_rotor) {
        marks.push(plots::Mark::declaration(time, rotor + 1, "", plots::PALETTE[4]));
    }
    marks
}

/// The plots rendered into temporary files in `dir`, not yet in place.
fn plot_files(dir: &mut OutputDir, record: &Record, scenario: &Scenario) -> Result<Vec<AtomicFile>, OutputError> {
    let col = |name: &str| record.timeseries_column(name).unwrap_or_default();
    let n = scenario.airframe.rotor_count();
    let t = col("t");
    let xyz = |a: &str, b: &str, c: &str| -> Vec<[f64; 3]> {
        let (x, y, z) = (col(a), col(b), col(c));
        x.iter().zip(&y).zip(&z).map(|((x, y), z)| [*x, *y, *z]).collect()
    };
    let name = &scenario.name;
    let marks = event_marks(record, scenario);
    let mut written = Vec::new();

    let f = dir.create("path_3d.svg")?;
    let p = f.temp_path().to_path_buf();
    let actual = xyz("x", "y", "z");
    let on_path = plots::point_marks(&marks, &t, &actual);
    plots::path_3d_marked(
        &p,
        &format!("{name}: 3-D path"),
        &actual,
        &xyz("x_ref", "y_ref", "z_ref"),
        ZAxis::Down,
        &on_path,
    )?;
    written.push(f);

    let f = dir.create("position.svg")?;
    let p = f.temp_path().to_path_buf();
    let axes = [("x", "x_ref", "x (m)"), ("y", "y_ref", "y (m)"), ("z", "z_ref", "z (m, down)")];
    let data: Vec<(Vec<f64>, Vec<f64>)> = axes.iter().map(|(a, r, _)| (col(a), col(r))).collect();
    let series: Vec<[Series; 2]> = data
        .iter()
        .map(|(a, r)| [Series { label: "actual", x: &t, y: a }, Series { label: "reference", x: &t, y: r }])
        .collect();
    let panels: Vec<Panel> =
        axes.iter().zip(&series).map(|((title, _, label), s)| Panel { title, y_label: label, series: s }).collect();
    plots::stacked_line_charts_marked(&p, &format!("{name}: position"), "t (s)", &panels, &marks)?;
    written.push(f);

    let f = dir.create("fault_factors.svg")?;
    let p = f.temp_path().to_path_buf();
    let truth: Vec<Vec<f64>> = (1..=n).map(|i| col(&format!("alpha_{i}"))).collect();
    let estimates: Vec<Vec<f64>> = (1..=n).map(|i| col(&format!("alpha_hat_{i}"))).collect();
    plots::fault_factor_chart(&p, &format!("{name}: fault factors"), &t, &truth, &estimates, &marks)?;
    written.push(f);

    let f = dir.create("rotor_speeds.svg")?;
    let p = f.temp_path().to_path_buf();
    let speeds: Vec<Vec<f64>> = (1..=n).map(|i| col(&format!("speed_{i}"))).collect();
    let labels: Vec<String> = (1..=n).map(|i| format!("rotor {i}")).collect();
    let series: Vec<Series> = (0..n).map(|i| Series { label: &labels[i], x: &t, y: &speeds[i] }).collect();
    plots::line_chart(&p, &format!("{name}: rotor speeds"), "t (s)", "rotor speed (rad/s)", &series)?;
    written.push(f);

    let f = dir.create("spin.svg")?;
    let p = f.temp_path().to_path_buf();
    let (r, ax, ay) = (col("r"), col("thrust_axis_x"), col("thrust_axis_y"));
    let spin = [Series { label: "r", x: &t, y: &r }];
    let axis = [Series { label: "x (north)", x: &t, y: &ax }, Series { label: "y (east)", x: &t, y: &ay }];
    let panels = [
        Panel { title: "body z rate", y_label: "r (rad/s)", series: &spin },
        Panel { title: "thrust axis -R e3, horizontal components (world)", y_label: "component", series: &axis },
    ];
    plots::stacked_line_charts_marked(&p, &format!("{name}: spin and thrust axis"), "t (s)", &panels, &marks)?;
    written.push(f);
    Ok(written)
}

#[cfg(test)]
// The long literals are exact values (ties, neighbours of powers of two) on purpose.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;

    #[test]
    fn a_row_is_display_numbers_comma_separated_with_a_newline() {
        let mut line = Vec::new();
        let row = [1.0, -0.25, f64::NAN, 1e-7, -0.0, 922142227234673.25, f64::INFINITY];
        format_row(&mut line, &row, &mut ryu::Buffer::new());
        assert_eq!(line, b"1,-0.25,NaN,0.0000001,-0,922142227234673.3,inf\n");
        format_row(&mut line, &[2.5], &mut ryu::Buffer::new());
        assert_eq!(line, b"2.5\n", "the buffer is cleared between rows");
    }
}
