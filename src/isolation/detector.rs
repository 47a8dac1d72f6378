//! A sequential fault detector on the gyro: which rotor lost effectiveness, decided
//! within tens of milliseconds, one declaration per fault. The paper's decision
//! ([`super::monitor`]) compares the H∞ identifier's wrench with the commanded one and
//! waits for its slow thrust channel; this one tests the rotational dynamics directly.
//!
//! ## The residual (Euler's equation with the commanded effect)
//! Between two gyro samples `ω_{k−1}`, `ω_k` (both delayed by the same `d_ω`), Euler's
//! equation `M ω̇ = τ − ω × Mω` with the torque `τ = Σ_j α_j a_j W_j` (`a_j` the torque
//! part of column `j` of the model's `A`, `W_j` the rotor effect lined up with the gyro)
//! gives the per-step residual (trapezoid in `W`, midpoint in `ω`)
//!
//! ```text
//! dy_k = ω_k − ω_{k−1} − h M⁻¹( Σ_j f_j a_j W̃_j − ω̃ × M ω̃ ),     W̃ = (W_k + W_{k−1})/2,
//! ```
//!
//! `f` the factors believed so far (1 healthy). Its running sum `Y_k = Σ dy` is the
//! measured rate minus the predicted one: under no (further) fault `Y_k = c + n_k`, `n_k`
//! the gyro's white noise (`σ` per axis and sample). A further loss `β ≥ 0` of rotor `i`
//! from the start of the data adds `β C_{i,k}`, `C_{i,k} = Σ g_{i,k}`,
//! `g_{i,k} = −h M⁻¹ a_i W̃_{i,k}`: a **one-signed** fault direction per rotor
//! (`0 ≤ α ≤ 1`: a rotor does not gain effect), so rotor 1 of the PNPNPN hexarotor
//! (`a_4 = −a_1` in torque) and rotor 4 separate at once, without the thrust channel.
//!
//! ## The statistic (exponentially weighted GLR)
//! With weights `w_m = λ^{k−m}` (`λ = e^{−h/T}`, `T` = [`DetectorConfig::window`]), the
//! weighted least-squares fit of `Y_m ≈ c + β C_{i,m}` has, writing `C̃ = C − C̄`
//! (`C̄` the weighted mean),
//!
//! ```text
//! N_i = Σ w C̃_i·Y,   D_i = Σ w |C̃_i|²,   V_i = Σ w² |C̃_i|²,
//! β̂_i = N_i / D_i,   z_i = N_i / (σ √V_i),   E_i = N_i² / (σ² D_i).
//! ```
//!
//! Under no fault and for regressors that do not depend on the noise, `z_i ~ N(0, 1)`
//! exactly, at every step (`proofs/detector_false_alarm_bound.md`); so the probability
//! that some `z_i` exceeds `h` at some step of a flight of `K` steps is at most
//! `K n Φ̄(h)` (union bound), whatever the correlation between steps:
//! [`expected_false_alarms`]. A **detection** is the first step with some `z_i ≥
//! threshold` (a loss, `β̂_i > 0`, significant at the chosen false-alarm rate).
//!
//! ## Isolation
//! From the detection on, every hypothesis is fitted by ordinary (unweighted) least squares
//! over the samples since then (all of which carry the fault), `E_i = N_i²/(σ² D_i)` the
//! residual sum of squares it removes, in `σ²`. Rotor `i` is **declared** when `β̂_i > 0`,
//! `E_i ≥ threshold²`, and `E_i − E_j ≥ isolation_margin` for every other rotor `j` with
//! `β̂_j > 0` (hypotheses with `β̂_j ≤ 0` are gains, not faults). The margin matters for
//! coaxial pairs (the X8's), whose directions differ only in yaw. When no rotor wins within
//! [`DetectorConfig::isolation_time`], the detection is dropped.
//!
//! All sums are updated recursively in `O(n)` per step, stored relative to the newest
//! sample so that no term grows with flight time (`accumulate`).
//!
//! ## A non-uniform mismatch (nuisance gain)
//! When the model's `k_t`, `k_d` and inertia are off by different factors, the true angular
//! acceleration is `κ ⊙ u`, `u` the predicted one, with a per-axis gain `κ`
//! (`proofs/ftc_mismatch_consistency.md`, part 2). `κ̂` is fitted per axis (exponential
//! weights of [`DetectorConfig::nuisance_window`], prior `1 ±`
//! [`DetectorConfig::nuisance_prior_sd`], soft-thresholded at [`NUISANCE_SIGNIFICANCE`]
//! standard deviations) from samples [`NUISANCE_LAG`] (0.1 s) old, on the healthy vehicle
//! only (frozen at the first declaration), and applied to the prediction and to every
//! fault direction. **Off by default** ([`DetectorConfig::learn_gain`]): the fit is of
//! closed-loop data, where the command answers the disturbance torque, so a disturbance
//! the command fights reads as `κ < 1` (RotorPy's flights in wind: `κ̂` 0.3–0.6 on every
//! axis, the truth 1; this simulator's realistic world: 0.47–1.14 for a truth of 0.85, no
//! better than 1). Without it a mismatch of the torque's scale is left in the residual as
//! `(κ − 1) u`, which the minimum loss of interest and the thrust confirmation must absorb.

//! ## One fault, one declaration
//! At a declaration the rotor's factor becomes `f_i − β̂_i` (clamped to `[0, f_i]`) and
//! the detector **refines** it in place for [`DetectorConfig::refine_time`]: an ordinary
//! (unweighted) least-squares fit of `c + γ C_i` over the samples since the declaration,
//! on the residual of the factors held before it, all of which carry the whole fault, so
//! `f_i = f_before − γ̂` (standard deviation `σ/√D`, reported). Then the factor is
//! settled, the detection sums restart on the residual of the settled factors, and a
//! later fault — on another rotor, or a further loss on the same one — is declared again.
//! A rotor whose factor is at most [`DEAD_FACTOR`] is not tested (it has nothing left to
//! lose).
//!
//! ## Parallel pairs (declared together)
//! When two columns of the model's `A` are parallel with a positive ratio, `a_j = t a_i`
//! (the printed paper octorotor's rotors 6 and 8, `t = 1`), no measurement of the wrench
//! tells their losses apart: under the controller's pseudo-inverse, with the two believed
//! factors equal, the commands are `W_j = t W_i`, so `g_j = t² g_i` and a loss `(β_i, β_j)`
//! enters the residual as `(β_i + t² β_j) g_i`. The detector then tests **one** hypothesis
//! for the pair, a loss `δ` of both believed factors, direction `g_i + g_j`, and declares
//! the pair ([`Declaration::partner`]); both factors are lowered by the same `δ̂`, so they
//! stay equal, and the loop's redistribution is the same for every split of the loss with
//! the same `β_i + t² β_j = (1 + t²) δ` (`proofs/detector_parallel_pair.md`). The minimum
//! loss of interest is of one rotor's effect: `δ ≥ β_min / (1 + t²)`. What can be known:
//! the pair's lost effect `(1 + t²) δ`; what cannot: which rotor lost it, or how it is
//! split.
//!
//! ## Thrust confirmation (the accelerometer)
//! A loss removes thrust as well as torque; a torque disturbance, or a model error the
//! torque residual reads as a loss, removes none. When the accelerometer's body-z specific
//! force `f_z` is given ([`SequentialDetector::observe_specific_force`], lined up with the
//! effect like the gyro) and the model's mass `m` is known
//! ([`SequentialDetector::with_thrust_confirmation`]), the thrust residual
//! `e_T = −m f_z − Σ_j f_j a_{T,j} W_j` (`a_T` the thrust row of `A`) is tracked: its level
//! `ē_T` and spread `σ̂_T` learn like `b̂`, from lagged samples, frozen from a detection. A
//! loss `β` of hypothesis `i` lowers `e_T` by `β a_{T,i} W_i` (the pair's sum for a parallel
//! pair). Over the `n` isolation samples the accelerometer's own estimate is
//! `β_acc = −Σ (e_T − ē_T) / Σ a_{T,i} W_i`, of standard deviation `σ̂_T √n / Σ a_{T,i} W_i`;
//! a hypothesis is declared only when `β_acc ≥ β̂/2` and `β_acc ≥` [`THRUST_SIGNIFICANCE`]
//! standard deviations (else isolation goes on, and is dropped at `isolation_time`). A
//! rotor commanded near zero has no thrust to lose and is never confirmed. During the
//! refinement the sums go on (at the factors held before the declaration), and the gyro's
//! refined loss is kept within `β_acc ± max(`[`THRUST_SIGNIFICANCE`]` sd, β_min)`: the two
//! sensors must agree to within the minimum loss of interest.
//!
//! ## The decision in the real sky
//! The white-noise bound above holds only where the model is exact and the noise level
//! known. Four additions keep the decision from harming a healthy vehicle elsewhere
//! (`proofs/detector_false_alarm_bound.md`, part 5, states what the argument assumes now):
//!
//! - **A minimum loss of interest** `β_min` ([`DetectorConfig::minimum_loss`], default
//!   [`MINIMUM_LOSS`] = 0.1): the hypothesis tested is the composite `β ≥ β_min`, by
//!   `z̃_i = (N_i − β_min D_i)/(σ̂ √V_i)` for the detection and `(N_i − β_min D_i)²/(σ̂² D_i)`
//!   for the isolation; a loss `β ≤ β_min` exceeds the threshold no more often than no
//!   loss. A declaration whose refined loss falls below `β_min` is **withdrawn**
//!   ([`DetectorEvent::Withdrawn`]): the factor is restored. The minimum is of a
//!   *typical rotor's effect*, not of the rotor's own: hypothesis `i` is tested against
//!   `β_min,i = β_min · max(1, W̄ / Ŵ_i)`, `Ŵ_i` the rotor's mean effect over the window and
//!   `W̄` the mean over the rotors (a rotor commanded near nothing, as the opposite rotor
//!   after a loss, has little left to lose, and a fraction of it is no larger than its
//!   motor model's error at low speed). It only ever raises the minimum, so the bound
//!   holds as before (`proofs/detector_false_alarm_bound.md`, part 6).
//! - **An online noise scale** `σ̂`: `√π/2` times the exponentially weighted mean of the
//!   step residual's absolute value (a difference of two gyro samples: `E|d| = 2σ/√π`),
//!   per axis, the largest axis used, window [`DetectorConfig::scale_window`], never below
//!   [`SCALE_FLOOR_FRACTION`] of the told `σ`; nothing is declared before it is warm.
//! - **A slowly varying disturbance** `b̂` (rad/s² per axis: wind torque, aerodynamic
//!   moments, a weak rotor, a centre-of-mass offset): the exponentially weighted mean of
//!   the residual angular acceleration, window [`DetectorConfig::bias_window`], from
//!   samples [`BIAS_LAG`] (0.05 s) old; removed from every step's residual. The test is of
//!   the jump, not the level: a loss is a step, `b̂` follows only what was there before.
//! - **A motor-lag error** `Δτ̂`: the model's motor response shifted by `Δτ`
//!   (`W(t + Δτ) ≈ W + Δτ Ẇ`) leaves `Δτ Δu` in each step; one scalar, learnt on the
//!   healthy vehicle, removed from every step ([`DetectorConfig::learn_motor_lag`], **off**
//!   by default). It learns from the residual before `b̂` is removed, so a steady torque
//!   reads as a lag (a ramp of the command under it) and drives `Δτ̂` to its limit: with
//!   a centre of mass 3 mm off, a loss of 0.7 is refined to 1.10 (held at the
//!   accelerometer's 0.70 + β_min); with the estimate off, to 0.703. With the per-axis
//!   gain learnt and the minimum of interest a fixed fraction, leaving it off declared more
//!   healthy rotors on RotorPy's flights in wind; with neither it declares fewer there too
//!   (the measurements: `docs/src/decision.md`).
//!
//! All these learn from samples lagged by a queue, not while a change is being isolated
//! or refined, and their queues are emptied at a detection, so that a loss's first
//! samples never enter them.
//!
//! ## Rates and uneven steps
//! Every constant is a time, never a count of steps: the weights are `e^{−h_k/T}` with
//! each update's own step `h_k = t_k − t_{k−1}`; the lags ([`NUISANCE_LAG`],
//! [`BIAS_LAG`]) are ages in seconds (a sample is learnt once it is at least the lag old,
//! to half a step, each with its own step's weight); the warm-ups compare a weighted time
//! `Σ w h` (which levels off at the window at every step) with half the window; the
//! thrust confirmation needs [`THRUST_MIN_TIME`] of isolation (and two samples). At a
//! fixed 1 ms step this is the same decision as counting 100, 50 and 500 steps, bit for
//! bit (the paper's reproduction and its fixtures). Steps up to [`MAX_DECISION_STEP`] are
//! used (100 Hz logs with their jitter); a longer one is a gap the caller
//! [`SequentialDetector::skip`]s. The white-noise argument holds for any step sequence
//! that does not depend on the noise (`proofs/detector_false_alarm_bound.md`, part 7).
//!
//! Per step nothing is allocated.

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use super::monitor::Declaration;
use crate::allocation::AllocationMatrix;

