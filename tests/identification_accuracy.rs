//! Identification accuracy on the case-1 flight: the simulator's true
//! wrench in `timeseries.csv`, and the paper's identifier measured against it from the FTC
//! start to the fault (`docs/src/identification.md`, "Identification accuracy on the case-1 flight").

use rotor_ftc::ftc::accuracy::{identification_accuracy, IdentificationAccuracy};
use rotor_ftc::ftc::FaultTolerantLoop;
use rotor_ftc::simulation::output::record::{self, RecordOptions, RunLabels};
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::sensors::NoiseLevels;

/// The true-wrench columns are `A_true (α_i ω_i²)` rebuilt from the same row's `speed_i`
/// and `alpha_i` columns and the true airframe — with a fault in the window, so the
/// factor is in — and they come after `pos_err`, followed only by the true wind.
#[test]
fn the_true_wrench_columns_are_a_true_times_the_true_effect() {
    let mut s = Scenario::load("paper-case1").unwrap();
    s.faults[0].time = 0.5;
    // The loop refuses a loss before it starts deciding (5 s in case 1).
    s.ftc.start_time = 0.0;
    let n = s.airframe.rotor_count();
    let a = s.airframe.allocation_matrix();
    let mut sim = s.build(FaultTolerantLoop::for_scenario(&s).unwrap()).unwrap();
    let options = RecordOptions { duration: 1.0, output_rate: 100.0, flight_log: false, alpha_window: 1.0 };
    let labels = RunLabels { scenario: "true-wrench", ftc: true, seed: s.seed };
    let rec = record::run(&mut sim, &options, &labels, &mut |_| {}).unwrap();
    let cols = &rec.timeseries_columns;
    let names = ["tau_x_true", "tau_y_true", "tau_z_true", "thrust_true"];
    // After `pos_err`, before the true wind (`wind_x, wind_y, wind_z`).
    let at = cols.iter().position(|c| c == "pos_err").unwrap();
    assert_eq!(&cols[at..at + 8], &["pos_err", names[0], names[1], names[2], names[3], "wind_x", "wind_y", "wind_z"]);
    let true_cols: Vec<Vec<f64>> = names.iter().map(|c| rec.timeseries_column(c).unwrap()).collect();
    let speed: Vec<Vec<f64>> = (1..=n).map(|i| rec.timeseries_column(&format!("speed_{i}")).unwrap()).collect();
    let alpha: Vec<Vec<f64>> = (1..=n).map(|i| rec.timeseries_column(&format!("alpha_{i}")).unwrap()).collect();
    let mut saw_fault = false;
    for row in 0..rec.timeseries_rows() {
        saw_fault |= alpha.iter().any(|c| c[row] < 1.0);
        for (r, col) in true_cols.iter().enumerate() {
            let expected: f64 = (0..n).map(|i| a.column(i)[r] * alpha[i][row] * speed[i][row].powi(2)).sum();
            let scale = if r == 3 { 60.0 } else { 1.0 };
            assert!((col[row] - expected).abs() <= 1e-9 * scale, "row {row} {}: {} vs {expected}", names[r], col[row]);
        }
    }
    assert!(saw_fault, "the window must contain the fault");
    // Before the fault (t < 0.5 s) the vehicle hovers on its true mass.
    let thrust = &true_cols[3][..50];
    let mg = s.airframe.mass().unwrap() * 9.80665;
    let mean = thrust.iter().sum::<f64>() / thrust.len() as f64;
    assert!((mean / mg - 1.0).abs() < 0.05, "mean true thrust {mean} N vs m g {mg} N");
}

fn case1(noise: Option<NoiseLevels>) -> IdentificationAccuracy {
    let mut s = Scenario::load("paper-case1").unwrap();
    if let Some(n) = noise {
        s.noise = n;
    }
    assert_eq!(s.seed, 1);
    let to = s.faults.first().map(|f| f.time).unwrap();
    let a = identification_accuracy(&s, s.ftc.start_time, to).unwrap();
    eprintln!("case 1, {} .. {to} s, noise {:?}: {a:#?}", s.ftc.start_time, s.noise);
    a
}

