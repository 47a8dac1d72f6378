//! One run of a campaign → one row: the scenario with the run's seed and fault, flown in
//! closed loop by the same library path as `rotor-ftc simulate` (`Scenario::build` and
//! [`record::run`], the fault-tolerant loop [`FaultTolerantLoop`] unless FTC is off), but
//! without the time series (two samples are kept, the metrics are accumulated on the fly
//! by `record::run`) and without the flight log or any file.
//!
//! A row depends only on (settings, rotor, α, onset, seed) and the FTC switch, never on
//! the thread it ran on: the sensor noise is seeded, each run is single-threaded, and the
//! run shares no state with others (it clones the scenario). Only `wall_s` varies.
//!
//! The row's decision columns come from the loop's public results alone (its
//! declarations: time and rotor; the factors it installed), through [`classify`].

use crate::ftc::FaultTolerantLoop;
use crate::simulation::output::record::{self, Record, RecordOptions, RunLabels};
use crate::simulation::runner::{FaultTolerance, NoFaultTolerance};
use crate::simulation::scenario::{Scenario, ScenarioError};
use crate::simulation::world::motors::Fault;

use super::grid::{GridFault, RunSpec};

/// One row of `runs.csv` (rotors 0-based here; the file writes them 1-based).
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// The injected fault (`None`: the fault-free run).
    pub fault: Option<GridFault>,
    /// Sensor-noise seed.
    pub seed: u64,
    /// The decision columns ([`classify`]).
    pub verdict: Verdict,
    /// Largest `|p − p_d|` from the onset on (the whole flight when fault-free), m; NaN
    /// if the run stopped before the onset.
    pub max_err_m: f64,
    /// RMS of `|p − p_d|` from the onset on (whole flight when fault-free), m; NaN as above.
    pub rmse_after_m: f64,
    /// The run diverged (position error above 50 m or a non-finite state) or could not go on.
    pub diverged: bool,
    /// Wall-clock time of the run, s (the only column that varies between equal runs).
    pub wall_s: f64,
    /// Simulated time reached, s.
    pub flight_s: f64,
    /// Simulated time during which the loop could declare (from the FTC start), s; 0
    /// without FTC.
    pub monitored_s: f64,
    /// Whether the fault-tolerant loop ran.
    pub ftc: bool,
    /// Scenario name.
    pub scenario: String,
    /// The settings combination's label (`key=value;…`).
    pub settings: String,
    /// Why the run or the loop stopped early, if it did (not divergence): empty otherwise.
    pub failure: String,
}

impl RunRow {
    /// The key that names the run within merged campaigns: everything the row depends on
    /// (scenario, settings, FTC, rotor, α, onset, seed).
    pub fn key(&self) -> String {
        let f = self.fault;
        format!(
            "{}|{}|{}|{}|{}|{}|{}",
            self.scenario,
            self.settings,
            self.ftc,
            f.map_or(0, |f| f.rotor + 1),
            f.map(|f| f.alpha.to_string()).unwrap_or_default(),
            f.map(|f| f.onset.to_string()).unwrap_or_default(),
            self.seed
        )
    }
}

/// The decision columns of a row (the definitions of `runs.csv`'s columns), rotors 0-based.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The first declared rotor, if any.
    pub isolated_rotor: Option<usize>,
    /// The rotor declared together with `isolated_rotor` when the two have parallel
    /// columns (a pair is declared as one: `6|8` in `runs.csv`), if any.
    pub isolated_partner: Option<usize>,
    /// The last factor installed for the faulty rotor; `None` without a fault or if
    /// nothing was ever declared.
    pub alpha_hat: Option<f64>,
    /// First declaration naming the faulty rotor at or after the onset, minus the onset, s.
    pub latency_s: Option<f64>,
    /// Something was declared before the onset, or anything in a fault-free run.
    pub false_alarm: bool,
    /// Declarations naming a rotor that has no fault.
    pub wrong_declarations: usize,
    /// All declarations.
    pub declarations: usize,
}