/// A rotor whose believed factor is at most this is not tested for a further loss.
pub const DEAD_FACTOR: f64 = 0.02;

/// Which fault decision the loop runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DetectorKind {
    /// The paper's path: the identifier's wrench through Algorithm 1 and the hold-time
    /// rule of [`super::monitor`] (unchanged, so the reproduction is exact).
    Paper,
    /// The sequential detector on the gyro of this module: one-signed
    /// fault directions, an exponentially weighted GLR with its threshold from a
    /// false-alarm bound, one declaration per fault refined in place.
    Glr,
}

impl DetectorKind {
    /// The name used on the command line and in scenario files (`paper`, `glr`).
    pub fn name(self) -> &'static str {
        match self {
            DetectorKind::Paper => "paper",
            DetectorKind::Glr => "glr",
        }
    }

    /// The kind for a name (`paper`, `glr`), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(DetectorKind::Paper),
            "glr" => Some(DetectorKind::Glr),
            _ => None,
        }
    }
}

/// The names of [`DetectorKind`], for messages.
pub const DETECTOR_NAMES: &str = "paper, glr";

/// The largest time magnitude the detector takes, s (about 317 years: a log's Unix time
/// passes; `t = 1e300`, a time in the wrong unit or garbage does not). Below it the
/// spacing of `f64` is at most 2 µs, so a 1 kHz step is resolved to 0.2 %.
pub const MAX_TIME_S: f64 = 1e10;

/// The longest step between two samples the detector takes, s (the identifier's limit
/// on a log's step, too): the detection window is tens of milliseconds, so a longer
/// gap is a hole in the data or a time in the wrong unit, not a sample interval.
pub const MAX_STEP_S: f64 = 0.1;

/// The nuisance gain's error is used only beyond this many of its standard deviations.
pub const NUISANCE_SIGNIFICANCE: f64 = 4.0;

/// How old the samples are that the nuisance gain, the motor-lag error and the noise
/// scale `σ̂` learn from, s (module docs; 100 steps at 1 kHz).
pub const NUISANCE_LAG: f64 = 0.1;

/// How old the samples are that the disturbance `b̂` and the thrust residual's level
/// learn from, s (module docs): the detection window's few time constants, so that a
/// loss's first 50 ms never enter them (50 steps at 1 kHz).
pub const BIAS_LAG: f64 = 0.05;

/// The shortest step the lag queues hold a whole lag of, s: each is sized for
/// `lag / LAG_QUEUE_STEP` samples, and at shorter steps its oldest sample is learnt
/// early, when the queue is full (at the scenario's shortest step, 10 µs, the lags are
/// a tenth of [`NUISANCE_LAG`] and [`BIAS_LAG`]).
pub const LAG_QUEUE_STEP: f64 = 1e-4;

/// The longest step the decision is made across, s: a longer one is a gap (the next
/// sample starts a new step, [`SequentialDetector::skip`]). The detection window
/// [`DetectorConfig::window`] (0.03 s) holds three such steps; logs from 100 Hz to
/// 1 kHz with their uneven steps (a 100 Hz log's up to about 13 ms) are within it.
pub const MAX_DECISION_STEP: f64 = 0.015;

/// The default minimum loss of interest `β_min` (module docs, "The decision in the real
/// sky"): 0.1 of a rotor's effect, half the smallest loss the goals test (`α = 0.8`) and
/// ten times a rotor 1 % weaker than the model.
pub const MINIMUM_LOSS: f64 = 0.1;

/// Whether a fault factor `alpha` is a loss of interest, `α ≤ 1 −` [`MINIMUM_LOSS`]: one
/// the decision is meant to declare. A loss of interest before the loop starts would never
/// be declared (`simulate` and `campaign` refuse it); a smaller one (a rotor a few per cent
/// weak from take-off) is a nuisance the loop must fly with.
pub fn is_loss_of_interest(alpha: f64) -> bool {
    // `α ≤ 0.9`, not `1 − α ≥ 0.1`: in floating point 1 − 0.9 is below 0.1.
    alpha <= 1.0 - MINIMUM_LOSS
}

/// The accelerometer's loss estimate must be this many of its standard deviations above
/// zero to confirm a declaration (module docs, "Thrust confirmation").
pub const THRUST_SIGNIFICANCE: f64 = 3.0;

/// Isolation time the thrust confirmation needs at least, s (five samples at 1 kHz)…
pub const THRUST_MIN_TIME: f64 = 0.005;

/// … and isolation samples at least (two at a log's 100 Hz).
pub const THRUST_MIN_SAMPLES: f64 = 2.0;

/// Two steps within this relative difference are the same step (module docs of
/// `Forgetting`): times such as `k · 0.001` give steps that differ in their last bits.
const SAME_STEP: f64 = 1e-9;

/// A lagged sample's step `h_old`, or the current step `h` when the two are the same step
/// (to [`SAME_STEP`]): at a fixed rate every sample is divided by the same number.
fn same_step(h_old: f64, h: f64) -> f64 {
    if (h_old - h).abs() <= SAME_STEP * h {
        h
    } else {
        h_old
    }
}

/// Whether `elapsed` seconds reach `needed` (to a millionth: a sum of steps of 1 ms
/// rounds to either side of a whole number of them).
fn reached(elapsed: f64, needed: f64) -> bool {
    elapsed >= needed * (1.0 - 1e-6)
}

/// `√(π/2)`: for `x` normal of standard deviation `σ`, `E|x| = σ √(2/π)`.
const MEAN_ABS_TO_SD: f64 = 1.253_314_137_315_500_3;

/// The online noise scale is never taken below this fraction of the told `σ`.
pub const SCALE_FLOOR_FRACTION: f64 = 0.5;

/// `√π / 2`: for `d = n_k − n_{k−1}`, `n` white normal of standard deviation `σ`,
/// `E|d| = 2σ/√π`, so `σ = E|d| · √π/2`.
const MEAN_ABS_TO_SIGMA: f64 = 0.886_226_925_452_758;

/// Prior standard deviation of the motor-lag error `Δτ` around 0, s.
pub const LAG_PRIOR_SD: f64 = 0.03;

/// The motor-lag error is never taken beyond this, s (the paper's nominal motor lags its
/// command by `2ζ/ω_n ≈ 0.047 s`).
pub const LAG_LIMIT: f64 = 0.05;

/// Settings of the detector (module docs). All times in seconds. With `serde`, the
/// fields by name (unknown names refused), as the Python `Detector(**settings)` takes them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields))]
#[non_exhaustive]
pub struct DetectorConfig {
    /// Gyro noise `σ`, rad/s per axis and sample (the paper's: 0.001). `> 0`.
    pub gyro_noise: f64,
    /// Detection threshold `h` on `z_i` (module docs). `> 0`; default 7, for which
    /// [`expected_false_alarms`] is `3.7·10⁻⁴` in 10 flight-hours of an 8-rotor
    /// vehicle at 1 kHz.
    pub threshold: f64,
    /// Time constant `T` of the exponential weights, s. `> 0`; default 0.03.
    pub window: f64,
    /// Isolation margin, in units of `σ²` of weighted residual. `≥ 0`; default 25.
    pub isolation_margin: f64,
    /// Longest isolation fit after a detection, s: when no rotor has won by then, the
    /// detection is dropped and detection restarts. `> 0`; default 0.3.
    pub isolation_time: f64,
    /// Time constant of the nuisance gain's weights, s. `> 0`; default 2.
    pub nuisance_window: f64,
    /// Prior standard deviation of the nuisance gain around 1. `> 0`; default 0.5.
    pub nuisance_prior_sd: f64,
    /// How long a declared rotor's factor is refined before it is settled, s. `> 0`;
    /// default 0.2.
    pub refine_time: f64,
    /// The minimum loss of interest `β_min` (absolute factor, module docs "The decision
    /// in the real sky"): the composite hypothesis tested is `β ≥ β_min`; a smaller loss
    /// is never declared. In `[0, 1)`; default [`MINIMUM_LOSS`].
    pub minimum_loss: f64,
    /// Time constant of the disturbance (bias) estimate `b̂`, s. `> 0`; default 0.3.
    pub bias_window: f64,
    /// Time constant of the online noise scale `σ̂`, s. `> 0`; default 1.
    pub scale_window: f64,
    /// Time constant of the motor-lag error estimate `Δτ̂`, s. `> 0`; default 2.
    pub lag_window: f64,
    /// Learn the motor-lag error `Δτ̂` on the healthy vehicle (module docs). Default
    /// `false`: a steady torque (a centre of mass 3 mm off, a 2 % rotor spread) reads as a
    /// lag and biases every refined loss; with the scaled minimum of interest and no gain
    /// learnt, leaving it at 0 is also better on RotorPy's flights, whose motors are
    /// quicker than the nominal model (`docs/src/decision.md`, "The motor-lag error").
    pub learn_motor_lag: bool,
    /// Learn the per-axis gain `κ̂` (module docs, "A non-uniform mismatch"). Off by
    /// default: in closed loop the command answers the disturbance torque, so the
    /// regression of the residual on the command reads a gust or an aerodynamic moment as
    /// a gain below 1 (0.3–0.6 on every axis in RotorPy's flights in wind, where the true
    /// gain is 1), and the fault directions shrink with it (`docs/src/decision.md`, "The
    /// per-axis gain").
    pub learn_gain: bool,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            gyro_noise: 0.001,
            threshold: 7.0,
            window: 0.03,
            isolation_margin: 25.0,
            isolation_time: 0.3,
            nuisance_window: 2.0,
            nuisance_prior_sd: 0.5,
            refine_time: 0.2,
            minimum_loss: MINIMUM_LOSS,
            bias_window: 0.3,
            scale_window: 1.0,
            lag_window: 2.0,
            learn_motor_lag: false,
            learn_gain: false,
        }
    }
}

