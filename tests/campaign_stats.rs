//! The campaign statistics on hand-made rows (every figure computed by hand here), the
//! nearest-rank percentile, the exact Poisson bound against published values and against
//! its definition summed term by term, and runs.csv rows read back exactly.

use rotor_ftc::campaign::files::{read_runs, row_line, COLUMNS};
use rotor_ftc::campaign::grid::GridFault;
use rotor_ftc::campaign::run::{RunRow, Verdict};
use rotor_ftc::campaign::stats::{distribution, percentile, poisson_upper_bound, statistics};

fn row(
    fault: Option<(usize, f64)>,
    ftc: bool,
    decl: &[(usize, bool)],
    latency: Option<f64>,
    alpha_hat: Option<f64>,
    diverged: bool,
) -> RunRow {
    // decl: (rotor, before the onset)
    let fault = fault.map(|(rotor, alpha)| GridFault { rotor, alpha, onset: 10.0 });
    let wrong = decl.iter().filter(|d| fault.map_or(true, |f| f.rotor != d.0)).count();
    RunRow {
        fault,
        seed: 1,
        verdict: Verdict {
            isolated_rotor: decl.first().map(|d| d.0),
            isolated_partner: None,
            alpha_hat,
            latency_s: latency,
            false_alarm: decl.iter().any(|d| d.1) || (fault.is_none() && !decl.is_empty()),
            wrong_declarations: wrong,
            declarations: decl.len(),
        },
        max_err_m: 1.0,
        rmse_after_m: 0.5,
        diverged,
        wall_s: 0.1,
        flight_s: 40.0,
        monitored_s: if ftc { 35.0 } else { 0.0 },
        ftc,
        scenario: "s".into(),
        settings: String::new(),
        failure: String::new(),
    }
}

#[test]
fn group_statistics_match_the_hand_computed_figures() {
    let rows = vec![
        // FTC: rotor 0 at α 0.3: correct (0.5 s, α̂ 0.32); wrong rotor 2 first, then right.
        row(Some((0, 0.3)), true, &[(0, false)], Some(0.5), Some(0.32), false),
        row(Some((0, 0.3)), true, &[(2, false), (0, false)], Some(0.9), Some(0.29), false),
        // rotor 1 at α 0.3 declared before the onset (false alarm, not correct), and at α 0.6 correct but diverged.
        row(Some((1, 0.3)), true, &[(1, true), (1, false)], Some(0.7), Some(0.30), false),
        row(Some((1, 0.6)), true, &[(1, false)], Some(0.6), Some(0.55), true),
        // rotor 0 at α 0.6: nothing declared.
        row(Some((0, 0.6)), true, &[], None, None, false),
        // Fault-free: one false alarm in two flights.
        row(None, true, &[(3, false)], None, None, false),
        row(None, true, &[], None, None, false),
        // Without FTC: α 0.3 diverges twice, α 0.6 survives.
        row(Some((0, 0.3)), false, &[], None, None, true),
        row(Some((1, 0.3)), false, &[], None, None, true),
        row(Some((0, 0.6)), false, &[], None, None, false),
        row(None, false, &[], None, None, false),
    ];
    let s = statistics(&rows);
    assert_eq!(s.runs, 11);
    assert_eq!(s.groups.len(), 2);
    let g = &s.groups[0];
    assert!(g.ftc, "FTC group first");
    assert_eq!((g.runs, g.faulty_runs), (7, 5));
    // Accuracy cells (rotor, α): (0, 0.3) 1/2, (0, 0.6) 0/1, (1, 0.3) 0/1, (1, 0.6) 1/1.
    let cells: Vec<(usize, f64, usize, usize)> =
        g.accuracy.iter().map(|c| (c.rotor, c.alpha, c.correct.count, c.correct.runs)).collect();
    assert_eq!(cells, vec![(0, 0.3, 1, 2), (0, 0.6, 0, 1), (1, 0.3, 0, 1), (1, 0.6, 1, 1)]);
    assert_eq!((g.detection.count, g.detection.runs), (2, 5));
    // Latencies 0.5, 0.9, 0.7, 0.6: median 0.65, p95 (rank 4) 0.9.
    let l = g.latency_s.as_ref().unwrap();
    assert_eq!(l.count, 4);
    assert!((l.median - 0.65).abs() < 1e-12 && l.p95 == 0.9 && l.max == 0.9 && l.min == 0.5);
    // α̂ errors over the two correct runs: 0.32 − 0.3 and 0.55 − 0.6.
    let e = g.alpha_error.as_ref().unwrap();
    assert_eq!(e.count, 2);
    assert!((e.mean - (0.02 - 0.05) / 2.0).abs() < 1e-12);
    assert!((g.alpha_abs_error.as_ref().unwrap().max - 0.05).abs() < 1e-12);
    // The 0.55 run diverged: among survivors only 0.02 is left.
    let survived = g.alpha_abs_error_survived.as_ref().unwrap();
    assert_eq!(survived.count, 1);
    assert!((survived.max - 0.02).abs() < 1e-12);
    // False alarms: 1 declaration in 70 s of monitored fault-free flight.
    let fa = &g.false_alarms;
    assert_eq!((fa.fault_free_runs, fa.declarations, fa.runs_with_false_alarm), (2, 1, 1));
    assert!((fa.monitored_h - 70.0 / 3600.0).abs() < 1e-15);
    assert!((fa.fault_free_flight_h - 80.0 / 3600.0).abs() < 1e-15);
    assert!((fa.per_flight_hour.unwrap() - 3600.0 / 70.0).abs() < 1e-9);
    assert!((fa.upper_95_per_flight_hour.unwrap() - 4.743865 * 3600.0 / 70.0).abs() < 1e-3);
    assert_eq!(fa.faulty_runs_with_early_declaration, 1);
    // Wrong declarations: rotor 2 in run 2, rotor 3 in the fault-free run.
    assert_eq!((g.wrong_declarations, g.runs_with_wrong_declarations), (2, 2));
    assert_eq!((g.survival.count, g.survival.runs), (4, 5));
    // Detection per α: 0.3 → 1/3, 0.6 → 1/2: never all; some at both (smallest loss 40 %).
    assert_eq!(g.smallest_loss_always_detected, None);
    assert!((g.smallest_loss_ever_detected.unwrap() - 0.4).abs() < 1e-12);
    // Survival per α: 0.3 → 3/3, 0.6 → 1/2: largest loss always survived 70 %.
    assert!((g.largest_loss_always_survived.unwrap() - 0.7).abs() < 1e-12);
    let o = &s.groups[1];
    assert!(!o.ftc);
    assert_eq!((o.survival.count, o.survival.runs), (1, 3));
    assert!((o.largest_loss_always_survived.unwrap() - 0.4).abs() < 1e-12);
    assert_eq!(o.false_alarms.per_flight_hour, None, "no monitored time without FTC");
    assert_eq!(s.comparisons.len(), 1);
    let c = &s.comparisons[0];
    assert_eq!((c.with_ftc.count, c.without_ftc.count), (4, 1));
    assert_eq!(c.by_alpha.len(), 2);
    assert_eq!((c.by_alpha[0].1.count, c.by_alpha[0].2.count), (3, 0));
    // The JSON writes rotors 1-based.
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["groups"][0]["accuracy"][0]["rotor"], 1);
    assert_eq!(json["groups"][0]["accuracy"][3]["rotor"], 2);
}

