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

use super::plant::State;
use crate::geometry::exp_so3;

/// Standard deviation of the noise on each channel (per component).
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// Delay of each channel, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delays {
    /// On `ω`, s.
    pub angular_velocity: f64,
    /// On `R`, s.
    pub attitude: f64,
    /// On `v`, s.
    pub velocity: f64,
    /// On `p`, s.
    pub position: f64,
}

impl Delays {
    /// The delays of §4.
    pub const PAPER: Delays = Delays { angular_velocity: 0.02, attitude: 0.02, velocity: 0.1, position: 0.1 };
    /// No delay.
    pub const NONE: Delays = Delays { angular_velocity: 0.0, attitude: 0.0, velocity: 0.0, position: 0.0 };
}

/// What the controller (and the fault-tolerance loop) sees at one step: the noisy,
/// delayed readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time at which the reading is delivered, s (the samples are older by the delays).
    pub time: f64,
    /// `ω̃`, rad/s (body).
    pub angular_velocity: Vector3<f64>,
    /// `R̃ ∈ SO(3)`.
    pub attitude: Matrix3<f64>,
    /// `ṽ`, m/s (world).
    pub velocity: Vector3<f64>,
    /// `p̃`, m (world).
    pub position: Vector3<f64>,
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
    /// Sensors with noise levels `noise`, delays `delays` at step `h`, seeded by `seed`.
    /// Each delay line holds `round(d / h) + 1` samples, at most [`MAX_DELAY_STEPS`]` + 1`.
    pub fn new(noise: NoiseLevels, delays: Delays, h: f64, seed: u64) -> Result<Self, SensorError> {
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
        Ok(Sensors {
            rng: StdRng::seed_from_u64(seed),
            noise,
            omega: DelayLine::new(steps("angular_velocity", delays.angular_velocity)?, z),
            attitude: DelayLine::new(steps("attitude", delays.attitude)?, Matrix3::identity()),
            velocity: DelayLine::new(steps("velocity", delays.velocity)?, z),
            position: DelayLine::new(steps("position", delays.position)?, z),
        })
    }

    fn gaussian(&mut self, sigma: f64) -> Vector3<f64> {
        if sigma == 0.0 {
            return Vector3::zeros();
        }
        let (a, b, c): (f64, f64, f64) =
            (self.rng.sample(StandardNormal), self.rng.sample(StandardNormal), self.rng.sample(StandardNormal));
        Vector3::new(a, b, c) * sigma
    }

    /// Sample the true state `x` at time `t`, and return what is read at `t`.
    pub fn measure(&mut self, t: f64, x: &State) -> Measurement {
        let n_w = self.gaussian(self.noise.angular_velocity);
        let delta = self.gaussian(self.noise.attitude);
        let n_v = self.gaussian(self.noise.velocity);
        let n_p = self.gaussian(self.noise.position);
        let r_noisy = if self.noise.attitude == 0.0 { x.attitude } else { x.attitude * exp_so3(&delta) };
        Measurement {
            time: t,
            angular_velocity: self.omega.push(x.angular_velocity + n_w),
            attitude: self.attitude.push(r_noisy),
            velocity: self.velocity.push(x.velocity + n_v),
            position: self.position.push(x.position + n_p),
        }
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
            let m = s.measure(k as f64 * 1e-3, &x);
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
}
