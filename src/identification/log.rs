//! Flight logs for `rotor-ftc identify`: CSV with a header row.
//!
//! | column | quantity | unit |
//! |---|---|---|
//! | `t` | time, strictly increasing | s |
//! | `wx, wy, wz` | body rates `ω` (FRD) | rad/s |
//! | `vx, vy, vz` | velocity `v`, world frame, z down | m/s |
//! | `r11 … r33` | attitude `R` (body → world), row by row | — |
//! | `cmd1 … cmdn` | commanded rotor speeds (after saturation), `W̄_i = cmd_i²`; optional | rad/s |
//!
//! Column order is free and other columns are ignored. Names are exact (lower case).
//! A column that looks like a required one with a unit attached (`wx_deg`, `t_ms`,
//! `vx[km/h]`, `wx (deg/s)`) while the plain column is missing is an error: the log
//! uses a unit this reader does not convert, and guessing would be worse than
//! stopping. Each row is checked: a value that is not a number is an error; an empty,
//! `NaN` or infinite value makes the row *missing* (skipped and counted, the
//! estimator waits for the next good row); `R` must be orthonormal to
//! [`ROTATION_TOLERANCE`] (which also catches degrees); the transpose of a rotation is
//! a rotation, so a transposed layout (`r12` holding `R[2][1]`) passes that check and is
//! caught instead by the kinematics: the attitudes must follow the logged body rates
//! (`Ṙ = R ω^`), checked over each turn of at least [`TURN_ANGLE`] (module
//! [`AttitudeCheck`]); `cmd1` and `cmd01` name the same rotor, so a header with both is
//! refused;
//! commanded speeds must be in `[0, 1e6]` rad/s ([`MAX_ROTOR_SPEED`]), body rates and
//! velocities within `±1e6` ([`MAX_RATE_OR_SPEED`]); a number that overflows `f64`
//! (`1e400`, unlike a spelt-out `inf`) is an error naming its line and column; time
//! must increase strictly.

use std::io::Read;

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// Largest logged body rate (rad/s) or velocity component (m/s): beyond it the
/// identifier's products (`ω × Jω`, `a(y) χ`) lose all precision.
pub const MAX_RATE_OR_SPEED: f64 = 1e6;

/// Largest commanded rotor speed, rad/s (its square, the effect, must stay finite and
/// meaningful).
pub const MAX_ROTOR_SPEED: f64 = 1e6;

/// `max |RᵀR − I|` allowed for a logged attitude.
pub const ROTATION_TOLERANCE: f64 = 1e-3;

/// The smallest turn, rad, over which [`AttitudeCheck`] compares the logged attitudes
/// with the integrated body rates (large against the attitude noise of a log, 0.01 rad
/// in the paper's world, so that a correct log is never refused).
pub const TURN_ANGLE: f64 = 0.1;

/// The longest a turn of [`TURN_ANGLE`] may take, s: a slower one starts afresh (the
/// integrated body rates would collect their bias).
pub const TURN_MAX_S: f64 = 2.0;

/// Turns before [`AttitudeCheck`] may decide.
pub const TURNS_TO_DECIDE: u32 = 5;

/// How much better the transposed attitudes must follow the body rates than the
/// attitudes as written, summed over the turns, for the log to be refused.
pub const TRANSPOSED_RATIO: f64 = 3.0;

/// The required columns, in the order they are stored in [`LogColumns::state`].
pub const STATE_COLUMNS: [&str; 15] =
    ["wx", "wy", "wz", "vx", "vy", "vz", "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33"];

