//! The report of the paper's cases (`rotor-ftc paper`): the claims table of each case
//! beside the paper, the two decisions side by side, the figures, `report.md` and
//! `report.json`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;

use super::cases::{
    metrics, run_scenario, run_scenario_with, CaseRun, OracleReconstruction, PaperCase, PaperError, RunMetrics, CASES,
    FINAL_WINDOW_S,
};
use crate::files::{FilesError, Inputs, OutputDir};
use crate::ftc::fault_loop::DetectorKind;
use crate::simulation::output::plots;
use crate::simulation::output::record::{self, RecordOptions, RunLabels};
use crate::simulation::output::{self, OutputError};
use crate::simulation::scenario::Scenario;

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
    /// The name of the default decision ([`DetectorKind::name`] of the built-in
    /// scenario's `ftc.detector`, which a scenario file gets when it names none).
    pub default_decision: Option<String>,
    /// The same case with the loop and the default decision, beside `with_ftc` (the
    /// paper's decision).
    pub with_default_decision: Option<RunMetrics>,
    /// Declarations of the default decision on the fault-free flight (false alarms).
    pub default_decision_fault_free: Option<usize>,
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
        default_decision: None,
        with_default_decision: None,
        default_decision_fault_free: None,
    }
}

/// The whole report (`report.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct PaperReport {
    /// One entry per case.
    pub cases: Vec<CaseReport>,
}

/// The folder of one run under the report directory, named by the decision that flew it:
/// `case1-paper` (the paper's decision), `case1-glr` (the default decision), `case1-no-ftc`
/// (the baseline alone, `None`).
pub fn run_folder(case: &PaperCase, decision: Option<DetectorKind>) -> String {
    format!("{}-{}", case.key, decision.map_or("no-ftc", DetectorKind::name))
}

/// The decisions whose flights of a case get a folder: the paper's, the baseline alone,
/// and the default decision `default` when it is not the paper's.
pub fn run_decisions(default: DetectorKind) -> Vec<Option<DetectorKind>> {
    let mut d = vec![Some(DetectorKind::Paper), None];
    if default != DetectorKind::Paper {
        d.push(Some(default));
    }
    d
}

/// Live progress of the four runs (simulated milliseconds per run), for a progress line.
#[derive(Debug, Default)]
pub struct Progress {
    /// Simulated time reached per run, ms, in the order case1-paper, case1-no-ftc, case2-paper, case2-no-ftc.
    pub millis: [AtomicU64; 4],
}

/// [`run_all_into`] a folder prepared with [`OutputDir::prepare`] (no `--force`).
pub fn run_all(out: &Path, threads: usize, progress: &Progress) -> Result<(PaperReport, Vec<PathBuf>), PaperError> {
    let dir = OutputDir::prepare(out, Inputs::default(), false).map_err(OutputError::from)?;
    run_all_into(dir, threads, progress, false)
}

