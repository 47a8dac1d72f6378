//! The sensors of §4: each channel sampled every step, corrupted by Gaussian noise and
//! delayed by a whole number of steps.
//!
//! - angular velocity `ω̃ = ω + n_ω`, `n_ω ~ N(0, σ_ω² I)`;
//! - attitude `R̃ = R exp(δ^)`, `δ ~ N(0, σ_R² I)` (a rotation, so `R̃ ∈ SO(3)`);
//! - velocity `ṽ = v + n_v`, position `p̃ = p + n_p`.
//!
//! Defaults (NOTES §4, the paper's "variance" read as standard deviations per
//! component): `σ_ω = 0.001` rad/s, `σ_R = 0.01` rad, `σ_v = 0.02` m/s, `σ_p = 0.1` m;
//! delays `0.02` s on `ω` and `R`, `0.1` s on `v` and `p`.
//!
//! Beyond §4 ([`InertialErrors`], the scenario's `[sensors]` table), from a second seeded
//! stream ([`world_rng`]`(seed, Inertial)`, so §4's stream is untouched):
//!
//! - gyro bias `b_ω`: a constant drawn per axis, `N(0, σ_b²)`, plus a random walk
//!   `b_{k+1} = b_k + σ_rw √h ν_k`, `ν_k ~ N(0, I)`;
//! - vibration: `a [sin(θ + φ_j) + sin(2θ + ψ_j)]` on gyro axis `j`, `θ` the mean rotor's
//!   angle (`θ̇` = the mean rotor speed: the rotor frequency and its first harmonic),
//!   phases `φ_j, ψ_j` uniform per seed;
//! - the accelerometer: the specific force at the centre of mass in the body frame,
//!   `f = Rᵀ (v̇ − g e₃)` (at hover `(0, 0, −g)`), read as `f̃ = f + b_a + n_a` with a
//!   constant bias `b_a ~ N(0, σ_ba² I)` per seed and white `n_a ~ N(0, σ_a² I)`, delayed
//!   like the other channels.
//!
//! Draw order on the second stream: at construction `b_ω` (3), `φ` (3), `ψ` (3), `b_a`
//! (3); per step the walk (3, if `σ_rw > 0`) then `n_a` (3, if `σ_a > 0`).
//!
//! Noise is drawn when a sample is taken (then delayed with it) from one seeded
//! `StdRng` (ChaCha12) in a fixed order `ω, δ, v, p` (three draws each, skipped for a
//! channel whose σ is 0), so a run is reproducible bit for bit for a given seed and
//! `Cargo.lock`. A delay of `d` seconds is `round(d / h)` steps; until that many
//! samples exist, the first sample is repeated (the sensor "holds" its first reading).

use nalgebra::{Matrix3, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use thiserror::Error;

use super::draws::{world_rng, Stream};
use super::plant::State;
use crate::geometry::exp_so3;
pub use crate::simulation::signals::{Delays, Measurement};

/// Standard deviation of the noise on each channel (per component).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct NoiseLevels {
    /// `σ_ω`, rad/s.
    pub angular_velocity: f64,
    /// `σ_R`, rad (of the rotation vector `δ`).
    pub attitude: f64,
    /// `σ_v`, m/s.
    pub velocity: f64,
    /// `σ_p`, m.
    pub position: f64,
}

impl NoiseLevels {
    /// The levels of §4 (NOTES).
    pub const PAPER: NoiseLevels =
        NoiseLevels { angular_velocity: 0.001, attitude: 0.01, velocity: 0.02, position: 0.1 };
    /// No noise.
    pub const NONE: NoiseLevels = NoiseLevels { angular_velocity: 0.0, attitude: 0.0, velocity: 0.0, position: 0.0 };
}

/// The inertial-sensor errors beyond §4 (`[sensors]`; module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct InertialErrors {
    /// σ of the constant gyro bias per axis, rad/s.
    pub gyro_bias: f64,
    /// Gyro bias random walk σ_rw, rad/s/√s.
    pub gyro_bias_walk: f64,
    /// Vibration amplitude on each gyro axis at the rotor frequency and at its harmonic, rad/s.
    pub vibration: f64,
    /// Accelerometer white-noise σ per axis, m/s².
    pub accelerometer_noise: f64,
    /// σ of the constant accelerometer bias per axis, m/s².
    pub accelerometer_bias: f64,
    /// Accelerometer delay, s.
    pub accelerometer_delay: f64,
}