/// What is wrong with a log. Every message names the file, the row (1-based line
/// number in the file, the header being line 1) or the column, and what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LogError {
    /// The file could not be opened or read, or is not CSV.
    #[error("{path}: cannot read the log: {message}")]
    Read {
        /// The path.
        path: String,
        /// The reader's message.
        message: String,
    },
    /// A required column is missing.
    #[error("{path}: column `{column}` is missing; expected {expected}")]
    MissingColumn {
        /// The path.
        path: String,
        /// The column name.
        column: String,
        /// What it holds.
        expected: String,
    },
    /// A column in a unit this reader does not take.
    #[error("{path}: column `{found}`: unknown unit; expected column `{column}` in {unit}")]
    UnknownUnit {
        /// The path.
        path: String,
        /// The header found.
        found: String,
        /// The column expected.
        column: String,
        /// Its unit.
        unit: &'static str,
    },
    /// The same column twice.
    #[error("{path}: column `{column}` appears twice in the header")]
    DuplicateColumn {
        /// The path.
        path: String,
        /// The column.
        column: String,
    },
    /// `cmd1 … cmdn` do not match the airframe.
    #[error("{path}: columns cmd1..cmd{found}: expected cmd1..cmd{expected}, one per rotor of the airframe{detail}")]
    RotorCount {
        /// The path.
        path: String,
        /// Highest `cmd` index found.
        found: usize,
        /// Rotors of the airframe.
        expected: usize,
        /// What is missing, if the numbering has a gap.
        detail: String,
    },
    /// A value that is not a number, or out of range.
    #[error("{path}: line {line}, column `{column}`: expected {expected}, got `{value}`")]
    BadValue {
        /// The path.
        path: String,
        /// 1-based line in the file.
        line: u64,
        /// The column.
        column: String,
        /// What was expected.
        expected: &'static str,
        /// The text found.
        value: String,
    },
    /// Time did not increase.
    #[error("{path}: line {line}, column `t`: expected a time after {previous} s (strictly increasing), got {got} s")]
    TimeNotIncreasing {
        /// The path.
        path: String,
        /// 1-based line.
        line: u64,
        /// Previous good time.
        previous: f64,
        /// The time found.
        got: f64,
    },
    /// Two `cmd` columns for one rotor (`cmd1` and `cmd01`).
    #[error("{path}: columns `{first}` and `{second}` both name rotor {rotor}'s commanded speed; expected one cmd column per rotor")]
    SameRotor {
        /// The path.
        path: String,
        /// The first column.
        first: String,
        /// The second one.
        second: String,
        /// The rotor, 1-based.
        rotor: usize,
    },
    /// The attitudes follow the logged body rates only as their transpose (or the body
    /// rates have the opposite sign).
    #[error(
        "{path}: line {line}, columns `r11..r33`: expected the attitude R (body to world) row by row, following the \
         body rates wx..wz (rad/s, FRD) as dR/dt = R hat(w); over {turns} turns of at least {turn} rad the attitudes \
         as written disagree with the integrated body rates by {as_written:.3} rad in all, their transposes by \
         {transposed:.3} rad: the matrix is written column by column (or the body rates have the wrong sign)"
    )]
    TransposedRotation {
        /// The path.
        path: String,
        /// 1-based line at which the evidence sufficed.
        line: u64,
        /// Turns compared.
        turns: u32,
        /// [`TURN_ANGLE`].
        turn: f64,
        /// Summed disagreement of the attitudes as written, rad.
        as_written: f64,
        /// Summed disagreement of their transposes, rad.
        transposed: f64,
    },
    /// The log has a header but no rows.
    #[error("{path}: no data rows after the header; expected at least two samples")]
    Empty {
        /// The path.
        path: String,
    },
}

/// The unit of each required column, for messages.
fn unit_of(column: &str) -> &'static str {
    match column.as_bytes()[0] {
        b't' => "s",
        b'w' => "rad/s (body FRD)",
        b'v' => "m/s (world frame, z down)",
        b'r' => "the rotation matrix entry R_ij (body to world), no unit",
        _ => "rad/s (commanded rotor speed)",
    }
}

/// Where each quantity is in a row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogColumns {
    /// Index of `t`.
    pub time: usize,
    /// Indices of [`STATE_COLUMNS`].
    pub state: [usize; 15],
    /// Indices of `cmd1 … cmdn` (empty when the log has none).
    pub commanded: Vec<usize>,
}

/// `wx_deg` → `wx` if `header` is a required column with a unit attached.
fn unit_variant(header: &str) -> Option<&'static str> {
    let names = std::iter::once("t").chain(STATE_COLUMNS);
    for name in names {
        if let Some(rest) = header.strip_prefix(name) {
            let rest = rest.trim_start();
            if rest.starts_with('_') || rest.starts_with('[') || rest.starts_with('(') {
                return Some(name);
            }
        }
    }
    None
}