/// One declaration as [`classify`] reads it: time, 0-based rotor, and the parallel
/// partner declared with it (a pair names both; `None` for one rotor).
pub type Declared = (f64, usize, Option<usize>);

/// The decision columns from the declarations in order and the factors installed at the
/// end (`installed[i]` for rotor `i`; ignored when nothing was declared). A declaration of
/// a parallel pair names the faulty rotor when either of the two is it.
pub fn classify(fault: Option<GridFault>, declarations: &[Declared], installed: &[f64]) -> Verdict {
    let isolated_rotor = declarations.first().map(|d| d.1);
    let isolated_partner = declarations.first().and_then(|d| d.2);
    let names = |d: &Declared, rotor: usize| d.1 == rotor || d.2 == Some(rotor);
    let (alpha_hat, latency_s, false_alarm, wrong) =
        match fault {
            None => (None, None, !declarations.is_empty(), declarations.len()),
            Some(f) => {
                // A parallel pair's own factors are equal (its split cannot be known): the
                // faulty rotor's is the pair's remaining effect with the partner healthy,
                // `f_r + f_p − 1` (equal columns, as the printed octorotor's).
                let partner = declarations.iter().find(|d| names(d, f.rotor)).and_then(|d| {
                    if d.1 == f.rotor {
                        d.2
                    } else {
                        Some(d.1)
                    }
                });
                let alpha_hat = match (declarations.is_empty(), partner) {
                    (true, _) => None,
                    (false, None) => installed.get(f.rotor).copied(),
                    (false, Some(p)) => installed.get(f.rotor).zip(installed.get(p)).map(|(a, b)| a + b - 1.0),
                };
                let latency = declarations.iter().find(|d| names(d, f.rotor) && d.0 >= f.onset).map(|d| d.0 - f.onset);
                let early = declarations.iter().any(|d| d.0 < f.onset);
                let wrong = declarations.iter().filter(|d| !names(d, f.rotor)).count();
                (alpha_hat, latency, early, wrong)
            }
        };
    Verdict {
        isolated_rotor,
        isolated_partner,
        alpha_hat,
        latency_s,
        false_alarm,
        wrong_declarations: wrong,
        declarations: declarations.len(),
    }
}

/// The scenario of one run: `base` with the run's seed and its fault (or none) in place
/// of the scenario's own faults. The same as `simulate --set seed=S --set 'fault=[…]'`.
pub fn run_scenario(base: &Scenario, spec: &RunSpec) -> Scenario {
    let mut s = base.clone();
    s.seed = spec.seed;
    s.faults = spec.fault.iter().map(|f| Fault { rotor: f.rotor, alpha: f.alpha, time: f.onset }).collect();
    s
}

/// Fly one run of `base` (the settings combination's scenario, labelled `settings`),
/// with the fault-tolerant loop if `ftc` (and the scenario enables it). `Err` only if the
/// loop cannot be built from the scenario (the same for every run: check with
/// [`check_buildable`] before a campaign); a run that fails while flying is a row with
/// `failure` set.
pub fn run_one(base: &Scenario, settings: &str, spec: &RunSpec, ftc: bool) -> Result<RunRow, RunError> {
    run_one_recorded(base, settings, spec, ftc, false).map(|(row, _)| row)
}

