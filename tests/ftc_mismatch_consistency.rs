//! `proofs/ftc_mismatch_consistency.md`: with the model scaled by `c` (mass, inertia,
//! `k_t`, `k_d` together), `A_model = c A` and the identifier on the model converges to
//! `c χ`, so `α` read from `(χ̂, W̄)` against `A_model` is unbiased.

use nalgebra::{Matrix3, Vector3};
use rotor_ftc::airframe::presets;
use rotor_ftc::ftc::paper::run_scenario;
use rotor_ftc::identification::{Identifier, RiccatiParams};
use rotor_ftc::simulation::scenario::Scenario;

#[test]
fn the_scaled_airframe_has_the_scaled_allocation() {
    for af in [presets::paper_hexarotor(), presets::x8_octorotor()] {
        let a = af.allocation_matrix();
        let b = af.scaled(0.8).allocation_matrix();
        for i in 0..a.rotor_count() {
            let (ca, cb) = (a.column(i), b.column(i));
            for r in 0..4 {
                assert!((cb[r] - 0.8 * ca[r]).abs() <= 1e-12 * ca[r].abs().max(1e-9), "column {i} row {r}");
            }
        }
    }
}

/// Noise-free flight of the true body under a constant wrench `χ`, identified on the
/// 0.8× model: `χ̂ → 0.8 χ`.
#[test]
fn the_identifier_on_the_scaled_model_returns_the_scaled_wrench() {
    let truth = presets::paper_hexarotor();
    let (m, j) = (truth.mass().unwrap(), truth.inertia().unwrap());
    let j_inv = j.try_inverse().unwrap();
    let mut id = Identifier::from_airframe(&truth.scaled(0.8), RiccatiParams::default()).unwrap();
    let tau = Vector3::new(0.004, -0.003, 0.002);
    let thrust = 0.95 * m * 9.80665;
    let (h, sub) = (1e-3, 20);
    let (mut w, mut v, r) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros(), Matrix3::<f64>::identity());
    for _ in 0..6000 {
        id.step(h, &w, &v, &r).unwrap();
        for _ in 0..sub {
            // Euler's equation and (1) with R = I held (the torque is tiny: R barely moves,
            // and the identifier is told R = I, consistent with this integration).
            let wd = j_inv * (tau - w.cross(&(j * w)));
            w += wd * (h / sub as f64);
            v += Vector3::new(0.0, 0.0, 9.80665 - thrust / m) * (h / sub as f64);
        }
    }
    let chi = id.wrench();
    let want = [0.8 * tau.x, 0.8 * tau.y, 0.8 * tau.z, 0.8 * thrust];
    for k in 0..4 {
        assert!((chi[k] - want[k]).abs() <= 0.01 * want[k].abs(), "component {k}: {} vs {}", chi[k], want[k]);
    }
    // And not the unscaled wrench.
    assert!((chi[3] - thrust).abs() > 0.1 * thrust);
}

/// In closed loop (case 2, fault-free, noise and delays), the isolator's per-sample
/// factors average to 1 within 0.01 for every rotor, with the 0.8 mismatch and without it.
#[test]
fn closed_loop_factors_are_unbiased_with_and_without_the_mismatch() {
    for mismatch in [0.8, 1.0] {
        let mut s = Scenario::load("paper-case2").unwrap();
        s.faults.clear();
        s.mismatch = rotor_ftc::simulation::scenario::Mismatch::uniform(mismatch);
        let run = run_scenario(&s, true, &mut |_| {}).unwrap();
        for (k, st) in run.sample_alpha.iter().enumerate() {
            let (mean, _, count) = st.unwrap();
            assert!(count > 1000);
            assert!((mean - 1.0).abs() <= 0.01, "mismatch {mismatch} rotor {}: mean alpha {mean}", k + 1);
        }
    }
}
