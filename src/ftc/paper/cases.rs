//! The paper's two cases (§4) and their runs: the case list, a run with or without
//! the loop (and with either decision), the oracle reconstruction, and the metrics of a
//! run.
//!
//! Metrics (all from the recorded time series at the scenario's output rate, 100 Hz for
//! the presets, except where noted):
//!
//! - **isolated rotor**, **detection latency** (first declaration − fault time);
//! - **`α̂`**: mean ± sd over the last 5 s of the loop's running estimate of the isolated
//!   rotor (what the controller uses), and of the isolator's per-sample factor (the
//!   noisy signal of the paper's Figures 6 and 10, samples in `[0, 1]`, every step);
//! - **position RMSE** of `|p − p_d|` before the fault (`[0, t_f)`) and after it
//!   (`[t_f, end]`), **maximum deviation** after it, RMSE over the last 5 s;
//! - **rotor-speed change at the fault** (Figure 11): for each rotor, the mean speed over
//!   `[t_f + 1, t_f + 3)` minus that over `[t_f − 2, t_f)` (the second after the fault is
//!   left out: it holds the detection transient); reported as the largest absolute change
//!   of a healthy rotor and the faulty rotor's change;
//! - **stable**: the run completed without divergence (position error ≤ 50 m, finite
//!   state); **back on the path**: moreover the position error over its last 5 s stayed
//!   below [`STABLE_FINAL_ERROR_M`].

use serde::Serialize;
use thiserror::Error;

use crate::allocation::AllocationMatrix;
use crate::ftc::fault_loop::{DetectorKind, FaultTolerantLoop, FtcError};
use crate::isolation::monitor::Declaration;
use crate::simulation::output::plots::PlotError;
use crate::simulation::output::record::{self, Record, RecordOptions, RunLabels};
use crate::simulation::output::OutputError;
use crate::simulation::runner::{AllocationUpdate, FaultTolerance, NoFaultTolerance, SimulationError};
use crate::simulation::scenario::{Scenario, ScenarioError};
use crate::simulation::world::sensors::Measurement;

/// Window at the end of a run for the `α̂` statistics and the final error, s.
pub const FINAL_WINDOW_S: f64 = 5.0;

/// A stable run is back on its path when its position error over the last
/// [`FINAL_WINDOW_S`] seconds stays below this, m.
pub const STABLE_FINAL_ERROR_M: f64 = 1.0;

/// Why a case could not be run or reported.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PaperError {
    /// The scenario could not be loaded or built.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The loop could not be built.
    #[error(transparent)]
    Ftc(#[from] FtcError),
    /// The simulation refused an allocation.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// An output file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A report file could not be written.
    #[error("{path}: cannot write: {message}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

/// One of the paper's cases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperCase {
    /// Short key (`case1`), used for folder names.
    pub key: &'static str,
    /// The built-in scenario.
    pub scenario: &'static str,
    /// Title for the report.
    pub title: &'static str,
    /// The paper's claim on stability without the loop.
    pub baseline_stable_claim: bool,
    /// Where the paper states it.
    pub reference: &'static str,
    /// Why the first declaration has to wait (for the report).
    pub latency_reason: &'static str,
}

/// Case 1 (§4.1) and case 2 (§4.2).
pub const CASES: [PaperCase; 2] = [
    PaperCase {
        key: "case1",
        scenario: "paper-case1",
        title: "Case 1: hexarotor, minimum snap, rotor 1 → α = 0.3 at 10 s (§4.1, Figures 3–6)",
        baseline_stable_claim: false,
        reference: "§4.1: \"the vehicle cannot be stabilized when the fault occurs in the case no fault-tolerant control scheme is used\"",
        latency_reason: "rotor 4, diametrically opposite rotor 1 and spinning the other way, has a torque column exactly the negative of \
                         rotor 1's, so only the thrust component of the deficit tells \"rotor 1 lost effect\" from \"rotor 4 gained it\"",
    },
    PaperCase {
        key: "case2",
        scenario: "paper-case2",
        title: "Case 2: X8 octorotor (corrected eq. 36), circle, rotor 1 → α = 0.4 at 14 s (§4.2, Figures 7–11)",
        baseline_stable_claim: true,
        reference: "§4.2: \"the baseline controller itself can stabilize the vehicle when the fault occurs\"",
        latency_reason: "the hypotheses separate with a confidence above the threshold only once the thrust component of the \
                         deficit has come through",
    },
];