/// [`run_one`], also returning the run's [`Record`] when `keep` (the time series and
/// flight log as `simulate` records them; the row is the same either way).
pub fn run_one_recorded(
    base: &Scenario,
    settings: &str,
    spec: &RunSpec,
    ftc: bool,
    keep: bool,
) -> Result<(RunRow, Option<Record>), RunError> {
    let scenario = run_scenario(base, spec);
    let ftc_on = ftc && scenario.ftc.enabled;
    let (flown, declarations, installed, loop_failure) = if ftc_on {
        let hook = FaultTolerantLoop::for_scenario(&scenario).map_err(|e| RunError::Ftc(e.to_string()))?;
        // Without kept files nothing reads the identifier under the sequential detector.
        let hook = if keep { hook } else { hook.without_unread_identifier() };
        let (flown, hook) = fly(&scenario, hook, ftc_on, keep)?;
        let d: Vec<Declared> = hook.declarations().iter().map(|d| (d.time, d.rotor, d.partner)).collect();
        (flown, d, hook.installed_factors().to_vec(), hook.failure().map(|f| f.to_string()))
    } else {
        let (flown, _) = fly(&scenario, NoFaultTolerance, ftc_on, keep)?;
        (flown, Vec::new(), Vec::new(), None)
    };
    let verdict = classify(spec.fault, &declarations, &installed);
    let (record, run_failure) = match flown {
        Ok(r) => (Some(r), None),
        Err(message) => (None, Some(message)),
    };
    let failure = run_failure.or(loop_failure).unwrap_or_default();
    let (max_err_m, rmse_after_m, diverged, wall_s, flight_s) = match record.as_ref().map(|r| &r.summary) {
        Some(s) => {
            let (max, rmse) = match spec.fault {
                None => (s.max_pos_err_m, s.pos_rmse_m),
                Some(_) => {
                    (s.max_pos_err_after_fault_m.unwrap_or(f64::NAN), s.pos_rmse_after_fault_m.unwrap_or(f64::NAN))
                }
            };
            (max, rmse, s.diverged, s.wall_time_s, s.sim_time_s)
        }
        None => (f64::NAN, f64::NAN, true, 0.0, f64::NAN),
    };
    let monitored_s = if ftc_on && flight_s.is_finite() { (flight_s - scenario.ftc.start_time).max(0.0) } else { 0.0 };
    let row = RunRow {
        fault: spec.fault,
        seed: spec.seed,
        verdict,
        max_err_m,
        rmse_after_m,
        diverged,
        wall_s,
        flight_s,
        monitored_s,
        ftc: ftc_on,
        scenario: scenario.name.clone(),
        settings: settings.to_string(),
        failure,
    };
    Ok((row, if keep { record } else { None }))
}

/// Why a run could not even start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The scenario cannot be assembled (e.g. a bad motor model).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The fault-tolerant loop cannot be built for it.
    #[error("{0}")]
    Ftc(String),
    /// A run whose record was wanted (`--keep-runs`) stopped with an error.
    #[error("{0}")]
    Stopped(String),
}

/// Build the loop once for `base` (and the simulation), so that a campaign refuses a bad
/// combination before it starts rather than in every run.
pub fn check_buildable(base: &Scenario, ftc: bool) -> Result<(), RunError> {
    if ftc && base.ftc.enabled {
        // The grid replaces the scenario's own faults (their onsets are checked in the plan).
        let mut probe = base.clone();
        probe.faults.clear();
        let hook = FaultTolerantLoop::for_scenario(&probe).map_err(|e| RunError::Ftc(e.to_string()))?;
        base.build(hook)?;
    } else {
        base.build(NoFaultTolerance)?;
    }
    // A combination that validates but cannot be flown is refused before any run, so
    // it leaves no row (with NaN in it) and no run folder.
    base.check_first_step()?;
    Ok(())
}