/// Why the detector could not be built or updated.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DetectorError {
    /// A setting is out of range.
    #[error("detector setting `{name}` is {value}, expected {expected}")]
    InvalidConfig {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// The inertia is not symmetric positive definite.
    #[error("detector: the inertia is not symmetric positive definite")]
    BadInertia,
    /// The effect vector has the wrong length.
    #[error("detector: effect has {got} entries, expected {expected} (one per rotor)")]
    EffectLength {
        /// Rotor count.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A non-finite input.
    #[error("detector: {input} has a non-finite entry at t = {time} s")]
    NotFinite {
        /// `"angular velocity"` or `"effect"`.
        input: &'static str,
        /// When.
        time: f64,
    },
    /// Time must be finite and strictly increasing.
    #[error("detector: time {got} s does not follow {previous} s (expected finite, strictly increasing time)")]
    TimeNotIncreasing {
        /// The previous time.
        previous: f64,
        /// The time given.
        got: f64,
    },
    /// A time that is not a finite number within `±`[`MAX_TIME_S`].
    #[error("detector: time {got:e} s, expected a finite time in seconds within ±{max:e} s", max = MAX_TIME_S)]
    TimeOutOfRange {
        /// The time given.
        got: f64,
    },
    /// Two samples farther apart than [`MAX_STEP_S`].
    #[error("detector: a step of {step} s from t = {previous} s, expected at most {max} s between samples", max = MAX_STEP_S)]
    StepTooLong {
        /// The previous time.
        previous: f64,
        /// The step given.
        step: f64,
    },
    /// A negative effect (an effect is a squared rotor speed).
    #[error("detector: the effect of rotor {} is {value} at t = {time} s, expected >= 0 (a squared rotor speed, rad^2/s^2)", rotor + 1)]
    NegativeEffect {
        /// 0-based rotor.
        rotor: usize,
        /// The value given.
        value: f64,
        /// When.
        time: f64,
    },
}

/// Check one sample's time and effect (the detector's entry validation, shared with
/// the loops that feed it): the time finite within `±`[`MAX_TIME_S`], every effect
/// finite and `≥ 0`, the rate finite.
pub fn check_sample(t: f64, omega: &Vector3<f64>, effect: &[f64]) -> Result<(), DetectorError> {
    if !(t.is_finite() && t.abs() <= MAX_TIME_S) {
        return Err(DetectorError::TimeOutOfRange { got: t });
    }
    if !omega.iter().all(|x| x.is_finite()) {
        return Err(DetectorError::NotFinite { input: "angular velocity", time: t });
    }
    if !effect.iter().all(|x| x.is_finite()) {
        return Err(DetectorError::NotFinite { input: "effect", time: t });
    }
    if let Some((rotor, &value)) = effect.iter().enumerate().find(|(_, w)| **w < 0.0) {
        return Err(DetectorError::NegativeEffect { rotor, value, time: t });
    }
    Ok(())
}

/// Check the step from `previous` to `t` (both checked by [`check_sample`]): `t` later,
/// by at most [`MAX_STEP_S`].
pub fn check_step(previous: f64, t: f64) -> Result<(), DetectorError> {
    if t <= previous {
        return Err(DetectorError::TimeNotIncreasing { previous, got: t });
    }
    if t - previous > MAX_STEP_S {
        return Err(DetectorError::StepTooLong { previous, step: t - previous });
    }
    Ok(())
}

impl DetectorConfig {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), DetectorError> {
        let bad = |name, value, expected| Err(DetectorError::InvalidConfig { name, value, expected });
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.gyro_noise) {
            return bad("gyro_noise", self.gyro_noise, "a finite number > 0 (rad/s)");
        }
        if !positive(self.threshold) {
            return bad("threshold", self.threshold, "a finite number > 0");
        }
        if !(self.isolation_margin.is_finite() && self.isolation_margin >= 0.0) {
            return bad("isolation_margin", self.isolation_margin, "a finite number >= 0");
        }
        if !positive(self.nuisance_prior_sd) {
            return bad("nuisance_prior_sd", self.nuisance_prior_sd, "a finite number > 0");
        }
        if !(self.minimum_loss.is_finite() && (0.0..1.0).contains(&self.minimum_loss)) {
            return bad("minimum_loss", self.minimum_loss, "a number in [0, 1)");
        }
        for (name, value) in [
            ("window", self.window),
            ("isolation_time", self.isolation_time),
            ("nuisance_window", self.nuisance_window),
            ("refine_time", self.refine_time),
            ("bias_window", self.bias_window),
            ("scale_window", self.scale_window),
            ("lag_window", self.lag_window),
        ] {
            if !positive(value) {
                return bad(name, value, "a finite number of seconds > 0");
            }
        }
        Ok(())
    }
}

/// `Φ̄(x) = P(Z > x)` for a standard normal `Z`, from `erfc` (W. J. Cody's rational
/// approximations are not needed here: the Numerical Recipes `erfcc` Chebyshev fit has a
/// relative error below `1.2·10⁻⁷` everywhere, enough for a bound).
pub fn normal_tail(x: f64) -> f64 {
    let z = x / std::f64::consts::SQRT_2;
    let a = z.abs();
    let t = 1.0 / (1.0 + 0.5 * a);
    let poly = -a * a - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    0.5 * if z >= 0.0 { erfc } else { 2.0 - erfc }
}

/// The union bound of `proofs/detector_false_alarm_bound.md`: the expected number of
/// false alarms (an upper bound) in `seconds` of fault-free flight of a vehicle with
/// `rotors` rotors sampled every `step` seconds, at detection threshold `threshold`:
/// `(seconds/step) · rotors · Φ̄(threshold)`.
pub fn expected_false_alarms(threshold: f64, rotors: usize, step: f64, seconds: f64) -> f64 {
    (seconds / step) * rotors as f64 * normal_tail(threshold)
}

/// The smallest threshold whose [`expected_false_alarms`] bound is at most `alarms` in
/// `seconds` (bisection on the monotone tail).
pub fn threshold_for(alarms: f64, rotors: usize, step: f64, seconds: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 40.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if expected_false_alarms(mid, rotors, step, seconds) > alarms {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// What the last update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DetectorEvent {
    /// Nothing new.
    None,
    /// A fault was declared (the factor is the first estimate; refinement follows).
    Declared(Declaration),
    /// The refining rotor's factor changed.
    Refined {
        /// 0-based rotor.
        rotor: usize,
        /// Its factor now (relative to the healthy airframe).
        factor: f64,
    },
    /// The refinement found a loss below the minimum of interest: the declaration is
    /// withdrawn and the rotor's factor restored.
    Withdrawn {
        /// 0-based rotor.
        rotor: usize,
        /// Its factor again (as before the declaration).
        factor: f64,
    },
    /// The refinement ended: the factor is settled.
    Settled {
        /// 0-based rotor.
        rotor: usize,
        /// Its settled factor.
        factor: f64,
        /// Standard deviation of the settled factor (white-noise model).
        sd: f64,
    },
}

/// The weighted sums of one hypothesis, relative to the newest sample.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    sc: Vector3<f64>,
    scc: f64,
    scy: f64,
    tc: Vector3<f64>,
    tcc: f64,
}

/// Shared sums: weights and the residual.
#[derive(Debug, Clone, Copy, Default)]
struct Shared {
    s0: f64,
    t0: f64,
    sy: Vector3<f64>,
}

impl Shared {
    /// Every stored sample's relative `Y` moves by `dy_shift` (module docs).
    fn shift_hypothesis(&self, h: &mut Sums, dc: &Vector3<f64>, dy: &Vector3<f64>) {
        // S_CY uses the old S_C and S_Y; S_CC the old S_C.
        h.scy += dc.dot(&self.sy) + dy.dot(&h.sc) + dc.dot(dy) * self.s0;
        h.scc += 2.0 * dc.dot(&h.sc) + dc.norm_squared() * self.s0;
        h.sc += dc * self.s0;
        h.tcc += 2.0 * dc.dot(&h.tc) + dc.norm_squared() * self.t0;
        h.tc += dc * self.t0;
    }
}

/// Add the step's residual `dy` and regressors `g` to the sums (weights `λ`, module
/// docs): every stored sample's relative value moves by `−dy`, `−g_j`; the weights are
/// multiplied by `λ` (`λ²` for the squared ones); the new sample enters at 0.
fn accumulate(shared: &mut Shared, sums: &mut [Sums], g: &[Vector3<f64>], dy: &Vector3<f64>, lambda: f64) {
    let dy_shift = -dy;
    let lambda2 = lambda * lambda;
    for (s, g) in sums.iter_mut().zip(g) {
        shared.shift_hypothesis(s, &(-g), &dy_shift);
        s.sc *= lambda;
        s.scc *= lambda;
        s.scy *= lambda;
        s.tc *= lambda2;
        s.tcc *= lambda2;
    }
    shared.sy += dy_shift * shared.s0;
    shared.sy *= lambda;
    shared.s0 = shared.s0 * lambda + 1.0;
    shared.t0 = shared.t0 * lambda2 + 1.0;
}

/// Exponentially weighted least squares per axis of a running sum `Y` on a running sum
/// `U` with an intercept, fed with their increments (`dy`, `du`) and stored relative to
/// the newest sample, as in `accumulate`: the moments of the nuisance gain and of the
/// motor-lag error.
#[derive(Debug, Clone, Copy, Default)]
struct AxisRegression {
    s0: f64,
    su: Vector3<f64>,
    suu: Vector3<f64>,
    suy: Vector3<f64>,
    sy: Vector3<f64>,
}

impl AxisRegression {
    /// Add a step with forgetting `λ`; then the centred moments `(Σ w Ũ Ỹ, Σ w Ũ²)` per axis.
    fn add(&mut self, dy: &Vector3<f64>, du: &Vector3<f64>, lambda: f64) -> (Vector3<f64>, Vector3<f64>) {
        // Relative values move by −dy and −du (as in `accumulate`, per axis).
        let (sy, su) = (-dy, -du);
        self.suy += su.component_mul(&self.sy) + sy.component_mul(&self.su) + su.component_mul(&sy) * self.s0;
        self.suu += su.component_mul(&self.su) * 2.0 + su.component_mul(&su) * self.s0;
        self.su += su * self.s0;
        self.sy += sy * self.s0;
        self.suy *= lambda;
        self.suu *= lambda;
        self.su *= lambda;
        self.sy *= lambda;
        self.s0 = self.s0 * lambda + 1.0;
        let mean = self.su / self.s0;
        let n = self.suy - mean.component_mul(&self.sy);
        let d = (self.suu - mean.component_mul(&self.su)).map(|x| x.max(0.0));
        (n, d)
    }
}

