//! Validation: the limits every scenario is held to and the checks of every field.

// Without `formats`, some checks serve only the file reader.
#![cfg_attr(not(feature = "formats"), allow(dead_code))]

use nalgebra::Vector3;

use super::{is_rotation, num, v3, Scenario, ScenarioError, V3};

/// Limits every scenario is held to (a file or [`Scenario::builder`]), so that no run
/// can allocate without bound, loop for days or feed the models numbers they cannot
/// represent. The README lists them with their reasons.
pub mod limits {
    /// Longest simulated duration, s (about 28 h).
    pub const MAX_DURATION_S: f64 = 1e5;
    /// Smallest step, s (100 kHz; the motor model's fastest mode is at 30 rad/s).
    pub const MIN_STEP_S: f64 = 1e-5;
    /// Largest step, s (the loop runs at 100 Hz or faster).
    pub const MAX_STEP_S: f64 = 0.01;
    /// Most steps in one run, `duration / step`: 1e7 is 2.8 h at 1 kHz, a flight log of
    /// about 5 GB and a few minutes of computing.
    pub const MAX_STEPS: f64 = 1e7;
    /// Longest sensor delay, s (each delay line holds `delay / step + 1 ≤ 1e5 + 1`
    /// samples, at most 7.2 MB for the attitude).
    pub const MAX_DELAY_S: f64 = 1.0;
    /// Most time-series rows per simulated second (and at most one per step).
    pub const MAX_OUTPUT_RATE: f64 = 1000.0;
    /// Most rotors on a simulated airframe.
    pub const MAX_ROTORS: usize = 64;
    /// Largest coordinate of a position (initial, trajectory), m.
    pub const MAX_POSITION_M: f64 = 1e5;
    /// Largest velocity component (initial), m/s.
    pub const MAX_VELOCITY: f64 = 1e3;
    /// Largest body-rate component (initial), rad/s.
    pub const MAX_ANGULAR_VELOCITY: f64 = 1e3;
    /// Largest angle in degrees (attitude, yaw, phase).
    pub const MAX_ANGLE_DEG: f64 = 3600.0;
    /// Noise standard deviations: body rates (rad/s), attitude (rad), velocity (m/s),
    /// position (m).
    pub const MAX_NOISE: [f64; 4] = [100.0, std::f64::consts::PI, 100.0, 1000.0];
    /// Largest mismatch factor (also `motor_bandwidth` and `gyro_noise`).
    pub const MAX_MISMATCH: f64 = 10.0;
    /// Largest `rotor_spread` (σ, relative): the draws are clipped to ±3σ, so every true
    /// coefficient stays ≥ 0.1 × nominal.
    pub const MAX_ROTOR_SPREAD: f64 = 0.3;
    /// Largest `com_offset` σ, m.
    pub const MAX_COM_OFFSET_M: f64 = 0.1;
    /// Largest gyro bias σ, vibration amplitude, rad/s; bias walk, rad/s/√s.
    pub const MAX_GYRO_ERROR: f64 = 10.0;
    /// Largest mean wind, turbulence σ or gust amplitude, m/s.
    pub const MAX_WIND: f64 = 100.0;
    /// Highest reference altitude of the Dryden low-altitude model, m (1000 ft).
    pub const MAX_WIND_ALTITUDE_M: f64 = 304.8;
    pub use crate::airframe::aero::{MAX_AERO, MAX_HUB_HEIGHT_M};
    /// Largest battery sag (fraction of the thrust lost).
    pub const MAX_BATTERY_SAG: f64 = 0.9;
    /// Largest accelerometer noise or bias σ, m/s².
    pub const MAX_ACCELEROMETER_ERROR: f64 = 100.0;
    /// Largest motor `2ζ`.
    pub const MAX_TWO_ZETA: f64 = 100.0;
    /// Largest motor natural frequency, rad/s.
    pub const MAX_NATURAL_FREQUENCY: f64 = 1e4;
    /// Largest controller gain (and `max_error_speed`, m/s).
    pub const MAX_GAIN: f64 = 1e6;
    /// Largest disturbance component, N or N m.
    pub const MAX_DISTURBANCE: f64 = 1e6;
    /// Shortest gust, in steps: `wind.gust_duration ≥ MIN_GUST_STEPS · step`.
    pub const MIN_GUST_STEPS: f64 = 10.0;
    /// Longest scenario name, characters.
    pub const MAX_NAME_LEN: usize = 100;
}

use limits::*;

pub(super) struct Checker<'a> {
    pub(super) origin: &'a str,
}

