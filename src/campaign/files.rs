//! A campaign's files (CSV and JSON live here, out of the run and statistics code):
//! `runs.csv` (one row per run, appended and flushed as each run finishes), the
//! `campaign.json` manifest (the arguments, so that `--resume` continues the same
//! campaign), and writing report files without ever leaving a half-written one (a
//! temporary name in the same folder, then a rename).
//!
//! `runs.csv` columns, in this order: [`COLUMNS`]. Rotors 1-based (`0` for a fault-free
//! run, whose `alpha` and `onset_s` are empty), booleans `true`/`false`, a missing value
//! empty, numbers in Rust's shortest round-trip form (so equal runs give equal text).
//!
//! Resuming: a last line without its newline is a run cut off mid-write; it is removed
//! and the run done again. Any other line that does not read is an error naming the
//! file, the line and the column.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::grid::GridFault;
use super::run::{RunRow, Verdict};
use crate::isolation::monitor::rotors_label;

/// The header of `runs.csv`.
pub const COLUMNS: [&str; 20] = [
    "rotor",
    "alpha",
    "onset_s",
    "seed",
    "isolated_rotor",
    "alpha_hat",
    "latency_s",
    "false_alarm",
    "wrong_declarations",
    "declarations",
    "max_err_m",
    "rmse_after_m",
    "diverged",
    "wall_s",
    "flight_s",
    "monitored_s",
    "ftc",
    "scenario",
    "settings",
    "failure",
];

