//! The paper's two cases (§4), each with and without the fault-tolerant loop, their
//! metrics beside the paper's claims, and the report (`rotor-ftc paper`).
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

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;
use thiserror::Error;

use super::fault_loop::{DetectorKind, FaultTolerantLoop, FtcError};
use crate::allocation::AllocationMatrix;
use crate::files::{FilesError, Inputs, OutputDir};
use crate::isolation::monitor::Declaration;
use crate::simulation::output::{self, OutputError};
use crate::simulation::plots::{self, PlotError, Series};
use crate::simulation::record::{self, Record, RecordOptions, RunLabels};
use crate::simulation::runner::{AllocationUpdate, FaultTolerance, NoFaultTolerance, SimulationError};
use crate::simulation::scenario::{Scenario, ScenarioError};
use crate::simulation::sensors::Measurement;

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
            return Some(AllocationUpdate { allocation: a.clone() });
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
    fn without_loop_data(ftc: bool, record: Record) -> CaseRun {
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

/// A row of a case's claims table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// What is compared.
    pub quantity: String,
    /// What the paper says.
    pub paper: String,
    /// Measured with the loop.
    pub with_ftc: String,
    /// Measured without it.
    pub without_ftc: String,
    /// Whether the measurement agrees with the paper (null where the paper gives no number).
    pub agrees: Option<bool>,
}

/// One case of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct CaseReport {
    /// `case1` or `case2`.
    pub case: String,
    /// The scenario.
    pub scenario: String,
    /// Injected fault: rotor (1-based), α, time s.
    pub fault: Option<(usize, f64, f64)>,
    /// FTC start, s.
    pub ftc_start_s: f64,
    /// With the loop.
    pub with_ftc: RunMetrics,
    /// Without.
    pub without_ftc: RunMetrics,
    /// The claims table.
    pub claims: Vec<Claim>,
    /// Where the model here disagrees with the paper.
    pub disagreements: Vec<String>,
    /// The same case without its fault, with the loop: declarations (false alarms) and
    /// the longest spurious evidence run, s (a declaration needs the hold time).
    pub fault_free: Option<(usize, f64)>,
    /// With [`OracleReconstruction`] (exact `Â` at the fault instant): RMSE and maximum
    /// deviation after the fault, m — the floor that detection latency is measured against.
    pub oracle_after_fault_m: Option<(f64, f64)>,
    /// The same case with the loop and the sequential detector ([`DetectorKind::Glr`]),
    /// beside `with_ftc` (the paper's decision).
    pub with_glr: Option<RunMetrics>,
    /// Declarations of the sequential detector on the fault-free flight (false alarms).
    pub glr_fault_free: Option<usize>,
}

fn f3(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.3}"))
}

fn pm(x: Option<(f64, f64)>) -> String {
    x.map_or("—".into(), |(m, s)| format!("{m:.3} ± {s:.3}"))
}

fn rotor(x: Option<usize>) -> String {
    x.map_or("none".into(), |r| format!("rotor {r}"))
}

fn stable(m: &RunMetrics) -> String {
    if m.diverged {
        "no (diverged)".into()
    } else if m.back_on_path {
        format!("yes, back on the path (final-5 s max error {:.2} m)", m.max_final_m)
    } else {
        format!("yes, bounded but off the path (final-5 s max error {:.2} m)", m.max_final_m)
    }
}