/// The per-axis gain `κ` of the commanded angular acceleration (module docs, "A
/// non-uniform mismatch"): exponentially weighted least squares, per axis, of the raw
/// residual on `h u` with an intercept, shrunk towards `κ = 1` by a prior.
#[derive(Debug, Clone, Copy)]
struct Nuisance {
    regression: AxisRegression,
    /// `σ² / prior_sd²`: the prior's weight, in the units of `D`.
    ridge: f64,
    sigma: f64,
    /// The weighted time behind the fit, `Σ w h` (s): levels off at the window, whatever
    /// the step.
    time: f64,
    /// The gain stays 1 until `time` reaches this (half the window), s.
    min_time: f64,
    gain: Vector3<f64>,
}

impl Nuisance {
    fn new(sigma: f64, prior_sd: f64, min_time: f64) -> Self {
        let ridge = (sigma / prior_sd).powi(2);
        let regression = AxisRegression::default();
        Nuisance { regression, ridge, sigma, time: 0.0, min_time, gain: Vector3::repeat(1.0) }
    }

    fn gain(&self) -> Vector3<f64> {
        self.gain
    }

    /// Add a step `h`: raw residual `dy`, regressor increment `du = h u`, forgetting `λ`.
    fn add(&mut self, dy: &Vector3<f64>, du: &Vector3<f64>, lambda: f64, h: f64) {
        let (moments_n, moments_d) = self.regression.add(dy, du, lambda);
        self.time = self.time * lambda + h;
        if !reached(self.time, self.min_time) {
            return;
        }
        for a in 0..3 {
            let (n, d) = (moments_n[a], moments_d[a]);
            // Soft-thresholded at NUISANCE_SIGNIFICANCE standard deviations (in units
            // of σ: sd(ε̂) = σ/√(D + ridge)); an insignificant gain error is left at 0.
            let estimate = n / (d + self.ridge);
            let sd = self.sigma / (d + self.ridge).sqrt();
            let kept = (estimate.abs() - NUISANCE_SIGNIFICANCE * sd).max(0.0);
            self.gain[a] = 1.0 + kept.copysign(estimate);
        }
    }
}

/// The motor-lag error `Δτ` (module docs, "The decision in the real sky"): when the
/// motors respond `Δτ` seconds earlier than the model, the residual rate `Y` carries
/// `Δτ u`, `u` the commanded angular acceleration. One scalar for all rotors and axes:
/// exponentially weighted least squares of `Y` on `u` with an intercept per axis, shrunk towards 0 by a prior of [`LAG_PRIOR_SD`],
/// soft-thresholded at [`NUISANCE_SIGNIFICANCE`] standard deviations and kept within
/// `±`[`LAG_LIMIT`].
#[derive(Debug, Clone, Copy, Default)]
struct Lag {
    regression: AxisRegression,
    lag: f64,
}

impl Lag {
    /// Add a step: residual `dy` and the change `du` of the commanded angular
    /// acceleration, forgetting `λ`; the estimate with noise scale `sigma`.
    fn add(&mut self, dy: &Vector3<f64>, du: &Vector3<f64>, lambda: f64, sigma: f64) {
        let (n, d) = self.regression.add(dy, du, lambda);
        let (n, d) = (n.sum(), d.sum());
        let ridge = (sigma / LAG_PRIOR_SD).powi(2);
        let estimate = n / (d + ridge);
        let sd = sigma / (d + ridge).sqrt();
        let kept = (estimate.abs() - NUISANCE_SIGNIFICANCE * sd).max(0.0);
        self.lag = kept.copysign(estimate).clamp(-LAG_LIMIT, LAG_LIMIT);
    }
}

/// An exponentially weighted mean per axis, normalised by its weight: the disturbance
/// `b̂` and the mean absolute residual behind `σ̂` (module docs).
#[derive(Debug, Clone, Copy, Default)]
struct WeightedMean {
    weight: f64,
    sum: Vector3<f64>,
}

impl WeightedMean {
    fn add(&mut self, x: &Vector3<f64>, lambda: f64) {
        self.sum = self.sum * lambda + x;
        self.weight = self.weight * lambda + 1.0;
    }

    /// Add `x` with weight `weight` (1: as [`Self::add`], bit for bit).
    fn add_weighted(&mut self, x: &Vector3<f64>, weight: f64, lambda: f64) {
        if weight == 1.0 {
            self.add(x, lambda);
        } else {
            self.sum = self.sum * lambda + x * weight;
            self.weight = self.weight * lambda + weight;
        }
    }

    fn mean(&self) -> Vector3<f64> {
        if self.weight > 0.0 {
            self.sum / self.weight
        } else {
            Vector3::zeros()
        }
    }
}

/// A fixed-capacity FIFO of samples, preallocated: `push` returns the sample that falls
/// out once it is full, `pop_older` the oldest once it is old enough. Each sample's
/// first entry is its time, the second its step (the lag queues of the module docs).
#[derive(Debug, Clone)]
struct Queue<const N: usize> {
    slots: Vec<[f64; N]>,
    head: usize,
    len: usize,
}

impl<const N: usize> Queue<N> {
    fn new(capacity: usize) -> Self {
        Queue { slots: vec![[0.0; N]; capacity.max(1)], head: 0, len: 0 }
    }

    fn push(&mut self, x: [f64; N]) -> Option<[f64; N]> {
        let cap = self.slots.len();
        let at = (self.head + self.len) % cap;
        if self.len < cap {
            self.slots[at] = x;
            self.len += 1;
            return None;
        }
        let out = std::mem::replace(&mut self.slots[self.head], x);
        self.head = (self.head + 1) % cap;
        Some(out)
    }

    /// The oldest sample, if it is at least `age` seconds older than `t` (its entry 0
    /// the time it was taken).
    fn pop_older(&mut self, t: f64, age: f64) -> Option<[f64; N]> {
        if self.len == 0 || t - self.slots[self.head][0] < age {
            return None;
        }
        let out = self.slots[self.head];
        self.head = (self.head + 1) % self.slots.len();
        self.len -= 1;
        Some(out)
    }

    /// The next sample to learn from after a `push` that returned `overflow`: the one
    /// that fell out, else the oldest at least `age` old.
    fn next_lagged(&mut self, overflow: &mut Option<[f64; N]>, t: f64, age: f64) -> Option<[f64; N]> {
        overflow.take().or_else(|| self.pop_older(t, age))
    }

    fn clear(&mut self) {
        self.len = 0;
        self.head = 0;
    }
}

/// The capacity of a queue that holds `lag` seconds of samples down to
/// [`LAG_QUEUE_STEP`].
fn lag_capacity(lag: f64) -> usize {
    (lag / LAG_QUEUE_STEP).ceil() as usize + 1
}

/// `(N, D, V)` of one hypothesis (module docs).
fn fit(shared: &Shared, h: &Sums) -> (f64, f64, f64) {
    if shared.s0 <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let mean_c = h.sc / shared.s0;
    let n = h.scy - mean_c.dot(&shared.sy);
    let d = (h.scc - mean_c.dot(&h.sc)).max(0.0);
    let v = (h.tcc - 2.0 * mean_c.dot(&h.tc) + mean_c.norm_squared() * shared.t0).max(0.0);
    (n, d, v)
}

/// Columns whose cosine is above this are parallel (module docs, "Parallel pairs"); the
/// printed octorotor's rotors 6 and 8 are equal to rounding.
pub const PARALLEL_COSINE: f64 = 1.0 - 1e-9;

/// The parallel pairs of `a` (module docs, "Parallel pairs"): for each rotor `i` the first
/// later rotor `j` not yet paired whose column is `t a_i` with `t > 0`; whether each rotor
/// is a pair's second; and each hypothesis's minimum loss (`β_min / (1 + t²)` for a pair).
/// A third parallel column stays a hypothesis of its own (ties with the pair; none of the
/// presets has one).
fn parallel_pairs(a: &AllocationMatrix, beta_min: f64) -> (Vec<Option<usize>>, Vec<bool>, Vec<f64>) {
    let n = a.rotor_count();
    let column = |k: usize| nalgebra::Vector4::from(a.column(k));
    let (mut partner, mut follower, mut minimum) = (vec![None; n], vec![false; n], vec![beta_min; n]);
    for i in 0..n {
        if follower[i] {
            continue;
        }
        let ci = column(i);
        for j in i + 1..n {
            let cj = column(j);
            let (ni, nj) = (ci.norm(), cj.norm());
            if follower[j] || ni == 0.0 || nj == 0.0 || ci.dot(&cj) / (ni * nj) <= PARALLEL_COSINE {
                continue;
            }
            let t = ci.dot(&cj) / (ni * ni);
            partner[i] = Some(j);
            follower[j] = true;
            minimum[i] = beta_min / (1.0 + t * t);
            break;
        }
    }
    (partner, follower, minimum)
}

/// The thrust residual's state (module docs, "Thrust confirmation").
#[derive(Debug, Clone)]
struct ThrustCheck {
    mass: f64,
    /// `a_{T,j}`: the thrust row of the model's `A`, N per unit effect.
    row: Vec<f64>,
    /// The specific force `f_z` given for the coming update, m/s².
    pending: Option<f64>,
    /// The level `ē_T` (x) and mean absolute deviation (y) of the residual, N.
    level: WeightedMean,
    spread: WeightedMean,
    /// Lagged samples `[t, h, e_T]`.
    queue: Queue<3>,
    /// Over the isolation samples: their count, their time `Σ h` (s) and `Σ e_T` (N),
    /// and `Σ a_{T,i} W_i` per hypothesis.
    count: f64,
    span: f64,
    sum: f64,
    direction: Vec<f64>,
}

impl ThrustCheck {
    /// `(β_acc, sd)` of hypothesis `i` over the isolation samples, if any can be formed.
    fn estimate(&self, i: usize) -> Option<(f64, f64)> {
        let d = self.direction[i];
        let enough = self.count >= THRUST_MIN_SAMPLES && reached(self.span, THRUST_MIN_TIME);
        if !enough || !(d > 0.0) || self.level.weight <= 0.0 {
            return None;
        }
        let level = self.level.mean().x;
        let scale = self.spread.mean().x * MEAN_ABS_TO_SD;
        let beta = -(self.sum - self.count * level) / d;
        Some((beta, scale * self.count.sqrt() / d))
    }
}

#[derive(Debug, Clone, Copy)]
struct Refinement {
    rotor: usize,
    start: f64,
    before: f64,
    shared: Shared,
    sums: Sums,
    sd: f64,
}

/// The forgetting factors `λ = e^{−h/T}` of a step `h` for each window `T` of the
/// settings, kept while the step stays the same, so that a row at a fixed rate costs no
/// `exp`. "The same" is to a relative 1e-9: times such as `k · 0.001` give steps that differ
/// in their last bits (≈ 1e-16 relative), and a λ reused for a step off by `δ` relative
/// is off by `(h/T) δ` relative, far below any figure the detector produces.
#[derive(Debug, Clone, Copy)]
struct Forgetting {
    /// The step they are for (NaN before the first).
    step: f64,
    window: f64,
    nuisance: f64,
    lag: f64,
    scale: f64,
    bias: f64,
}

