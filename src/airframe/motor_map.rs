//! From a flight controller's motor outputs to rotor speeds: the airframe file's
//! `[motor]` table, for flight logs that carry outputs rather than speeds (PX4's
//! `actuator_outputs` in µs, `actuator_motors` in 0…1).
//!
//! Two inputs ([`MotorInput`]), both with the ESC taken as linear in speed:
//!
//! - `input = "pwm"`: with `$y = (p - p_{min})/(p_{max} - p_{min})$` the command's fraction
//!   of the PWM range, `$\omega = 0$` for `$y \le d$` (the deadband, and any non-finite
//!   output) and `$\omega = \omega_0 + k\,\min(y, 1)$` above it (`speed_offset` `$\omega_0$`,
//!   `speed_per_unit` `$k$`). `pwm_min`/`pwm_max` default to the log's
//!   `PWM_MAIN_MIN`/`PWM_MAIN_MAX`.
//! - `input = "normalized"`: PX4's allocator output `$u \in [0, 1]$` is a relative thrust;
//!   PX4 turns it into the ESC command `$y$` through its thrust curve
//!   `$f y^2 + (1 - f) y = u$` (`THR_MDL_FAC` `$= f \in [0, 1]$`), whose root in `$[0, 1]$` is
//!   `$y = 2u / \big((1 - f) + \sqrt{(1 - f)^2 + 4 f u}\big)$`
//!   (`proofs/motor_map_thrust_curve.md`), and `$\omega = \omega_{max}\, y$`.
//!   `thrust_model_factor` defaults to the log's `THR_MDL_FAC` (else PX4's default 0),
//!   `max_speed` to each rotor's `max_speed`.
//!
//! `outputs = [c_1, …, c_n]` (1-based output channels) says which channel drives each
//! rotor; without it channel `$i$` drives rotor `$i$`.

/// The kind of motor output a log carries, with the table's keys (unset: from the log).
#[derive(Debug, Clone, PartialEq)]
pub enum MotorInput {
    /// PWM pulse widths in µs.
    Pwm {
        /// The pulse of zero command, µs (default: the log's `PWM_MAIN_MIN`).
        pwm_min: Option<f64>,
        /// The pulse of full command, µs (default: the log's `PWM_MAIN_MAX`).
        pwm_max: Option<f64>,
        /// Fraction of the range below which the rotor stands still, in [0, 1).
        deadband: f64,
        /// Speed at the bottom of the range, rad/s.
        speed_offset: f64,
        /// Speed gained over the full range, rad/s.
        speed_per_unit: f64,
    },
    /// Relative thrust in [0, 1] before PX4's thrust curve.
    Normalized {
        /// PX4's `THR_MDL_FAC` (default: the log's, else 0).
        thrust_model_factor: Option<f64>,
        /// Top speed, rad/s (default: each rotor's `max_speed`).
        max_speed: Option<f64>,
    },
}

/// The airframe's `[motor]` table (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MotorMap {
    /// How outputs become speeds.
    pub input: MotorInput,
    /// Output channel (0-based) of each rotor; `None`: channel i drives rotor i.
    pub outputs: Option<Vec<usize>>,
}

/// A [`MotorMap`] with every default filled in, ready to convert outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedMotorMap {
    /// How outputs become speeds.
    pub law: SpeedLaw,
    /// Output channel (0-based) of each rotor.
    pub outputs: Vec<usize>,
}

/// The conversion of one output to a speed.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedLaw {
    /// `ω = 0` for `y ≤ deadband`, else `speed_offset + speed_per_unit · min(y, 1)`.
    Pwm {
        /// µs at zero command.
        pwm_min: f64,
        /// µs at full command.
        pwm_max: f64,
        /// In [0, 1).
        deadband: f64,
        /// rad/s.
        speed_offset: f64,
        /// rad/s.
        speed_per_unit: f64,
    },
    /// `ω = max_speed_i · y(u)` through the thrust curve.
    Normalized {
        /// `THR_MDL_FAC` in [0, 1].
        thrust_model_factor: f64,
        /// Per rotor, rad/s.
        max_speed: Vec<f64>,
    },
}