impl InertialErrors {
    /// The paper's world: no gyro bias or vibration; an accelerometer (the paper has
    /// none) with σ = 0.02 m/s² (a MEMS part of ~70 µg/√Hz over a 500 Hz band), no bias,
    /// delayed like the gyro (0.02 s).
    pub const PAPER: InertialErrors = InertialErrors {
        gyro_bias: 0.0,
        gyro_bias_walk: 0.0,
        vibration: 0.0,
        accelerometer_noise: 0.02,
        accelerometer_bias: 0.0,
        accelerometer_delay: 0.02,
    };
}

/// A fixed-length delay line: `push` returns the value pushed `delay` calls ago.
#[derive(Debug, Clone)]
struct DelayLine<T: Copy> {
    buffer: Vec<T>,
    head: usize,
    filled: bool,
}

impl<T: Copy> DelayLine<T> {
    fn new(delay_steps: usize, zero: T) -> Self {
        DelayLine { buffer: vec![zero; delay_steps + 1], head: 0, filled: false }
    }

    fn push(&mut self, x: T) -> T {
        if !self.filled {
            self.buffer.iter_mut().for_each(|b| *b = x);
            self.filled = true;
        }
        self.buffer[self.head] = x;
        // The oldest entry sits just after the head in the ring.
        self.head += 1;
        if self.head == self.buffer.len() {
            self.head = 0;
        }
        self.buffer[self.head]
    }
}

/// The sensor suite: noise generator and one delay line per channel.
#[derive(Debug, Clone)]
pub struct Sensors {
    rng: StdRng,
    noise: NoiseLevels,
    omega: DelayLine<Vector3<f64>>,
    attitude: DelayLine<Matrix3<f64>>,
    velocity: DelayLine<Vector3<f64>>,
    position: DelayLine<Vector3<f64>>,
    inertial_rng: StdRng,
    errors: InertialErrors,
    gyro_errors: bool,
    walk_scale: f64,
    gyro_bias: Vector3<f64>,
    phase_1: Vector3<f64>,
    phase_2: Vector3<f64>,
    accelerometer_bias: Vector3<f64>,
    accelerometer: DelayLine<Vector3<f64>>,
}

/// The longest delay line, in steps (1 s at 100 kHz, the scenario limits' corner).
pub const MAX_DELAY_STEPS: usize = 100_000;

/// `round(d / h)` steps for a delay `d ≥ 0` (negative or non-finite count as 0; the
/// scenario validation refuses them before they get here). Saturates at
/// [`MAX_DELAY_STEPS`]` + 1` (so a caller's `+ 1` cannot overflow; [`Sensors::new`]
/// refuses such a delay).
pub fn delay_steps(d: f64, h: f64) -> usize {
    let k = d / h;
    if d.is_finite() && d > 0.0 && k.is_finite() {
        k.round().min((MAX_DELAY_STEPS + 1) as f64) as usize
    } else if d.is_finite() && d > 0.0 {
        MAX_DELAY_STEPS + 1
    } else {
        0
    }
}

/// Why a sensor suite could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SensorError {
    /// The step is not a finite positive number.
    #[error("the step must be a finite number > 0, got {0}")]
    Step(f64),
    /// A delay needs more than [`MAX_DELAY_STEPS`] steps (or is not finite and ≥ 0).
    #[error("delay `{channel}` of {delay} s at a step of {step} s needs more than {MAX_DELAY_STEPS} steps (or is not a finite number >= 0)")]
    Delay {
        /// The channel.
        channel: &'static str,
        /// The delay, s.
        delay: f64,
        /// The step, s.
        step: f64,
    },
}

impl Sensors {
    /// Sensors with noise levels `noise`, delays `delays` at step `h`, seeded by `seed`,
    /// and the inertial errors of [`InertialErrors::PAPER`].
    /// Each delay line holds `round(d / h) + 1` samples, at most [`MAX_DELAY_STEPS`]` + 1`.
    pub fn new(noise: NoiseLevels, delays: Delays, h: f64, seed: u64) -> Result<Self, SensorError> {
        Self::with_errors(noise, delays, InertialErrors::PAPER, h, seed)
    }

