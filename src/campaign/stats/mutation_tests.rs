//! Tests that a plausible bug in the statistics fails: each pins a rule of the module
//! docs on rows chosen so that the rule and its plausible misreading give different
//! figures (nearest-rank `⌈p n / 100⌉` against rounding, declarations against runs with
//! a declaration, a failed run's NaN flight time, the largest against the smallest loss).

use super::super::grid::GridFault;
use super::super::run::{RunRow, Verdict};
use super::*;

/// A row of scenario `s` with FTC on, 40 s of flight of which 35 s monitored.
fn row(fault: Option<(usize, f64)>, declarations: usize, diverged: bool) -> RunRow {
    let fault = fault.map(|(rotor, alpha)| GridFault { rotor, alpha, onset: 10.0 });
    RunRow {
        fault,
        seed: 1,
        verdict: Verdict {
            isolated_rotor: fault.map(|f| f.rotor),
            isolated_partner: None,
            alpha_hat: fault.map(|f| f.alpha),
            latency_s: fault.map(|_| 0.1),
            false_alarm: fault.is_none() && declarations > 0,
            wrong_declarations: if fault.is_none() { declarations } else { 0 },
            declarations,
        },
        max_err_m: 1.0,
        rmse_after_m: 0.5,
        diverged,
        wall_s: 0.1,
        flight_s: 40.0,
        monitored_s: 35.0,
        ftc: true,
        scenario: "s".into(),
        settings: String::new(),
        failure: String::new(),
    }
}

/// `⌈0.95 · 11⌉ = ⌈10.45⌉ = 11`: the 95th percentile of 1..=11 is 11 (rounding gives
/// rank 10, the value 10); `⌈0.5 · 3⌉ = 2` (rounding 1.5 half away from zero gives 2
/// too, so also `⌈0.4 · 3⌉ = ⌈1.2⌉ = 2`, where rounding gives 1).
#[test]
fn nearest_rank_is_the_ceiling_of_p_n_over_100() {
    let v: Vec<f64> = (1..=11).map(f64::from).collect();
    assert_eq!(percentile(&v, 95.0), 11.0);
    assert_eq!(percentile(&v, 50.0), 6.0);
    assert_eq!(percentile(&[1.0, 2.0, 3.0], 40.0), 2.0);
    assert_eq!(distribution(v.iter().copied()).map(|d| d.p95), Some(11.0));
}

/// A fault-free flight with two declarations counts two false alarms, not one: the rate
/// is per declaration (`2 / (35 s)`), and the Poisson bound is the one for `k = 2`.
#[test]
fn false_alarms_count_declarations_not_runs() {
    let rows = vec![row(None, 2, false), row(None, 0, false), row(Some((0, 0.5)), 1, false)];
    let fa = &statistics(&rows).groups[0].false_alarms;
    assert_eq!((fa.fault_free_runs, fa.declarations, fa.runs_with_false_alarm), (2, 2, 1));
    let monitored_h = 70.0 / 3600.0;
    assert!((fa.monitored_h - monitored_h).abs() < 1e-15);
    assert!((fa.per_flight_hour.unwrap() - 2.0 / monitored_h).abs() < 1e-9);
    // k = 2: 6.295794 (χ²₀.₉₅(6) / 2).
    assert!((fa.upper_95_per_flight_hour.unwrap() - 6.295794 / monitored_h).abs() < 1e-3);
}

/// A failed fault-free run has `flight_s = NaN`: it adds nothing to the flight hours
/// (the total stays finite and equals the other runs' 80 s).
#[test]
fn a_failed_runs_nan_flight_time_is_left_out_of_the_flight_hours() {
    let mut failed = row(None, 0, false);
    failed.flight_s = f64::NAN;
    failed.failure = "the loop refused the scenario".into();
    let rows = vec![row(None, 0, false), row(None, 0, false), failed];
    let g = &statistics(&rows).groups[0];
    assert_eq!(g.false_alarms.fault_free_runs, 3);
    assert_eq!(g.false_alarms.fault_free_flight_h, 80.0 / 3600.0);
    assert_eq!(g.failures, 1);
}

/// Every run survives at α = 0.3 and α = 0.6 (α = 0.1 loses one of two): the largest
/// loss always survived is 0.7, not the smallest (0.4); the smallest loss always
/// detected is 0.4, not the largest.
#[test]
fn the_largest_loss_survived_is_the_largest_of_the_all_surviving_alphas() {
    let rows = vec![
        row(Some((0, 0.1)), 1, true),
        row(Some((1, 0.1)), 1, false),
        row(Some((0, 0.3)), 1, false),
        row(Some((1, 0.3)), 1, false),
        row(Some((0, 0.6)), 1, false),
        row(Some((1, 0.6)), 1, false),
    ];
    let g = &statistics(&rows).groups[0];
    assert_eq!(g.survival_by_alpha.iter().map(|b| b.share.count).collect::<Vec<_>>(), vec![1, 2, 2]);
    assert!((g.largest_loss_always_survived.unwrap() - 0.7).abs() < 1e-12);
    assert!((g.smallest_loss_always_detected.unwrap() - 0.4).abs() < 1e-12);
    assert!((g.smallest_loss_ever_detected.unwrap() - 0.4).abs() < 1e-12);
    // The shares as rates: 6 of 6 isolated, 5 of 6 survived, 1 of 2 at α = 0.1.
    assert_eq!(g.detection.rate, Some(1.0));
    assert_eq!(g.survival.rate, Some(5.0 / 6.0));
    assert_eq!(g.survival_by_alpha[0].share.rate, Some(0.5));
    assert_eq!(g.false_alarms.per_flight_hour, None, "no fault-free run, no monitored time");
}