/// The ESC command `y ∈ [0, 1]` PX4 derives from the relative thrust `u` with the thrust
/// curve `f y² + (1 − f) y = u` (`u` clamped to [0, 1], NaN read as 0). The form without
/// a division by `f` holds at `f = 0` (`y = u`) and loses no digits for small `f`.
pub fn thrust_curve_command(u: f64, f: f64) -> f64 {
    let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
    let a = 1.0 - f;
    let root = (a * a + 4.0 * f * u).sqrt();
    if a + root == 0.0 {
        return 0.0;
    }
    2.0 * u / (a + root)
}

impl ResolvedMotorMap {
    /// The speed (rad/s) of rotor `rotor` (0-based) for output value `value`.
    pub fn speed(&self, rotor: usize, value: f64) -> f64 {
        match &self.law {
            SpeedLaw::Pwm { pwm_min, pwm_max, deadband, speed_offset, speed_per_unit } => {
                let y = (value - pwm_min) / (pwm_max - pwm_min);
                if !(y > *deadband) {
                    return 0.0;
                }
                speed_offset + speed_per_unit * y.min(1.0)
            }
            SpeedLaw::Normalized { thrust_model_factor, max_speed } => {
                max_speed[rotor] * thrust_curve_command(value, *thrust_model_factor)
            }
        }
    }

    /// The speeds of every rotor from one output message (`outputs[c]` is channel `c`;
    /// a channel the message lacks reads as NaN, so 0 rad/s).
    pub fn speeds(&self, outputs: &[f64], speeds: &mut [f64]) {
        for (i, s) in speeds.iter_mut().enumerate() {
            let c = self.outputs[i];
            *s = self.speed(i, outputs.get(c).copied().unwrap_or(f64::NAN));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thrust_curve_command_solves_px4s_curve() {
        for f in [0.0, 1e-9, 0.3, 0.7, 1.0] {
            for u in [0.0, 1e-6, 0.1, 0.5, 0.9, 1.0] {
                let y = thrust_curve_command(u, f);
                assert!((0.0..=1.0).contains(&y));
                assert!((f * y * y + (1.0 - f) * y - u).abs() < 1e-12, "f {f} u {u} y {y}");
            }
        }
        // f = 1: the square root; f = 0: the identity; out of range clamped, NaN is 0.
        assert!((thrust_curve_command(0.25, 1.0) - 0.5).abs() < 1e-15);
        assert_eq!(thrust_curve_command(0.4, 0.0), 0.4);
        assert_eq!(thrust_curve_command(2.0, 0.5), 1.0);
        assert_eq!(thrust_curve_command(-1.0, 0.5), 0.0);
        assert_eq!(thrust_curve_command(f64::NAN, 0.5), 0.0);
    }

    #[test]
    fn pwm_speeds_follow_the_linear_map_above_the_deadband() {
        let m = ResolvedMotorMap {
            law: SpeedLaw::Pwm {
                pwm_min: 1000.0,
                pwm_max: 2000.0,
                deadband: 0.05,
                speed_offset: 100.0,
                speed_per_unit: 800.0,
            },
            outputs: vec![2, 0],
        };
        assert_eq!(m.speed(0, 1500.0), 100.0 + 800.0 * 0.5);
        assert_eq!(m.speed(0, 1050.0), 0.0); // at the deadband: still
        assert!((m.speed(0, 1051.0) - (100.0 + 800.0 * 0.051)).abs() < 1e-9);
        assert_eq!(m.speed(0, 900.0), 0.0); // disarmed pulse
        assert_eq!(m.speed(0, 2100.0), 900.0); // clamped at full
        assert_eq!(m.speed(0, f64::NAN), 0.0);
        let mut s = [0.0; 2];
        m.speeds(&[1500.0, 2000.0, 1250.0], &mut s);
        assert_eq!(s, [300.0, 500.0]); // rotor 1 on channel 3, rotor 2 on channel 1
        m.speeds(&[1500.0], &mut s);
        assert_eq!(s, [0.0, 500.0]); // a channel the message lacks
    }

    #[test]
    fn normalized_speeds_scale_each_rotors_top_speed() {
        let m = ResolvedMotorMap {
            law: SpeedLaw::Normalized { thrust_model_factor: 1.0, max_speed: vec![600.0, 800.0] },
            outputs: vec![0, 1],
        };
        let mut s = [0.0; 2];
        m.speeds(&[0.25, 0.64], &mut s);
        assert!((s[0] - 300.0).abs() < 1e-12 && (s[1] - 640.0).abs() < 1e-9, "{s:?}");
    }
}