#[test]
fn nearest_rank_percentiles_and_medians() {
    let v: Vec<f64> = (1..=20).map(f64::from).collect();
    assert_eq!(percentile(&v, 95.0), 19.0);
    assert_eq!(percentile(&v, 100.0), 20.0);
    assert_eq!(percentile(&v, 5.0), 1.0);
    assert_eq!(percentile(&[3.0], 95.0), 3.0);
    let d = distribution([4.0, 1.0, 3.0, 2.0, f64::NAN]).unwrap();
    assert_eq!((d.count, d.median, d.min, d.max, d.mean), (4, 2.5, 1.0, 4.0, 2.5));
    assert_eq!(distribution([5.0, 1.0, 3.0]).unwrap().median, 3.0);
    assert!(distribution(std::iter::empty()).is_none());
}

/// Published one-sided 95 % upper limits (χ²₀.₉₅(2k + 2)/2): 2.996, 4.744, 6.296, 7.754;
/// k = 10: 16.962. And the defining equation P(N ≤ k; μ_u) = 0.05, summed term by term.
#[test]
fn poisson_upper_bound_matches_the_tables_and_its_definition() {
    for (k, table) in [(0u64, 2.995732), (1, 4.743865), (2, 6.295794), (3, 7.753657), (10, 16.9622)] {
        let mu = poisson_upper_bound(k, 0.95);
        assert!((mu - table).abs() < 2e-4, "k = {k}: {mu} against {table}");
    }
    assert!((poisson_upper_bound(0, 0.95) - 20f64.ln()).abs() < 1e-8);
    for k in [0u64, 1, 5, 17, 40] {
        for conf in [0.9, 0.95, 0.99] {
            let mu = poisson_upper_bound(k, conf);
            let mut term = (-mu).exp();
            let mut cdf = term;
            for j in 1..=k {
                term *= mu / j as f64;
                cdf += term;
            }
            assert!((cdf - (1.0 - conf)).abs() < 1e-8, "k = {k}, {conf}: P(N <= k) = {cdf}");
        }
    }
}

#[test]
fn rows_are_read_back_exactly_and_torn_lines_are_detected() {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-campaign-rows-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut a = row(Some((2, 0.3)), true, &[(2, false)], Some(0.5380000000000003), Some(0.31234567890123), false);
    a.settings = "mismatch.factor=0.9;initial.position=[1, 2, 3]".into();
    a.failure = "t = 3 s: \"quoted\", with a comma".into();
    a.max_err_m = f64::NAN;
    let b = row(None, false, &[], None, None, true);
    let p = dir.join("runs.csv");
    let text = format!("{}\n{}{}", COLUMNS.join(","), row_line(&a), row_line(&b));
    std::fs::write(&p, &text).unwrap();
    let (rows, torn) = read_runs(&p).unwrap();
    assert!(!torn);
    assert_eq!(rows.len(), 2);
    assert!(rows[0].max_err_m.is_nan());
    let mut a2 = rows[0].clone();
    a2.max_err_m = a.max_err_m;
    a.wall_s = a2.wall_s; // written with 4 decimals
    assert_eq!(format!("{a2:?}"), format!("{a:?}"));
    assert_eq!(rows[1], b);
    assert_eq!(rows[0].key(), a.key());
    std::fs::write(&p, &text[..text.len() - 5]).unwrap();
    let (rows, torn) = read_runs(&p).unwrap();
    assert!(torn);
    assert_eq!(rows.len(), 1);
    // A bad row in the middle is an error naming the file, the line and the column.
    std::fs::write(&p, text.replacen(",true,", ",maybe,", 1)).unwrap();
    let e = read_runs(&p).unwrap_err().to_string();
    assert!(e.contains("runs.csv") && e.contains("line 2") && e.contains("true or false"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
