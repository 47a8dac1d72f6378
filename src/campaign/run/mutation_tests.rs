//! Tests that a plausible bug in one run fails: the FTC switch (the campaign's and the
//! scenario's, both needed), the monitored time, the two-sample record of a run that is
//! not kept, the check that the loop can be built, a declaration exactly at the onset.
//! Each flies a short hover (0.4–2 s) rather than a whole campaign.

use super::*;

/// A hover of the paper hexarotor, 1 m up, told the truth, with the fault-tolerant loop
/// from 0.1 s, written at 100 Hz: cheap to load (no minimum-snap search) and to fly, even
/// at the mutation profile's `opt-level = 0`.
pub(in crate::campaign) const HOVER: &str = "name = \"hover\"\nairframe = \"paper-hexarotor\"\nduration = 1.0\n\
    output_rate = 100.0\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -1.0]\n\
    [ftc]\nenabled = true\nstart_time = 0.1\n";

/// [`HOVER`] written to a file of its own (for the campaign's planning, which loads a
/// scenario by name or path).
pub(in crate::campaign) fn hover_file(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-campaign-mutation-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let path = dir.join("hover.toml");
    std::fs::write(&path, HOVER).expect("written");
    path
}

/// [`HOVER`] cut to `duration` s, its loop on or off.
fn short(duration: f64, ftc_enabled: bool) -> Scenario {
    let dir = std::env::temp_dir();
    let mut s = Scenario::from_toml_str(HOVER, "hover", "hover", &dir).expect("a valid scenario");
    s.duration = duration;
    s.ftc.enabled = ftc_enabled;
    s
}

const FAULT_FREE: RunSpec = RunSpec { settings: 0, seed: 7, fault: None };

/// The loop runs only when both the campaign and the scenario ask for it; the time it
/// could declare is the flight from the FTC start on (0.4 − 0.1 s), and 0 without it.
#[test]
fn the_loop_runs_only_when_campaign_and_scenario_both_ask_and_its_time_is_counted_from_its_start() {
    let on = run_one(&short(0.4, true), "", &FAULT_FREE, true).expect("flies");
    assert!(on.ftc, "{on:?}");
    assert!((on.flight_s - 0.4).abs() < 1e-9, "{on:?}");
    assert!((on.monitored_s - 0.3).abs() < 1e-9, "monitored {} s, expected 0.4 − 0.1", on.monitored_s);
    for (enabled, ftc) in [(true, false), (false, true), (false, false)] {
        let off = run_one(&short(0.4, enabled), "", &FAULT_FREE, ftc).expect("flies");
        assert!(!off.ftc, "scenario FTC {enabled}, campaign FTC {ftc}: {off:?}");
        assert_eq!(off.monitored_s, 0.0, "scenario FTC {enabled}, campaign FTC {ftc}");
        assert!((off.flight_s - 0.4).abs() < 1e-9);
        assert_eq!(off.verdict.declarations, 0);
    }
}

/// A run not kept records two time-series rows (start and end: the summary's metrics are
/// accumulated on the fly); a kept one every `1 / output_rate` s (100 Hz: 201 rows in
/// 2 s) with its flight log.
#[test]
fn a_run_not_kept_records_two_rows_and_a_kept_one_every_output_step() {
    let s = short(2.0, true);
    let (flown, _) = fly(&s, NoFaultTolerance, false, false).expect("builds");
    let record = flown.expect("flies");
    assert_eq!(record.timeseries_rows(), 2);
    assert!(record.flight_log.is_empty());
    let (flown, _) = fly(&s, NoFaultTolerance, false, true).expect("builds");
    let record = flown.expect("flies");
    assert_eq!(s.output_rate, 100.0);
    assert_eq!(record.timeseries_rows(), 201);
    assert!(!record.flight_log.is_empty());
    let (row, kept) = run_one_recorded(&s, "", &FAULT_FREE, true, true).expect("flies");
    let kept = kept.expect("kept");
    assert_eq!(kept.timeseries_rows(), 201);
    let (same, none) = run_one_recorded(&s, "", &FAULT_FREE, true, false).expect("flies");
    assert!(none.is_none());
    assert_eq!(RunRow { wall_s: 0.0, ..row }, RunRow { wall_s: 0.0, ..same });
}

/// The loop is built (and can refuse) only when it would run. A scenario whose FTC
/// start time is not finite is refused either way, but by the loop (`RunError::Ftc`)
/// only when the loop runs; otherwise by the scenario's own check, which names the field.
/// And a scenario that cannot be assembled is refused.
#[test]
fn check_buildable_builds_the_loop_only_when_it_would_run() {
    let mut s = short(0.4, true);
    s.ftc.start_time = f64::NAN;
    match check_buildable(&s, true) {
        Err(RunError::Ftc(message)) => assert!(message.contains("start_time"), "{message}"),
        other => panic!("expected the loop refused, got {other:?}"),
    }
    for (enabled, ftc) in [(true, false), (false, true)] {
        s.ftc.enabled = enabled;
        match check_buildable(&s, ftc) {
            Err(RunError::Scenario(e)) => assert!(e.to_string().contains("ftc.start_time"), "{e}"),
            other => panic!("scenario FTC {enabled}, campaign FTC {ftc}: expected the scenario refused, got {other:?}"),
        }
    }
    let mut broken = short(0.4, false);
    broken.duration = f64::NAN;
    assert!(matches!(check_buildable(&broken, false), Err(RunError::Scenario(_))));
    assert_eq!(check_buildable(&short(0.4, true), true), Ok(()));
    assert_eq!(check_buildable(&short(0.4, true), false), Ok(()));
}

/// A declaration exactly at the onset is the detection (latency 0), not a false alarm.
#[test]
fn a_declaration_at_the_onset_is_no_false_alarm() {
    let fault = Some(GridFault { rotor: 2, alpha: 0.3, onset: 10.0 });
    let at = classify(fault, &[(10.0, 2, None)], &[1.0, 1.0, 0.3]);
    assert!(!at.false_alarm, "{at:?}");
    assert_eq!(at.latency_s, Some(0.0));
    assert!(classify(fault, &[(10.0 - 1e-9, 2, None)], &[1.0, 1.0, 0.3]).false_alarm);
}