/// Measured on case 1 (seed 1, paper noise, delays, 0.8× model), 5 s .. 10 s (`docs/src/identification.md`):
/// thrust 0.78 % aligned (0.85 % unaligned) — the goal (≤ 1.5 %) is met; torque ratio 0.94
/// aligned (1.02 unaligned) — the goal (≤ 0.4) is NOT met: the figure is pinned in its
/// band so a regression shows, and an improvement below 0.4 must update this test and the
/// guide (`docs/src/identification.md`).
#[test]
fn case1_identification_accuracy_before_the_fault() {
    let a = case1(None);
    assert_eq!(a.samples, 5000);
    assert_eq!((a.torque_scale, a.thrust_scale), (0.8, 0.8));
    // Goal met: thrust RMS error ≤ 1.5 % of the mean thrust, aligned and unaligned.
    assert!(a.aligned.thrust_error_percent <= 1.5, "{:?}", a.aligned);
    assert!(a.unaligned.thrust_error_percent <= 1.5, "{:?}", a.unaligned);
    // Goal not met: torque ratio measured 0.94 (aligned); pinned to its order.
    assert!(
        a.aligned.torque_error_ratio > 0.4,
        "goal met now: update the test and docs/src/identification.md: {:?}",
        a.aligned
    );
    assert!(a.aligned.torque_error_ratio < 1.2, "regression: {:?}", a.aligned);
    // The alignment helps both channels (the instants the identifier sees).
    assert!(a.aligned.torque_rms_error < a.unaligned.torque_rms_error, "{a:?}");
    assert!(a.aligned.thrust_rms_error < a.unaligned.thrust_rms_error, "{a:?}");
}

/// Why the torque goal is missed: with the paper's noise, the true torque itself is mostly
/// the controller's answer to gyro noise (RMS 0.072 N·m, against 0.0011 N·m on the same
/// flight without noise), far above the identifier's bandwidth (torque time constant
/// 0.24 s). Without noise the ratio meets the goal; against the truth passed through the
/// identifier's own response the noisy ratio drops well below the raw one.
#[test]
fn case1_torque_error_is_the_noise_driven_torque_above_the_identifier_bandwidth() {
    let quiet = case1(Some(NoiseLevels::NONE));
    let noisy = case1(None);
    assert!(quiet.aligned.torque_error_ratio <= 0.4, "{quiet:?}");
    assert!(noisy.rms_torque > 20.0 * quiet.rms_torque, "{quiet:?} {noisy:?}");
    assert!(noisy.lagged.torque_error_ratio < 0.5 * noisy.aligned.torque_error_ratio, "{noisy:?}");
}

/// Under a per-parameter mismatch the identifier's wrench scales by the inertia factor
/// (torque) and the mass factor (thrust), not by the rotor coefficients
/// (`proofs/ftc_mismatch_consistency.md`, part 3): noise-free case 1 with the non-uniform mismatch's
/// factors (mass 1.1, inertia 0.8, k_t 0.9, k_d 1.2), against that scale and the
/// identifier's own response (the `lagged` figures), leaves 0.04 % thrust and 0.008 torque
/// ratio (measured); the scale of k_t (0.9) on the thrust would leave 18 %, that of k_t
/// (0.9) on the torque 12 %.
#[test]
fn per_parameter_mismatch_scales_torque_by_inertia_and_thrust_by_mass() {
    use rotor_ftc::simulation::scenario::Mismatch;
    let mut s = Scenario::load("paper-case1").unwrap();
    s.noise = NoiseLevels::NONE;
    s.mismatch =
        Mismatch { mass: 1.1, inertia: 0.8, thrust_coefficient: 0.9, torque_coefficient: 1.2, ..Mismatch::NONE };
    let to = s.faults[0].time;
    let a = identification_accuracy(&s, s.ftc.start_time, to).unwrap();
    assert_eq!((a.torque_scale, a.thrust_scale), (0.8, 1.1));
    assert!(a.lagged.thrust_error_percent <= 0.2, "{a:?}");
    assert!(a.lagged.torque_error_ratio <= 0.05, "{a:?}");
    assert!(a.aligned.thrust_error_percent <= 1.5, "{a:?}");
}