impl LogColumns {
    /// Find the columns in a header; `rotors` is the airframe's rotor count.
    pub fn from_header(path: &str, header: &[&str], rotors: usize) -> Result<LogColumns, LogError> {
        let trimmed: Vec<&str> = header.iter().map(|h| h.trim()).collect();
        for (i, h) in trimmed.iter().enumerate() {
            let known = *h == "t" || STATE_COLUMNS.contains(h) || cmd_index(h).is_some();
            if known && trimmed[..i].contains(h) {
                return Err(LogError::DuplicateColumn { path: path.into(), column: h.to_string() });
            }
        }
        let find = |name: &'static str| -> Result<usize, LogError> {
            if let Some(i) = trimmed.iter().position(|h| *h == name) {
                return Ok(i);
            }
            if let Some(found) = trimmed.iter().find(|h| unit_variant(h) == Some(name)) {
                return Err(LogError::UnknownUnit {
                    path: path.into(),
                    found: found.to_string(),
                    column: name.into(),
                    unit: unit_of(name),
                });
            }
            Err(LogError::MissingColumn { path: path.into(), column: name.into(), expected: unit_of(name).into() })
        };
        let time = find("t")?;
        let mut state = [0; 15];
        for (k, name) in STATE_COLUMNS.iter().enumerate() {
            state[k] = find(name)?;
        }
        let mut cmds: Vec<(usize, usize)> =
            trimmed.iter().enumerate().filter_map(|(i, h)| cmd_index(h).map(|k| (k, i))).collect();
        cmds.sort_unstable();
        if let Some(w) = cmds.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(LogError::SameRotor {
                path: path.into(),
                first: trimmed[w[0].1].to_string(),
                second: trimmed[w[1].1].to_string(),
                rotor: w[0].0,
            });
        }
        let commanded: Vec<usize> = cmds.iter().map(|&(_, i)| i).collect();
        if !cmds.is_empty() {
            let highest = cmds.last().map_or(0, |c| c.0);
            let gap = (1..=highest).find(|k| !cmds.iter().any(|c| c.0 == *k));
            if highest != rotors || gap.is_some() {
                return Err(LogError::RotorCount {
                    path: path.into(),
                    found: highest,
                    expected: rotors,
                    detail: gap.map(|g| format!(" (cmd{g} is missing)")).unwrap_or_default(),
                });
            }
        }
        Ok(LogColumns { time, state, commanded })
    }
}

/// `cmd7` → 7.
fn cmd_index(h: &str) -> Option<usize> {
    let digits = h.strip_prefix("cmd")?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok().filter(|&k| k > 0)
}

/// One row of the log.
#[derive(Debug, Clone, PartialEq)]
pub enum Row {
    /// A complete row.
    Sample {
        /// Time, s.
        t: f64,
        /// Body rates, rad/s.
        omega: Vector3<f64>,
        /// World velocity, m/s.
        velocity: Vector3<f64>,
        /// Attitude, body → world.
        rotation: Matrix3<f64>,
    },
    /// A row with an empty, `NaN` or infinite value: skipped. `t` is its time if that
    /// was readable (NaN otherwise); `column` the first column missing.
    Missing {
        /// Time of the row, or NaN.
        t: f64,
        /// The first column without a finite value.
        column: String,
    },
}

/// The kinematic check of the logged attitudes: over each turn (the integrated body
/// rates `P = Π exp(ω̄_k^ Δt_k)` from an anchor row `a` reach [`TURN_ANGLE`]), how far
/// the attitudes as written, `L_aᵀ L`, and as their transposes, `L_a Lᵀ`, are from `P`
/// (rotation angles). With the attitudes as written `L = R`, `L_aᵀ L = R_aᵀ R = P` up to
/// noise, while `L_a Lᵀ = R_a Rᵀ = R_a Pᵀ R_aᵀ`, a rotation by the same angle the other
/// way about `R_a`'s image of the axis: about twice the turn away unless the vehicle is
/// upside down. With `L = Rᵀ` the two swap. So the sums over the turns tell the layouts
/// apart; a log is refused once [`TURNS_TO_DECIDE`] turns are in and the written layout
/// disagrees [`TRANSPOSED_RATIO`] times more than the transposed one. A skipped row or a
/// turn slower than [`TURN_MAX_S`] starts a new turn. No allocation.
#[derive(Debug, Clone, Default)]
pub struct AttitudeCheck {
    /// The anchor's attitude, time and body rates, and the last row's.
    anchor: Option<Matrix3<f64>>,
    anchor_time: f64,
    last: Option<(f64, Vector3<f64>)>,
    /// The integrated body rates since the anchor.
    turned: Matrix3<f64>,
    turns: u32,
    as_written: f64,
    transposed: f64,
}

impl AttitudeCheck {
    /// Start afresh at the next row (after a skipped row).
    pub fn restart(&mut self) {
        self.anchor = None;
        self.last = None;
    }