/// Fly `scenario` with `hook`: the record (or the simulation's error message) and the
/// hook with what it learnt. Without `keep` the record holds two time-series samples and
/// no flight log; its summary's metrics are accumulated on the fly either way.
fn fly<F: FaultTolerance>(
    scenario: &Scenario,
    hook: F,
    ftc_on: bool,
    keep: bool,
) -> Result<(Result<Record, String>, F), ScenarioError> {
    let mut sim = scenario.build(hook)?;
    let options = if keep {
        RecordOptions {
            duration: scenario.duration,
            output_rate: scenario.output_rate,
            flight_log: true,
            alpha_window: 5.0,
        }
    } else {
        RecordOptions {
            duration: scenario.duration,
            output_rate: 1.0 / scenario.duration,
            flight_log: false,
            alpha_window: 0.0,
        }
    };
    let flown = record::run(
        &mut sim,
        &options,
        &RunLabels { scenario: &scenario.name, ftc: ftc_on, seed: scenario.seed },
        &mut |_| {},
    )
    .map_err(|e| e.to_string());
    Ok((flown, sim.into_fault_tolerance()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: GridFault = GridFault { rotor: 2, alpha: 0.3, onset: 10.0 };

    #[test]
    fn classify_follows_the_issue_definitions() {
        let installed = [1.0, 1.0, 0.31, 1.0];
        let none = classify(Some(F), &[], &installed);
        assert_eq!(
            none,
            Verdict {
                isolated_rotor: None,
                isolated_partner: None,
                alpha_hat: None,
                latency_s: None,
                false_alarm: false,
                wrong_declarations: 0,
                declarations: 0
            }
        );
        let right = classify(Some(F), &[(10.5, 2, None), (11.0, 2, None)], &installed);
        assert_eq!(right.isolated_rotor, Some(2));
        assert_eq!(right.alpha_hat, Some(0.31));
        assert_eq!(right.latency_s, Some(0.5));
        assert!(!right.false_alarm);
        assert_eq!((right.wrong_declarations, right.declarations), (0, 2));
        // A wrong rotor first, then the right one: isolated is the first, latency the right one's.
        let mixed = classify(Some(F), &[(10.2, 0, None), (10.8, 2, None)], &installed);
        assert_eq!(mixed.isolated_rotor, Some(0));
        assert!((mixed.latency_s.unwrap() - 0.8).abs() < 1e-12);
        assert_eq!(mixed.wrong_declarations, 1);
        assert!(!mixed.false_alarm);
        // The right rotor before the onset is a false alarm, and not the detection.
        let early = classify(Some(F), &[(9.0, 2, None), (10.4, 2, None)], &installed);
        assert!(early.false_alarm);
        assert!((early.latency_s.unwrap() - 0.4).abs() < 1e-12);
        assert_eq!(early.wrong_declarations, 0);
        // A declaration exactly at the onset counts as a detection with latency 0.
        assert_eq!(classify(Some(F), &[(10.0, 2, None)], &installed).latency_s, Some(0.0));
        // Fault-free: anything declared is a false alarm and names a healthy rotor.
        let clean = classify(None, &[(20.0, 1, None)], &installed);
        assert!(clean.false_alarm);
        assert_eq!((clean.isolated_rotor, clean.alpha_hat, clean.latency_s), (Some(1), None, None));
        assert_eq!(clean.wrong_declarations, 1);
        assert!(!classify(None, &[], &installed).false_alarm);
        // A parallel pair declared as one names the faulty rotor whichever of the two it is.
        for (first, partner) in [(2, 3), (3, 2)] {
            let pair = classify(Some(F), &[(10.1, first, Some(partner))], &installed);
            assert_eq!((pair.isolated_rotor, pair.isolated_partner), (Some(first), Some(partner)));
            assert_eq!((pair.wrong_declarations, pair.declarations), (0, 1));
            assert!((pair.latency_s.unwrap() - 0.1).abs() < 1e-12);
            // The pair's remaining effect 0.31 + 1.0 with the partner taken healthy.
            assert!((pair.alpha_hat.unwrap() - 0.31).abs() < 1e-12, "{pair:?}");
        }
        let other_pair = classify(Some(F), &[(10.1, 0, Some(1))], &installed);
        assert_eq!((other_pair.wrong_declarations, other_pair.latency_s), (1, None));
    }
}

#[cfg(test)]
pub(super) mod mutation_tests;