/// A reference hook that knows the injected faults: at each fault time it installs the
/// exact reconstruction `A_model Λ` (eq. 34 with the true factors). Not a fault-tolerant
/// scheme (it reads the fault schedule), but the best any isolator could do: the report
/// uses it to separate the cost of detection latency from that of the fault itself.
#[derive(Debug, Clone)]
pub struct OracleReconstruction {
    schedule: Vec<(f64, AllocationMatrix)>,
    next: usize,
}

impl OracleReconstruction {
    /// The oracle for `scenario`'s faults, on its model allocation.
    pub fn for_scenario(scenario: &Scenario) -> Self {
        let model = scenario.model_airframe().allocation_matrix();
        let n = model.rotor_count();
        let mut factors = vec![1.0; n];
        let mut faults = scenario.faults.clone();
        faults.sort_by(|a, b| a.time.total_cmp(&b.time));
        let schedule = faults
            .iter()
            .filter(|f| f.rotor < n)
            .map(|f| {
                factors[f.rotor] = f.alpha;
                (f.time, model.with_fault_factors(&factors))
            })
            .collect();
        OracleReconstruction { schedule, next: 0 }
    }
}

impl FaultTolerance for OracleReconstruction {
    fn update(&mut self, t: f64, _measured: &Measurement, _commanded: &[f64]) -> Option<AllocationUpdate> {
        let (time, a) = self.schedule.get(self.next)?;
        if t >= *time {
            self.next += 1;
            return Some(AllocationUpdate::full(a.clone()));
        }
        None
    }
}

/// One recorded run.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// With the loop.
    pub ftc: bool,
    /// The recording.
    pub record: Record,
    /// The loop's declarations (empty without the loop).
    pub declarations: Vec<Declaration>,
    /// The longest evidence run before the first declaration, s (with the loop).
    pub longest_evidence_s: Option<f64>,
    /// Per rotor: mean, sd and count of the isolator's per-sample `α̂` (relative to the
    /// healthy model) over the last [`FINAL_WINDOW_S`] seconds.
    pub sample_alpha: Vec<Option<(f64, f64, u64)>>,
    /// Why the loop stopped deciding, if it did.
    pub loop_failure: Option<String>,
    /// The factors of the controller's allocation at the end (with the loop).
    pub installed_factors: Vec<f64>,
}

impl CaseRun {
    /// A run whose hook kept no loop data (the baseline, or the oracle hook).
    pub(crate) fn without_loop_data(ftc: bool, record: Record) -> CaseRun {
        CaseRun {
            ftc,
            record,
            declarations: Vec::new(),
            longest_evidence_s: None,
            sample_alpha: Vec::new(),
            loop_failure: None,
            installed_factors: Vec::new(),
        }
    }
}

/// Run `scenario` with (`ftc`, the paper's decision [`DetectorKind::Paper`], so that the
/// reproduction stays exact) or without the loop; `progress(t)` gets the simulated time.
pub fn run_scenario(scenario: &Scenario, ftc: bool, progress: &mut dyn FnMut(f64)) -> Result<CaseRun, PaperError> {
    run_scenario_with(scenario, ftc.then_some(DetectorKind::Paper), progress)
}