    /// Feed one row; `Some((turns, as_written, transposed))` once the attitudes are
    /// known to be transposed.
    pub fn update(&mut self, t: f64, omega: &Vector3<f64>, rotation: &Matrix3<f64>) -> Option<(u32, f64, f64)> {
        use crate::geometry::{exp_so3, rotation_angle};
        let (Some(anchor), Some((t_last, w_last))) = (self.anchor, self.last) else {
            self.anchor = Some(*rotation);
            self.anchor_time = t;
            self.turned = Matrix3::identity();
            self.last = Some((t, *omega));
            return None;
        };
        self.turned *= exp_so3(&((w_last + omega) * (0.5 * (t - t_last))));
        self.last = Some((t, *omega));
        if rotation_angle(&self.turned) >= TURN_ANGLE {
            self.as_written += rotation_angle(&(self.turned.transpose() * anchor.transpose() * rotation));
            self.transposed += rotation_angle(&(self.turned.transpose() * anchor * rotation.transpose()));
            self.turns += 1;
            self.anchor = None;
            self.last = None;
            // This row anchors the next turn.
            self.update(t, omega, rotation);
            if self.turns >= TURNS_TO_DECIDE && self.as_written > TRANSPOSED_RATIO * self.transposed {
                return Some((self.turns, self.as_written, self.transposed));
            }
        } else if t - self.anchor_time > TURN_MAX_S {
            self.anchor = None;
            self.update(t, omega, rotation);
        }
        None
    }
}

/// Reads a log row by row, validating as it goes (module docs).
pub struct LogReader<R: Read> {
    path: String,
    reader: csv::Reader<CrlfAsLf<R>>,
    header: Vec<String>,
    columns: LogColumns,
    record: csv::StringRecord,
    line: u64,
    last_time: Option<f64>,
    commanded: Vec<f64>,
    attitude: AttitudeCheck,
}

/// A reader that drops every `\r` just before a `\n`, so that a log written with CRLF
/// line ends reads as the same log with LF ones. The csv reader takes either, but counts
/// a CRLF file's lines one short (the `\n` of a record's CRLF is consumed only when the
/// next record starts), and the messages name lines. A lone `\r` is kept.
#[derive(Debug)]
struct CrlfAsLf<R> {
    inner: R,
    /// The last byte read was a `\r`, not yet passed on: whether it is dropped depends on
    /// the next byte.
    held_cr: bool,
    /// A byte read but not yet passed on (after a one-byte read).
    spilled: Option<u8>,
}

impl<R: Read> CrlfAsLf<R> {
    /// Fill `buf` (at least two bytes) with the next bytes, CRLF → LF.
    fn read_some(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            let start = usize::from(self.held_cr);
            let n = self.inner.read(&mut buf[start..])?;
            if self.held_cr {
                buf[0] = b'\r';
                self.held_cr = false;
                if n == 0 {
                    // End of input: the held `\r` is passed on as it is.
                    return Ok(1);
                }
            }
            let total = start + n;
            if total == 0 {
                return Ok(0);
            }
            let mut kept = 0;
            for i in 0..total {
                let b = buf[i];
                if b == b'\r' && i + 1 == total {
                    // Whether it is dropped depends on the next byte.
                    self.held_cr = true;
                    continue;
                }
                if b == b'\r' && buf[i + 1] == b'\n' {
                    continue;
                }
                buf[kept] = b;
                kept += 1;
            }
            if kept > 0 {
                return Ok(kept);
            }
        }
    }
}

impl<R: Read> Read for CrlfAsLf<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let Some(slot) = buf.first_mut() else { return Ok(0) };
        if let Some(b) = self.spilled.take() {
            *slot = b;
            return Ok(1);
        }
        if buf.len() >= 2 {
            return self.read_some(buf);
        }
        // A buffer of one byte (the csv reader asks for kilobytes): read through two and
        // keep the second for the next call.
        let mut two = [0u8; 2];
        let n = self.read_some(&mut two)?;
        match buf.first_mut() {
            Some(slot) if n > 0 => {
                *slot = two[0];
                if n == 2 {
                    self.spilled = Some(two[1]);
                }
                Ok(1)
            }
            _ => Ok(0),
        }
    }
}

/// The longest line [`LogReader::open`] reads, bytes: a log line is a few hundred bytes;
/// `/dev/zero` or a binary file given as a log stops at this bound with an error.
pub const MAX_LINE_BYTES: usize = 1 << 20;

