//! Tests that a plausible bug in the statistics fails: each pins a rule of the module
//! docs on rows chosen so that the rule and its plausible misreading give different
//! figures (nearest-rank `⌈p n / 100⌉` against rounding, declarations against runs with
//! a declaration, a failed run's NaN flight time, the largest against the smallest loss).

use super::super::grid::GridFault;
use super::super::run::{RunRow, Verdict};
use super::*;

/// A row of scenario `s` with FTC on, 40 s of flight of which 35 s monitored.
pub(in crate::campaign) fn row(fault: Option<(usize, f64)>, declarations: usize, diverged: bool) -> RunRow {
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

/// Rotors are 0-based in the library and written 1-based: rotor index 2 is written 3
/// (neither `2 − 1` nor `2 · 1`).
#[test]
fn rotors_are_written_one_based() {
    let cell = AccuracyCell { rotor: 2, alpha: 0.5, correct: Rate::of(1, 1) };
    let json = serde_json::to_value(&cell).unwrap();
    assert_eq!(json["rotor"], serde_json::json!(3));
}

/// A correct isolation needs both the right rotor and no declaration before the onset:
/// the right rotor after an early declaration is not correct, nor is a wrong rotor
/// without one; the parallel partner counts as the right rotor.
#[test]
fn a_correct_isolation_needs_the_right_rotor_and_no_early_declaration() {
    let right = row(Some((1, 0.5)), 1, false);
    assert!(correct(&right));
    let mut early = right.clone();
    early.verdict.false_alarm = true;
    assert!(!correct(&early), "right rotor, but declared before the onset");
    let mut wrong = right.clone();
    wrong.verdict.isolated_rotor = Some(0);
    assert!(!correct(&wrong), "wrong rotor, no early declaration");
    let mut partner = wrong.clone();
    partner.verdict.isolated_partner = Some(1);
    assert!(correct(&partner), "the faulty rotor named as the partner of a pair");
    assert!(!correct(&row(None, 1, false)), "a fault-free run is never a correct isolation");
}

/// Groups come FTC first for the same scenario and settings (the module docs), and the
/// comparison pairs the FTC group with the other.
#[test]
fn groups_with_ftc_come_first() {
    let mut off = row(Some((0, 0.5)), 1, true);
    off.ftc = false;
    let rows = vec![off, row(Some((0, 0.5)), 1, false)];
    let s = statistics(&rows);
    assert_eq!(s.groups.iter().map(|g| g.ftc).collect::<Vec<_>>(), vec![true, false]);
    assert_eq!(s.comparisons.len(), 1);
    assert_eq!((s.comparisons[0].with_ftc.count, s.comparisons[0].without_ftc.count), (1, 0));
}

/// An even count's median is the mean of the two middle values, and the mean is the
/// sum over the count: for 10, 1, 3, 2 (unsorted, non-finite values dropped) the sorted
/// sample is 1, 2, 3, 10, so median (2 + 3) / 2 = 2.5, mean 16 / 4 = 4.
#[test]
fn an_even_counts_median_is_the_mean_of_the_middle_two() {
    let d = distribution([10.0, f64::NAN, 1.0, 3.0, f64::INFINITY, 2.0]).unwrap();
    assert_eq!(d, Distribution { count: 4, min: 1.0, mean: 4.0, median: 2.5, p95: 10.0, max: 10.0 });
    assert_eq!(distribution([f64::NAN]), None);
}

/// The exact 95 % Poisson upper bound for `k` events: the `μ` with
/// `Σ_{j ≤ k} e^{−μ} μʲ / j! = 0.05`, i.e. `χ²₀.₉₅(2k + 2) / 2`. The figures are an
/// independent bisection (200 halvings of `[0, 1000]` on that direct sum, in Python);
/// `k = 0` is `−ln 0.05`. Every `k` here must bracket and converge, `k = 0` included
/// (its `μ = 0` end has `ln μ = −∞`).
#[test]
fn the_poisson_upper_bound_matches_an_independent_bisection() {
    for (k, mu) in [
        (0, 2.995732273553991),
        (1, 4.743864518390578),
        (2, 6.295793621871989),
        (10, 16.9622192357219),
        (50, 63.287074095747165),
    ] {
        let got = poisson_upper_bound(k, 0.95);
        assert!((got - mu).abs() <= 1e-9 * mu, "k = {k}: {got}, expected {mu}");
    }
    assert!((poisson_upper_bound(0, 0.95) + 0.05f64.ln()).abs() < 1e-9);
}

/// At a confidence where the first bracket guess is too low (`k = 0`, `1 − 10⁻⁶`: `μ =
/// −ln 10⁻⁶ ≈ 13.8` beyond the guess of 10 for `k = 0`) the bracket must grow: the
/// closed form `−ln(1 − confidence)` for `k = 0`. At a low confidence the bound is
/// small (`μ ≈ 0.01` at 1 %) and the `10⁻¹⁰` tolerance stays relative to it.
#[test]
fn the_poisson_bracket_grows_until_it_holds_the_bound() {
    for c in [0.999999f64, 1.0 - 1e-12, 0.5, 0.01] {
        let mu = -(1.0 - c).ln();
        let got = poisson_upper_bound(0, c);
        assert!((got - mu).abs() <= 1e-9 * mu, "confidence {c}: {got}, expected {mu}");
    }
}

/// A share of no runs has no rate (null in the JSON), not `0 / 0`: a group of
/// fault-free rows only has no detection or survival rate.
#[test]
fn a_share_of_no_runs_has_no_rate() {
    assert_eq!(Rate::of(0, 0).rate, None);
    assert_eq!(Rate::of(3, 0).rate, Some(0.0));
    let g = &statistics(&[row(None, 0, false)]).groups[0];
    assert_eq!((g.detection.runs, g.detection.rate), (0, None));
    assert_eq!((g.survival.runs, g.survival.rate), (0, None));
}

/// Accuracy per rotor × α cell (rotor-major, α ascending, empty cells left out) and the
/// `α̂ − α` errors over correct isolations (all, and of runs that did not diverge), on
/// four runs with binary-exact factors:
///
/// | rotor | α | isolated | α̂ | diverged | correct | α̂ − α |
/// |---|---|---|---|---|---|---|
/// | 0 | 0.5 | 0 | 0.625 | no | yes | 0.125 |
/// | 0 | 0.5 | 1 | 0.5 | no | no | — |
/// | 1 | 0.5 | 1 | 0.25 | yes | yes | −0.25 |
/// | 1 | 0.25 | 1 | 0.3125 | no | yes | 0.0625 |
#[test]
fn accuracy_cells_and_factor_errors_follow_their_definitions() {
    let with = |rotor, alpha, isolated, alpha_hat, diverged| {
        let mut r = row(Some((rotor, alpha)), 1, diverged);
        r.verdict.isolated_rotor = Some(isolated);
        r.verdict.alpha_hat = Some(alpha_hat);
        r
    };
    let rows = vec![
        with(0, 0.5, 0, 0.625, false),
        with(0, 0.5, 1, 0.5, false),
        with(1, 0.5, 1, 0.25, true),
        with(1, 0.25, 1, 0.3125, false),
    ];
    let g = &statistics(&rows).groups[0];
    let cells: Vec<(usize, f64, usize, usize)> =
        g.accuracy.iter().map(|c| (c.rotor, c.alpha, c.correct.runs, c.correct.count)).collect();
    assert_eq!(cells, vec![(0, 0.5, 2, 1), (1, 0.25, 1, 1), (1, 0.5, 1, 1)]);
    let e = g.alpha_error.as_ref().unwrap();
    assert_eq!((e.count, e.min, e.median, e.max), (3, -0.25, 0.0625, 0.125));
    let a = g.alpha_abs_error.as_ref().unwrap();
    assert_eq!((a.count, a.min, a.max), (3, 0.0625, 0.25));
    let s = g.alpha_abs_error_survived.as_ref().unwrap();
    assert_eq!((s.count, s.min, s.max), (2, 0.0625, 0.125));
}

/// Fault-free runs whose loop never armed (no monitored time) give neither a rate nor
/// a Poisson bound; and a run at `α = 1` (no loss) is no "smallest loss detected", even
/// when isolated: the smallest is that of `α = 0.5`, 0.5.
#[test]
fn no_monitored_time_gives_no_bound_and_alpha_one_is_no_loss() {
    let mut unarmed = row(None, 0, false);
    unarmed.monitored_s = 0.0;
    let rows = vec![unarmed, row(Some((0, 1.0)), 1, false), row(Some((0, 0.5)), 1, false)];
    let g = &statistics(&rows).groups[0];
    assert_eq!(g.false_alarms.monitored_h, 0.0);
    assert_eq!(g.false_alarms.per_flight_hour, None);
    assert_eq!(g.false_alarms.upper_95_per_flight_hour, None);
    assert_eq!(g.detection_by_alpha.iter().map(|b| b.share.count).collect::<Vec<_>>(), vec![1, 1]);
    assert_eq!(g.smallest_loss_always_detected, Some(0.5));
    assert_eq!(g.smallest_loss_ever_detected, Some(0.5));
}

/// The smallest loss ever detected is over the α with at least one correct isolation:
/// nothing isolated at α = 0.75 (loss 0.25), one of two at α = 0.5, so it is 0.5, and
/// no loss is always detected.
#[test]
fn the_smallest_loss_ever_detected_skips_factors_never_isolated() {
    let mut missed = row(Some((0, 0.75)), 0, false);
    missed.verdict.isolated_rotor = None;
    let mut missed_too = row(Some((1, 0.5)), 0, false);
    missed_too.verdict.isolated_rotor = None;
    let rows = vec![missed, missed_too, row(Some((0, 0.5)), 1, false)];
    let g = &statistics(&rows).groups[0];
    assert_eq!(
        g.detection_by_alpha.iter().map(|b| (b.alpha, b.share.count)).collect::<Vec<_>>(),
        vec![(0.5, 1), (0.75, 0)]
    );
    assert_eq!(g.smallest_loss_ever_detected, Some(0.5));
    assert_eq!(g.smallest_loss_always_detected, None);
}

/// Wrong declarations are summed over all runs, and the runs with at least one are
/// counted: 0, 2 and 1 wrong declarations give 3 and 2 runs.
#[test]
fn runs_with_wrong_declarations_are_those_with_at_least_one() {
    let rows: Vec<RunRow> = [0, 2, 1]
        .into_iter()
        .map(|w| {
            let mut r = row(Some((0, 0.5)), 1 + w, false);
            r.verdict.wrong_declarations = w;
            r
        })
        .collect();
    let g = &statistics(&rows).groups[0];
    assert_eq!((g.wrong_declarations, g.runs_with_wrong_declarations), (3, 2));
}

/// Survival is compared only between the FTC and the no-FTC group of the same scenario
/// *and* settings: two scenarios flown both ways give two comparisons, each with its
/// own counts; settings flown with FTC only give none.
#[test]
fn survival_is_compared_within_one_scenario_and_settings() {
    let run = |scenario: &str, settings: &str, ftc: bool, diverged: bool| {
        let mut r = row(Some((0, 0.5)), 1, diverged);
        (r.scenario, r.settings, r.ftc) = (scenario.into(), settings.into(), ftc);
        r
    };
    let rows = vec![
        run("a", "", true, false),
        run("a", "", false, true),
        run("b", "", true, false),
        run("b", "", true, false),
        run("b", "", false, false),
        run("b", "", false, true),
        run("a", "x", true, false),
    ];
    let s = statistics(&rows);
    let got: Vec<(&str, &str, usize, usize, usize, usize)> = s
        .comparisons
        .iter()
        .map(|c| {
            let (w, o) = (&c.with_ftc, &c.without_ftc);
            (c.scenario.as_str(), c.settings.as_str(), w.count, w.runs, o.count, o.runs)
        })
        .collect();
    assert_eq!(got, vec![("a", "", 1, 1, 0, 1), ("b", "", 2, 2, 1, 2)]);
    assert_eq!(s.comparisons[1].by_alpha.len(), 1);
    assert_eq!((s.comparisons[1].by_alpha[0].1.count, s.comparisons[1].by_alpha[0].2.count), (2, 1));
}