impl Forgetting {
    const NONE: Forgetting = Forgetting { step: f64::NAN, window: 0.0, nuisance: 0.0, lag: 0.0, scale: 0.0, bias: 0.0 };

    /// The factors for the step `h` under the settings `c` (recomputed when `h` differs).
    fn for_step(&mut self, h: f64, c: &DetectorConfig) -> Forgetting {
        if !((h - self.step).abs() <= SAME_STEP * self.step) {
            *self = Forgetting {
                step: h,
                window: (-h / c.window).exp(),
                nuisance: (-h / c.nuisance_window).exp(),
                lag: (-h / c.lag_window).exp(),
                scale: (-h / c.scale_window).exp(),
                bias: (-h / c.bias_window).exp(),
            };
        }
        *self
    }
}

/// The sequential detector (module docs).
#[derive(Debug, Clone)]
pub struct SequentialDetector {
    config: DetectorConfig,
    forgetting: Forgetting,
    /// The forgetting factors of the lagged samples' own steps (module docs).
    lagged: Forgetting,
    inertia: Matrix3<f64>,
    inertia_inverse: Matrix3<f64>,
    /// `M⁻¹ a_j` (torque part of column `j`, through the inverse inertia).
    directions: Vec<Vector3<f64>>,
    factors: Vec<f64>,
    /// For the first rotor `i` of a parallel pair (module docs, "Parallel pairs"), its
    /// partner `j > i`; `None` otherwise.
    partner: Vec<Option<usize>>,
    /// True for the second rotor of a parallel pair: it has no hypothesis of its own.
    follower: Vec<bool>,
    /// The minimum loss of interest of each hypothesis: `β_min`, or `β_min / (1 + t²)`
    /// for a pair's (module docs).
    minimum: Vec<f64>,
    /// The exponentially weighted mean effect of each rotor (window
    /// [`DetectorConfig::window`]), rad²/s², and the weights' sum: the scale of the
    /// minimum loss of interest (module docs, "A minimum loss of interest").
    effect_mean: Vec<f64>,
    effect_weight: f64,
    /// `W̄`: the mean of `effect_mean` over the rotors.
    effect_typical: f64,
    shared: Shared,
    sums: Vec<Sums>,
    g: Vec<Vector3<f64>>,
    z: Vec<f64>,
    /// `z̃_i`, the composite statistic of `β ≥ β_min` (module docs).
    composite: Vec<f64>,
    beta: Vec<f64>,
    explained: Vec<f64>,
    previous: Option<(f64, Vector3<f64>)>,
    previous_effect: Vec<f64>,
    refinement: Option<Refinement>,
    nuisance: Nuisance,
    /// Lagged samples `[t, h, raw residual, h u, Δu]` (module docs).
    nuisance_queue: Queue<11>,
    /// The slowly varying disturbance `b̂`: the weighted mean of the residual angular
    /// acceleration, rad/s² per axis (module docs).
    bias: WeightedMean,
    disturbance: Vector3<f64>,
    bias_queue: Queue<11>,
    /// The mean absolute residual per step, rad/s per axis, behind `σ̂`.
    spread: WeightedMean,
    /// The weighted time behind `spread`, `Σ w h` (s): it levels off at
    /// [`DetectorConfig::scale_window`] whatever the step.
    spread_time: f64,
    /// The motor-lag error `Δτ̂` (module docs).
    lag: Lag,
    /// Declarations withdrawn (module docs, "The decision in the real sky").
    withdrawn: Vec<Declaration>,
    /// The thrust confirmation (module docs, "Thrust confirmation"), when enabled.
    thrust: Option<ThrustCheck>,
    armed: bool,
    /// Since when the isolation fit runs (after a detection).
    isolating: Option<f64>,
    iso_shared: Shared,
    iso_sums: Vec<Sums>,
    declarations: Vec<Declaration>,
    /// Start of the current run of positive `z` of the leading rotor (the onset estimate).
    lead: Option<(usize, f64)>,
    max_z: f64,
    /// Steps longer than [`MAX_DECISION_STEP`] seen (gaps).
    gaps: u64,
    /// The first step seen (NaN before): the unit of the disturbance's sample weights.
    first_step: f64,
}

impl SequentialDetector {
    /// A detector for the vehicle the controller believes: its allocation `a` (4 × n,
    /// rows τx, τy, τz, T) and inertia `M`.
    pub fn new(a: &AllocationMatrix, inertia: &Matrix3<f64>, config: DetectorConfig) -> Result<Self, DetectorError> {
        config.validate()?;
        let inertia_inverse = inertia.cholesky().ok_or(DetectorError::BadInertia)?.inverse();
        let n = a.rotor_count();
        let directions = (0..n)
            .map(|j| {
                let c = a.column(j);
                inertia_inverse * Vector3::new(c[0], c[1], c[2])
            })
            .collect();
        let (partner, follower, minimum) = parallel_pairs(a, config.minimum_loss);
        Ok(SequentialDetector {
            config,
            forgetting: Forgetting::NONE,
            lagged: Forgetting::NONE,
            inertia: *inertia,
            inertia_inverse,
            directions,
            factors: vec![1.0; n],
            partner,
            follower,
            minimum,
            effect_mean: vec![0.0; n],
            effect_weight: 0.0,
            effect_typical: 0.0,
            shared: Shared::default(),
            sums: vec![Sums::default(); n],
            g: vec![Vector3::zeros(); n],
            z: vec![0.0; n],
            composite: vec![0.0; n],
            beta: vec![0.0; n],
            explained: vec![0.0; n],
            previous: None,
            previous_effect: vec![0.0; n],
            refinement: None,
            nuisance: Nuisance::new(config.gyro_noise, config.nuisance_prior_sd, 0.5 * config.nuisance_window),
            nuisance_queue: Queue::new(lag_capacity(NUISANCE_LAG)),
            bias: WeightedMean::default(),
            disturbance: Vector3::zeros(),
            bias_queue: Queue::new(lag_capacity(BIAS_LAG)),
            spread: WeightedMean::default(),
            spread_time: 0.0,
            lag: Lag::default(),
            withdrawn: Vec::with_capacity(2 * n),
            thrust: None,
            armed: true,
            isolating: None,
            iso_shared: Shared::default(),
            iso_sums: vec![Sums::default(); n],
            declarations: Vec::with_capacity(2 * n),
            lead: None,
            max_z: 0.0,
            gaps: 0,
            first_step: f64::NAN,
        })
    }

    /// Feed one gyro sample `ω` (rad/s, body) at time `t` with the rotor effect `W`
    /// (rad²/s²) lined up with it (same instant as the rate the gyro reports). Refused,
    /// with the state unchanged: a wrong effect length, a sample [`check_sample`] refuses
    /// (time, rate, effect) and a step [`check_step`] refuses.
    pub fn update(&mut self, t: f64, omega: &Vector3<f64>, effect: &[f64]) -> Result<DetectorEvent, DetectorError> {
        let n = self.factors.len();
        if effect.len() != n {
            return Err(DetectorError::EffectLength { expected: n, got: effect.len() });
        }
        check_sample(t, omega, effect)?;
        let Some((t0, omega0)) = self.previous else {
            self.previous = Some((t, *omega));
            self.previous_effect.copy_from_slice(effect);
            return Ok(DetectorEvent::None);
        };
        check_step(t0, t)?;
        let h = t - t0;
        if self.first_step.is_nan() {
            self.first_step = h;
        }
        if h > MAX_DECISION_STEP {
            // A gap (module docs, "Rates and uneven steps"): no residual across it.
            self.gaps += 1;
            self.break_continuity();
            self.previous = Some((t, *omega));
            self.previous_effect.copy_from_slice(effect);
            return Ok(DetectorEvent::None);
        }
        let lambdas = self.forgetting.for_step(h, &self.config);
        self.effect_weight = self.effect_weight * lambdas.window + 1.0;
        let new_weight = 1.0 / self.effect_weight;
        for (m, w) in self.effect_mean.iter_mut().zip(effect) {
            *m += (w - *m) * new_weight;
        }
        self.effect_typical = self.effect_mean.iter().sum::<f64>() / n as f64;
        // The residual dy and the regressors g_j of the module docs.
        let mid = (omega + omega0) * 0.5;
        let drift = -(self.inertia_inverse * mid.cross(&(self.inertia * mid)));
        // The commanded angular acceleration u = M⁻¹ Σ f_j a_j W̃_j, and the gain κ̂
        // (nuisance, module docs) applied to it and to every fault direction.
        let mut u = Vector3::zeros();
        let effects = || effect.iter().zip(&self.previous_effect).map(|(e, p)| 0.5 * (e + p));
        for ((d, f), w) in self.directions.iter().zip(&self.factors).zip(effects()) {
            u += d * (f * w);
        }
        let raw = omega - omega0 - (drift + u) * h;
        // The step's change of the commanded angular acceleration, at the factors held
        // now (the regressor of the motor-lag error Δτ).
        let mut du_lag = Vector3::zeros();
        for ((d, f), (e, p)) in self.directions.iter().zip(&self.factors).zip(effect.iter().zip(&self.previous_effect))
        {
            du_lag += d * (f * (e - p));
        }
        let gain = self.nuisance.gain();
        for ((g, d), w) in self.g.iter_mut().zip(&self.directions).zip(effects()) {
            *g = d.component_mul(&gain) * (-h * w);
        }
        // A parallel pair's one hypothesis: both believed factors lose the same `δ`.
        for i in 0..n {
            if let Some(j) = self.partner[i] {
                let gj = self.g[j];
                self.g[i] += gj;
            }
        }
        let one = Vector3::repeat(1.0);
        let dy = raw - (gain - one).component_mul(&u) * h - self.disturbance * h - du_lag * self.lag.lag;
        if self.isolating.is_none() && self.refinement.is_none() {
            // The nuisances learn from samples `NUISANCE_LAG` old, so that the
            // start of a fault (dropped from the queue at its detection) never enters
            // them, and not while a change is being isolated or refined. The gain learns
            // on the healthy vehicle only: it is frozen at the first declaration (after
            // a severe loss the vehicle flies where the model is least exact, and the
            // mismatch it estimates has not changed); the disturbance and the scale
            // go on learning.
            let du = u * h;
            let sample = [t, h, raw.x, raw.y, raw.z, du.x, du.y, du.z, du_lag.x, du_lag.y, du_lag.z];
            // Every sample at least NUISANCE_LAG old (to half the step: one per step at
            // a fixed rate, the 100th before at 1 kHz), each with its own step.
            let mut overflow = self.nuisance_queue.push(sample);
            while let Some(old) = self.nuisance_queue.next_lagged(&mut overflow, t, NUISANCE_LAG - 0.5 * h) {
                self.learn_nuisances(&old, h, &gain);
            }
            let mut overflow = self.bias_queue.push(sample);
            while let Some(old) = self.bias_queue.next_lagged(&mut overflow, t, BIAS_LAG - 0.5 * h) {
                let lambdas = self.lagged.for_step(old[1], &self.config);
                let (r, d) = (Vector3::new(old[2], old[3], old[4]), Vector3::new(old[5], old[6], old[7]));
                let d_lag = Vector3::new(old[8], old[9], old[10]);
                let e = r - (gain - one).component_mul(&d) - d_lag * self.lag.lag;
                // Weighted by its step (relative to the first step; exactly 1 at a fixed
                // rate): b̂ = Σ w e / Σ w h, whose noise telescopes at uneven steps too.
                let step = same_step(old[1], h);
                let weight = if (step - self.first_step).abs() <= SAME_STEP * self.first_step {
                    1.0
                } else {
                    step / self.first_step
                };
                self.bias.add_weighted(&(e / step), weight, lambdas.bias);
                self.disturbance = self.bias.mean();
            }
        }
        let learning = self.isolating.is_none() && self.refinement.is_none();
        let refining = self.refinement.map(|r| (r.rotor, r.before));
        if let Some(c) = self.thrust.as_mut() {
            if let Some(f_z) = c.pending.take() {
                // The thrust residual e_T and each hypothesis's thrust direction (module docs),
                // while refining at the factors held before the declaration.
                let predicted: f64 = c.row.iter().zip(&self.factors).zip(effect).map(|((a, f), w)| a * f * w).sum();
                let mut e = -c.mass * f_z - predicted;
                if let Some((i, before)) = refining {
                    let mut d = c.row[i] * effect[i];
                    if let Some(j) = self.partner[i] {
                        d += c.row[j] * effect[j];
                    }
                    e -= (before - self.factors[i]) * d;
                }
                if learning {
                    let mut overflow = c.queue.push([t, h, e]);
                    while let Some([_, old_h, old]) = c.queue.next_lagged(&mut overflow, t, BIAS_LAG - 0.5 * h) {
                        let lambda = self.lagged.for_step(old_h, &self.config).bias;
                        let deviation = (old - c.level.mean().x).abs();
                        if c.level.weight > 0.0 {
                            c.spread.add(&Vector3::new(deviation, 0.0, 0.0), lambda);
                        }
                        c.level.add(&Vector3::new(old, 0.0, 0.0), lambda);
                    }
                } else {
                    c.count += 1.0;
                    c.span += h;
                    c.sum += e;
                    for i in 0..n {
                        let mut d = c.row[i] * effect[i];
                        if let Some(j) = self.partner[i] {
                            d += c.row[j] * effect[j];
                        }
                        c.direction[i] += d;
                    }
                }
            }
        }
        self.previous = Some((t, *omega));
        self.previous_effect.copy_from_slice(effect);

        if let Some(mut r) = self.refinement {
            return Ok(self.refine(t, &mut r, &dy));
        }
        if let Some(start) = self.isolating {
            return Ok(self.isolate(t, start, &dy));
        }
        // Exponentially weighted sums, shifted to the newest sample (module docs).
        let lambda = lambdas.window;
        accumulate(&mut self.shared, &mut self.sums, &self.g, &dy, lambda);
        let sigma = self.noise_scale();
        let mut best: Option<usize> = None;
        for j in 0..n {
            let (num, d, v) = fit(&self.shared, &self.sums[j]);
            let beta_min = self.minimum_now(j);
            let live = !self.follower[j] && self.factors[j] > DEAD_FACTOR && d > 0.0 && v > 0.0;
            self.z[j] = if live { num / (sigma * v.sqrt()) } else { 0.0 };
            // The composite test of `β ≥ β_min` (module docs).
            self.composite[j] = if live { (num - beta_min * d) / (sigma * v.sqrt()) } else { 0.0 };
            if self.composite[j] > 0.0 && best.map_or(true, |b| self.composite[j] > self.composite[b]) {
                best = Some(j);
            }
        }
        let Some(best) = best else {
            self.lead = None;
            return Ok(DetectorEvent::None);
        };
        match self.lead {
            Some((r, _)) if r == best => {}
            _ => self.lead = Some((best, t)),
        }
        if self.armed {
            self.max_z = self.max_z.max(self.composite[best]);
        }
        if self.armed && self.scale_ready() && self.composite[best] >= self.config.threshold {
            // Detected: isolate on the samples from now on (module docs).
            self.isolating = Some(t);
            self.nuisance_queue.clear();
            self.bias_queue.clear();
            if let Some(c) = self.thrust.as_mut() {
                c.queue.clear();
                c.count = 0.0;
                c.span = 0.0;
                c.sum = 0.0;
                c.direction.iter_mut().for_each(|d| *d = 0.0);
            }
            self.iso_shared = Shared::default();
            self.iso_sums.iter_mut().for_each(|s| *s = Sums::default());
        }
        Ok(DetectorEvent::None)
    }