/// Run the four simulations on `threads` threads (rayon), write each run's outputs
/// (`timeseries.csv`, `summary.json`, SVG plots) into a folder per case and decision of
/// `dir` ([`run_folder`]: `case1-paper/`, `case1-no-ftc/`, and `case1-glr/` for the
/// default decision's flight),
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
    let mut scenarios = Vec::new();
    for case in &CASES {
        scenarios.push(Scenario::load(case.scenario)?);
    }
    // Per case: the paper's decision and no FTC (flown below as `jobs`), and the default
    // decision's flight where the default is not the paper's.
    let mut run_dirs = Vec::new();
    let mut default_dirs = Vec::new();
    for (case, scenario) in CASES.iter().zip(&scenarios) {
        run_dirs.push(dir.subdir(&run_folder(case, Some(DetectorKind::Paper)), force).map_err(files)?);
        run_dirs.push(dir.subdir(&run_folder(case, None), force).map_err(files)?);
        let default = scenario.ftc.detector;
        default_dirs.push(match default {
            DetectorKind::Paper => None,
            _ => Some(dir.subdir(&run_folder(case, Some(default)), force).map_err(files)?),
        });
    }
    dir.check_names(&["report.md", "report.json"]).map_err(files)?;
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
    // The default decision (the scenario's) on each case and on its fault-free flight.
    let default_jobs: Vec<(usize, bool)> = (0..CASES.len()).flat_map(|c| [(c, true), (c, false)]).collect();
    let default_runs: Vec<Result<CaseRun, PaperError>> = pool.install(|| {
        default_jobs
            .par_iter()
            .map(|&(c, faulty)| {
                let mut s = scenarios[c].clone();
                if !faulty {
                    s.faults.clear();
                }
                let kind = s.ftc.detector;
                run_scenario_with(&s, Some(kind), &mut |_| {})
            })
            .collect()
    });
    let default_runs = default_runs.into_iter().collect::<Result<Vec<_>, _>>()?;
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
    for (c, default_dir) in default_dirs.iter_mut().enumerate() {
        if let Some(d) = default_dir {
            let run = &default_runs[2 * c];
            output::write_record(d, &run.record)?;
            output::write_plots(d, &run.record, &scenarios[c])?;
        }
    }
    let mut cases = Vec::new();
    let mut written = Vec::new();
    for (c, case) in CASES.iter().enumerate().rev() {
        let without = runs.pop().ok_or_else(|| missing(out))?;
        let with = runs.pop().ok_or_else(|| missing(out))?;
        let scenario = &scenarios[c];
        let default = &default_runs[2 * c];
        let f = dir.create(&format!("{}_position_error.svg", case.key)).map_err(files)?;
        let flights = DecisionFlights { no_ftc: &without, paper: &with, default: (scenario.ftc.detector, default) };
        decisions_figure(f.temp_path(), case.key, scenario, &flights)?;
        written.push(dir.commit(f).map_err(files)?);
        let (mw, mo) = (metrics(scenario, &with), metrics(scenario, &without));
        let mut report = case_report(case, &scenarios[c], mw, mo);
        let free = &fault_free[c];
        report.fault_free = Some((free.declarations.len(), free.longest_evidence_s.unwrap_or(0.0)));
        let o = &oracle[c];
        report.oracle_after_fault_m = o.rmse_after_fault_m.zip(o.max_deviation_after_fault_m);
        report.default_decision = Some(scenario.ftc.detector.name().to_string());
        report.with_default_decision = Some(metrics(scenario, default));
        report.default_decision_fault_free = Some(default_runs[2 * c + 1].declarations.len());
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

/// The three flights of one case that its headline figure compares.
#[derive(Debug, Clone, Copy)]
pub struct DecisionFlights<'a> {
    /// The baseline controller alone.
    pub no_ftc: &'a CaseRun,
    /// The loop with the paper's decision ([`DetectorKind::Paper`]).
    pub paper: &'a CaseRun,
    /// The loop with the default decision, and which one that is.
    pub default: (DetectorKind, &'a CaseRun),
}

/// Colours of the headline figure: no FTC grey, the paper's decision orange, the
/// default decision blue (the palette's first three roles).
const NO_FTC_COLOUR: plots::Rgb = plots::PALETTE[7];
const PAPER_COLOUR: plots::Rgb = plots::PALETTE[1];
const DEFAULT_COLOUR: plots::Rgb = plots::PALETTE[0];

/// The headline figure of a case (`caseN_position_error.svg`): the position error
/// `|p − p_d|` against time, on a log axis (a diverging flight and one within
/// centimetres both stay readable), of the flight without the loop, with the paper's
/// decision and with the default decision, each labelled with its largest error after
/// the fault; the fault instant (dotted, black) and each decision's first declaration
/// (dashed, in its line's colour) marked.
pub fn decisions_figure(
    path: &Path,
    key: &str,
    scenario: &Scenario,
    flights: &DecisionFlights,
) -> Result<(), PaperError> {
    let column = |run: &CaseRun, name: &str| run.record.timeseries_column(name).unwrap_or_default();
    let (kind, default) = flights.default;
    let default_name = kind.name();
    let runs = [
        (flights.no_ftc, "no FTC".to_string(), NO_FTC_COLOUR),
        (flights.paper, "paper's decision".to_string(), PAPER_COLOUR),
        (default, format!("{default_name}, the default decision"), DEFAULT_COLOUR),
    ];
    let data: Vec<(Vec<f64>, Vec<f64>)> = runs.iter().map(|(r, _, _)| (column(r, "t"), column(r, "pos_err"))).collect();
    let mut lines = Vec::new();
    for ((run, label, colour), (t, e)) in runs.iter().zip(&data) {
        let m = metrics(scenario, run);
        let peak = match (m.diverged, m.max_deviation_after_fault_m) {
            (true, _) => " (diverges)".to_string(),
            (false, Some(max)) => format!(" (max {max:.2} m after the fault)"),
            (false, None) => String::new(),
        };
        lines.push(plots::Line::solid(&format!("{label}{peak}"), t, e, *colour));
    }
    let mut marks: Vec<plots::Mark> =
        scenario.faults.iter().map(|f| plots::Mark::fault(f.time, f.rotor + 1, f.alpha)).collect();
    for (run, who, colour) in [(flights.paper, "paper", PAPER_COLOUR), (default, default_name, DEFAULT_COLOUR)] {
        if let Some(d) = run.declarations.first() {
            marks.push(plots::Mark::declaration(d.time, d.rotor + 1, who, colour));
        }
    }
    let title = format!("{key}: position error without FTC, with the paper's decision and with {default_name}");
    let chart = plots::Chart {
        title: &title,
        x_label: "t (s)",
        y_label: "|p − p_d| (m, log scale)",
        y_scale: plots::YScale::Log10,
        lines,
        marks,
    };
    plots::chart(path, &chart)?;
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
        (
            "declarations on the fault-free flight",
            free(c.fault_free.map(|(n, _)| n)),
            free(c.default_decision_fault_free),
        ),
    ];
    let name = c.default_decision.as_deref().unwrap_or("default");
    let what = if DetectorKind::from_name(name) == Some(DetectorKind::Glr) {
        "the sequential detector on the gyro, `rotor_ftc::isolation::detector`"
    } else {
        "the scenarios' default decision"
    };
    let mut s = format!(
        "Both decisions on the same flight (`paper`: the identifier, Algorithm 1 and the hold-time rule, \
         as above; `{name}`: {what}, the default):\n\n\
         | quantity | paper | {name} |\n|---|---|---|\n",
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
        if let Some(g) = &c.with_default_decision {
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
        s.push_str(&format!(
            "![position error: no FTC, the paper's decision, the default decision]({}_position_error.svg)\n\n",
            c.case
        ));
        let default = c.default_decision.as_deref().and_then(DetectorKind::from_name).unwrap_or(DetectorKind::Paper);
        for decision in run_decisions(default) {
            let folder = format!("{}-{}", c.case, decision.map_or("no-ftc", DetectorKind::name));
            let label = match decision {
                None => "without FTC".to_string(),
                Some(DetectorKind::Paper) => "with FTC, the paper's decision".to_string(),
                Some(k) => format!("with FTC, the default decision ({})", k.name()),
            };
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
