//! With the `serde` feature the result types derive both `Serialize` and
//! `Deserialize` (the feature tables say so): the checker's report and a run's summary
//! read back what they write, and `summary.json`'s 1-based rotor comes back 0-based.

use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::assumptions::{check, AssumptionReport};
use rotor_ftc::simulation::output::record::Summary;

#[test]
fn the_checkers_report_reads_back_what_it_writes() {
    let report = check(&presets::paper_octorotor_as_printed().allocation_matrix()).expect("a valid matrix");
    assert!(!report.parallel_pairs.is_empty(), "the printed eq. (36) has a parallel pair");
    let json = serde_json::to_string(&report).expect("serialises");
    let back: AssumptionReport = serde_json::from_str(&json).expect("deserialises");
    // serde_json reads a float back to within one unit in the last place.
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    assert!(close(back.margins.rank, report.margins.rank) && close(back.margins.pairwise, report.margins.pairwise));
    assert!(close(back.margins.row_deletion, report.margins.row_deletion));
    assert_eq!(
        (back.margins.pairwise_worst, back.margins.row_deletion_worst),
        (report.margins.pairwise_worst, report.margins.row_deletion_worst)
    );
    assert_eq!(
        (back.rotors, back.rank, back.isolable, back.surjective),
        (report.rotors, report.rank, report.isolable, report.surjective)
    );
    assert_eq!((&back.parallel_pairs, &back.zero_columns), (&report.parallel_pairs, &report.zero_columns));
    assert_eq!(back.rank_deficient_row_deletions, report.rank_deficient_row_deletions);
}

/// A `summary.json` as `simulate` writes it (rotor 1 for people): read, it names index
/// 0; written again, it is the same JSON value.
#[test]
fn a_summary_reads_back_with_its_rotor_numbering() {
    let text = r#"{"scenario":"paper-case1","ftc":true,"seed":1,"steps":40000,"sim_time_s":40.0,
        "wall_time_s":0.79,"fault_time_s":10.0,"isolated_rotor":1,"isolated_rotors":[1],"alpha_hat":[0.3,1.0,1.0,1.0,1.0,1.0],
        "detection_time_s":10.023,"pos_rmse_m":0.26,"pos_rmse_after_fault_m":0.29,
        "max_pos_err_after_fault_m":0.50,"max_pos_err_m":0.50,"diverged":false,"diverged_at_s":null}"#;
    let summary: Summary = serde_json::from_str(text).expect("a summary.json");
    assert_eq!(summary.isolated_rotor, Some(0), "rotor 1 in the file is index 0");
    let again: serde_json::Value = serde_json::to_value(&summary).expect("serialises");
    let original: serde_json::Value = serde_json::from_str(text).expect("JSON");
    assert_eq!(again, original);
    let zero = text.replace(r#""isolated_rotor":1"#, r#""isolated_rotor":0"#);
    let err = serde_json::from_str::<Summary>(&zero).expect_err("rotor 0 does not exist for people");
    assert!(err.to_string().contains("start at 1"), "{err}");
}
