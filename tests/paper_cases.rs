//! The scenario suite: the paper's two cases, full length (40 s, 40 000 steps each),
//! seeded, with and without the fault-tolerant loop, and fault-free flights.
//!
//! Thresholds and why:
//! - `α̂` within 0.05 of the truth (the reproduction's bound) over the last 5 s;
//! - bounded with FTC: no divergence, maximum deviation after the fault below 10 m (an
//!   exact reconstruction installed 1 s after the fault, the latency of a decision that
//!   has to wait for the identifier's slow thrust channel, already deviates 6 m in case 1),
//!   and back on the path: error below 1 m over the last 5 s;
//! - "worse without FTC": case 1 diverges without the loop (the paper's claim, and it holds
//!   here); in case 2 the baseline survives (as the paper says), so worse means a position
//!   RMSE after the fault at least twice that with the loop and a larger maximum deviation.
//!   Figure 11's claim (healthy rotors' speeds change less with the loop) does not hold
//!   here (the reallocation moves load off rotor 1 onto them): the report says so, and no
//!   test pretends otherwise.

use rotor_ftc::ftc::paper::{metrics, run_scenario, RunMetrics};
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::motors::Fault;

fn run(name: &str, seed: u64, ftc: bool, edit: impl FnOnce(&mut Scenario)) -> RunMetrics {
    let mut s = Scenario::load(name).unwrap();
    s.seed = seed;
    edit(&mut s);
    let r = run_scenario(&s, ftc, &mut |_| {}).unwrap();
    assert!(r.loop_failure.is_none(), "{:?}", r.loop_failure);
    metrics(&s, &r)
}

fn assert_isolated(m: &RunMetrics, rotor: usize, alpha: f64, t_f: f64) {
    assert_eq!(m.isolated_rotor, Some(rotor), "{m:?}");
    assert_eq!(m.false_alarms_before_fault, 0, "{m:?}");
    assert!(m.declarations.iter().all(|d| d.0 == rotor && d.1 > t_f), "only rotor {rotor}, after the fault: {m:?}");
    let (mean, _) = m.alpha_hat_running.unwrap();
    assert!((mean - alpha).abs() <= 0.05, "alpha_hat {mean} vs {alpha}");
    let (sample_mean, _) = m.alpha_hat_samples.unwrap();
    assert!((sample_mean - alpha).abs() <= 0.05, "per-sample alpha_hat {sample_mean} vs {alpha}");
    assert!(!m.diverged && m.max_deviation_after_fault_m.unwrap() < 10.0, "{m:?}");
    assert!(m.back_on_path && m.max_final_m < 1.0, "{m:?}");
}

#[test]
fn case1_the_loop_isolates_rotor_1_and_keeps_the_hexarotor_on_its_path() {
    for seed in [1, 7] {
        let m = run("paper-case1", seed, true, |_| {});
        assert_isolated(&m, 1, 0.3, 10.0);
    }
}

#[test]
fn case1_without_the_loop_the_hexarotor_diverges() {
    let with = run("paper-case1", 1, true, |_| {});
    let without = run("paper-case1", 1, false, |_| {});
    assert!(without.diverged, "{without:?}");
    assert!(with.max_deviation_after_fault_m.unwrap() < without.max_deviation_after_fault_m.unwrap());
}

#[test]
fn case2_the_loop_isolates_rotor_1_and_beats_the_baseline() {
    let with = run("paper-case2", 1, true, |_| {});
    assert_isolated(&with, 1, 0.4, 14.0);
    let without = run("paper-case2", 1, false, |_| {});
    assert!(!without.diverged, "the paper's baseline survives case 2: {without:?}");
    let (a, b) = (with.rmse_after_fault_m.unwrap(), without.rmse_after_fault_m.unwrap());
    assert!(2.0 * a <= b, "RMSE after the fault {a} with vs {b} without");
    assert!(with.max_deviation_after_fault_m.unwrap() < without.max_deviation_after_fault_m.unwrap());
}

#[test]
fn fault_free_flights_declare_nothing() {
    for name in ["paper-case1", "paper-case2"] {
        for seed in [1, 2, 3] {
            let m = run(name, seed, true, |s| s.faults.clear());
            assert!(m.declarations.is_empty(), "{name} seed {seed}: {m:?}");
            // Not even the start of a spurious run of evidence long enough to matter.
            assert!(m.longest_evidence_s.unwrap() < 0.1, "{name} seed {seed}: {m:?}");
        }
    }
}

#[test]
fn a_second_fault_after_the_first_is_isolated_too() {
    let m = run("paper-case2", 1, true, |s| s.faults.push(Fault { rotor: 4, alpha: 0.5, time: 24.0 }));
    assert!(!m.diverged && m.back_on_path, "{m:?}");
    assert_eq!(m.declarations.first().map(|d| d.0), Some(1));
    let last5 = m.declarations.iter().rfind(|d| d.0 == 5).expect("rotor 5 declared");
    assert!(last5.1 > 24.0, "{m:?}");
    assert!((last5.3 - 0.5).abs() <= 0.05, "rotor 5 factor {} vs 0.5: {m:?}", last5.3);
    let (mean1, _) = m.alpha_hat_running.unwrap();
    assert!((mean1 - 0.4).abs() <= 0.05, "rotor 1 running factor {mean1} vs 0.4");
    assert!(m.declarations.iter().all(|d| d.0 == 1 || d.0 == 5), "{m:?}");
}

/// The report's explanation of case 1's latency: rotor 4's torque column is exactly the
/// negative of rotor 1's, so only the thrust row separates the two hypotheses.
#[test]
fn hexarotor_rotor_4_torque_column_is_minus_rotor_1s() {
    let a = rotor_ftc::airframe::presets::paper_hexarotor().allocation_matrix();
    let (c1, c4) = (a.column(0), a.column(3));
    for r in 0..3 {
        assert!((c1[r] + c4[r]).abs() <= 1e-12 * c1[r].abs().max(1e-6), "row {r}: {} vs {}", c1[r], c4[r]);
    }
    assert!((c1[3] - c4[3]).abs() <= 1e-12 * c1[3].abs(), "same thrust");
}

/// The oracle (exact reconstruction at the fault instant) keeps case 1 within 1 m: the
/// loop's larger deviation is the cost of its detection latency, not of the fault.
#[test]
fn an_exact_reconstruction_at_the_fault_keeps_case_1_within_a_metre() {
    use rotor_ftc::ftc::paper::OracleReconstruction;
    use rotor_ftc::simulation::output::record::{self, RecordOptions};
    let s = Scenario::load("paper-case1").unwrap();
    let mut sim = s.build(OracleReconstruction::for_scenario(&s)).unwrap();
    let options = RecordOptions { duration: s.duration, output_rate: 100.0, flight_log: false, alpha_window: 5.0 };
    let rec =
        record::run(&mut sim, &options, &record::RunLabels { scenario: "oracle", ftc: true, seed: 1 }, &mut |_| {})
            .unwrap();
    assert!(!rec.summary.diverged);
    assert!(rec.summary.max_pos_err_after_fault_m.unwrap() < 1.0, "{:?}", rec.summary);
}
