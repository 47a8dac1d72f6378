//! Running a [`Simulation`] for a duration while recording what the outputs need:
//! the time series (at the output rate), the flight log (every step, in the
//! identifier's log format) and the summary metrics, all in one pass.
//!
//! Two ways: [`run`] keeps every row in memory (buffers reserved before the loop, for
//! tests and the paper's metrics); [`stream`] hands each row to a [`RecordSink`] (the
//! CSV files of `simulation::output`, feature `formats`) and keeps only a decimated copy of the time series
//! (at most [`MAX_PLOT_ROWS`] rows, for the plots) and the last `alpha_window` seconds
//! of `α̂`, so its memory does not grow with the flight. Neither allocates per step.

use crate::allocation::reduced::AttitudeMode;
use std::time::Instant;

use nalgebra::Matrix3;
#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use thiserror::Error;

use crate::simulation::runner::{FaultTolerance, Reference, RunOutcome, Simulation, SimulationError};

/// Most rows of the decimated time series [`stream`] keeps for the plots.
pub const MAX_PLOT_ROWS: usize = 10_000;

/// What labels a run's summary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunLabels<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Whether the fault-tolerance loop runs.
    pub ftc: bool,
    /// Seed of the sensor noise.
    pub seed: u64,
}

/// Where [`stream`] sends the rows as they are recorded.
pub trait RecordSink {
    /// One time-series row ([`timeseries_columns`]).
    fn timeseries_row(&mut self, row: &[f64]) -> std::io::Result<()>;
    /// One flight-log row ([`flight_log_columns`]; only if `RecordOptions::flight_log`).
    fn flight_log_row(&mut self, row: &[f64]) -> std::io::Result<()>;
}

/// Why a streamed run stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The simulation could not go on.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The sink could not take a row (e.g. the disk is full).
    #[error("cannot write a recorded row: {0}")]
    Sink(#[from] std::io::Error),
}

#[cfg(feature = "serde")]
fn one_based<S: serde::Serializer>(rotor: &Option<usize>, s: S) -> Result<S::Ok, S::Error> {
    match rotor {
        Some(r) => s.serialize_some(&(r + 1)),
        None => s.serialize_none(),
    }
}

/// The inverse of `one_based`: `summary.json`'s 1-based rotor back to the library's
/// 0-based index (a rotor 0 in the file is an error).
#[cfg(feature = "serde")]
fn from_one_based<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    match <Option<usize> as serde::Deserialize>::deserialize(d)? {
        Some(0) => Err(serde::de::Error::custom("rotor numbers in summary.json start at 1")),
        Some(r) => Ok(Some(r - 1)),
        None => Ok(None),
    }
}

#[cfg(feature = "serde")]
fn all_one_based<S: serde::Serializer>(rotors: &[usize], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(rotors.iter().map(|r| r + 1))
}

/// The inverse of `all_one_based` (a rotor 0 in the file is an error).
#[cfg(feature = "serde")]
fn all_from_one_based<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<usize>, D::Error> {
    let rotors = <Vec<usize> as serde::Deserialize>::deserialize(d)?;
    if rotors.contains(&0) {
        return Err(serde::de::Error::custom("rotor numbers in summary.json start at 1"));
    }
    Ok(rotors.into_iter().map(|r| r - 1).collect())
}

/// How to run and what to record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordOptions {
    /// Simulated time to run, s.
    pub duration: f64,
    /// Rows of the time series per simulated second (at most one per step).
    pub output_rate: f64,
    /// Record the flight log (every step).
    pub flight_log: bool,
    /// Window at the end of the run over which `alpha_hat` is averaged, s (5 for the paper's claims).
    pub alpha_window: f64,
}