impl LogReader<crate::files::LineBound<std::fs::File>> {
    /// Open `path` for an airframe with `rotors` rotors (lines bounded by
    /// [`MAX_LINE_BYTES`]).
    pub fn open(path: &str, rotors: usize) -> Result<Self, LogError> {
        let file =
            std::fs::File::open(path).map_err(|e| LogError::Read { path: path.into(), message: e.to_string() })?;
        LogReader::new(path, crate::files::LineBound::new(file, MAX_LINE_BYTES), rotors)
    }
}

impl<R: Read> LogReader<R> {
    /// Read the header from `input`; `path` names it in messages.
    pub fn new(path: &str, input: R, rotors: usize) -> Result<Self, LogError> {
        let input = CrlfAsLf { inner: input, held_cr: false, spilled: None };
        let mut reader = csv::ReaderBuilder::new().has_headers(true).flexible(false).from_reader(input);
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| LogError::Read { path: path.into(), message: e.to_string() })?
            .iter()
            .map(|s| s.trim().to_string())
            .collect();
        let refs: Vec<&str> = header.iter().map(String::as_str).collect();
        let columns = LogColumns::from_header(path, &refs, rotors)?;
        let n = columns.commanded.len();
        Ok(LogReader {
            path: path.into(),
            reader,
            header,
            columns,
            record: csv::StringRecord::new(),
            line: 1,
            last_time: None,
            commanded: vec![0.0; n],
            attitude: AttitudeCheck::default(),
        })
    }

    /// The columns found.
    pub fn columns(&self) -> &LogColumns {
        &self.columns
    }

    /// Whether the log has commanded speeds (`cmd1 … cmdn`).
    pub fn has_commands(&self) -> bool {
        !self.columns.commanded.is_empty()
    }

    /// The commanded effect `W̄_i = cmd_i²` of the last [`Row::Sample`].
    pub fn commanded_effect(&self) -> &[f64] {
        &self.commanded
    }

    /// 1-based line number of the last row read.
    pub fn line(&self) -> u64 {
        self.line
    }

    /// The next row, `None` at the end of the file.
    pub fn next_row(&mut self) -> Result<Option<Row>, LogError> {
        let more = self
            .reader
            .read_record(&mut self.record)
            .map_err(|e| LogError::Read { path: self.path.clone(), message: e.to_string() })?;
        if !more {
            return Ok(None);
        }
        self.line = self.record.position().map_or(self.line + 1, |p| p.line());
        let t = match self.value(self.columns.time, "a time in s")? {
            Some(t) => t,
            None => return Ok(Some(self.missing(f64::NAN, "t".into()))),
        };
        let mut s = [0.0; 15];
        for k in 0..15 {
            match self.value(self.columns.state[k], "a number")? {
                Some(v) if k < 6 && v.abs() > MAX_RATE_OR_SPEED => {
                    let expected = if k < 3 { "a body rate within ±1e6 rad/s" } else { "a velocity within ±1e6 m/s" };
                    return Err(self.bad(self.columns.state[k], expected));
                }
                Some(v) => s[k] = v,
                None => return Ok(Some(self.missing(t, STATE_COLUMNS[k].into()))),
            }
        }
        for k in 0..self.columns.commanded.len() {
            match self.value(self.columns.commanded[k], "a rotor speed in rad/s")? {
                Some(v) if v < 0.0 => {
                    return Err(self.bad(self.columns.commanded[k], "a rotor speed >= 0 rad/s"));
                }
                Some(v) if v > MAX_ROTOR_SPEED => {
                    return Err(self.bad(self.columns.commanded[k], "a rotor speed of at most 1e6 rad/s"));
                }
                Some(v) => self.commanded[k] = v * v,
                None => return Ok(Some(self.missing(t, format!("cmd{}", k + 1)))),
            }
        }
        if let Some(previous) = self.last_time {
            if t <= previous {
                return Err(LogError::TimeNotIncreasing { path: self.path.clone(), line: self.line, previous, got: t });
            }
        }
        let rotation = Matrix3::new(s[6], s[7], s[8], s[9], s[10], s[11], s[12], s[13], s[14]);
        if (rotation.transpose() * rotation - Matrix3::identity()).abs().max() > ROTATION_TOLERANCE
            || rotation.determinant() < 0.0
        {
            return Err(self.bad(
                self.columns.state[6],
                "r11..r33 to form a rotation matrix (orthonormal to 1e-3, det +1), row by row",
            ));
        }
        self.last_time = Some(t);
        let omega = Vector3::new(s[0], s[1], s[2]);
        if let Some((turns, as_written, transposed)) = self.attitude.update(t, &omega, &rotation) {
            return Err(LogError::TransposedRotation {
                path: self.path.clone(),
                line: self.line,
                turns,
                turn: TURN_ANGLE,
                as_written,
                transposed,
            });
        }
        Ok(Some(Row::Sample { t, omega, velocity: Vector3::new(s[3], s[4], s[5]), rotation }))
    }

    /// A skipped row: the attitude check starts a new turn after it.
    fn missing(&mut self, t: f64, column: String) -> Row {
        self.attitude.restart();
        Row::Missing { t, column }
    }

    fn bad(&self, index: usize, expected: &'static str) -> LogError {
        LogError::BadValue {
            path: self.path.clone(),
            line: self.line,
            column: self.header[index].clone(),
            expected,
            value: self.record.get(index).unwrap_or("").trim().to_string(),
        }
    }

    /// The value at `index`: `Some(finite)`, `None` for empty/NaN/inf, error otherwise.
    fn value(&self, index: usize, expected: &'static str) -> Result<Option<f64>, LogError> {
        let text = self.record.get(index).unwrap_or("").trim();
        if text.is_empty() {
            return Ok(None);
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            // A number written out that does not fit in f64 (`1e400`) is an error; only a
            // spelt-out `inf`/`infinity`/`NaN` marks a missing value.
            Ok(_) if !text.to_ascii_lowercase().contains("inf") && !text.to_ascii_lowercase().contains("nan") => {
                Err(self.bad(index, "a number within the range of f64 (this one overflows)"))
            }
            Ok(_) => Ok(None),
            Err(_) => Err(self.bad(index, expected)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// Hands out its bytes in pieces of the given sizes, in turn.
    struct Pieces<'a> {
        bytes: &'a [u8],
        sizes: Vec<usize>,
        next: usize,
    }

    impl Read for Pieces<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let size = self.sizes[self.next % self.sizes.len()].min(buf.len()).min(self.bytes.len());
            self.next += 1;
            buf[..size].copy_from_slice(&self.bytes[..size]);
            self.bytes = &self.bytes[size..];
            Ok(size)
        }
    }

    fn through_crlf_as_lf(bytes: &[u8], sizes: Vec<usize>, read_size: usize) -> Vec<u8> {
        let mut r = CrlfAsLf { inner: Pieces { bytes, sizes, next: 0 }, held_cr: false, spilled: None };
        let (mut out, mut buf) = (Vec::new(), vec![0u8; read_size]);
        loop {
            let n = r.read(&mut buf).expect("in memory");
            if n == 0 {
                return out;
            }
            out.extend_from_slice(&buf[..n]);
        }
    }

    #[test]
    fn crlf_as_lf_drops_exactly_the_cr_of_each_crlf_however_the_input_is_cut() {
        let cases: [&[u8]; 6] = [b"a,b\r\n1,2\r\n", b"\r\r\n\r", b"x\ry\r\n\n\r\n", b"\r", b"", b"\n\r\n\r\r"];
        for bytes in cases {
            let text = String::from_utf8(bytes.to_vec()).expect("ascii");
            let expected = text.replace("\r\n", "\n").into_bytes();
            for sizes in [vec![1], vec![2], vec![1, 3], vec![7], vec![3, 1, 2]] {
                for read_size in [1, 2, 3, 64] {
                    let got = through_crlf_as_lf(bytes, sizes.clone(), read_size);
                    assert_eq!(got, expected, "{text:?} in pieces {sizes:?}, reads of {read_size}");
                }
            }
        }
    }

    #[test]
    fn a_crlf_log_names_the_same_lines_as_the_lf_one() {
        let row = "0.0,0,0,0,0,0,0,1,0,0,0,1,0,0,0,1";
        for bad_line in 2..6 {
            let lines: Vec<String> = (0..5)
                .map(|k| {
                    if k + 2 == bad_line {
                        row.replacen("0.0", "zz", 1)
                    } else {
                        row.replacen("0.0", &format!("{k}"), 1)
                    }
                })
                .collect();
            let lf = format!("{HEADER}\n{}\n", lines.join("\n"));
            let crlf = lf.replace('\n', "\r\n");
            let mut messages = Vec::new();
            for text in [&lf, &crlf] {
                let mut r = LogReader::new("log.csv", Cursor::new(text.as_bytes()), 0).expect("header");
                let e = loop {
                    match r.next_row() {
                        Err(e) => break e.to_string(),
                        Ok(Some(_)) => {}
                        Ok(None) => panic!("no error found"),
                    }
                };
                messages.push(e);
            }
            assert_eq!(messages[0], messages[1]);
            assert!(messages[0].contains(&format!("line {bad_line},")), "{}", messages[0]);
        }
    }

    const HEADER: &str = "t,wx,wy,wz,vx,vy,vz,r11,r12,r13,r21,r22,r23,r31,r32,r33";

    fn reader(text: &str, rotors: usize) -> Result<LogReader<&[u8]>, LogError> {
        LogReader::new("log.csv", text.as_bytes(), rotors)
    }

    #[test]
    fn header_problems_name_the_column() {
        let e = reader("t,wx,wy,vx,vy,vz,r11,r12,r13,r21,r22,r23,r31,r32,r33\n", 6).err().unwrap();
        assert_eq!(e.to_string(), "log.csv: column `wz` is missing; expected rad/s (body FRD)");
        let deg = HEADER.replace("wx,", "wx_deg,");
        let e = reader(&format!("{deg}\n"), 6).err().unwrap();
        assert_eq!(e.to_string(), "log.csv: column `wx_deg`: unknown unit; expected column `wx` in rad/s (body FRD)");
        let e = reader(&format!("{HEADER},cmd1,cmd2,cmd3,cmd4\n"), 6).err().unwrap();
        assert!(e.to_string().contains("cmd1..cmd4: expected cmd1..cmd6"), "{e}");
        let e = reader(&format!("{HEADER},cmd1,cmd2,cmd4,cmd5,cmd6,cmd3,cmd3\n"), 6).err().unwrap();
        assert!(matches!(e, LogError::DuplicateColumn { .. }), "{e}");
        let e = reader(&format!("{HEADER},cmd1,cmd2,cmd4,cmd5,cmd6\n"), 6).err().unwrap();
        assert!(e.to_string().contains("(cmd3 is missing)"), "{e}");
        // Extra columns and any order are fine.
        let shuffled = "r33,x,t,wz,wy,wx,vz,vy,vx,r11,r12,r13,r21,r22,r23,r31,r32,cmd2,cmd1";
        let text = format!("{shuffled}\n");
        let r = reader(&text, 2).unwrap();
        assert_eq!(r.columns().time, 2);
        assert_eq!(r.columns().commanded, vec![18, 17]);
    }

    /// A log of `seconds` at 100 Hz turning with varying body rates (roll, pitch and yaw,
    /// from a 40° heading), the attitude written with a deterministic pseudo-random error of
    /// up to `noise` rad about each axis (the paper's attitude noise is σ = 0.01 rad), and
    /// transposed if `transpose`; `negate` flips the sign of the logged body rates.
    fn turning_log(seconds: f64, noise: f64, transpose: bool, negate: bool) -> String {
        use crate::geometry::exp_so3;
        let dt = 0.01;
        let mut r = exp_so3(&Vector3::new(0.0, 0.0, 40f64.to_radians()));
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut text = format!("{HEADER}\n");
        for k in 0..(seconds / dt) as usize {
            let t = k as f64 * dt;
            let w = Vector3::new(0.4 * (0.9 * t).sin(), 0.3 * (0.6 * t).cos(), 0.25);
            let logged = r * exp_so3(&Vector3::new(uniform(), uniform(), uniform()).scale(noise));
            let m = if transpose { logged.transpose() } else { logged };
            let w_logged = if negate { -w } else { w };
            text += &format!("{t},{},{},{},0,0,0", w_logged.x, w_logged.y, w_logged.z);
            for i in 0..3 {
                for j in 0..3 {
                    text += &format!(",{}", m[(i, j)]);
                }
            }
            text += "\n";
            r *= exp_so3(&(w * dt));
        }
        text
    }

    /// Every row of `text`, or the first error.
    fn read_all(text: &str) -> Result<usize, LogError> {
        let mut r = reader(text, 0).expect("header");
        let mut n = 0;
        while r.next_row()?.is_some() {
            n += 1;
        }
        Ok(n)
    }

    /// The transpose of a rotation is a rotation: the kinematic check catches it (and body
    /// rates of the wrong sign) after a few turns, never a correct log, noisy or not.
    #[test]
    fn a_transposed_attitude_is_caught_by_the_kinematics_and_a_correct_one_never() {
        for noise in [0.0, 0.01, 0.02] {
            assert_eq!(read_all(&turning_log(30.0, noise, false, false)).expect("a correct log"), 3000);
            for (transpose, negate) in [(true, false), (false, true)] {
                match read_all(&turning_log(30.0, noise, transpose, negate)) {
                    Err(LogError::TransposedRotation { line, turns, as_written, transposed, .. }) => {
                        assert_eq!(turns, TURNS_TO_DECIDE, "decided as soon as allowed");
                        assert!(line < 1000, "line {line}");
                        assert!(as_written > TRANSPOSED_RATIO * transposed, "{as_written} vs {transposed}");
                    }
                    other => panic!("noise {noise}, transposed {transpose}, negated {negate}: {other:?}"),
                }
            }
        }
        // A skipped row restarts the turn: no false alarm across it.
        let text = turning_log(30.0, 0.01, false, false);
        let holed: String = text
            .lines()
            .enumerate()
            .map(|(i, l)| if i % 37 == 0 && i > 0 { l.replacen(",0,0,0,", ",0,NaN,0,", 1) } else { l.to_string() } + "\n")
            .collect();
        assert!(read_all(&holed).is_ok());
    }

    #[test]
    fn rows_are_checked_and_missing_values_skipped() {
        let id = "1,0,0,0,1,0,0,0,1";
        let text = format!(
            "{HEADER}\n0,0.1,0,0,1,2,3,{id}\n0.001,NaN,0,0,1,2,3,{id}\n0.002,,0,0,1,2,3,{id}\n0.003,0.1,0,0,1,2,3,{id}\n0.003,0.1,0,0,1,2,3,{id}\n"
        );
        let mut r = reader(&text, 6).unwrap();
        assert!(matches!(r.next_row().unwrap(), Some(Row::Sample { .. })));
        assert_eq!(r.next_row().unwrap(), Some(Row::Missing { t: 0.001, column: "wx".into() }));
        assert_eq!(r.next_row().unwrap(), Some(Row::Missing { t: 0.002, column: "wx".into() }));
        assert!(matches!(r.next_row().unwrap(), Some(Row::Sample { .. })));
        let e = r.next_row().unwrap_err();
        assert_eq!(
            e.to_string(),
            "log.csv: line 6, column `t`: expected a time after 0.003 s (strictly increasing), got 0.003 s"
        );
        let bad = format!("{HEADER}\n0,abc,0,0,1,2,3,{id}\n");
        let e = reader(&bad, 6).unwrap().next_row().unwrap_err();
        assert_eq!(e.to_string(), "log.csv: line 2, column `wx`: expected a number, got `abc`");
        let huge = format!("{HEADER}\n0,1e400,0,0,1,2,3,{id}\n");
        let e = reader(&huge, 6).unwrap().next_row().unwrap_err();
        assert_eq!(
            e.to_string(),
            "log.csv: line 2, column `wx`: expected a number within the range of f64 (this one overflows), got `1e400`"
        );
        let fast = format!("{HEADER}\n0,0,0,0,2e6,2,3,{id}\n");
        let e = reader(&fast, 6).unwrap().next_row().unwrap_err();
        assert!(e.to_string().contains("line 2, column `vx`: expected a velocity within ±1e6 m/s"), "{e}");
        let cmd = format!("{HEADER},cmd1,cmd2\n0,0,0,0,1,2,3,{id},400,1e200\n");
        let e = reader(&cmd, 2).unwrap().next_row().unwrap_err();
        assert!(
            e.to_string().contains("line 2, column `cmd2`: expected a rotor speed of at most 1e6 rad/s, got `1e200`"),
            "{e}"
        );
        let same = reader(&format!("{HEADER},cmd1,cmd2,cmd01\n"), 2).err().unwrap();
        assert_eq!(
            same.to_string(),
            "log.csv: columns `cmd1` and `cmd01` both name rotor 1's commanded speed; expected one cmd column per rotor"
        );
        let degrees = format!("{HEADER}\n0,0,0,0,0,0,0,90,0,0,0,1,0,0,0,1\n");
        let e = reader(&degrees, 6).unwrap().next_row().unwrap_err();
        assert!(e.to_string().contains("line 2, column `r11`: expected r11..r33 to form a rotation"), "{e}");
    }
}