impl Checker<'_> {
    pub(super) fn err(&self, field: impl Into<String>, expected: impl Into<String>) -> ScenarioError {
        ScenarioError::Field { origin: self.origin.to_string(), field: field.into(), expected: expected.into() }
    }

    /// `v` finite and in `(0, max]` (`lo_open`) or `[0, max]`.
    pub(super) fn range(
        &self,
        field: &str,
        v: f64,
        zero_allowed: bool,
        max: f64,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        let low_ok = if zero_allowed { v >= 0.0 } else { v > 0.0 };
        if v.is_finite() && low_ok && v <= max {
            Ok(v)
        } else {
            let low = if zero_allowed { ">= 0" } else { "> 0" };
            Err(self.err(field, format!("a finite number {low} and at most {}{unit}, got {}", num(max), num(v))))
        }
    }

    /// Each component finite with `|x| ≤ max`.
    pub(super) fn bounded(&self, field: &str, v: &Vector3<f64>, max: f64, unit: &str) -> Result<(), ScenarioError> {
        if v.iter().all(|x| x.is_finite() && x.abs() <= max) {
            Ok(())
        } else {
            Err(self.err(
                field,
                format!("3 finite numbers within ±{}{unit}, got [{}, {}, {}]", num(max), num(v.x), num(v.y), num(v.z)),
            ))
        }
    }

    pub(super) fn vector(&self, field: &str, v: V3, max: f64, unit: &str) -> Result<Vector3<f64>, ScenarioError> {
        let v = v3(v);
        self.bounded(field, &v, max, unit)?;
        Ok(v)
    }

    pub(super) fn angle(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v.abs() <= MAX_ANGLE_DEG {
            Ok(v)
        } else {
            Err(self.err(field, format!("a finite angle within ±{MAX_ANGLE_DEG} degrees, got {}", num(v))))
        }
    }
}