    /// [`Sensors::new`] with the inertial errors `errors`.
    pub fn with_errors(
        noise: NoiseLevels,
        delays: Delays,
        errors: InertialErrors,
        h: f64,
        seed: u64,
    ) -> Result<Self, SensorError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(SensorError::Step(h));
        }
        let steps = |channel: &'static str, delay: f64| {
            let k = delay_steps(delay, h);
            if !(delay.is_finite() && delay >= 0.0) || k > MAX_DELAY_STEPS {
                Err(SensorError::Delay { channel, delay, step: h })
            } else {
                Ok(k)
            }
        };
        let z = Vector3::zeros();
        let mut inertial_rng = world_rng(seed, Stream::Inertial);
        let normal3 = |sigma: f64, rng: &mut StdRng| -> Vector3<f64> {
            Vector3::from(std::array::from_fn::<f64, 3, _>(|_| rng.sample::<f64, _>(StandardNormal) * sigma))
        };
        let gyro_bias = normal3(errors.gyro_bias, &mut inertial_rng);
        let tau = std::f64::consts::TAU;
        let phase_1 = Vector3::from(std::array::from_fn::<f64, 3, _>(|_| inertial_rng.random::<f64>() * tau));
        let phase_2 = Vector3::from(std::array::from_fn::<f64, 3, _>(|_| inertial_rng.random::<f64>() * tau));
        let accelerometer_bias = normal3(errors.accelerometer_bias, &mut inertial_rng);
        let gyro_errors = errors.gyro_bias != 0.0 || errors.gyro_bias_walk != 0.0 || errors.vibration != 0.0;
        Ok(Sensors {
            rng: StdRng::seed_from_u64(seed),
            noise,
            omega: DelayLine::new(steps("angular_velocity", delays.angular_velocity)?, z),
            attitude: DelayLine::new(steps("attitude", delays.attitude)?, Matrix3::identity()),
            velocity: DelayLine::new(steps("velocity", delays.velocity)?, z),
            position: DelayLine::new(steps("position", delays.position)?, z),
            accelerometer: DelayLine::new(steps("accelerometer", errors.accelerometer_delay)?, z),
            inertial_rng,
            errors,
            gyro_errors,
            walk_scale: errors.gyro_bias_walk * h.sqrt(),
            gyro_bias,
            phase_1,
            phase_2,
            accelerometer_bias,
        })
    }

    /// The gyro bias now (constant part plus the walk), rad/s.
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.gyro_bias
    }

    /// The accelerometer's constant bias, m/s².
    pub fn accelerometer_bias(&self) -> Vector3<f64> {
        self.accelerometer_bias
    }

    fn gaussian(&mut self, sigma: f64) -> Vector3<f64> {
        if sigma == 0.0 {
            return Vector3::zeros();
        }
        let (a, b, c): (f64, f64, f64) =
            (self.rng.sample(StandardNormal), self.rng.sample(StandardNormal), self.rng.sample(StandardNormal));
        Vector3::new(a, b, c) * sigma
    }

    /// Sample the true state `x`, the true specific force `f` (body, m/s²) and the mean
    /// rotor's angle `rotor_angle` (rad, for the vibration) at time `t`, and return what
    /// is read at `t`.
    pub fn measure(&mut self, t: f64, x: &State, specific_force: &Vector3<f64>, rotor_angle: f64) -> Measurement {
        let n_w = self.gaussian(self.noise.angular_velocity);
        let delta = self.gaussian(self.noise.attitude);
        let n_v = self.gaussian(self.noise.velocity);
        let n_p = self.gaussian(self.noise.position);
        let r_noisy = if self.noise.attitude == 0.0 { x.attitude } else { x.attitude * exp_so3(&delta) };
        let mut gyro = x.angular_velocity + n_w;
        if self.gyro_errors {
            if self.walk_scale != 0.0 {
                let walk = self.inertial_gaussian(self.walk_scale);
                self.gyro_bias += walk;
            }
            let a = self.errors.vibration;
            let vibration = Vector3::from(std::array::from_fn::<f64, 3, _>(|j| {
                a * ((rotor_angle + self.phase_1[j]).sin() + (2.0 * rotor_angle + self.phase_2[j]).sin())
            }));
            gyro += self.gyro_bias + vibration;
        }
        let n_a = self.inertial_gaussian(self.errors.accelerometer_noise);
        Measurement {
            time: t,
            angular_velocity: self.omega.push(gyro),
            attitude: self.attitude.push(r_noisy),
            velocity: self.velocity.push(x.velocity + n_v),
            position: self.position.push(x.position + n_p),
            specific_force: self.accelerometer.push(specific_force + self.accelerometer_bias + n_a),
        }
    }

    fn inertial_gaussian(&mut self, sigma: f64) -> Vector3<f64> {
        if sigma == 0.0 {
            return Vector3::zeros();
        }
        let r = &mut self.inertial_rng;
        Vector3::from(std::array::from_fn::<f64, 3, _>(|_| r.sample::<f64, _>(StandardNormal) * sigma))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_line_delays_by_whole_steps_and_holds_the_first_value() {
        let mut d = DelayLine::new(3, 0.0);
        let out: Vec<f64> = (1..=8).map(|k| d.push(k as f64)).collect();
        assert_eq!(out, vec![1.0, 1.0, 1.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        let mut none = DelayLine::new(0, 0.0);
        assert_eq!(none.push(7.0), 7.0);
        assert_eq!(none.push(8.0), 8.0);
    }

    #[test]
    fn delays_are_rounded_to_steps() {
        assert_eq!(delay_steps(0.02, 1e-3), 20);
        assert_eq!(delay_steps(0.1, 1e-3), 100);
        assert_eq!(delay_steps(0.0, 1e-3), 0);
        assert_eq!(delay_steps(-1.0, 1e-3), 0);
        // The step that once indexed out of bounds (5e-324): d / h overflows; saturated, then refused.
        assert_eq!(delay_steps(0.02, 5e-324), MAX_DELAY_STEPS + 1);
        assert_eq!(delay_steps(1e20, 1e-3), MAX_DELAY_STEPS + 1);
        let e = Sensors::new(NoiseLevels::PAPER, Delays::PAPER, 5e-324, 1).unwrap_err();
        assert!(matches!(e, SensorError::Delay { channel: "angular_velocity", .. }), "{e}");
        let d = Delays { velocity: 1e20, ..Delays::PAPER };
        assert!(matches!(
            Sensors::new(NoiseLevels::PAPER, d, 1e-3, 1),
            Err(SensorError::Delay { channel: "velocity", .. })
        ));
        assert!(Sensors::new(NoiseLevels::PAPER, Delays { velocity: 100.0, ..Delays::PAPER }, 1e-3, 1).is_ok());
        assert!(Sensors::new(NoiseLevels::PAPER, Delays { velocity: 100.002, ..Delays::PAPER }, 1e-3, 1).is_err());
    }

    #[test]
    fn noise_has_the_requested_spread_and_attitude_stays_a_rotation() {
        let mut s = Sensors::new(NoiseLevels::PAPER, Delays::NONE, 1e-3, 7).unwrap();
        let x = State::at_rest(Vector3::zeros());
        let n = 20_000;
        let (mut sw, mut sp) = (0.0, 0.0);
        for k in 0..n {
            let m = s.measure(k as f64 * 1e-3, &x, &Vector3::zeros(), 0.0);
            sw += m.angular_velocity.norm_squared();
            sp += m.position.norm_squared();
            let r = m.attitude;
            assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-14);
        }
        // Per-component standard deviation from 3n samples, within 3 %.
        let sd_w = (sw / (3.0 * n as f64)).sqrt();
        let sd_p = (sp / (3.0 * n as f64)).sqrt();
        assert!((sd_w / 0.001 - 1.0).abs() < 0.03, "{sd_w}");
        assert!((sd_p / 0.1 - 1.0).abs() < 0.03, "{sd_p}");
    }

    fn errors_only(errors: InertialErrors, seed: u64) -> Sensors {
        Sensors::with_errors(NoiseLevels::NONE, Delays::NONE, errors, 1e-3, seed).unwrap()
    }

    #[test]
    fn the_accelerometer_reads_the_specific_force_late_with_its_bias_and_noise() {
        let x = State::at_rest(Vector3::zeros());
        // Delay only: the reading is the force pushed 20 steps before.
        let e = InertialErrors { accelerometer_noise: 0.0, accelerometer_delay: 0.02, ..InertialErrors::PAPER };
        let mut s = errors_only(e, 1);
        let f = |k: usize| Vector3::new(k as f64, 0.0, -9.81);
        let out: Vec<Vector3<f64>> = (0..40).map(|k| s.measure(0.0, &x, &f(k), 0.0).specific_force).collect();
        assert_eq!(out[19], f(0));
        assert_eq!(out[20], f(0));
        assert_eq!(out[21], f(1));
        assert_eq!(out[39], f(19));
        // Bias: constant per seed, σ per axis; noise: white, σ per axis.
        let e = InertialErrors { accelerometer_noise: 0.1, accelerometer_bias: 0.05, accelerometer_delay: 0.0, ..e };
        let mut biases = Vec::new();
        for seed in 0..400 {
            biases.push(errors_only(e, seed).accelerometer_bias());
        }
        let sd_b = (biases.iter().map(|b| b.norm_squared()).sum::<f64>() / (3.0 * 400.0)).sqrt();
        assert!((sd_b / 0.05 - 1.0).abs() < 0.1, "{sd_b}");
        let mut s = errors_only(e, 3);
        let b = s.accelerometer_bias();
        let n = 20_000;
        let (mut sum, mut sq) = (Vector3::zeros(), 0.0);
        for _ in 0..n {
            let d = s.measure(0.0, &x, &f(0), 0.0).specific_force - f(0) - b;
            sum += d;
            sq += d.norm_squared();
        }
        assert!((sum / n as f64).amax() < 0.005, "mean {}", sum / n as f64);
        let sd = (sq / (3.0 * n as f64)).sqrt();
        assert!((sd / 0.1 - 1.0).abs() < 0.03, "{sd}");
    }

    #[test]
    fn the_gyro_bias_walks_with_the_stated_rate_and_the_vibration_follows_the_rotor() {
        let x = State::at_rest(Vector3::zeros());
        let zero = Vector3::zeros();
        // Random walk: after k steps of h the spread is σ_rw √(k h) per axis.
        let e = InertialErrors { gyro_bias_walk: 0.01, accelerometer_noise: 0.0, ..InertialErrors::PAPER };
        let (runs, steps) = (300, 1000);
        let mut sq = 0.0;
        for seed in 0..runs {
            let mut s = errors_only(e, seed);
            assert_eq!(s.gyro_bias(), zero);
            let mut last = zero;
            for _ in 0..steps {
                last = s.measure(0.0, &x, &zero, 0.0).angular_velocity;
            }
            assert_eq!(last, s.gyro_bias());
            sq += last.norm_squared();
        }
        let sd = (sq / (3.0 * runs as f64)).sqrt();
        let expected = 0.01 * (steps as f64 * 1e-3).sqrt();
        assert!((sd / expected - 1.0).abs() < 0.1, "{sd} vs {expected}");
        // Vibration: a [sin(θ + φ) + sin(2θ + ψ)], so over a turn its mean is 0, its
        // mean square a², and it repeats with θ.
        let e = InertialErrors { vibration: 0.002, accelerometer_noise: 0.0, ..InertialErrors::PAPER };
        let mut s = errors_only(e, 5);
        let m = 3600;
        let (mut sum, mut sq) = (zero, zero);
        let mut first = zero;
        for k in 0..=m {
            let theta = std::f64::consts::TAU * k as f64 / m as f64;
            let w = s.measure(0.0, &x, &zero, theta).angular_velocity;
            if k == 0 {
                first = w;
            } else {
                sum += w;
                sq += w.component_mul(&w);
            }
        }
        assert!((w_last(&mut s, &x) - first).amax() < 1e-15);
        assert!((sum / m as f64).amax() < 1e-12);
        for j in 0..3 {
            assert!((sq[j] / m as f64 / 0.002f64.powi(2) - 1.0).abs() < 1e-9, "{}", sq[j]);
        }
        assert!(first.amax() > 0.0 && first.amax() <= 0.004);
    }

    fn w_last(s: &mut Sensors, x: &State) -> Vector3<f64> {
        s.measure(0.0, x, &Vector3::zeros(), std::f64::consts::TAU * 10.0).angular_velocity
    }
}