    /// Learn the nuisance gain, the motor-lag error and the noise scale from one lagged
    /// sample `old` (`[t, h, raw residual, h u, Δu]`), the current step `h`, the gain `κ̂`
    /// in use (module docs).
    fn learn_nuisances(&mut self, old: &[f64; 11], h: f64, gain: &Vector3<f64>) {
        let one = Vector3::repeat(1.0);
        let lambdas = self.lagged.for_step(old[1], &self.config);
        let step = same_step(old[1], h);
        let (r, d) = (Vector3::new(old[2], old[3], old[4]), Vector3::new(old[5], old[6], old[7]));
        let d_lag = Vector3::new(old[8], old[9], old[10]);
        if self.declarations.is_empty() && self.config.learn_gain {
            // The gain learns from the residual after the disturbance: a steady
            // torque the controller answers with a steady command would otherwise
            // read as a gain error of −100 % on its axis (a rotor 1 % weak from
            // take-off drove κ̂ to 0, and every rotor was then declared).
            let after_disturbance = r - self.disturbance * step;
            self.nuisance.add(&after_disturbance, &d, lambdas.nuisance, step);
        }
        let after_gain = r - (gain - one).component_mul(&d);
        if self.declarations.is_empty() && self.config.learn_motor_lag {
            // Like the gain, the motor lag is learnt on the healthy vehicle only.
            let sigma = self.noise_scale();
            self.lag.add(&after_gain, &d_lag, lambdas.lag, sigma);
        }
        let deviation = after_gain - d_lag * self.lag.lag - self.disturbance * step;
        self.spread.add(&deviation.abs(), lambdas.scale);
        self.spread_time = self.spread_time * lambdas.scale + step;
    }

    /// One step of the isolation fit: unweighted least squares of every hypothesis over
    /// the samples since the detection; declare the best when it beats every other
    /// physical (loss) hypothesis by `isolation_margin` and is itself significant.
    fn isolate(&mut self, t: f64, start: f64, dy: &Vector3<f64>) -> DetectorEvent {
        let n = self.factors.len();
        accumulate(&mut self.iso_shared, &mut self.iso_sums, &self.g, dy, 1.0);
        let sigma = self.noise_scale();
        let sigma2 = sigma * sigma;
        let mut best: Option<usize> = None;
        for j in 0..n {
            let (num, d, _) = fit(&self.iso_shared, &self.iso_sums[j]);
            let live = !self.follower[j] && self.factors[j] > DEAD_FACTOR && d > 0.0 && num > 0.0;
            self.beta[j] = if live { num / d } else { 0.0 };
            self.explained[j] = if live { num * num / (d * sigma2) } else { 0.0 };
            if live && best.map_or(true, |b| self.explained[j] > self.explained[b]) {
                best = Some(j);
            }
        }
        let significant = self.config.threshold * self.config.threshold;
        if let Some(b) = best {
            let runner_up =
                (0..n).filter(|&j| j != b && self.beta[j] > 0.0).map(|j| self.explained[j]).fold(0.0_f64, f64::max);
            // Significant against `β ≤ β_min` (the composite hypothesis), and better than
            // every other loss hypothesis by the margin.
            let (num, d, _) = fit(&self.iso_shared, &self.iso_sums[b]);
            let excess = num - self.minimum_now(b) * d;
            let composite = excess > 0.0 && excess * excess / (d * sigma2) >= significant;
            if composite && self.explained[b] - runner_up >= self.config.isolation_margin && self.thrust_agrees(b) {
                self.isolating = None;
                return DetectorEvent::Declared(self.declare(t, b));
            }
        }
        if t - start >= self.config.isolation_time {
            // No rotor explains it: back to detection, from scratch.
            self.isolating = None;
            self.restart_detection();
        }
        DetectorEvent::None
    }

    /// The minimum loss of interest of hypothesis `i` now, as a fraction of its rotor's
    /// effect (module docs, "A minimum loss of interest"): `β_min,i · max(1, W̄ / Ŵ_i)`,
    /// `Ŵ_i` the rotor's mean effect over the window and `W̄` the mean of all rotors'
    /// (a loss of interest removes at least `β_min` of a typical rotor's effect now).
    /// Infinite for a rotor commanded to nothing (it has nothing to lose).
    fn minimum_now(&self, i: usize) -> f64 {
        let typical = self.effect_typical;
        let own = self.effect_mean[i];
        if own >= typical || self.minimum[i] == 0.0 {
            self.minimum[i]
        } else if own > 0.0 {
            self.minimum[i] * (typical / own)
        } else {
            f64::INFINITY
        }
    }

    /// The accelerometer agrees with a loss of hypothesis `i` (module docs, "Thrust
    /// confirmation"), or the confirmation is off (no mass, or no specific force given).
    fn thrust_agrees(&self, i: usize) -> bool {
        let Some(c) = self.thrust.as_ref() else { return true };
        if c.count == 0.0 {
            // No specific force during this isolation: nothing to confirm with.
            return true;
        }
        match c.estimate(i) {
            Some((beta, sd)) => beta >= 0.5 * self.beta[i] && beta >= THRUST_SIGNIFICANCE * sd,
            None => false,
        }
    }

    /// Set hypothesis `i`'s believed factor: rotor `i`'s, and its parallel partner's
    /// (module docs, "Parallel pairs": the two stay equal).
    fn set_factor(&mut self, i: usize, factor: f64) {
        self.factors[i] = factor;
        if let Some(j) = self.partner[i] {
            self.factors[j] = factor;
        }
    }

    /// The parallel partner of `rotor` (module docs, "Parallel pairs"), either way round:
    /// the rotor whose column is a positive multiple of its own, if any.
    pub fn parallel_partner(&self, rotor: usize) -> Option<usize> {
        self.partner.get(rotor).copied().flatten().or_else(|| self.partner.iter().position(|p| *p == Some(rotor)))
    }

    fn restart_detection(&mut self) {
        self.shared = Shared::default();
        self.sums.iter_mut().for_each(|s| *s = Sums::default());
        self.lead = None;
    }

    fn declare(&mut self, t: f64, rotor: usize) -> Declaration {
        let before = self.factors[rotor];
        let factor = (before - self.beta[rotor]).clamp(0.0, before);
        self.set_factor(rotor, factor);
        let onset = self.lead.map_or(t, |(_, s)| s);
        let partner = self.partner[rotor];
        let d = Declaration { rotor, time: t, onset, alpha: factor / before, factor, partner };
        self.declarations.push(d);
        // The refinement goes on with the isolation fit of this rotor (same residual:
        // the factors held before the declaration).
        let sd = self.noise_scale() / fit(&self.iso_shared, &self.iso_sums[rotor]).1.sqrt();
        self.refinement =
            Some(Refinement { rotor, start: t, before, shared: self.iso_shared, sums: self.iso_sums[rotor], sd });
        d
    }

