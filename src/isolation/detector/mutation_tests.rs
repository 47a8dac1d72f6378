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