/// Run `scenario` with the loop and decision `detector`, or without the loop (`None`).
pub fn run_scenario_with(
    scenario: &Scenario,
    detector: Option<DetectorKind>,
    progress: &mut dyn FnMut(f64),
) -> Result<CaseRun, PaperError> {
    let ftc = detector.is_some();
    let options = RecordOptions {
        duration: scenario.duration,
        output_rate: scenario.output_rate,
        flight_log: false,
        alpha_window: FINAL_WINDOW_S,
    };
    let labels = &RunLabels { scenario: &scenario.name, ftc, seed: scenario.seed };
    if let Some(kind) = detector {
        let mut fl =
            FaultTolerantLoop::for_scenario_with(scenario, FaultTolerantLoop::scenario_settings(scenario, kind))?;
        fl.collect_statistics_from(scenario.duration - FINAL_WINDOW_S);
        let mut sim = scenario.build(fl)?;
        let record = record::run(&mut sim, &options, labels, progress)?;
        let fl = sim.into_fault_tolerance();
        let n = scenario.airframe.rotor_count();
        Ok(CaseRun {
            ftc,
            record,
            declarations: fl.declarations().to_vec(),
            longest_evidence_s: Some(fl.longest_evidence_run()),
            sample_alpha: (0..n).map(|k| fl.statistics().mean_sd(k)).collect(),
            loop_failure: fl.failure().map(|f| f.to_string()),
            installed_factors: fl.installed_factors().to_vec(),
        })
    } else {
        let mut sim = scenario.build(NoFaultTolerance)?;
        let record = record::run(&mut sim, &options, labels, progress)?;
        Ok(CaseRun::without_loop_data(ftc, record))
    }
}

/// The metrics of one run (module docs). Rotor numbers 1-based.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct RunMetrics {
    /// With the loop.
    pub ftc: bool,
    /// First rotor declared faulty.
    pub isolated_rotor: Option<usize>,
    /// Every declaration: (rotor, time s, relative α̂, cumulative factor).
    pub declarations: Vec<(usize, f64, f64, f64)>,
    /// The faulty rotor's factor in the controller's allocation at the end.
    pub installed_factor: Option<f64>,
    /// First declaration − fault time, s.
    pub detection_latency_s: Option<f64>,
    /// Declarations before the fault (false alarms).
    pub false_alarms_before_fault: usize,
    /// Running estimate of the faulty rotor's factor over the last 5 s: mean, sd.
    pub alpha_hat_running: Option<(f64, f64)>,
    /// Per-sample isolator factor of the faulty rotor over the last 5 s: mean, sd.
    pub alpha_hat_samples: Option<(f64, f64)>,
    /// RMS position error before the fault, m.
    pub rmse_before_fault_m: f64,
    /// RMS position error from the fault on, m.
    pub rmse_after_fault_m: Option<f64>,
    /// Largest position error from the fault on, m.
    pub max_deviation_after_fault_m: Option<f64>,
    /// RMS position error over the last 5 s, m.
    pub rmse_final_m: f64,
    /// Largest position error over the last 5 s, m.
    pub max_final_m: f64,
    /// Largest |Δ mean speed| of a healthy rotor at the fault, rad/s.
    pub healthy_speed_change_rad_s: Option<f64>,
    /// The faulty rotor's Δ mean speed at the fault, rad/s.
    pub faulty_speed_change_rad_s: Option<f64>,
    /// Per rotor Δ mean speed at the fault, rad/s.
    pub speed_changes_rad_s: Vec<f64>,
    /// Diverged (position error above 50 m or a non-finite state).
    pub diverged: bool,
    /// Completed without divergence.
    pub stable: bool,
    /// Stable and final error below [`STABLE_FINAL_ERROR_M`].
    pub back_on_path: bool,
    /// The longest spurious evidence run before the first declaration, s.
    pub longest_evidence_s: Option<f64>,
    /// Steps simulated and wall time of the loop (with recording), s.
    pub steps: u64,
    /// Wall time, s.
    pub wall_time_s: f64,
}

fn mean_sd(values: &[f64]) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    Some((mean, var.sqrt()))
}