    fn refine(&mut self, t: f64, r: &mut Refinement, dy: &Vector3<f64>) -> DetectorEvent {
        let i = r.rotor;
        // The residual of the factors held before the declaration (module docs).
        let dy_before = dy - self.g[i] * (self.factors[i] - r.before);
        accumulate(&mut r.shared, std::slice::from_mut(&mut r.sums), std::slice::from_ref(&self.g[i]), &dy_before, 1.0);
        let (num, d, _) = fit(&r.shared, &r.sums);
        let sigma = self.noise_scale();
        let mut event = DetectorEvent::None;
        if d > 0.0 {
            let mut loss = num / d;
            if let Some((beta, sd)) = self.thrust.as_ref().and_then(|c| c.estimate(i)) {
                // The accelerometer's loss bounds the gyro's to within the larger of its
                // own THRUST_SIGNIFICANCE standard deviations and β_min (module docs).
                let tolerance = (THRUST_SIGNIFICANCE * sd).max(self.config.minimum_loss);
                loss = loss.clamp(beta - tolerance, beta + tolerance);
            }
            let factor = (r.before - loss).clamp(0.0, r.before);
            r.sd = sigma / d.sqrt();
            if factor != self.factors[i] {
                self.set_factor(i, factor);
                event = DetectorEvent::Refined { rotor: i, factor };
            }
        }
        if t - r.start >= self.config.refine_time {
            self.refinement = None;
            self.restart_detection();
            if r.before - self.factors[i] < self.minimum[i] {
                // The refined loss is below the minimum of interest: the later evidence
                // contradicts the declaration, which is withdrawn (module docs).
                self.set_factor(i, r.before);
                if let Some(mut last) = self.declarations.pop() {
                    last.factor = r.before;
                    last.alpha = 1.0;
                    self.withdrawn.push(last);
                }
                return DetectorEvent::Withdrawn { rotor: i, factor: r.before };
            }
            if let Some(last) = self.declarations.last_mut() {
                last.factor = self.factors[i];
                last.alpha = self.factors[i] / r.before;
            }
            return DetectorEvent::Settled { rotor: i, factor: self.factors[i], sd: r.sd };
        }
        self.refinement = Some(*r);
        event
    }

    /// Enable the thrust confirmation (module docs, "Thrust confirmation") for a vehicle
    /// whose model has mass `mass` (kg, `> 0`; otherwise left off) and allocation `a`
    /// (the one given to [`SequentialDetector::new`]): declarations then need the
    /// accelerometer's agreement on every update that has a specific force
    /// ([`SequentialDetector::observe_specific_force`]).
    pub fn with_thrust_confirmation(mut self, a: &AllocationMatrix, mass: f64) -> Self {
        let n = self.factors.len();
        if mass.is_finite() && mass > 0.0 && a.rotor_count() == n {
            self.thrust = Some(ThrustCheck {
                mass,
                row: (0..n).map(|j| a.column(j)[3]).collect(),
                pending: None,
                level: WeightedMean::default(),
                spread: WeightedMean::default(),
                queue: Queue::new(lag_capacity(BIAS_LAG)),
                count: 0.0,
                span: 0.0,
                sum: 0.0,
                direction: vec![0.0; n],
            });
        }
        self
    }

    /// The accelerometer's body-z specific force `f_z` (m/s², about −9.81 at hover) for the
    /// next [`SequentialDetector::update`], read at the instant the gyro sample reports
    /// (module docs, "Thrust confirmation"). Ignored unless the confirmation is enabled; a
    /// non-finite value is ignored.
    pub fn observe_specific_force(&mut self, f_z: f64) {
        if let Some(c) = self.thrust.as_mut() {
            c.pending = f_z.is_finite().then_some(f_z);
        }
    }

    /// The thrust residual's level `ē_T` and scale `σ̂_T` (N), when the confirmation runs.
    pub fn thrust_residual(&self) -> Option<(f64, f64)> {
        self.thrust.as_ref().map(|c| (c.level.mean().x, c.spread.mean().x * MEAN_ABS_TO_SD))
    }

    /// Arm or disarm the decision: a disarmed detector learns (residual, nuisance gain)
    /// but declares nothing (the loop disarms it before the FTC start time). Armed by
    /// default.
    pub fn arm(&mut self, armed: bool) {
        self.armed = armed;
    }

    /// The per-axis gain `κ̂` of the commanded angular acceleration (1: the model's
    /// torques are right; module docs).
    pub fn nuisance_gain(&self) -> Vector3<f64> {
        self.nuisance.gain()
    }

    /// The factors believed now (1 healthy), relative to the healthy airframe.
    pub fn factors(&self) -> &[f64] {
        &self.factors
    }

    /// The faults declared so far, in order; a declaration's `factor` and `alpha` are
    /// updated when its refinement settles.
    pub fn declarations(&self) -> &[Declaration] {
        &self.declarations
    }

    /// The declarations withdrawn so far (their refined loss fell below the minimum of
    /// interest), in order; each with the factor restored (`alpha` 1).
    pub fn withdrawn(&self) -> &[Declaration] {
        &self.withdrawn
    }

    /// The motor-lag error `Δτ̂`, s (module docs): how much earlier the motors respond
    /// than the model.
    pub fn motor_lag_error(&self) -> f64 {
        self.lag.lag
    }

    /// `z_i` of the last update, the plain statistic of `β > 0` (0 while refining, or for a
    /// dead rotor); the decision uses the composite `z̃_i` ([`Self::composite_statistics`]).
    pub fn statistics(&self) -> &[f64] {
        &self.z
    }

    /// `z̃_i = z_i − β_min D_i/(σ̂ √V_i)` of the last update: the composite statistic of
    /// `β ≥ β_min` that the detection compares with the threshold (module docs).
    pub fn composite_statistics(&self) -> &[f64] {
        &self.composite
    }

    /// `E_i` of the last update: the weighted residual each hypothesis removes, in `σ²`.
    pub fn explained(&self) -> &[f64] {
        &self.explained
    }

    /// `β̂_i` of the last update: each hypothesis's further loss (absolute factor).
    pub fn loss_estimates(&self) -> &[f64] {
        &self.beta
    }

    /// The largest composite `z̃` of a leading hypothesis seen so far (the margin to the threshold on
    /// a fault-free flight).
    pub fn max_statistic(&self) -> f64 {
        self.max_z
    }

    /// How many steps were longer than [`MAX_DECISION_STEP`]: gaps no residual was formed
    /// across (module docs, "Rates and uneven steps").
    pub fn gaps(&self) -> u64 {
        self.gaps
    }

    /// True while a declared rotor's factor is being refined.
    pub fn refining(&self) -> bool {
        self.refinement.is_some()
    }

    /// The noise scale `σ̂` the statistics use now, rad/s per sample (module docs): the
    /// told [`DetectorConfig::gyro_noise`] until the online estimate is warm, then the
    /// largest axis's `E|e| · √π/2`, never below [`SCALE_FLOOR_FRACTION`] of the told
    /// value.
    pub fn noise_scale(&self) -> f64 {
        let told = self.config.gyro_noise;
        if !self.scale_ready() {
            return told;
        }
        let estimate = self.spread.mean().max() * MEAN_ABS_TO_SIGMA;
        estimate.max(SCALE_FLOOR_FRACTION * told)
    }

    /// True once the online scale has half a window of time behind it (its weighted time
    /// `Σ w h` levels off at the window, at every step); nothing is declared before.
    fn scale_ready(&self) -> bool {
        reached(self.spread_time, 0.5 * self.config.scale_window)
    }

    /// True once the online noise scale `σ̂` is warm (about `ln 2 ·`
    /// [`DetectorConfig::scale_window`] of learning, after [`NUISANCE_LAG`]): nothing is
    /// declared before.
    pub fn ready(&self) -> bool {
        self.scale_ready()
    }

    /// Drop a sample that must not be used (a clipped sensor): nothing is learnt or
    /// tested from it, and the next [`Self::update`] starts a new step from its own sample
    /// (its residual is not formed across the dropped ones; a step longer than
    /// [`MAX_DECISION_STEP`] is treated the same way by `update` itself). A refinement in
    /// progress goes on with the later samples; a detection or an isolation in progress restarts from the next
    /// samples (`proofs/detector_false_alarm_bound.md`, part 7: a window across the
    /// dropped samples would carry their noise as a level shift).
    pub fn skip(&mut self) {
        self.previous = None;
        self.break_continuity();
    }

    /// The detection window and any isolation restart at the next sample (a gap or a
    /// dropped sample, [`Self::skip`]); a refinement goes on.
    fn break_continuity(&mut self) {
        self.isolating = None;
        self.restart_detection();
    }

    /// The slowly varying disturbance `b̂` removed from the residual, rad/s² per axis
    /// (module docs).
    pub fn disturbance(&self) -> Vector3<f64> {
        self.disturbance
    }