impl Scenario {
    /// Check every value against [`limits`] and the models' own conditions; an error
    /// names the field as a scenario file spells it. [`ScenarioBuilder::build`](super::ScenarioBuilder::build) and
    /// [`Scenario::build`] call it, so a scenario changed in code after loading is
    /// checked again before it runs.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let c = Checker { origin: &self.origin };
        if self.name.chars().count() > MAX_NAME_LEN || !crate::files::is_plain_name(&self.name) {
            return Err(c.err(
                "name",
                format!(
                    "a plain name of at most {MAX_NAME_LEN} characters (it names the output folder: no `/`, `\\`, `..` or leading `.`), got \"{}\"",
                    self.name.escape_debug()
                ),
            ));
        }
        if self.airframe.mass().is_none() || self.airframe.inertia().is_none() {
            return Err(self.missing_body());
        }
        if let Err(e) = self.airframe.effect_limits() {
            return Err(c.err("airframe", format!("an airframe with speed limits ({e})")));
        }
        let rotors = self.airframe.rotor_count();
        if rotors > MAX_ROTORS {
            return Err(c.err("airframe", format!("at most {MAX_ROTORS} rotors, got {rotors}")));
        }
        let duration = c.range("duration", self.duration, false, MAX_DURATION_S, " s")?;
        let step = self.step;
        if !(step.is_finite() && (MIN_STEP_S..=MAX_STEP_S).contains(&step)) {
            return Err(c.err(
                "step",
                format!(
                    "a step from {} to {MAX_STEP_S} s (the loop runs at 100 Hz to 100 kHz), got {}",
                    num(MIN_STEP_S),
                    num(step)
                ),
            ));
        }
        if duration < step {
            return Err(c.err("duration", format!("at least one step ({} s), got {} s", num(step), num(duration))));
        }
        if duration / step > MAX_STEPS {
            return Err(c.err(
                "duration",
                format!(
                    "at most {MAX_STEPS:e} steps (duration / step), got {} s / {} s = {:.3e}",
                    num(duration),
                    num(step),
                    duration / step
                ),
            ));
        }
        let max_rate = MAX_OUTPUT_RATE.min(1.0 / step);
        if !(self.output_rate.is_finite() && self.output_rate > 0.0 && self.output_rate <= max_rate * (1.0 + 1e-9)) {
            return Err(c.err(
                "output_rate",
                format!(
                    "a rate > 0 and at most {} rows/s ({MAX_OUTPUT_RATE} and one row per step), got {}",
                    num(max_rate),
                    num(self.output_rate)
                ),
            ));
        }
        self.validate_trajectory(&c)?;
        let x = &self.initial;
        c.bounded("initial.position", &x.position, MAX_POSITION_M, " m")?;
        c.bounded("initial.velocity", &x.velocity, MAX_VELOCITY, " m/s")?;
        c.bounded("initial.angular_velocity", &x.angular_velocity, MAX_ANGULAR_VELOCITY, " rad/s")?;
        if !is_rotation(&x.attitude) {
            return Err(c.err("initial.rotation", "a rotation matrix (orthonormal to 1e-6, determinant +1)"));
        }
        let n = &self.noise;
        let noise = [n.angular_velocity, n.attitude, n.velocity, n.position];
        let d = &self.delays;
        let delays = [d.angular_velocity, d.attitude, d.velocity, d.position];
        let channels = ["angular_velocity", "attitude", "velocity", "position"];
        let units = [" rad/s", " rad", " m/s", " m"];
        for k in 0..4 {
            c.range(&format!("noise.{}", channels[k]), noise[k], true, MAX_NOISE[k], units[k])?;
        }
        let max_delay = MAX_DELAY_S.min(duration);
        for k in 0..4 {
            c.range(&format!("delays.{}", channels[k]), delays[k], true, max_delay, " s (and at most the duration)")?;
        }
        let m = &self.mismatch;
        // Uniform (the `factor` shorthand) when all four are the same bits, NaN included, so
        // that a bad `factor` is named as such.
        let same = |x: f64| x.to_bits() == m.mass.to_bits();
        let uniform = (same(m.inertia) && same(m.thrust_coefficient) && same(m.torque_coefficient)).then_some(m.mass);
        match uniform {
            Some(factor) => {
                c.range("mismatch.factor", factor, false, MAX_MISMATCH, "")?;
            }
            None => {
                for (key, v) in [
                    ("mass", m.mass),
                    ("inertia", m.inertia),
                    ("thrust_coefficient", m.thrust_coefficient),
                    ("torque_coefficient", m.torque_coefficient),
                ] {
                    c.range(&format!("mismatch.{key}"), v, false, MAX_MISMATCH, "")?;
                }
            }
        }
        c.range("mismatch.rotor_spread", m.rotor_spread, true, MAX_ROTOR_SPREAD, "")?;
        c.range("mismatch.com_offset", m.com_offset, true, MAX_COM_OFFSET_M, " m")?;
        c.range("mismatch.motor_bandwidth", m.motor_bandwidth, false, MAX_MISMATCH, "")?;
        c.range("mismatch.gyro_noise", m.gyro_noise, false, MAX_MISMATCH, "")?;
        let told_delay = self.delays.angular_velocity + m.gyro_delay;
        if !(m.gyro_delay.is_finite() && (0.0..=max_delay).contains(&told_delay)) {
            return Err(c.err(
                "mismatch.gyro_delay",
                format!(
                    "a finite difference (s) that keeps the told gyro delay `delays.angular_velocity + gyro_delay` in [0, {}] s, got {} + {}",
                    num(max_delay),
                    num(self.delays.angular_velocity),
                    num(m.gyro_delay)
                ),
            ));
        }
        let e = &self.sensors;
        for (key, v, max, unit) in [
            ("gyro_bias", e.gyro_bias, MAX_GYRO_ERROR, " rad/s"),
            ("gyro_bias_walk", e.gyro_bias_walk, MAX_GYRO_ERROR, " rad/s/sqrt(s)"),
            ("vibration", e.vibration, MAX_GYRO_ERROR, " rad/s"),
            ("accelerometer_noise", e.accelerometer_noise, MAX_ACCELEROMETER_ERROR, " m/s^2"),
            ("accelerometer_bias", e.accelerometer_bias, MAX_ACCELEROMETER_ERROR, " m/s^2"),
            ("accelerometer_delay", e.accelerometer_delay, max_delay, " s (and at most the duration)"),
        ] {
            c.range(&format!("sensors.{key}"), v, true, max, unit)?;
        }
        let w = &self.wind;
        c.range("wind.mean", w.mean, true, MAX_WIND, " m/s")?;
        c.angle("wind.direction_deg", w.direction_deg)?;
        c.range("wind.turbulence", w.turbulence, true, MAX_WIND, " m/s")?;
        c.range("wind.altitude", w.altitude, false, MAX_WIND_ALTITUDE_M, " m")?;
        c.range("wind.gust_amplitude", w.gust_amplitude, true, MAX_WIND, " m/s")?;
        c.range("wind.gust_duration", w.gust_duration, false, MAX_DURATION_S, " s")?;
        // A gust shorter than a few steps is not a `1 − cos` but a spike (or nothing, if
        // it falls between two steps).
        if w.gust_duration < MIN_GUST_STEPS * step {
            return Err(c.err(
                "wind.gust_duration",
                format!(
                    "at least {MIN_GUST_STEPS} steps ({} s at step = {} s), so that the 1 - cos gust is sampled, got {} s",
                    num(MIN_GUST_STEPS * step),
                    num(step),
                    num(w.gust_duration)
                ),
            ));
        }
        c.range("wind.gust_interval", w.gust_interval, false, MAX_DURATION_S, " s")?;
        c.range("battery.sag", self.battery.sag, true, MAX_BATTERY_SAG, "")?;
        c.range("battery.over", self.battery.over, false, MAX_DURATION_S, " s")?;
        if let Some(a) = &self.aero {
            a.check().map_err(|(key, e)| c.err(format!("aero.{key}"), e))?;
        } else if !w.is_calm() {
            // The wind acts on the vehicle only through the aerodynamics (the air speed of
            // the drag, lift and flapping terms): without them it would be reported and
            // change nothing.
            let (key, v) = [("mean", w.mean), ("turbulence", w.turbulence), ("gust_amplitude", w.gust_amplitude)]
                .into_iter()
                .find(|&(_, v)| v != 0.0)
                .unwrap_or(("mean", w.mean));
            return Err(c.err(
                format!("wind.{key}"),
                format!(
                    "0 without the aerodynamics: the wind acts on the vehicle only through `[aero]` (set \
                     `aero.enabled = true`, or `world = \"realistic\"`), got {}",
                    num(v)
                ),
            ));
        }
        c.range("motor.two_zeta", self.motor_two_zeta, false, MAX_TWO_ZETA, "")?;
        c.range("motor.natural_frequency", self.motor_natural_frequency, false, MAX_NATURAL_FREQUENCY, " rad/s")?;
        let g = &self.gains;
        for (key, v) in [
            ("position", g.position),
            ("velocity", g.velocity),
            ("attitude", g.attitude),
            ("rate", g.rate),
            ("max_error_speed", g.max_error_speed),
        ] {
            c.range(&format!("gains.{key}"), v, false, MAX_GAIN, "")?;
        }
        if !(g.max_acceleration_g.is_finite() && g.max_acceleration_g > 0.0 && g.max_acceleration_g < 1.0) {
            return Err(c.err(
                "gains.max_acceleration_g",
                format!("a number > 0 and below 1 (the thrust must keep pointing up), got {}", g.max_acceleration_g),
            ));
        }
        if !(g.min_thrust_fraction.is_finite() && g.min_thrust_fraction >= 0.0 && g.min_thrust_fraction < 1.0) {
            return Err(c.err(
                "gains.min_thrust_fraction",
                format!("a number >= 0 and below 1 (a fraction of the weight), got {}", g.min_thrust_fraction),
            ));
        }
        c.bounded("disturbance.force", &self.disturbance.force, MAX_DISTURBANCE, " N")?;
        c.bounded("disturbance.torque", &self.disturbance.torque, MAX_DISTURBANCE, " N m")?;
        c.range("ftc.start_time", self.ftc.start_time, true, MAX_DURATION_S, " s")?;
        for (k, f) in self.faults.iter().enumerate() {
            let field = |x: &str| format!("fault[{}].{x}", k + 1);
            if f.rotor >= rotors {
                return Err(c.err(
                    field("rotor"),
                    format!("a rotor number from 1 to {rotors}, got {}", f.rotor.saturating_add(1)),
                ));
            }
            if !(0.0..=1.0).contains(&f.alpha) {
                return Err(c.err(field("alpha"), format!("a fault factor in [0, 1], got {}", num(f.alpha))));
            }
            c.range(&field("time"), f.time, true, MAX_DURATION_S, " s")?;
        }
        Ok(())
    }

    /// The reference must stay finite and within [`MAX_POSITION_M`] (sampled at the
    /// start, every tenth of the run and the end).
    fn validate_trajectory(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        for k in 0..=10 {
            let t = self.duration * k as f64 / 10.0;
            let r = self.trajectory.sample(t);
            let finite = r.position.iter().chain(r.velocity.iter()).chain(r.acceleration.iter()).all(|x| x.is_finite());
            if !finite || r.position.amax() > MAX_POSITION_M || !r.yaw.is_finite() {
                return Err(c.err(
                    "trajectory",
                    format!(
                        "a reference within ±{MAX_POSITION_M} m; at t = {t} s it is at [{}, {}, {}]",
                        r.position.x, r.position.y, r.position.z
                    ),
                ));
            }
        }
        Ok(())
    }
}