/// The claims table and disagreements of one case.
pub fn case_report(case: &PaperCase, scenario: &Scenario, with: RunMetrics, without: RunMetrics) -> CaseReport {
    let fault = scenario.faults.first().copied();
    let truth = fault.map(|f| f.alpha);
    let mut claims = Vec::new();
    let mut disagreements = Vec::new();
    let fault_rotor = fault.map(|f| f.rotor + 1);
    claims.push(Claim {
        quantity: "isolated rotor".into(),
        paper: rotor(fault_rotor),
        with_ftc: rotor(with.isolated_rotor),
        without_ftc: "— (no loop)".into(),
        agrees: Some(with.isolated_rotor == fault_rotor),
    });
    let alpha_ok = with.alpha_hat_running.zip(truth).map(|((m, _), a)| (m - a).abs() <= 0.05);
    claims.push(Claim {
        quantity: "α̂ of the faulty rotor, last 5 s: running estimate (mean ± sd)".into(),
        paper: format!("{} (\"in line with the injected fault\", with estimation error)", f3(truth)),
        with_ftc: pm(with.alpha_hat_running),
        without_ftc: "—".into(),
        agrees: alpha_ok,
    });
    claims.push(Claim {
        quantity: "α̂ of the faulty rotor, last 5 s: isolator per sample (mean ± sd)".into(),
        paper: "noisy (Figures 6, 10)".into(),
        with_ftc: pm(with.alpha_hat_samples),
        without_ftc: "—".into(),
        agrees: None,
    });
    claims.push(Claim {
        quantity: "faulty rotor's factor in the controller's allocation Â at the end".into(),
        paper: f3(truth),
        with_ftc: f3(with.installed_factor),
        without_ftc: "1 (never changed)".into(),
        agrees: with.installed_factor.zip(truth).map(|(f, a)| (f - a).abs() <= 0.05),
    });
    claims.push(Claim {
        quantity: "detection latency (s)".into(),
        paper: "not stated".into(),
        with_ftc: f3(with.detection_latency_s),
        without_ftc: "—".into(),
        agrees: None,
    });
    claims.push(Claim {
        quantity: "false alarms before the fault".into(),
        paper: "none shown".into(),
        with_ftc: with.false_alarms_before_fault.to_string(),
        without_ftc: "—".into(),
        agrees: Some(with.false_alarms_before_fault == 0),
    });
    claims.push(Claim {
        quantity: "position RMSE before the fault (m)".into(),
        paper: "not stated".into(),
        with_ftc: format!("{:.3}", with.rmse_before_fault_m),
        without_ftc: format!("{:.3}", without.rmse_before_fault_m),
        agrees: None,
    });
    let rmse_claim = if case.baseline_stable_claim {
        "bigger deviation without the loop (Figures 8–9)"
    } else {
        "small with the loop, converging; unbounded without (Figures 4–5)"
    };
    let rmse_ok = match (with.rmse_after_fault_m, without.rmse_after_fault_m) {
        (Some(a), Some(b)) => Some(a < b || without.diverged),
        _ => None,
    };
    claims.push(Claim {
        quantity: "position RMSE after the fault (m)".into(),
        paper: rmse_claim.into(),
        with_ftc: f3(with.rmse_after_fault_m),
        without_ftc: f3(without.rmse_after_fault_m),
        agrees: rmse_ok,
    });
    let max_ok = match (with.max_deviation_after_fault_m, without.max_deviation_after_fault_m) {
        (Some(a), Some(b)) => Some(a < b || without.diverged),
        _ => None,
    };
    claims.push(Claim {
        quantity: "maximum deviation after the fault (m)".into(),
        paper: "\"deviates a little\" with the loop; larger without".into(),
        with_ftc: f3(with.max_deviation_after_fault_m),
        without_ftc: f3(without.max_deviation_after_fault_m),
        agrees: max_ok,
    });
    let speed_ok = match (with.healthy_speed_change_rad_s, without.healthy_speed_change_rad_s) {
        (Some(a), Some(b)) => Some(a < b),
        _ => None,
    };
    claims.push(Claim {
        quantity: "largest change of a healthy rotor's mean speed, 2 s before vs [t_f+1, t_f+3) (rad/s)".into(),
        paper: "Figure 11: \"does not vary greatly\" with the loop, \"varies obviously\" without".into(),
        with_ftc: f3(with.healthy_speed_change_rad_s),
        without_ftc: f3(without.healthy_speed_change_rad_s),
        agrees: speed_ok,
    });
    claims.push(Claim {
        quantity: "change of the faulty rotor's mean speed (rad/s)".into(),
        paper: "not stated".into(),
        with_ftc: f3(with.faulty_speed_change_rad_s),
        without_ftc: f3(without.faulty_speed_change_rad_s),
        agrees: None,
    });
    let stable_ok = with.stable && without.stable == case.baseline_stable_claim;
    claims.push(Claim {
        quantity: "stays stable".into(),
        paper: format!("with the loop: yes; without: {}", if case.baseline_stable_claim { "yes" } else { "no" }),
        with_ftc: stable(&with),
        without_ftc: stable(&without),
        agrees: Some(stable_ok),
    });
    if with.isolated_rotor != fault_rotor {
        disagreements.push(format!(
            "The loop isolated {} where the paper isolates {}.",
            rotor(with.isolated_rotor),
            rotor(fault_rotor)
        ));
    }
    if alpha_ok == Some(false) {
        disagreements.push(format!(
            "The running α̂ ({}) is more than 0.05 from the injected α = {}.",
            pm(with.alpha_hat_running),
            f3(truth)
        ));
    }
    if !with.back_on_path {
        disagreements.push(format!("With the loop the vehicle does not stay on its path: {}.", stable(&with)));
    }
    if without.stable != case.baseline_stable_claim {
        if case.baseline_stable_claim {
            disagreements.push(format!(
                "The paper says the baseline alone stays stable; here it does not: {}.",
                stable(&without)
            ));
        } else {
            disagreements.push(format!(
                "{} Here the baseline controller alone survives the fault: it completes the flight with \
                 final-5 s max error {:.2} m (RMSE after the fault {} m, max deviation {} m, against {} m and {} m with the loop; \
                 see the position-error figure). The geometric controller with a bounded outer loop, on these \
                 rotor limits, has enough authority to fly with rotor 1 at 30 %: the loss shows as a larger transient, not as divergence.",
                case.reference,
                without.max_final_m,
                f3(without.rmse_after_fault_m),
                f3(without.max_deviation_after_fault_m),
                f3(with.rmse_after_fault_m),
                f3(with.max_deviation_after_fault_m),
            ));
        }
    }
    if rmse_ok == Some(false) {
        disagreements.push(format!(
            "The position RMSE after the fault is not smaller with the loop ({} m) than without ({} m).",
            f3(with.rmse_after_fault_m),
            f3(without.rmse_after_fault_m)
        ));
    }
    if max_ok == Some(false) {
        disagreements.push(format!(
            "The maximum deviation after the fault is not smaller with the loop ({} m) than without ({} m).",
            f3(with.max_deviation_after_fault_m),
            f3(without.max_deviation_after_fault_m)
        ));
    }
    if speed_ok == Some(false) {
        disagreements.push(format!(
            "Figure 11's claim does not hold here: the largest healthy-rotor speed change is {} rad/s with the loop and {} rad/s \
             without (faulty rotor: {} and {} rad/s). The reconstructed allocation Â⁺ = (A Λ̂)⁺ is minimum-norm in W̄, so the \
             weakened rotor, whose W̄ buys α times less wrench, is given a smaller share and the healthy rotors take up the rest; \
             the baseline instead raises the faulty rotor's speed through its attitude feedback, leaving the others closer to \
             where they were. See the rotor-speed figures.",
            f3(with.healthy_speed_change_rad_s),
            f3(without.healthy_speed_change_rad_s),
            f3(with.faulty_speed_change_rad_s),
            f3(without.faulty_speed_change_rad_s)
        ));
    }
    CaseReport {
        case: case.key.into(),
        scenario: scenario.name.clone(),
        fault: fault.map(|f| (f.rotor + 1, f.alpha, f.time)),
        ftc_start_s: scenario.ftc.start_time,
        with_ftc: with,
        without_ftc: without,
        claims,
        disagreements,
        fault_free: None,
        oracle_after_fault_m: None,
        with_glr: None,
        glr_fault_free: None,
    }
}