/// Why a campaign file could not be read or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum FilesError {
    /// The system refused.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
    /// A row or the header does not read.
    #[error("{path}: line {line}, column `{column}`: expected {expected}, got \"{got}\"")]
    Row {
        /// The file.
        path: String,
        /// 1-based line.
        line: u64,
        /// The column.
        column: String,
        /// What was expected.
        expected: String,
        /// What was found.
        got: String,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> FilesError + '_ {
    move |e| FilesError::Io { path: path.display().to_string(), message: e.to_string() }
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The fields of `row` in [`COLUMNS`] order.
pub fn row_fields(row: &RunRow) -> Vec<String> {
    let v = &row.verdict;
    let f = row.fault;
    vec![
        f.map_or(0, |f| f.rotor + 1).to_string(),
        opt(f.map(|f| f.alpha)),
        opt(f.map(|f| f.onset)),
        row.seed.to_string(),
        v.isolated_rotor.map_or("0".to_string(), |r| rotors_label(r, v.isolated_partner)),
        opt(v.alpha_hat),
        opt(v.latency_s),
        v.false_alarm.to_string(),
        v.wrong_declarations.to_string(),
        v.declarations.to_string(),
        row.max_err_m.to_string(),
        row.rmse_after_m.to_string(),
        row.diverged.to_string(),
        format!("{:.4}", row.wall_s),
        row.flight_s.to_string(),
        row.monitored_s.to_string(),
        row.ftc.to_string(),
        row.scenario.clone(),
        row.settings.clone(),
        row.failure.clone(),
    ]
}

/// One CSV line (with its newline) for `row`.
pub fn row_line(row: &RunRow) -> String {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    // Writing into memory cannot fail; an error here would be a csv bug.
    let _ = w.write_record(row_fields(row));
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Read a row from its CSV `record` (line `line` of `path`).
pub fn parse_row(record: &csv::StringRecord, path: &Path, line: u64) -> Result<RunRow, FilesError> {
    let err = |k: usize, expected: &str| FilesError::Row {
        path: path.display().to_string(),
        line,
        column: COLUMNS[k].to_string(),
        expected: expected.to_string(),
        got: record.get(k).unwrap_or("").to_string(),
    };
    if record.len() != COLUMNS.len() {
        return Err(FilesError::Row {
            path: path.display().to_string(),
            line,
            column: "(all)".into(),
            expected: format!("{} fields", COLUMNS.len()),
            got: format!("{} fields", record.len()),
        });
    }
    let s = |k: usize| record.get(k).unwrap_or("");
    let uint = |k: usize| s(k).parse::<u64>().map_err(|_| err(k, "a whole number >= 0"));
    let float = |k: usize| s(k).parse::<f64>().map_err(|_| err(k, "a number"));
    let opt_float = |k: usize| if s(k).is_empty() { Ok(None) } else { float(k).map(Some) };
    let boolean = |k: usize| match s(k) {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(err(k, "true or false")),
    };
    let max_rotors = crate::airframe::MAX_ROTORS;
    let rotor = uint(0)? as usize;
    if rotor > max_rotors {
        return Err(err(0, &format!("a rotor number from 0 (fault-free) to {max_rotors}")));
    }
    let fault = if rotor == 0 {
        None
    } else {
        let alpha = opt_float(1)?.ok_or_else(|| err(1, "a fault factor (the rotor is not 0)"))?;
        if !(0.0..=1.0).contains(&alpha) {
            return Err(err(1, "a fault factor in [0, 1]"));
        }
        let onset = opt_float(2)?.ok_or_else(|| err(2, "an onset (the rotor is not 0)"))?;
        if !(onset.is_finite() && onset >= 0.0) {
            return Err(err(2, "a finite onset >= 0 s"));
        }
        Some(GridFault { rotor: rotor - 1, alpha, onset })
    };
    // `0`, a rotor, or a parallel pair `6|8` (both 1-based).
    let one_based = |text: &str| match text.parse::<usize>() {
        Ok(r) if r <= max_rotors => Ok(r),
        _ => Err(err(4, &format!("a rotor number up to {max_rotors}, 0, or a pair as 6|8"))),
    };
    // What a run writes: a finite estimate, a latency >= 0 (a declaration before the onset
    // is a false alarm, never a latency).
    let alpha_hat = opt_float(5)?;
    if alpha_hat.is_some_and(|a| !a.is_finite()) {
        return Err(err(5, "a finite fault-factor estimate, or empty"));
    }
    let latency_s = opt_float(6)?;
    if latency_s.is_some_and(|l| !(l.is_finite() && l >= 0.0)) {
        return Err(err(6, "a finite latency >= 0 s, or empty"));
    }
    let (isolated, partner) = match s(4).split_once('|') {
        Some((a, b)) => (one_based(a)?, Some(one_based(b)?)),
        None => (one_based(s(4))?, None),
    };
    if partner == Some(0) || (partner.is_some() && isolated == 0) {
        return Err(err(4, "a pair of rotor numbers >= 1, as 6|8"));
    }
    Ok(RunRow {
        fault,
        seed: uint(3)?,
        verdict: Verdict {
            isolated_rotor: isolated.checked_sub(1),
            isolated_partner: partner.and_then(|p| p.checked_sub(1)),
            alpha_hat,
            latency_s,
            false_alarm: boolean(7)?,
            wrong_declarations: uint(8)? as usize,
            declarations: uint(9)? as usize,
        },
        max_err_m: float(10)?,
        rmse_after_m: float(11)?,
        diverged: boolean(12)?,
        wall_s: float(13)?,
        flight_s: float(14)?,
        monitored_s: float(15)?,
        ftc: boolean(16)?,
        scenario: s(17).to_string(),
        settings: s(18).to_string(),
        failure: s(19).to_string(),
    })
}

/// Read every row of a `runs.csv` (the header must be [`COLUMNS`]). A last line without
/// its newline is left out (`torn` is then `true`): it is a run cut off mid-write.
pub fn read_runs(path: &Path) -> Result<(Vec<RunRow>, bool), FilesError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let complete = match bytes.iter().rposition(|&b| b == b'\n') {
        Some(i) => i + 1,
        None => 0,
    };
    let torn = complete < bytes.len();
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(&bytes[..complete]);
    let header = reader.headers().map_err(|e| row_error(path, 1, e))?.clone();
    if complete == 0 || header.iter().collect::<Vec<_>>() != COLUMNS {
        return Err(FilesError::Row {
            path: path.display().to_string(),
            line: 1,
            column: "(header)".into(),
            expected: COLUMNS.join(","),
            got: header.iter().collect::<Vec<_>>().join(","),
        });
    }
    let mut rows = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let line = k as u64 + 2;
        let record = record.map_err(|e| row_error(path, line, e))?;
        rows.push(parse_row(&record, path, line)?);
    }
    Ok((rows, torn))
}