/// The metrics of `run` of `scenario` (module docs).
pub fn metrics(scenario: &Scenario, run: &CaseRun) -> RunMetrics {
    let rec = &run.record;
    let col = |name: &str| rec.timeseries_column(name).unwrap_or_default();
    let t = col("t");
    let err = col("pos_err");
    let n = scenario.airframe.rotor_count();
    let fault = scenario.faults.first().copied();
    let t_f = fault.map_or(f64::INFINITY, |f| f.time);
    let t_end = t.last().copied().unwrap_or(0.0);
    let select = |lo: f64, hi: f64, v: &[f64]| -> Vec<f64> {
        t.iter().zip(v).filter(|(ti, _)| **ti >= lo && **ti < hi).map(|(_, x)| *x).collect()
    };
    let rms =
        |v: &[f64]| if v.is_empty() { 0.0 } else { (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt() };
    let max = |v: &[f64]| v.iter().copied().fold(0.0f64, f64::max);
    let before = select(f64::NEG_INFINITY, t_f, &err);
    let after = select(t_f, f64::INFINITY, &err);
    let fin = select(t_end - FINAL_WINDOW_S, f64::INFINITY, &err);
    let faulty = fault.map(|f| f.rotor);
    let alpha_hat_running = faulty.and_then(|k| {
        let a = col(&format!("alpha_hat_{}", k + 1));
        let v: Vec<f64> =
            select(t_end - FINAL_WINDOW_S, f64::INFINITY, &a).into_iter().filter(|x| x.is_finite()).collect();
        if run.ftc {
            mean_sd(&v)
        } else {
            None
        }
    });
    let alpha_hat_samples = faulty.and_then(|k| run.sample_alpha.get(k).copied().flatten()).map(|(m, s, _)| (m, s));
    let speed_changes: Vec<f64> = if fault.is_some() && t_end >= t_f + 3.0 {
        (1..=n)
            .map(|i| {
                let s = col(&format!("speed_{i}"));
                let b = mean_sd(&select(t_f - 2.0, t_f, &s)).map_or(f64::NAN, |x| x.0);
                let a = mean_sd(&select(t_f + 1.0, t_f + 3.0, &s)).map_or(f64::NAN, |x| x.0);
                a - b
            })
            .collect()
    } else {
        Vec::new()
    };
    let healthy_speed_change = faulty.filter(|_| !speed_changes.is_empty()).map(|k| {
        speed_changes.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, d)| d.abs()).fold(0.0f64, f64::max)
    });
    let faulty_speed_change = faulty.and_then(|k| speed_changes.get(k).copied());
    let diverged = rec.summary.diverged;
    let max_final = max(&fin);
    RunMetrics {
        ftc: run.ftc,
        isolated_rotor: run.declarations.first().map(|d| d.rotor + 1),
        declarations: run.declarations.iter().map(|d| (d.rotor + 1, d.time, d.alpha, d.factor)).collect(),
        installed_factor: faulty.and_then(|k| run.installed_factors.get(k).copied()),
        detection_latency_s: run.declarations.first().filter(|_| fault.is_some()).map(|d| d.time - t_f),
        false_alarms_before_fault: run.declarations.iter().filter(|d| d.time < t_f).count(),
        alpha_hat_running,
        alpha_hat_samples,
        rmse_before_fault_m: rms(&before),
        rmse_after_fault_m: (!after.is_empty()).then(|| rms(&after)),
        max_deviation_after_fault_m: (!after.is_empty()).then(|| max(&after)),
        rmse_final_m: rms(&fin),
        max_final_m: max_final,
        healthy_speed_change_rad_s: healthy_speed_change,
        faulty_speed_change_rad_s: faulty_speed_change,
        speed_changes_rad_s: speed_changes,
        diverged,
        stable: !diverged,
        back_on_path: !diverged && max_final < STABLE_FINAL_ERROR_M,
        longest_evidence_s: run.longest_evidence_s,
        steps: rec.summary.steps,
        wall_time_s: rec.summary.wall_time_s,
    }
}