/// The whole report (`report.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct PaperReport {
    /// One entry per case.
    pub cases: Vec<CaseReport>,
}

/// The folder of one run under the report directory (`case1-ftc`, `case1-no-ftc`).
pub fn run_folder(case: &PaperCase, ftc: bool) -> String {
    format!("{}-{}", case.key, if ftc { "ftc" } else { "no-ftc" })
}

/// Live progress of the four runs (simulated milliseconds per run), for a progress line.
#[derive(Debug, Default)]
pub struct Progress {
    /// Simulated time reached per run, ms, in the order case1-ftc, case1-no-ftc, case2-ftc, case2-no-ftc.
    pub millis: [AtomicU64; 4],
}

/// [`run_all_into`] a folder prepared with [`OutputDir::prepare`] (no `--force`).
pub fn run_all(out: &Path, threads: usize, progress: &Progress) -> Result<(PaperReport, Vec<PathBuf>), PaperError> {
    let dir = OutputDir::prepare(out, Inputs::default(), false).map_err(OutputError::from)?;
    run_all_into(dir, threads, progress, false)
}

/// Run the four simulations on `threads` threads (rayon), write each run's outputs
/// (`timeseries.csv`, `summary.json`, SVG plots) into `<case>-<ftc|no-ftc>/` of `dir`,
/// the comparison figures, `report.md` and `report.json`, every file atomically
/// ([`crate::files`]; `force` lets the run folders hold foreign files). `progress` is
/// updated as they go.
pub fn run_all_into(
    mut dir: OutputDir,
    threads: usize,
    progress: &Progress,
    force: bool,
) -> Result<(PaperReport, Vec<PathBuf>), PaperError> {
    use rayon::prelude::*;
    let out = dir.path().to_path_buf();
    let out = out.as_path();
    let files = |e: FilesError| PaperError::Output(OutputError::from(e));
    let mut run_dirs = Vec::new();
    for case in &CASES {
        for ftc in [true, false] {
            run_dirs.push(dir.subdir(&run_folder(case, ftc), force).map_err(files)?);
        }
    }
    dir.check_names(&["report.md", "report.json"]).map_err(files)?;
    let mut scenarios = Vec::new();
    for case in &CASES {
        scenarios.push(Scenario::load(case.scenario)?);
    }
    let jobs: Vec<(usize, usize, bool)> =
        (0..CASES.len()).flat_map(|c| [(c, 2 * c, true), (c, 2 * c + 1, false)]).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| PaperError::Write { path: out.display().to_string(), message: e.to_string() })?;
    let fault_free: Vec<Result<CaseRun, PaperError>> = pool.install(|| {
        scenarios
            .par_iter()
            .map(|s| {
                let mut clean = s.clone();
                clean.faults.clear();
                run_scenario(&clean, true, &mut |_| {})
            })
            .collect()
    });
    let fault_free = fault_free.into_iter().collect::<Result<Vec<_>, _>>()?;
    let oracle: Vec<Result<RunMetrics, PaperError>> = pool.install(|| {
        scenarios
            .par_iter()
            .map(|s| {
                let mut sim = s.build(OracleReconstruction::for_scenario(s))?;
                let options = RecordOptions {
                    duration: s.duration,
                    output_rate: s.output_rate,
                    flight_log: false,
                    alpha_window: FINAL_WINDOW_S,
                };
                let record = record::run(
                    &mut sim,
                    &options,
                    &RunLabels { scenario: &s.name, ftc: true, seed: s.seed },
                    &mut |_| {},
                )?;
                let run = CaseRun::without_loop_data(true, record);
                Ok(metrics(s, &run))
            })
            .collect()
    });
    let oracle = oracle.into_iter().collect::<Result<Vec<_>, _>>()?;
    // The sequential detector on each case and on its fault-free flight.
    let glr_jobs: Vec<(usize, bool)> = (0..CASES.len()).flat_map(|c| [(c, true), (c, false)]).collect();
    let glr: Vec<Result<CaseRun, PaperError>> = pool.install(|| {
        glr_jobs
            .par_iter()
            .map(|&(c, faulty)| {
                let mut s = scenarios[c].clone();
                if !faulty {
                    s.faults.clear();
                }
                run_scenario_with(&s, Some(DetectorKind::Glr), &mut |_| {})
            })
            .collect()
    });
    let glr = glr.into_iter().collect::<Result<Vec<_>, _>>()?;
    let runs: Vec<Result<CaseRun, PaperError>> = pool.install(|| {
        jobs.par_iter()
            .map(|&(c, slot, ftc)| {
                let mut report = |t: f64| progress.millis[slot].store((t * 1000.0) as u64, Ordering::Relaxed);
                let run = run_scenario(&scenarios[c], ftc, &mut report)?;
                progress.millis[slot].store((scenarios[c].duration * 1000.0) as u64, Ordering::Relaxed);
                Ok(run)
            })
            .collect()
    });
    let mut runs = runs.into_iter().collect::<Result<Vec<_>, _>>()?;
    for (&(c, slot, _), run) in jobs.iter().zip(&runs) {
        let run_dir = &mut run_dirs[slot];
        output::write_record(run_dir, &run.record)?;
        output::write_plots(run_dir, &run.record, &scenarios[c])?;
    }
    let mut cases = Vec::new();
    let mut written = Vec::new();
    for (c, case) in CASES.iter().enumerate().rev() {
        let without = runs.pop().ok_or_else(|| missing(out))?;
        let with = runs.pop().ok_or_else(|| missing(out))?;
        let f = dir.create(&format!("{}_position_error.svg", case.key)).map_err(files)?;
        comparison_plot(f.temp_path(), case, &with, &without)?;
        written.push(dir.commit(f).map_err(files)?);
        let (mw, mo) = (metrics(&scenarios[c], &with), metrics(&scenarios[c], &without));
        let mut report = case_report(case, &scenarios[c], mw, mo);
        let free = &fault_free[c];
        report.fault_free = Some((free.declarations.len(), free.longest_evidence_s.unwrap_or(0.0)));
        let o = &oracle[c];
        report.oracle_after_fault_m = o.rmse_after_fault_m.zip(o.max_deviation_after_fault_m);
        report.with_glr = Some(metrics(&scenarios[c], &glr[2 * c]));
        report.glr_fault_free = Some(glr[2 * c + 1].declarations.len());
        cases.push(report);
    }
    cases.reverse();
    let report = PaperReport { cases };
    let md = dir.write("report.md", markdown(&report).as_bytes()).map_err(files)?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| PaperError::Write {
        path: out.join("report.json").display().to_string(),
        message: e.to_string(),
    })?;
    let js = dir.write("report.json", (json + "\n").as_bytes()).map_err(files)?;
    written.push(md);
    written.push(js);
    Ok((report, written))
}