/// The summary of a run (`summary.json`). Rotor numbers are 0-based here and 1-based
/// in the JSON.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[non_exhaustive]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Whether the fault-tolerance loop ran.
    pub ftc: bool,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the loop (with recording), s.
    pub wall_time_s: f64,
    /// Time of the first injected fault, s (null without faults).
    pub fault_time_s: Option<f64>,
    /// Rotor the fault-tolerance loop isolated, 0-based (1-based in `summary.json`;
    /// null if none or no FTC).
    #[cfg_attr(feature = "serde", serde(serialize_with = "one_based", deserialize_with = "from_one_based"))]
    pub isolated_rotor: Option<usize>,
    /// Every rotor the first declaration names, 0-based (1-based in `summary.json`):
    /// `[isolated_rotor]`, both rotors of a parallel pair declared as one (`[5, 7]`), or
    /// empty. Absent in older files (read as empty).
    #[cfg_attr(
        feature = "serde",
        serde(default, serialize_with = "all_one_based", deserialize_with = "all_from_one_based")
    )]
    pub isolated_rotors: Vec<usize>,
    /// Mean `α̂_i` per rotor over the last `alpha_window` seconds (null without FTC).
    pub alpha_hat: Option<Vec<f64>>,
    /// When the fault was first declared, s (null if never or no FTC).
    pub detection_time_s: Option<f64>,
    /// RMS of `|p − p_d|` over the whole run (every step), m.
    pub pos_rmse_m: f64,
    /// RMS of `|p − p_d|` from the first fault on, m (null without faults or if the run
    /// ended before it).
    pub pos_rmse_after_fault_m: Option<f64>,
    /// Largest `|p − p_d|` from the first fault on, m.
    pub max_pos_err_after_fault_m: Option<f64>,
    /// Largest `|p − p_d|` over the whole run, m.
    pub max_pos_err_m: f64,
    /// The position error exceeded 50 m or the state became non-finite; the run stopped.
    pub diverged: bool,
    /// When it stopped, s (null if it completed).
    pub diverged_at_s: Option<f64>,
}

/// Everything recorded in a run.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Record {
    /// Column names of [`Record::timeseries`].
    pub timeseries_columns: Vec<String>,
    /// Time-series rows, row-major.
    pub timeseries: Vec<f64>,
    /// Column names of [`Record::flight_log`].
    pub flight_log_columns: Vec<String>,
    /// Flight-log rows, row-major (empty if not recorded).
    pub flight_log: Vec<f64>,
    /// The summary.
    pub summary: Summary,
}

impl Record {
    /// Number of time-series rows.
    pub fn timeseries_rows(&self) -> usize {
        self.timeseries.len() / self.timeseries_columns.len()
    }

    /// Column `name` of the time series, if there is one.
    pub fn timeseries_column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.timeseries_columns.iter().position(|x| x == name)?;
        let w = self.timeseries_columns.len();
        Some(self.timeseries.chunks_exact(w).map(|r| r[c]).collect())
    }
}

/// Column names of the time series for `n` rotors (see `docs/src/simulation.md`):
/// `t`, true position `x y z`, reference `x_ref y_ref z_ref`, velocity `vx vy vz`,
/// attitude `roll_deg pitch_deg yaw_deg` (Z-Y-X Euler angles of `R`), body rates
/// `p q r`, commanded wrench `tau_x_cmd tau_y_cmd tau_z_cmd thrust_cmd`,
/// `cmd_speed_i`, actual `speed_i`, true `alpha_i`, identified wrench
/// `tau_x_id tau_y_id tau_z_id thrust_id` and `alpha_hat_i` (NaN while no
/// fault-tolerance loop provides them), `pos_err`, and the simulator's true wrench
/// `tau_x_true tau_y_true tau_z_true thrust_true` ([`Simulation::true_wrench`], true
/// units: `A_true W` with the faults) and the true wind at the vehicle `wind_x wind_y
/// wind_z` (m/s, world), then the attitude law `reduced` (1 while the controller gives up
/// yaw, [`crate::allocation::reduced`], else 0) and the thrust axis `thrust_axis_x
/// thrust_axis_y thrust_axis_z` (`−R e₃`, world, z down: `(0, 0, −1)` level), appended
/// last so the earlier columns keep their places.
pub fn timeseries_columns(n: usize) -> Vec<String> {
    let mut c: Vec<String> = [
        "t",
        "x",
        "y",
        "z",
        "x_ref",
        "y_ref",
        "z_ref",
        "vx",
        "vy",
        "vz",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "p",
        "q",
        "r",
        "tau_x_cmd",
        "tau_y_cmd",
        "tau_z_cmd",
        "thrust_cmd",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for prefix in ["cmd_speed", "speed", "alpha"] {
        c.extend((1..=n).map(|i| format!("{prefix}_{i}")));
    }
    c.extend(["tau_x_id", "tau_y_id", "tau_z_id", "thrust_id"].iter().map(|s| s.to_string()));
    c.extend((1..=n).map(|i| format!("alpha_hat_{i}")));
    c.push("pos_err".into());
    c.extend(["tau_x_true", "tau_y_true", "tau_z_true", "thrust_true"].iter().map(|s| s.to_string()));
    c.extend(["wind_x", "wind_y", "wind_z"].iter().map(|s| s.to_string()));
    c.extend(["reduced", "thrust_axis_x", "thrust_axis_y", "thrust_axis_z"].iter().map(|s| s.to_string()));
    c
}

/// Column names of the flight log, the identifier's log format:
/// `t,wx,wy,wz,vx,vy,vz,r11,r12,r13,r21,…,r33,cmd1,…,cmdn,ax,ay,az` — measured (noisy,
/// delayed) body rates, world velocity and attitude (row-major), the commanded rotor
/// speeds, and the accelerometer's specific force (m/s², body).
pub fn flight_log_columns(n: usize) -> Vec<String> {
    let mut c: Vec<String> = ["t", "wx", "wy", "wz", "vx", "vy", "vz"].iter().map(|s| s.to_string()).collect();
    for i in 1..=3 {
        for j in 1..=3 {
            c.push(format!("r{i}{j}"));
        }
    }
    c.extend((1..=n).map(|i| format!("cmd{i}")));
    c.extend(["ax", "ay", "az"].iter().map(|s| s.to_string()));
    c
}

/// Z-Y-X Euler angles `(roll, pitch, yaw)` of `R` in degrees.
pub fn euler_deg(r: &Matrix3<f64>) -> [f64; 3] {
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let pitch = -r[(2, 0)].clamp(-1.0, 1.0).asin();
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()]
}

