//! Tests that a moved default of the detector fails: each default of [`DetectorConfig`]
//! is the value its documentation states (the false-alarm figure `3.7·10⁻⁴` in 10
//! flight-hours of an 8-rotor vehicle at 1 kHz is computed from the threshold 7), and
//! the defaults pass their own validation.

use super::*;

#[test]
fn the_defaults_are_the_documented_ones() {
    let c = DetectorConfig::default();
    assert_eq!(c.gyro_noise, 0.001);
    assert_eq!(c.threshold, 7.0);
    assert_eq!(c.window, 0.03);
    assert_eq!(c.isolation_margin, 25.0);
    assert_eq!(c.isolation_time, 0.3);
    assert_eq!(c.nuisance_window, 2.0);
    assert_eq!(c.nuisance_prior_sd, 0.5);
    assert_eq!(c.refine_time, 0.2);
    assert_eq!(c.lag_window, 2.0);
    assert!(!c.learn_motor_lag, "the motor-lag error is not learnt by default");
    assert!(!c.learn_gain, "the per-axis gain is not learnt by default");
    assert!(c.validate().is_ok());
    // Φ̄(7) = 1.28·10⁻¹²: 3.6·10⁷ steps × 8 rotors × Φ̄(7) = 3.68·10⁻⁴.
    let ten_hours = expected_false_alarms(c.threshold, 8, 0.001, 36_000.0);
    assert!((ten_hours - 3.7e-4).abs() < 0.05e-4, "{ten_hours}");
}

fn hexarotor(minimum_loss: f64) -> SequentialDetector {
    let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
    let config = DetectorConfig { minimum_loss, ..DetectorConfig::default() };
    SequentialDetector::new(&a, &(Matrix3::identity() * 0.2), config).unwrap()
}

/// The minimum loss of interest of hypothesis `i` is `β_min · max(1, W̄ / Ŵ_i)`, by hand:
/// a rotor at or above the typical effect keeps `β_min`; one at two sevenths of it
/// (`W̄ = 1.75`, `Ŵ₅ = 0.5`) needs 3.5 times as much; one commanded to nothing can lose
/// nothing (infinite); and with no minimum at all (`β_min = 0`) it stays 0, never 0 · ∞.
#[test]
fn the_minimum_loss_is_of_a_typical_rotors_effect_by_hand() {
    let mut d = hexarotor(0.05);
    d.effect_mean = vec![2.0, 2.0, 1.75, 2.0, 2.0, 0.5];
    d.effect_typical = 1.75;
    assert_eq!(d.minimum_now(0), 0.05);
    assert_eq!(d.minimum_now(2), 0.05);
    assert_eq!(d.minimum_now(5), 0.05 * 3.5);
    d.effect_mean[5] = 0.0;
    assert_eq!(d.minimum_now(5), f64::INFINITY);
    let mut none = hexarotor(0.0);
    none.effect_mean = vec![2.0, 2.0, 1.75, 2.0, 2.0, 0.0];
    none.effect_typical = 1.625;
    assert_eq!(none.minimum_now(5), 0.0);
    assert_eq!(none.minimum_now(0), 0.0);
}

/// `Ŵ_i` is the exponentially weighted mean of the rotor's effect over the window
/// (`λ = e^{−h/T}` a step, the newest sample weight 1) and `W̄` the mean over the rotors:
/// after three steps, `(λ² w₁ + λ w₂ + w₃) / (1 + λ + λ²)`; the first sample only starts
/// the clock.
#[test]
fn the_mean_effect_is_the_windows_weighted_mean_by_hand() {
    let mut d = hexarotor(0.05);
    let zero = Vector3::zeros();
    let effects = [[9.0; 6], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [2.0; 6], [4.0, 0.0, 4.0, 0.0, 4.0, 0.0]];
    for (k, e) in effects.iter().enumerate() {
        d.update(k as f64 * 1e-3, &zero, e).unwrap();
    }
    let lambda = (-1e-3 / d.config.window).exp();
    let sum = 1.0 + lambda + lambda * lambda;
    for i in 0..6 {
        let by_hand = (lambda * lambda * effects[1][i] + lambda * effects[2][i] + effects[3][i]) / sum;
        assert!((d.effect_mean[i] - by_hand).abs() < 1e-12, "rotor {i}: {} vs {by_hand}", d.effect_mean[i]);
    }
    let typical = d.effect_mean.iter().sum::<f64>() / 6.0;
    assert!((d.effect_typical - typical).abs() < 1e-12);
    assert!((d.effect_weight - sum).abs() < 1e-12);
}

/// The per-axis gain `κ̂` is learnt only when asked ([`DetectorConfig::learn_gain`]): a
/// vehicle whose torques are all 5 % short of the model's, its rotors' commands swinging
/// independently, noise-free. With learning off `κ̂` stays exactly 1; with it on it moves
/// towards 0.95 within 2.5 s. The gain learns only before the first declaration, so the
/// minimum loss of interest is set high (0.9) for nothing to be declared either way.
/// (Flown on, with learning the detector declares rotors 3 and 6 dead at 2.9 s on this
/// loss-free vehicle, and without it nothing in 6 s: another sign of why it is off.)
#[test]
fn the_per_axis_gain_is_learnt_only_when_asked() {
    let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
    let j = 0.2;
    for learn in [false, true] {
        let config = DetectorConfig { learn_gain: learn, minimum_loss: 0.9, ..DetectorConfig::default() };
        let mut d = SequentialDetector::new(&a, &(Matrix3::identity() * j), config).unwrap();
        let (h, mut omega) = (1e-3, Vector3::zeros());
        for k in 0..2500 {
            let t = k as f64 * h;
            let effect: Vec<f64> = (0..6)
                .map(|i| 1.5e5 * (1.0 + 0.05 * (std::f64::consts::TAU * (0.7 + 0.31 * i as f64) * t).sin()))
                .collect();
            d.update(t, &omega, &effect).unwrap();
            let w = a.wrench(&effect);
            omega += Vector3::new(w[1], w[2], w[3]) * (0.95 * h / j);
        }
        assert!(d.declarations().is_empty(), "learn {learn}: {:?}", d.declarations());
        let g = d.nuisance_gain();
        if learn {
            assert!(g.iter().any(|k| (k - 1.0).abs() > 0.01) && g.iter().all(|k| *k < 1.0), "learnt {g:?}");
        } else {
            assert_eq!(g, Vector3::repeat(1.0));
        }
    }
}