fn missing(out: &Path) -> PaperError {
    PaperError::Write { path: out.display().to_string(), message: "a run is missing".into() }
}

fn comparison_plot(path: &Path, case: &PaperCase, with: &CaseRun, without: &CaseRun) -> Result<(), PaperError> {
    let tw = with.record.timeseries_column("t").unwrap_or_default();
    let ew = with.record.timeseries_column("pos_err").unwrap_or_default();
    let to = without.record.timeseries_column("t").unwrap_or_default();
    let eo = without.record.timeseries_column("pos_err").unwrap_or_default();
    let series = [Series { label: "with FTC", x: &tw, y: &ew }, Series { label: "without FTC", x: &to, y: &eo }];
    plots::line_chart(path, &format!("{}: position error", case.key), "t (s)", "|p − p_d| (m)", &series)?;
    Ok(())
}

/// `report.md`: figures (relative links), one claims table per case, disagreements.
/// The two decisions side by side (a column per detector) for one case.
fn detector_table(c: &CaseReport, g: &RunMetrics) -> String {
    let p = &c.with_ftc;
    let decl = |m: &RunMetrics| {
        let d: Vec<String> = m.declarations.iter().map(|(r, t, _, f)| format!("({r}, {t:.3}, {f:.3})")).collect();
        format!("{}: {}", m.declarations.len(), d.join(", "))
    };
    let free = |x: Option<usize>| x.map_or("—".into(), |n| n.to_string());
    let rows = [
        ("first rotor declared", rotor(p.isolated_rotor), rotor(g.isolated_rotor)),
        ("detection latency (s)", f3(p.detection_latency_s), f3(g.detection_latency_s)),
        ("declarations (rotor, time s, factor)", decl(p), decl(g)),
        ("faulty rotor's factor in Â at the end", f3(p.installed_factor), f3(g.installed_factor)),
        ("position RMSE after the fault (m)", f3(p.rmse_after_fault_m), f3(g.rmse_after_fault_m)),
        ("maximum deviation after the fault (m)", f3(p.max_deviation_after_fault_m), f3(g.max_deviation_after_fault_m)),
        ("stable", stable(p), stable(g)),
        ("declarations on the fault-free flight", free(c.fault_free.map(|(n, _)| n)), free(c.glr_fault_free)),
    ];
    let mut s = String::from(
        "Both decisions on the same flight (`paper`: the identifier, Algorithm 1 and the hold-time rule, \
         as above; `glr`: the sequential detector on the gyro, `rotor_ftc::isolation::detector`):\n\n\
         | quantity | paper | glr |\n|---|---|---|\n",
    );
    for (q, a, b) in rows {
        s.push_str(&format!("| {q} | {a} | {b} |\n"));
    }
    s.push('\n');
    s
}