/// Where the rows of a run go: everything into memory, or to a sink.
enum Rows<'a> {
    Memory { timeseries: &'a mut Vec<f64>, flight_log: &'a mut Vec<f64> },
    Sink { sink: &'a mut dyn RecordSink, row: Vec<f64>, plot: &'a mut Vec<f64>, keep_every: u64, last_kept: bool },
}

impl Rows<'_> {
    fn timeseries<R: Reference, F: FaultTolerance>(
        &mut self,
        sim: &Simulation<R, F>,
        index: u64,
        window: &mut AlphaWindow,
    ) -> std::io::Result<()> {
        match self {
            Rows::Memory { timeseries, .. } => {
                let start = timeseries.len();
                push_timeseries_row(sim, timeseries);
                window.push(&timeseries[start..]);
            }
            Rows::Sink { sink, row, plot, keep_every, last_kept } => {
                row.clear();
                push_timeseries_row(sim, row);
                window.push(row);
                sink.timeseries_row(row)?;
                *last_kept = index.is_multiple_of(*keep_every);
                if *last_kept {
                    plot.extend_from_slice(row);
                }
            }
        }
        Ok(())
    }

    fn flight_log<R: Reference, F: FaultTolerance>(&mut self, sim: &Simulation<R, F>) -> std::io::Result<()> {
        match self {
            Rows::Memory { flight_log, .. } => push_flight_log_row(sim, flight_log),
            Rows::Sink { sink, row, .. } => {
                row.clear();
                push_flight_log_row(sim, row);
                sink.flight_log_row(row)?;
            }
        }
        Ok(())
    }

    /// The decimated copy always ends with the last row.
    fn finish(&mut self) {
        if let Rows::Sink { row, plot, last_kept: false, .. } = self {
            plot.extend_from_slice(row);
        }
    }
}

/// The `α̂` columns of the time-series rows of the last `alpha_window` seconds (a ring
/// sized once: the rows are `every · h` apart).
struct AlphaWindow {
    first: usize,
    n: usize,
    capacity: usize,
    /// `(t, α̂_1..n)` per row.
    rows: Vec<f64>,
    next: usize,
    len: usize,
}

impl AlphaWindow {
    fn new(first: usize, n: usize, capacity: usize) -> Self {
        AlphaWindow { first, n, capacity, rows: vec![0.0; capacity * (n + 1)], next: 0, len: 0 }
    }