/// Whether the file `path` holds no complete line (empty, or a header cut off before
/// its newline): a `runs.csv` without a single run, which a fresh campaign may replace.
pub fn holds_no_line(path: &Path) -> Result<bool, FilesError> {
    use std::io::Read;
    let len = std::fs::metadata(path).map_err(io(path))?.len();
    let mut head = Vec::new();
    File::open(path).map_err(io(path))?.take(1 << 16).read_to_end(&mut head).map_err(io(path))?;
    Ok(!head.contains(&b'\n') && len <= head.len() as u64)
}

fn row_error(path: &Path, line: u64, e: csv::Error) -> FilesError {
    FilesError::Row {
        path: path.display().to_string(),
        line,
        column: "(all)".into(),
        expected: "a CSV row".into(),
        got: e.to_string(),
    }
}

/// `runs.csv` open for appending: each row is written with one `write_all` and flushed.
#[derive(Debug)]
pub struct RunsFile {
    path: PathBuf,
    file: File,
}

impl RunsFile {
    /// Create `path` with the header (the file must not exist).
    pub fn create(path: &Path) -> Result<RunsFile, FilesError> {
        let mut file = OpenOptions::new().write(true).create_new(true).open(path).map_err(io(path))?;
        file.write_all(format!("{}\n", COLUMNS.join(",")).as_bytes()).map_err(io(path))?;
        file.flush().map_err(io(path))?;
        Ok(RunsFile { path: path.to_path_buf(), file })
    }

    /// [`create`](Self::create), or, where `path` holds no complete line
    /// ([`holds_no_line`]: the disk filled while the header was written), replace it.
    pub fn create_or_replace_empty(path: &Path) -> Result<RunsFile, FilesError> {
        if path.exists() && holds_no_line(path)? {
            std::fs::remove_file(path).map_err(io(path))?;
        }
        Self::create(path)
    }

    /// Open an existing `path` to continue it: cut a torn last line off and return the
    /// rows already there (and whether a torn line was removed).
    pub fn resume(path: &Path) -> Result<(RunsFile, Vec<RunRow>, bool), FilesError> {
        let (rows, torn) = read_runs(path)?;
        if torn {
            let bytes = std::fs::read(path).map_err(io(path))?;
            let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            let f = OpenOptions::new().write(true).open(path).map_err(io(path))?;
            f.set_len(keep as u64).map_err(io(path))?;
        }
        let file = OpenOptions::new().append(true).open(path).map_err(io(path))?;
        Ok((RunsFile { path: path.to_path_buf(), file }, rows, torn))
    }

    /// Append one row and flush it.
    pub fn append(&mut self, row: &RunRow) -> Result<(), FilesError> {
        self.file.write_all(row_line(row).as_bytes()).map_err(io(&self.path))?;
        self.file.flush().map_err(io(&self.path))
    }
}

/// Write `bytes` to `path` without ever leaving a half-written file there: a
/// [`crate::files::AtomicFile`] (a temporary in the same folder, renamed into place).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), FilesError> {
    let shared =
        |e: crate::files::FilesError| FilesError::Io { path: path.display().to_string(), message: e.to_string() };
    let mut f = crate::files::AtomicFile::create(path, &crate::files::Inputs::default()).map_err(shared)?;
    f.write_all(bytes).map_err(io(path))?;
    f.commit().map_err(shared)?;
    Ok(())
}

/// Read a JSON manifest written by [`write_manifest`].
pub fn read_manifest(path: &Path) -> Result<serde_json::Value, FilesError> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    serde_json::from_str(&text)
        .map_err(|e| FilesError::Io { path: path.display().to_string(), message: format!("not valid JSON: {e}") })
}

/// Write `manifest` as pretty JSON, atomically.
pub fn write_manifest(path: &Path, manifest: &serde_json::Value) -> Result<(), FilesError> {
    let text = serde_json::to_string_pretty(manifest).unwrap_or_default() + "\n";
    write_atomically(path, text.as_bytes())
}

#[cfg(test)]
mod mutation_tests;
