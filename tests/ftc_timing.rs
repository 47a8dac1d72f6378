//! The timing alignment of the loop (`proofs/ftc_timing_alignment.md`): the identifier's
//! own response times that [`Alignment::Matched`] assumes, and the bias of the per-sample
//! `α̂` with and without the alignment on fault-free closed-loop flights.

use nalgebra::{Matrix3, Vector3};
use rotor_ftc::airframe::presets;
use rotor_ftc::ftc::{Alignment, FaultTolerantLoop, LoopSettings};
use rotor_ftc::identification::{Identifier, RiccatiParams};
use rotor_ftc::simulation::scenario::Scenario;

/// 63 % rise times of `χ̂` after steps in torque and thrust, noise-free, hexarotor 0.8×.
#[test]
fn the_identifier_response_times_are_the_ones_the_alignment_assumes() {
    let model = presets::paper_hexarotor().scaled(0.8);
    let (m, j) = (model.mass().unwrap(), model.inertia().unwrap());
    let j_inv = j.try_inverse().unwrap();
    let mut id = Identifier::from_airframe(&model, RiccatiParams::default()).unwrap();
    let h = 1e-3;
    let g = 9.80665;
    let (mut w, mut v) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros());
    let (mut rise_tau, mut rise_thrust) = (None, None);
    for k in 0..14_000 {
        let t = k as f64 * h;
        let (tau, thrust) = if t >= 10.0 { (0.1, 0.9 * m * g) } else { (0.0, m * g) };
        id.step(h, &w, &v, &Matrix3::identity()).unwrap();
        let c = id.wrench();
        if t >= 10.0 && rise_tau.is_none() && c[0] >= 0.632 * 0.1 {
            rise_tau = Some(t - 10.0);
        }
        if t >= 10.0 && rise_thrust.is_none() && c[3] <= m * g - 0.632 * 0.1 * m * g {
            rise_thrust = Some(t - 10.0);
        }
        w += j_inv * Vector3::new(tau, 0.0, 0.0) * h;
        v += Vector3::new(0.0, 0.0, g - thrust / m) * h;
    }
    let (lag_tau, lag_thrust) = LoopSettings::tuned(0.0).identifier_lag;
    let (a, b) = (rise_tau.unwrap(), rise_thrust.unwrap());
    assert!((a / lag_tau - 1.0).abs() < 0.1, "torque rise {a} s vs assumed {lag_tau} s");
    assert!((b / lag_thrust - 1.0).abs() < 0.1, "thrust rise {b} s vs assumed {lag_thrust} s");
}

fn per_sample_bias(name: &str, alignment: Alignment) -> f64 {
    let mut s = Scenario::load(name).unwrap();
    s.faults.clear();
    let mut settings = LoopSettings::tuned(s.ftc.start_time);
    settings.alignment = alignment;
    let mut fl = FaultTolerantLoop::for_scenario_with(&s, settings).unwrap();
    fl.collect_statistics_from(s.ftc.start_time);
    let mut sim = s.build(fl).unwrap();
    for _ in 0..((s.duration / s.step) as usize) {
        sim.step().unwrap();
    }
    let st = sim.fault_tolerance().statistics();
    (0..s.airframe.rotor_count()).map(|k| (st.mean_sd(k).unwrap().0 - 1.0).abs()).fold(0.0, f64::max)
}

/// Measured (`docs/src/ftc.md`): matched bias ≤ 0.004, raw bias ≈ 0.11 (case 1) and 0.15 (case 2).
#[test]
fn alignment_removes_the_bias_of_the_per_sample_factors() {
    for name in ["paper-case1", "paper-case2"] {
        let matched = per_sample_bias(name, Alignment::Matched);
        let raw = per_sample_bias(name, Alignment::Raw);
        assert!(matched < 0.01, "{name}: matched bias {matched}");
        assert!(raw > 5.0 * matched && raw > 0.05, "{name}: raw bias {raw} vs matched {matched}");
    }
}