    fn push(&mut self, row: &[f64]) {
        let w = self.n + 1;
        let slot = &mut self.rows[self.next * w..(self.next + 1) * w];
        slot[0] = row[0];
        slot[1..].copy_from_slice(&row[self.first..self.first + self.n]);
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Mean of the finite `α̂_i` per rotor over rows with `t ≥ from` (NaN if none).
    fn means(&self, from: f64) -> Vec<f64> {
        let w = self.n + 1;
        (0..self.n)
            .map(|i| {
                let (mut sum, mut count) = (0.0, 0u64);
                for r in self.rows.chunks_exact(w).take(self.len) {
                    if r[0] >= from && r[1 + i].is_finite() {
                        sum += r[1 + i];
                        count += 1;
                    }
                }
                if count == 0 {
                    f64::NAN
                } else {
                    sum / count as f64
                }
            })
            .collect()
    }
}

fn push_timeseries_row<R: Reference, F: FaultTolerance>(sim: &Simulation<R, F>, out: &mut Vec<f64>) {
    let n = sim.motors().len();
    let t = sim.time();
    let x = sim.state();
    let target = sim.reference().target(t);
    out.push(t);
    out.extend(x.position.iter());
    out.extend(target.position.iter());
    out.extend(x.velocity.iter());
    out.extend(euler_deg(&x.attitude));
    out.extend(x.angular_velocity.iter());
    out.extend(sim.controller().wrench());
    out.extend(sim.controller().commanded_speed());
    out.extend(sim.motors().speeds());
    out.extend(sim.motors().fault_factors());
    let ftc = sim.fault_tolerance();
    out.extend(ftc.identified_wrench().unwrap_or([f64::NAN; 4]));
    match ftc.fault_factors() {
        Some(a) if a.len() == n => out.extend(a),
        _ => out.extend((0..n).map(|_| f64::NAN)),
    }
    out.push((x.position - target.position).norm());
    out.extend(sim.true_wrench());
    out.extend(sim.wind().iter());
    out.push(if sim.controller().mode() == AttitudeMode::Reduced { 1.0 } else { 0.0 });
    out.extend((-x.attitude.column(2)).iter());
}

fn push_flight_log_row<R: Reference, F: FaultTolerance>(sim: &Simulation<R, F>, out: &mut Vec<f64>) {
    let m = sim.measurement();
    out.push(m.time);
    out.extend(m.angular_velocity.iter());
    out.extend(m.velocity.iter());
    for i in 0..3 {
        for j in 0..3 {
            out.push(m.attitude[(i, j)]);
        }
    }
    out.extend(sim.controller().commanded_speed());
    out.extend(m.specific_force.iter());
}

/// Run `sim` for `options.duration`, keeping every row in memory; `progress(t)` is
/// called every 1000 steps with the simulated time. Stops early when the run diverges
/// ([`Simulation::divergence`]). `labels` only label the summary.
pub fn run<R: Reference, F: FaultTolerance>(
    sim: &mut Simulation<R, F>,
    options: &RecordOptions,
    labels: &RunLabels<'_>,
    progress: &mut dyn FnMut(f64),
) -> Result<Record, SimulationError> {
    let n = sim.motors().len();
    let (total_steps, every) = schedule(sim, options);
    let ts_cols = timeseries_columns(n);
    let fl_cols = flight_log_columns(n);
    let mut timeseries = Vec::with_capacity((total_steps / every + 2) as usize * ts_cols.len());
    let mut flight_log =
        Vec::with_capacity(if options.flight_log { (total_steps as usize + 1) * fl_cols.len() } else { 0 });
    let rows = Rows::Memory { timeseries: &mut timeseries, flight_log: &mut flight_log };
    let summary = drive(sim, options, labels, rows, progress).map_err(|e| match e {
        RecordError::Simulation(e) => e,
        // Invariant: memory rows never fail (a Vec push aborts on exhaustion instead).
        RecordError::Sink(_) => unreachable!("rows kept in memory cannot fail to be written"),
    })?;
    Ok(Record { timeseries_columns: ts_cols, timeseries, flight_log_columns: fl_cols, flight_log, summary })
}

/// Run `sim` like [`run`], sending every row to `sink` as it is recorded. The returned
/// [`Record`] holds the summary, an empty flight log and a **decimated** time series
/// (every `k`-th row so that at most [`MAX_PLOT_ROWS`] are kept, and always the last
/// one), for the plots. Memory stays flat whatever the duration.
pub fn stream<R: Reference, F: FaultTolerance>(
    sim: &mut Simulation<R, F>,
    options: &RecordOptions,
    labels: &RunLabels<'_>,
    sink: &mut dyn RecordSink,
    progress: &mut dyn FnMut(f64),
) -> Result<Record, RecordError> {
    let n = sim.motors().len();
    let (total_steps, every) = schedule(sim, options);
    let ts_cols = timeseries_columns(n);
    let fl_cols = flight_log_columns(n);
    let rows_total = total_steps / every + 2;
    let keep_every = rows_total.div_ceil(MAX_PLOT_ROWS as u64 - 1).max(1);
    let mut plot = Vec::with_capacity((rows_total / keep_every + 2) as usize * ts_cols.len());
    let row = Vec::with_capacity(ts_cols.len().max(fl_cols.len()));
    let rows = Rows::Sink { sink, row, plot: &mut plot, keep_every, last_kept: true };
    let summary = drive(sim, options, labels, rows, progress)?;
    Ok(Record {
        timeseries_columns: ts_cols,
        timeseries: plot,
        flight_log_columns: fl_cols,
        flight_log: Vec::new(),
        summary,
    })
}

/// `(steps to run, steps between time-series rows)`.
fn schedule<R: Reference, F: FaultTolerance>(sim: &Simulation<R, F>, options: &RecordOptions) -> (u64, u64) {
    let h = sim.step_size();
    let total_steps = (options.duration / h).round().max(0.0) as u64;
    let every = ((1.0 / (options.output_rate * h)).round() as u64).max(1);
    (total_steps, every)
}

/// The one pass: step, record, accumulate the summary.
fn drive<R: Reference, F: FaultTolerance>(
    sim: &mut Simulation<R, F>,
    options: &RecordOptions,
    labels: &RunLabels<'_>,
    mut rows: Rows<'_>,
    progress: &mut dyn FnMut(f64),
) -> Result<Summary, RecordError> {
    let n = sim.motors().len();
    let h = sim.step_size();
    let (total_steps, every) = schedule(sim, options);
    let ts_cols = timeseries_columns(n);
    let first_alpha = ts_cols.iter().position(|c| c == "alpha_hat_1").unwrap_or(0);
    // Rows in the window are `every · h` apart: at most window / (every h) + 1 of them,
    // and the extra row of a divergence.
    let span = (options.alpha_window.max(0.0) / (every as f64 * h)).floor();
    let capacity = if span.is_finite() { (span as u64).min(total_steps / every + 2) + 3 } else { 3 };
    let mut window = AlphaWindow::new(first_alpha, n, capacity as usize);
    let fault_time = sim.motors().faults().first().map(|f| f.time);

    let start = Instant::now();
    let mut index = 0u64;
    rows.timeseries(sim, index, &mut window)?;
    let (mut sum_sq, mut max_err, mut count) = (0.0, 0.0f64, 0u64);
    let (mut sum_sq_after, mut max_after, mut count_after) = (0.0, 0.0f64, 0u64);
    let mut outcome = RunOutcome::Completed;
    for k in 0..total_steps {
        let t = sim.time();
        sim.step()?;
        if options.flight_log {
            rows.flight_log(sim)?;
        }
        let e = sim.position_error();
        sum_sq += e * e;
        max_err = max_err.max(e);
        count += 1;
        if fault_time.is_some_and(|tf| t >= tf) {
            sum_sq_after += e * e;
            max_after = max_after.max(e);
            count_after += 1;
        }
        if let Some(o) = sim.divergence() {
            outcome = o;
            index += 1;
            rows.timeseries(sim, index, &mut window)?;
            break;
        }
        if (k + 1) % every == 0 {
            index += 1;
            rows.timeseries(sim, index, &mut window)?;
        }
        if (k + 1) % 1000 == 0 {
            progress(sim.time());
        }
    }
    rows.finish();
    let wall = start.elapsed().as_secs_f64();

    let ftc = sim.fault_tolerance();
    let t_last = sim.time();
    let alpha_hat = ftc.fault_factors().map(|_| window.means(t_last - options.alpha_window));
    let rms = |s: f64, c: u64| if c > 0 { (s / c as f64).sqrt() } else { 0.0 };
    Ok(Summary {
        scenario: labels.scenario.to_string(),
        ftc: labels.ftc,
        seed: labels.seed,
        steps: sim.steps(),
        sim_time_s: t_last,
        wall_time_s: wall,
        fault_time_s: fault_time,
        isolated_rotor: ftc.isolated_rotor(),
        isolated_rotors: ftc.isolated_rotor().into_iter().chain(ftc.isolated_partner()).collect(),
        alpha_hat,
        detection_time_s: ftc.detection_time(),
        pos_rmse_m: rms(sum_sq, count),
        pos_rmse_after_fault_m: (count_after > 0).then(|| rms(sum_sq_after, count_after)),
        max_pos_err_after_fault_m: (count_after > 0).then_some(max_after),
        max_pos_err_m: max_err,
        diverged: matches!(outcome, RunOutcome::Diverged { .. }),
        diverged_at_s: match outcome {
            RunOutcome::Diverged { time } => Some(time),
            RunOutcome::Completed => None,
        },
    })
}