/// `report.md`: the claims table per case, the two detectors side by side, the figures.
pub fn markdown(report: &PaperReport) -> String {
    let mut s = String::new();
    s.push_str("# rotor-ftc: the paper's two cases, reproduced\n\n");
    s.push_str(
        "Yu & Dong 2019, §4. Each case is run with the fault-tolerant loop of Figure 1 \
         (identifier → decision → isolator → Â = A Λ̂) and with the baseline controller alone, \
         under the paper's noise, delays and 0.8× parameter mismatch. Metrics are defined in \
         `rotor_ftc::ftc::paper` (RMSE from the 100 Hz time series; stable = no divergence; \
         back on the path = final-5 s max error below 1 m). `report.json` holds the same numbers.\n\n",
    );
    for c in &report.cases {
        let case = CASES.iter().find(|k| k.key == c.case);
        let title = case.map_or(c.case.as_str(), |k| k.title);
        s.push_str(&format!("## {title}\n\n"));
        if let Some((r, a, t)) = c.fault {
            s.push_str(&format!(
                "Fault: rotor {r} to α = {a} at {t} s; decisions from {} s. Steps: {} with FTC ({:.3} s wall), {} without ({:.3} s wall).\n\n",
                c.ftc_start_s, c.with_ftc.steps, c.with_ftc.wall_time_s, c.without_ftc.steps, c.without_ftc.wall_time_s
            ));
        }
        s.push_str("| quantity | paper | with FTC | without FTC | agrees |\n|---|---|---|---|---|\n");
        for cl in &c.claims {
            let agrees = match cl.agrees {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "—",
            };
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                cl.quantity, cl.paper, cl.with_ftc, cl.without_ftc, agrees
            ));
        }
        s.push('\n');
        if !c.with_ftc.declarations.is_empty() {
            s.push_str("Declarations (rotor, time s, relative α̂, cumulative factor): ");
            let d: Vec<String> =
                c.with_ftc.declarations.iter().map(|(r, t, a, f)| format!("({r}, {t:.3}, {a:.3}, {f:.3})")).collect();
            s.push_str(&d.join(", "));
            s.push_str(".\n\n");
        }
        if let Some((count, longest)) = c.fault_free {
            s.push_str(&format!(
                "The same flight without its fault, with the loop: {count} declarations; longest run of \
                 spurious evidence {longest:.3} s against the hold time of 0.3 s.\n\n"
            ));
        }
        if let (Some((rmse, max)), Some(latency)) = (c.oracle_after_fault_m, c.with_ftc.detection_latency_s) {
            s.push_str(&format!(
                "For scale: the exact reconstruction Â = A_model Λ installed at the fault instant (an oracle that reads the \
                 fault schedule) gives an RMSE after the fault of {rmse:.3} m and a maximum deviation of {max:.3} m; the loop, \
                 which has to wait {latency:.3} s for its first declaration, gives {} m and {} m. The wait: {}, and the \
                 identifier's thrust channel responds with a time constant of about 0.87 s (0.24 s for torque).\n\n",
                f3(c.with_ftc.rmse_after_fault_m),
                f3(c.with_ftc.max_deviation_after_fault_m),
                case.map_or("", |k| k.latency_reason)
            ));
        }
        if let Some(g) = &c.with_glr {
            s.push_str(&detector_table(c, g));
        }
        if c.disagreements.is_empty() {
            s.push_str("The measurements agree with every claim the paper makes for this case.\n\n");
        } else {
            s.push_str("**Where the model here disagrees with the paper:**\n\n");
            for d in &c.disagreements {
                s.push_str(&format!("- {d}\n"));
            }
            s.push('\n');
        }
        s.push_str(&format!("![position error with and without FTC]({}_position_error.svg)\n\n", c.case));
        for ftc in [true, false] {
            let folder = format!("{}-{}", c.case, if ftc { "ftc" } else { "no-ftc" });
            let label = if ftc { "with FTC" } else { "without FTC" };
            s.push_str(&format!("### {label} (`{folder}/`)\n\n"));
            for (f, what) in [
                ("path_3d.svg", "3-D path"),
                ("position.svg", "position"),
                ("fault_factors.svg", "fault factors"),
                ("rotor_speeds.svg", "rotor speeds"),
            ] {
                s.push_str(&format!("![{what}, {label}]({folder}/{f})\n"));
            }
            s.push('\n');
        }
    }
    s
}