    /// The settings in use.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// The smallest loss `1 − α` of `rotor` that the statistic reaches the threshold for,
    /// in the steady state of a constant effect `effect` (rad²/s²) at step `step`, noise
    /// as configured (the told `σ`): `β_min + h σ √V / (|g| D)` for a unit ramp (module
    /// docs), `β_min` the minimum loss of interest. Losses below it are not declared, by
    /// design.
    pub fn minimum_detectable_loss(&self, rotor: usize, effect: f64, step: f64) -> Option<f64> {
        let g = self.directions.get(rotor)?.norm() * effect * step;
        if self.parallel_partner(rotor).is_some() {
            // A parallel pair is tested as one (module docs): no single-rotor figure.
            return None;
        }
        if g.is_nan() || g <= 0.0 {
            return None;
        }
        let lambda = (-step / self.config.window).exp();
        // Steady-state weighted moments of the ramp j = 0, 1, 2, … (j samples ago).
        let (mut s0, mut s1, mut s2, mut t0, mut t1, mut t2) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut w, mut w2) = (1.0, 1.0);
        let mut j = 0.0;
        while w > 1e-16 {
            s0 += w;
            s1 += w * j;
            s2 += w * j * j;
            t0 += w2;
            t1 += w2 * j;
            t2 += w2 * j * j;
            w *= lambda;
            w2 *= lambda * lambda;
            j += 1.0;
        }
        let mean = s1 / s0;
        let d = s2 - mean * s1;
        let v = t2 - 2.0 * mean * t1 + mean * mean * t0;
        Some(self.config.minimum_loss + self.config.threshold * self.config.gyro_noise * v.sqrt() / (g * d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forgetting_factors_follow_the_step_and_are_reused_only_for_the_same_step() {
        let c = DetectorConfig::default();
        let mut f = Forgetting::NONE;
        let fresh = |h: f64| (-h / c.window).exp();
        assert_eq!(f.for_step(1e-3, &c).window, fresh(1e-3));
        // Times such as k · 0.001 give steps that differ from 0.001 in their last bits;
        // within 1e-9 they are the same step.
        let h: f64 = 1e-3 * (1.0 + 1e-13);
        assert_ne!(h.to_bits(), 1e-3f64.to_bits());
        let reused = f.for_step(h, &c);
        assert_eq!(reused.step, 1e-3);
        // |Δλ| = λ (h/T) |Δh/h| at most: here 1e-13 of h/T.
        assert!((reused.window - fresh(h)).abs() <= 1e-13 * h / c.window);
        // A different step (a log at 2 ms, a dropped row) recomputes every factor.
        let two = f.for_step(2e-3, &c);
        assert_eq!(two.step, 2e-3);
        assert_eq!(
            [two.window, two.nuisance, two.lag, two.scale, two.bias],
            [c.window, c.nuisance_window, c.lag_window, c.scale_window, c.bias_window].map(|w| (-2e-3 / w).exp())
        );
    }

    /// The recursive, shifted sums give the `(N, D, V)` of the literal weighted sums
    /// over the whole history (`proofs/detector_false_alarm_bound.md`, step 1).
    #[test]
    fn recursive_sums_equal_the_literal_weighted_sums() {
        let mut seed = 12345u64;
        let mut rand = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for lambda in [1.0, 0.97, 0.5] {
            let (mut shared, mut sums) = (Shared::default(), vec![Sums::default(); 2]);
            let (mut c, mut y) = (vec![Vector3::zeros(); 2], Vector3::zeros());
            let mut history: Vec<([Vector3<f64>; 2], Vector3<f64>)> = Vec::new();
            for _ in 0..300 {
                let g = [Vector3::new(rand(), rand(), rand()) * 0.02, Vector3::new(rand(), rand(), rand())];
                let dy = Vector3::new(rand(), rand(), rand()) * 0.01;
                accumulate(&mut shared, &mut sums, &g, &dy, lambda);
                c[0] += g[0];
                c[1] += g[1];
                y += dy;
                history.push(([c[0], c[1]], y));
            }
            let k = history.len();
            for i in 0..2 {
                let w = |m: usize| lambda.powi((k - 1 - m) as i32);
                let s0: f64 = (0..k).map(w).sum();
                let mean_c: Vector3<f64> = (0..k).map(|m| history[m].0[i] * w(m)).sum::<Vector3<f64>>() / s0;
                let mean_y: Vector3<f64> = (0..k).map(|m| history[m].1 * w(m)).sum::<Vector3<f64>>() / s0;
                let n: f64 = (0..k).map(|m| w(m) * (history[m].0[i] - mean_c).dot(&(history[m].1 - mean_y))).sum();
                let d: f64 = (0..k).map(|m| w(m) * (history[m].0[i] - mean_c).norm_squared()).sum();
                let v: f64 = (0..k).map(|m| w(m) * w(m) * (history[m].0[i] - mean_c).norm_squared()).sum();
                let (rn, rd, rv) = fit(&shared, &sums[i]);
                assert!((rn - n).abs() <= 1e-9 * n.abs().max(d.sqrt()), "lambda {lambda}: N {rn} vs {n}");
                assert!((rd - d).abs() <= 1e-9 * d, "lambda {lambda}: D {rd} vs {d}");
                assert!((rv - v).abs() <= 1e-9 * v, "lambda {lambda}: V {rv} vs {v}");
            }
        }
    }

    /// Part 7 of `proofs/detector_false_alarm_bound.md`: with a forgetting factor per step
    /// (`λ_k = e^{−h_k/T}`, uneven steps), the recursive sums are the literal sums with
    /// the weights `w_m = Π_{l>m} λ_l = e^{−(t_k − t_m)/T}`.
    #[test]
    fn recursive_sums_with_a_factor_per_step_equal_the_literal_weighted_sums() {
        let mut seed = 777u64;
        let mut rand = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let (mut shared, mut sums) = (Shared::default(), vec![Sums::default(); 1]);
        let (mut c, mut y, mut t) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        let mut history: Vec<(f64, Vector3<f64>, Vector3<f64>)> = Vec::new();
        let window = 0.03;
        for _ in 0..400 {
            // Steps of 1–10 ms.
            let h = 0.0055 + 0.009 * rand();
            t += h;
            let g = [Vector3::new(rand(), rand(), rand()) * 0.02];
            let dy = Vector3::new(rand(), rand(), rand()) * 0.01;
            accumulate(&mut shared, &mut sums, &g, &dy, (-h / window).exp());
            c += g[0];
            y += dy;
            history.push((t, c, y));
        }
        let w = |m: usize| (-(t - history[m].0) / window).exp();
        let k = history.len();
        let s0: f64 = (0..k).map(w).sum();
        let mean_c: Vector3<f64> = (0..k).map(|m| history[m].1 * w(m)).sum::<Vector3<f64>>() / s0;
        let mean_y: Vector3<f64> = (0..k).map(|m| history[m].2 * w(m)).sum::<Vector3<f64>>() / s0;
        let n: f64 = (0..k).map(|m| w(m) * (history[m].1 - mean_c).dot(&(history[m].2 - mean_y))).sum();
        let d: f64 = (0..k).map(|m| w(m) * (history[m].1 - mean_c).norm_squared()).sum();
        let v: f64 = (0..k).map(|m| w(m) * w(m) * (history[m].1 - mean_c).norm_squared()).sum();
        let (rn, rd, rv) = fit(&shared, &sums[0]);
        assert!((rn - n).abs() <= 1e-9 * n.abs().max(d.sqrt()), "N {rn} vs {n}");
        assert!((rd - d).abs() <= 1e-9 * d, "D {rd} vs {d}");
        assert!((rv - v).abs() <= 1e-9 * v, "V {rv} vs {v}");
    }

    /// The warm-up and the lags are times: at 1 ms and at 10 ms steps the noise scale is
    /// ready after the same time (`NUISANCE_LAG` plus `ln 2 ·` the scale window, to a
    /// step), and a gap or a skipped sample restarts the detection.
    #[test]
    fn the_warm_up_is_a_time_at_every_step_and_a_gap_restarts_the_detection() {
        let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
        let j = Matrix3::identity() * 0.2;
        let c = DetectorConfig::default();
        let expected = NUISANCE_LAG + std::f64::consts::LN_2 * c.scale_window;
        for h in [1e-3, 4e-3, 1e-2] {
            let mut d = SequentialDetector::new(&a, &j, c).unwrap();
            let mut k = 0;
            let ready_at = loop {
                let t = k as f64 * h;
                d.update(t, &Vector3::new(1e-3 * (k % 3) as f64, 0.0, 0.0), &[1e5; 6]).unwrap();
                if d.ready() {
                    break t;
                }
                k += 1;
                assert!(k < 100_000, "step {h}: never ready");
            };
            assert!((ready_at - expected).abs() <= 1.5 * h, "step {h}: ready at {ready_at} s, expected {expected} s");
            // A step beyond MAX_DECISION_STEP is a gap: counted, nothing formed across it.
            let t = k as f64 * h + 2.0 * MAX_DECISION_STEP;
            d.update(t, &Vector3::zeros(), &[1e5; 6]).unwrap();
            assert_eq!(d.gaps(), 1, "step {h}");
            assert_eq!(d.shared.s0, 0.0, "step {h}: the detection restarts at a gap");
            d.update(t + h, &Vector3::zeros(), &[1e5; 6]).unwrap();
            assert_eq!(d.shared.s0, 1.0, "step {h}: one step since the gap");
            d.skip();
            d.update(t + 2.0 * h, &Vector3::zeros(), &[1e5; 6]).unwrap();
            assert_eq!(d.shared.s0, 0.0, "step {h}: the sample after a skipped one starts a new step");
        }
    }

    #[test]
    fn bad_settings_and_inputs_are_refused() {
        let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
        let j = Matrix3::identity() * 0.2;
        let bad = DetectorConfig { threshold: -1.0, ..DetectorConfig::default() };
        assert!(matches!(
            SequentialDetector::new(&a, &j, bad),
            Err(DetectorError::InvalidConfig { name: "threshold", .. })
        ));
        assert!(matches!(SequentialDetector::new(&a, &-j, DetectorConfig::default()), Err(DetectorError::BadInertia)));
        let mut d = SequentialDetector::new(&a, &j, DetectorConfig::default()).unwrap();
        let w = Vector3::zeros();
        assert!(matches!(d.update(0.0, &w, &[1.0; 5]), Err(DetectorError::EffectLength { expected: 6, got: 5 })));
        d.update(0.0, &w, &[1.0; 6]).unwrap();
        assert!(matches!(d.update(0.0, &w, &[1.0; 6]), Err(DetectorError::TimeNotIncreasing { .. })));
        assert!(matches!(
            d.update(0.001, &Vector3::new(f64::NAN, 0.0, 0.0), &[1.0; 6]),
            Err(DetectorError::NotFinite { .. })
        ));
    }

    /// The entry validation: negative effects, absurd and NaN times, long steps are refused
    /// with their own error, and a refused sample leaves the detector as it was.
    #[test]
    fn negative_effects_absurd_times_and_long_steps_are_refused() {
        let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
        let j = Matrix3::identity() * 0.2;
        let new = || SequentialDetector::new(&a, &j, DetectorConfig::default()).unwrap();
        let w = Vector3::zeros();
        let mut d = new();
        // A NaN first time: the message says the time is NaN (not that it does not follow NaN).
        let e = d.update(f64::NAN, &w, &[1.0; 6]).unwrap_err();
        assert!(matches!(e, DetectorError::TimeOutOfRange { got } if got.is_nan()));
        assert_eq!(e.to_string(), "detector: time NaN s, expected a finite time in seconds within ±1e10 s");
        for t in [1e300, -1e300, f64::INFINITY, MAX_TIME_S * 1.0000001] {
            assert!(matches!(d.update(t, &w, &[1.0; 6]), Err(DetectorError::TimeOutOfRange { .. })), "{t}");
        }
        // Unix time passes.
        d.update(1.7e9, &w, &[1.0; 6]).unwrap();
        let mut d = new();
        let mut effect = [1.5e5; 6];
        effect[2] = -1.0;
        let e = d.update(0.0, &w, &effect).unwrap_err();
        assert_eq!(e, DetectorError::NegativeEffect { rotor: 2, value: -1.0, time: 0.0 });
        assert!(e.to_string().contains("the effect of rotor 3 is -1 at t = 0 s, expected >= 0"), "{e}");
        effect[2] = 0.0;
        d.update(0.0, &w, &effect).unwrap();
        effect[2] = -1e-9;
        assert!(matches!(d.update(0.001, &w, &effect), Err(DetectorError::NegativeEffect { rotor: 2, .. })));
        effect[2] = 0.0;
        // The refused sample changed nothing: the next one follows t = 0.
        d.update(0.001, &w, &effect).unwrap();
        let late = 0.001 + MAX_STEP_S * 1.001;
        assert_eq!(
            d.update(late, &w, &effect).unwrap_err(),
            DetectorError::StepTooLong { previous: 0.001, step: late - 0.001 }
        );
        d.update(0.001 + MAX_STEP_S * 0.999, &w, &effect).unwrap();
        assert!(matches!(d.update(1e300, &w, &effect), Err(DetectorError::TimeOutOfRange { .. })));
    }
}

#[cfg(test)]
mod mutation_tests;

#[cfg(test)]
mod pair_tests;
