//! The loop of Figure 1 as a [`FaultTolerance`] hook of the simulator:
//!
//! ```text
//! measured (ω, v, R) ──► identifier (§3.1, eqs. 10–11) ──► χ̂ ──┐
//!   (delayed, noisy)      on the controller's model (0.8×)        ├─► FaultMonitor: isolator (Alg. 1)
//! commanded W̄ (after ──► motor model ──► delay line ─────────────┘     + decision rule
//!   saturation)                                                           │ declaration (rotor i, α̂)
//!                                                                         ▼
//!                                  controller ◄── AllocationUpdate: Â = A_model Λ̂ (eq. 34)
//! ```
//!
//! ## Timing alignment
//! The identifier sees the vehicle late: `ω` and `R` are `d_ω = d_R = 0.02 s` old, `v` is
//! `d_v = 0.1 s` old (§4), and the motors follow their commands through a second-order
//! lag (`ω_n = 30 rad/s`, `2ζ = 1.414`: group delay `2ζ/ω_n ≈ 47 ms`). Comparing the
//! identified wrench with the effect commanded *now* compares two different instants. With
//! [`Alignment::Matched`] (the default) the hook lines them up, all with preallocated
//! ring buffers:
//!
//! 1. the identifier's translational channel uses `a(y) = −R e₃/m` with `v`: `R` is
//!    delayed by a further `d_v − d_R` so both are read at `t − d_v` (the rotational
//!    channel does not use `R`);
//! 2. the identified torque (at `t − d_ω`) is delayed by `d_v − d_ω`, so the whole
//!    wrench `χ̂` refers to `t − d` with `d = max(d_ω, d_v)`;
//! 3. the commanded effect goes through a copy of the nominal motor model (the same
//!    exact discretisation as the simulator's [`Motors`], speeds `√W̄`, saturated), and
//!    that modelled effect through a delay line of `d`.
//!
//! The monitor then compares `χ̂(t − d)` with `W(t − d)`. [`Alignment::Raw`] feeds the
//! monitor `χ̂` and `W̄` as they come (the ablation: `proofs/ftc_timing_alignment.md`
//! and the guide's `docs/src/ftc.md` give the measured bias of `α̂` both ways).
//!
//! ## Decisions
//! The identifier runs from the first sample (so that it has converged); the monitor is fed
//! only from the scenario's FTC start time on. Its rule (hold time, thresholds, `α̂`
//! outside `[0, 1]` not acted on, sequential faults relative to `Â`) is
//! [`crate::isolation::monitor`]'s; the thresholds tuned on the closed loop are
//! [`tuned_monitor_config`]. At a declaration the hook hands the controller
//! `Â = A_model Λ̂` (eq. 34, `A_model` the controller's 0.8× allocation, which is
//! consistent with the identifier on the 0.8× model: `proofs/ftc_mismatch_consistency.md`).
//!
//! With [`DetectorKind::Glr`] (the scenarios' default, `LoopSettings::detector`) the
//! decision is instead [`crate::isolation::detector`]'s sequential detector on the gyro:
//! the identifier still runs for the logs (not when nothing reads them:
//! [`FaultTolerantLoop::without_unread_identifier`], a campaign's runs), the modelled
//! effect is delayed like the gyro (`d_ω`) rather than the whole wrench, the detector learns from the first sample and
//! decides from the FTC start time, and the allocation is reinstalled at its declaration,
//! while its refinement moves the factor and when it settles.
//!
//! Per step nothing is allocated; a declaration allocates once (the new model, its
//! isolator and the [`AllocationUpdate`]).

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use crate::airframe::Airframe;
use crate::allocation::acai::hover_wrench;
use crate::allocation::reduced::{attitude_mode, AttitudeMode};
use crate::allocation::AllocationMatrix;
use crate::identification::{IdentificationError, Identifier, RiccatiParams};
use crate::isolation::detector::{DetectorConfig, DetectorError, DetectorEvent, SequentialDetector};
pub use crate::isolation::detector::{DetectorKind, DETECTOR_NAMES};
use crate::isolation::monitor::{Declaration, FaultMonitor, MonitorConfig, MonitorError, SampleClass};
use crate::isolation::Outcome;
use crate::simulation::flight::{Belief, Timing};
use crate::simulation::runner::{AllocationUpdate, FaultTolerance};
use crate::simulation::scenario::Scenario;
use crate::simulation::world::motors::{MotorError, Motors};
use crate::simulation::world::sensors::{delay_steps, Measurement};

/// How the identified wrench and the commanded effect are lined up in time before the
/// monitor compares them (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Alignment {
    /// `χ̂` and `W̄` as they come (no compensation of sensor delays or motor lag).
    Raw,
    /// `R` delayed to match `v`, torque delayed to match thrust, `W̄` through the motor
    /// model and the sensor delay (the default).
    Matched,
}

/// Settings of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LoopSettings {
    /// From when decisions are taken, s (the identifier runs from the start).
    pub start_time: f64,
    /// The decision rule's thresholds.
    pub monitor: MonitorConfig,
    /// The identifier's tuning (default: the paper's `P₀ = I`, `Q₀ = 3·10⁻⁷ I`, `KKᵀ = 10 I`).
    pub riccati: RiccatiParams,
    /// Timing alignment.
    pub alignment: Alignment,
    /// After a declaration the monitor is not fed for this long, s: the new allocation
    /// changes `W̄` at once while the identifier's thrust estimate follows with its own
    /// lag (time constant of a few tenths of a second), so for a while the two do not
    /// describe the same vehicle (`docs/src/ftc.md`: without it, the reallocation transient of case 1
    /// reads as a total loss of the same rotor). Default 1 s.
    pub settle_time: f64,
    /// The identifier's own response times `(torque, thrust)`, s, used by
    /// [`Alignment::Matched`]: the modelled effect is low-passed with the thrust time
    /// constant and the torque estimate passed through the lead-lag
    /// `(1 + τ_τ s)/(1 + τ_T s)`, so that both sides of the comparison have been through
    /// the same (slow) response. Default `(0.24, 0.87)`: the 63 % rise times of the
    /// identifier on the paper's hexarotor (0.8× model) after a step in torque and in thrust
    /// (`tests/ftc_timing.rs` measures them).
    pub identifier_lag: (f64, f64),
    /// After a declaration, the controller's allocation follows the monitor's running
    /// estimates `α̂_k`: it is reinstalled (`Â = A_model diag(α̂)`) when some declared rotor's
    /// estimate has moved more than this from the installed factor, at most once per
    /// `settle_time`. The monitor's own model changes only at declarations (a relative
    /// factor above its `alpha_threshold` is not declared), so without this the controller
    /// would keep an error of up to `1 − alpha_threshold` (case 2: 0.467 installed for a
    /// true 0.4). Default 0.02.
    pub refine_tolerance: f64,
    /// Which decision runs ([`DetectorKind::Paper`] in [`LoopSettings::tuned`]).
    pub detector: DetectorKind,
    /// The settings of [`DetectorKind::Glr`].
    pub sequential: DetectorConfig,
    /// Whether a reconstruction may give up yaw ([`crate::allocation::reduced`]; on in
    /// [`LoopSettings::tuned`]; for a scenario, its `[ftc] reduced_attitude` and only with
    /// `[aero]` on, whose rotor drag damps the spin).
    pub reduced_attitude: bool,
}

impl LoopSettings {
    /// The tuned thresholds ([`tuned_monitor_config`]), matched alignment, the paper's
    /// identifier tuning, decisions from `start_time`.
    pub fn tuned(start_time: f64) -> Self {
        LoopSettings {
            start_time,
            monitor: tuned_monitor_config(),
            riccati: RiccatiParams::default(),
            alignment: Alignment::Matched,
            settle_time: 1.0,
            identifier_lag: (0.24, 0.87),
            refine_tolerance: 0.02,
            detector: DetectorKind::Paper,
            sequential: DetectorConfig::default(),
            reduced_attitude: true,
        }
    }

    /// [`LoopSettings::tuned`] with the decision `detector`.
    pub fn with_detector(start_time: f64, detector: DetectorKind) -> Self {
        LoopSettings { detector, ..LoopSettings::tuned(start_time) }
    }
}

/// The smallest gyro noise the sequential detector is told, rad/s: with the noise turned
/// off, what is left is the residual's own modelling error (integration, interpolation),
/// measured well below this on noise-free flights (`tests/ftc_detector.rs`).
pub const GYRO_NOISE_FLOOR: f64 = 1e-4;

/// The decision thresholds tuned on the closed loop of both paper cases (`docs/src/ftc.md`, "Decision
/// thresholds"): `α̂ < 0.85` with confidence `≥ 0.2` held for `0.3 s`, running
/// estimate time constant `1 s`.
pub fn tuned_monitor_config() -> MonitorConfig {
    MonitorConfig { alpha_threshold: 0.85, min_confidence: 0.2, hold_time: 0.3, ..MonitorConfig::default() }
}

/// Why the loop could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FtcError {
    /// The model airframe has no usable mass or inertia, or the identifier tuning is bad.
    #[error("fault-tolerant loop: identifier: {0}")]
    Identification(#[from] IdentificationError),
    /// The sequential detector refused its configuration or the model.
    #[error("fault-tolerant loop: detector: {0}")]
    Detector(#[from] DetectorError),
    /// The monitor refused its configuration or the model.
    #[error("fault-tolerant loop: monitor: {0}")]
    Monitor(#[from] MonitorError),
    /// The motor model is invalid.
    #[error("fault-tolerant loop: motor model: {0}")]
    Motor(#[from] MotorError),
    /// A loss of interest (at least [`MINIMUM_LOSS`](crate::isolation::detector::MINIMUM_LOSS))
    /// starts before the loop decides: it would never be declared (the decision needs the
    /// healthy vehicle first).
    #[error(
        "fault-tolerant loop: `fault[{fault}].time` is {time} s, expected an onset at or after `ftc.start_time` = \
         {start} s for a loss of 0.1 or more (the fault decision starts then and needs the healthy vehicle first: a \
         loss already there is never declared; a smaller one, a rotor weak from take-off, is flown; --no-ftc flies any \
         without the loop)"
    )]
    FaultBeforeStart {
        /// The fault, 1-based as the scenario file numbers them.
        fault: usize,
        /// Its onset, s.
        time: f64,
        /// The loop's start, s.
        start: f64,
    },
    /// A setting is out of range.
    #[error("fault-tolerant loop: `{name}` is {value}, expected {expected}")]
    Setting {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
}

/// Why a running loop stopped deciding (reported, never a panic).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LoopFailure {
    /// The identifier refused a measurement or lost positive definiteness.
    #[error("t = {time} s: identifier: {source}")]
    Identification {
        /// When.
        time: f64,
        /// Why.
        source: IdentificationError,
    },
    /// The sequential detector failed.
    #[error("t = {time} s: detector: {source}")]
    Detector {
        /// When.
        time: f64,
        /// Why.
        source: DetectorError,
    },
    /// The monitor failed.
    #[error("t = {time} s: monitor: {source}")]
    Monitor {
        /// When.
        time: f64,
        /// Why.
        source: MonitorError,
    },
}

/// A fixed-length delay line over vectors of `width` numbers, preallocated: `push(x)`
/// returns the vector pushed `delay` pushes ago (the first vector pushed fills it).
#[derive(Debug, Clone)]
pub(crate) struct VectorDelay {
    width: usize,
    slots: usize,
    buffer: Vec<f64>,
    head: usize,
    filled: bool,
}

impl VectorDelay {
    /// A delay of `delay` steps over vectors of `width`.
    pub fn new(width: usize, delay: usize) -> Self {
        VectorDelay { width, slots: delay + 1, buffer: vec![0.0; width * (delay + 1)], head: 0, filled: false }
    }

    /// The delay in steps (used by the tests).
    #[cfg(test)]
    pub fn delay(&self) -> usize {
        self.slots - 1
    }

    /// Push `x` (length `width`) and return the vector from `delay` pushes ago.
    pub fn push(&mut self, x: &[f64]) -> &[f64] {
        let w = self.width;
        if self.slots == 1 {
            self.buffer.copy_from_slice(x);
            return &self.buffer;
        }
        if !self.filled {
            for slot in self.buffer.chunks_exact_mut(w) {
                slot.copy_from_slice(x);
            }
            self.filled = true;
        }
        let at = self.head * w;
        self.buffer[at..at + w].copy_from_slice(x);
        // The oldest entry sits just after the head.
        self.head += 1;
        if self.head == self.slots {
            self.head = 0;
        }
        let at = self.head * w;
        &self.buffer[at..at + w]
    }
}

/// Statistics of the isolator's per-sample factors `α̂_i` (relative to the healthy
/// model) from a chosen time on, accumulated without allocation.
#[derive(Debug, Clone)]
pub struct SampleStatistics {
    from: f64,
    count: Vec<u64>,
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
}

impl SampleStatistics {
    fn new(n: usize) -> Self {
        SampleStatistics { from: f64::INFINITY, count: vec![0; n], sum: vec![0.0; n], sum_sq: vec![0.0; n] }
    }

    fn add(&mut self, rotor: usize, x: f64) {
        self.count[rotor] += 1;
        self.sum[rotor] += x;
        self.sum_sq[rotor] += x * x;
    }

    /// Mean and standard deviation of rotor `rotor`'s samples in `[0, 1]` (those the rule
    /// acts on), and how many there were; `None` without samples.
    pub fn mean_sd(&self, rotor: usize) -> Option<(f64, f64, u64)> {
        let c = *self.count.get(rotor)?;
        if c == 0 {
            return None;
        }
        let mean = self.sum[rotor] / c as f64;
        let var = (self.sum_sq[rotor] / c as f64 - mean * mean).max(0.0);
        Some((mean, var.sqrt(), c))
    }
}

/// The sequential detector's input path, one place for the loop and for `identify` on
/// flight logs: the commanded effect through a copy of the nominal motor model (speeds
/// `√W̄`, saturated) and a delay line of the gyro's delay `d_ω`, so that the detector sees
/// the effect at the instant the gyro reports (module docs).
#[derive(Debug, Clone)]
pub struct GyroChannel {
    detector: SequentialDetector,
    motors: Motors,
    delay: VectorDelay,
    /// The accelerometer's specific force delayed to the gyro's instant, when its delay is
    /// at most the gyro's ([`GyroChannel::align_accelerometer`]); `None`: not used.
    force_delay: Option<VectorDelay>,
    speeds: Vec<f64>,
    effect: Vec<f64>,
    started: bool,
}

/// Every rotor's top speed, rad/s: the motor replicas saturate, so a rotor without one is
/// refused like a bad setting.
pub(crate) fn top_speeds(model: &Airframe) -> Result<Vec<f64>, FtcError> {
    model.rotors().iter().map(|r| r.max_speed).collect::<Option<Vec<f64>>>().ok_or(FtcError::Setting {
        name: "max_speed",
        value: f64::NAN,
        expected: "every rotor's top speed (rad/s)",
    })
}

/// The sequential detector for a vehicle whose model is `model` (allocation, inertia,
/// and the thrust confirmation when it has a mass), with `config`.
pub(crate) fn model_detector(model: &Airframe, config: DetectorConfig) -> Result<SequentialDetector, FtcError> {
    let inertia = model.inertia().ok_or(FtcError::Setting {
        name: "inertia",
        value: f64::NAN,
        expected: "an airframe with an inertia",
    })?;
    let a = model.allocation_matrix();
    let mut detector = SequentialDetector::new(&a, &inertia, config)?;
    if let Some(mass) = model.mass() {
        detector = detector.with_thrust_confirmation(&a, mass);
    }
    Ok(detector)
}

impl GyroChannel {
    /// The channel for a vehicle whose model is `model` (allocation and inertia), with
    /// `timing` (step, gyro delay, motor model) and the detector's `config`.
    pub fn new(model: &Airframe, timing: Timing, config: DetectorConfig) -> Result<Self, FtcError> {
        let n = model.rotor_count();
        let detector = model_detector(model, config)?;
        let min: Vec<f64> = model.rotors().iter().map(|r| r.min_speed).collect();
        let max = top_speeds(model)?;
        let motors =
            Motors::new(min, max, timing.step, timing.motor_two_zeta, timing.motor_natural_frequency, Vec::new())?;
        let delay = VectorDelay::new(n, delay_steps(timing.delays.angular_velocity, timing.step));
        Ok(GyroChannel {
            detector,
            motors,
            delay,
            force_delay: None,
            speeds: vec![0.0; n],
            effect: vec![0.0; n],
            started: false,
        })
    }

    /// Use the accelerometer for the detector's thrust confirmation
    /// (`rotor_ftc::isolation::detector`, "Thrust confirmation"), its specific force read
    /// `accelerometer_delay` seconds late: delayed further to the gyro's delay `d_ω` when
    /// `accelerometer_delay ≤ d_ω`; otherwise (it cannot be advanced) not used.
    pub fn align_accelerometer(&mut self, timing: Timing, accelerometer_delay: f64) {
        let (k_w, k_a) =
            (delay_steps(timing.delays.angular_velocity, timing.step), delay_steps(accelerometer_delay, timing.step));
        self.force_delay = (accelerometer_delay.is_finite() && k_a <= k_w).then(|| VectorDelay::new(1, k_w - k_a));
    }

    /// One sample: time `t`, the gyro's `ω`, the commanded effect `W̄` (after saturation)
    /// that drove the motors up to `t`, the accelerometer's specific force if any (used
    /// only after [`GyroChannel::align_accelerometer`]); the detector decides only when
    /// `armed`.
    pub fn update(
        &mut self,
        t: f64,
        omega: &Vector3<f64>,
        commanded: &[f64],
        specific_force: Option<&Vector3<f64>>,
        armed: bool,
    ) -> Result<DetectorEvent, DetectorError> {
        if commanded.len() != self.speeds.len() {
            return Err(DetectorError::EffectLength { expected: self.speeds.len(), got: commanded.len() });
        }
        for (s, w) in self.speeds.iter_mut().zip(commanded) {
            *s = w.max(0.0).sqrt();
        }
        if self.started {
            self.motors.step(&self.speeds, t);
        } else {
            self.motors.set_steady(&self.speeds);
            self.started = true;
        }
        self.motors.effect(&mut self.effect);
        let w = self.delay.push(&self.effect);
        if let (Some(line), Some(f)) = (self.force_delay.as_mut(), specific_force) {
            let f_z = line.push(&[f.z])[0];
            self.detector.observe_specific_force(f_z);
        }
        self.detector.arm(armed);
        self.detector.update(t, omega, w)
    }

    /// The detector.
    pub fn detector(&self) -> &SequentialDetector {
        &self.detector
    }
}

/// The fault-tolerant loop of Figure 1 (module docs).
#[derive(Debug, Clone)]
pub struct FaultTolerantLoop {
    settings: LoopSettings,
    identifier: Identifier,
    monitor: FaultMonitor,
    attitude_delay: VectorDelay,
    torque_delay: VectorDelay,
    thrust_delay: VectorDelay,
    effect_delay: VectorDelay,
    motors: Motors,
    speed_command: Vec<f64>,
    modelled_effect: Vec<f64>,
    aligned_effect: Vec<f64>,
    aligned_wrench: [f64; 4],
    last_time: Option<f64>,
    failure: Option<LoopFailure>,
    evidence: Option<(usize, f64)>,
    longest_evidence: f64,
    statistics: SampleStatistics,
    lagged_effect: Vec<f64>,
    lagged_torque: [f64; 3],
    lag_started: bool,
    model_allocation: AllocationMatrix,
    installed: Vec<f64>,
    installed_at: f64,
    detector: Option<GyroChannel>,
    /// Whether the identifier runs when the sequential detector decides (it then only
    /// feeds the logs: [`FaultTolerantLoop::without_unread_identifier`]).
    identify: bool,
    /// The model's effect limits and hover wrench, for the attitude-mode rule.
    mode_rule: Option<(Vec<[f64; 2]>, [f64; 4])>,
    mode: AttitudeMode,
}

impl FaultTolerantLoop {
    /// The loop for a flight computer that believes `belief` (the model airframe: its
    /// mass, inertia and allocation `A_model`; the told timing), with `settings`. It reads
    /// nothing else: the plant's truth never reaches it ([`crate::simulation::world`]).
    pub fn new(belief: &Belief, settings: LoopSettings) -> Result<Self, FtcError> {
        let (model, timing) = (belief.model(), belief.timing());
        if !(timing.step.is_finite() && timing.step > 0.0) {
            return Err(FtcError::Setting { name: "step", value: timing.step, expected: "a finite number > 0" });
        }
        if !(settings.settle_time.is_finite() && settings.settle_time >= 0.0) {
            return Err(FtcError::Setting {
                name: "settle_time",
                value: settings.settle_time,
                expected: "a finite number of seconds >= 0",
            });
        }
        let (lag_tau, lag_thrust) = settings.identifier_lag;
        if !(lag_tau.is_finite() && lag_thrust.is_finite() && lag_tau >= 0.0 && lag_thrust >= lag_tau) {
            return Err(FtcError::Setting {
                name: "identifier_lag",
                value: lag_thrust,
                expected: "finite times 0 <= torque <= thrust, s",
            });
        }
        if !settings.start_time.is_finite() {
            return Err(FtcError::Setting {
                name: "start_time",
                value: settings.start_time,
                expected: "a finite time",
            });
        }
        let n = model.rotor_count();
        let identifier = Identifier::from_airframe(model, settings.riccati)?;
        let monitor = FaultMonitor::new(&model.allocation_matrix(), settings.monitor)?;
        let detector = match settings.detector {
            DetectorKind::Paper => None,
            DetectorKind::Glr => {
                let mut channel = GyroChannel::new(model, timing, settings.sequential)?;
                channel.align_accelerometer(timing, belief.sensors().accelerometer_delay);
                Some(channel)
            }
        };
        let min: Vec<f64> = model.rotors().iter().map(|r| r.min_speed).collect();
        let max = top_speeds(model)?;
        let motors =
            Motors::new(min, max, timing.step, timing.motor_two_zeta, timing.motor_natural_frequency, Vec::new())?;
        let h = timing.step;
        let d = &timing.delays;
        let (k_w, k_r, k_v) =
            (delay_steps(d.angular_velocity, h), delay_steps(d.attitude, h), delay_steps(d.velocity, h));
        let matched = settings.alignment == Alignment::Matched;
        // Rotational channel at t − k_w; translational at t − max(k_v, k_r) once R waits for v.
        let k_trans = k_v.max(k_r);
        let k_ref = k_w.max(k_trans);
        let pick = |k: usize| if matched { k } else { 0 };
        Ok(FaultTolerantLoop {
            settings,
            identifier,
            monitor,
            attitude_delay: VectorDelay::new(9, pick(k_v.saturating_sub(k_r))),
            torque_delay: VectorDelay::new(3, pick(k_ref - k_w)),
            thrust_delay: VectorDelay::new(1, pick(k_ref - k_trans)),
            effect_delay: VectorDelay::new(n, pick(k_ref)),
            motors,
            speed_command: vec![0.0; n],
            modelled_effect: vec![0.0; n],
            aligned_effect: vec![0.0; n],
            aligned_wrench: [0.0; 4],
            last_time: None,
            failure: None,
            evidence: None,
            longest_evidence: 0.0,
            statistics: SampleStatistics::new(n),
            lagged_effect: vec![0.0; n],
            lagged_torque: [0.0; 3],
            lag_started: false,
            model_allocation: model.allocation_matrix(),
            installed: vec![1.0; n],
            installed_at: f64::NEG_INFINITY,
            detector,
            identify: true,
            mode_rule: model.effect_limits().ok().zip(model.mass().map(hover_wrench)),
            mode: AttitudeMode::Full,
        })
    }

    /// The loop for `scenario`: what its flight computer is told
    /// ([`Scenario::belief`]: the model airframe, the told step, delays and motor model)
    /// and its FTC start time, with the tuned thresholds.
    pub fn for_scenario(scenario: &Scenario) -> Result<Self, FtcError> {
        Self::for_scenario_with(scenario, Self::scenario_settings(scenario, scenario.ftc.detector))
    }

    /// The settings [`FaultTolerantLoop::for_scenario`] uses, with decision `detector`:
    /// the tuned thresholds, the scenario's FTC start time and, for the sequential
    /// detector, the told gyro noise ([`Scenario::belief`], at least [`GYRO_NOISE_FLOOR`]).
    pub fn scenario_settings(scenario: &Scenario, detector: DetectorKind) -> LoopSettings {
        let settings = Self::belief_settings(&scenario.belief(), scenario.ftc.start_time, detector);
        // Yaw is given up only where the rotors' drag damps the spin (`[aero]` on): without
        // it the relaxed hover has no equilibrium (`proofs/reduced_attitude.md`).
        let damped = scenario.aero.is_some();
        LoopSettings { reduced_attitude: scenario.ftc.reduced_attitude && damped, ..settings }
    }

    /// The tuned settings for a flight computer told `belief`, deciding from `start_time`
    /// with `detector`: the sequential detector's gyro noise is the told one (at least
    /// [`GYRO_NOISE_FLOOR`]).
    pub fn belief_settings(belief: &Belief, start_time: f64, detector: DetectorKind) -> LoopSettings {
        let mut settings = LoopSettings::with_detector(start_time, detector);
        settings.sequential.gyro_noise = belief.sensors().gyro_noise.max(GYRO_NOISE_FLOOR);
        settings
    }

    /// The loop for `scenario` with explicit settings (built from [`Scenario::belief`] only).
    ///
    /// A loss of the scenario of at least [`MINIMUM_LOSS`](crate::isolation::detector::MINIMUM_LOSS)
    /// before `settings.start_time` is refused ([`FtcError::FaultBeforeStart`]).
    pub fn for_scenario_with(scenario: &Scenario, settings: LoopSettings) -> Result<Self, FtcError> {
        let early = |f: &&crate::simulation::world::motors::Fault| {
            f.time < settings.start_time && crate::isolation::detector::is_loss_of_interest(f.alpha)
        };
        if let Some((k, f)) = scenario.faults.iter().enumerate().find(|(_, f)| early(f)) {
            return Err(FtcError::FaultBeforeStart { fault: k + 1, time: f.time, start: settings.start_time });
        }
        Self::new(&scenario.belief(), settings)
    }

    /// The loop without the identifier when nothing reads it: with [`DetectorKind::Glr`]
    /// the decision never reads `χ̂` (module docs), which then only feeds the logs
    /// ([`FaultTolerance::identified_wrench`], here `None`) and
    /// [`FaultTolerantLoop::aligned_wrench`] (left at 0). The declarations, installed
    /// factors and allocations are those of the loop with it, except after an identifier
    /// failure, which no longer stops the loop. For runs whose time series nobody keeps (a
    /// campaign's rows); with [`DetectorKind::Paper`] the identifier feeds the decision and
    /// keeps running.
    pub fn without_unread_identifier(mut self) -> Self {
        self.identify = self.detector.is_none();
        self
    }

    /// Accumulate [`SampleStatistics`] from time `from` on (e.g. the last 5 s of a run).
    pub fn collect_statistics_from(&mut self, from: f64) {
        self.statistics.from = from;
    }

    /// The per-sample `α̂` statistics collected so far.
    pub fn statistics(&self) -> &SampleStatistics {
        &self.statistics
    }

    /// The monitor (declarations, model `Â`, last isolation).
    pub fn monitor(&self) -> &FaultMonitor {
        &self.monitor
    }

    /// The identifier.
    pub fn identifier(&self) -> &Identifier {
        &self.identifier
    }

    /// The fault factors of the allocation handed to the controller last (`Â = A_model
    /// diag(factors)`).
    pub fn installed_factors(&self) -> &[f64] {
        &self.installed
    }

    /// The settings in use.
    pub fn settings(&self) -> &LoopSettings {
        &self.settings
    }

    /// The wrench `χ̂` as handed to the monitor (after alignment).
    pub fn aligned_wrench(&self) -> &[f64; 4] {
        &self.aligned_wrench
    }

    /// The effect as handed to the monitor (after the motor model and the delay line).
    pub fn aligned_effect(&self) -> &[f64] {
        &self.aligned_effect
    }

    /// The faults declared, in order (by the decision in use).
    pub fn declarations(&self) -> &[Declaration] {
        match &self.detector {
            Some(d) => d.detector().declarations(),
            None => self.monitor.declarations(),
        }
    }

    /// The sequential detector, when it is the decision in use.
    pub fn sequential_detector(&self) -> Option<&SequentialDetector> {
        self.detector.as_ref().map(GyroChannel::detector)
    }

    /// Why the loop stopped, if it did.
    pub fn failure(&self) -> Option<&LoopFailure> {
        self.failure.as_ref()
    }

    /// The longest run of consistent evidence (candidates for one rotor, omitted samples
    /// in between) seen before the first declaration, s: a false alarm needs
    /// `hold_time`, so `hold_time − longest` is the margin in a fault-free flight.
    pub fn longest_evidence_run(&self) -> f64 {
        self.longest_evidence
    }

    fn track_evidence(&mut self, t: f64) {
        if !self.monitor.declarations().is_empty() {
            return;
        }
        match self.monitor.last_class() {
            SampleClass::Candidate { rotor, .. } => match self.evidence {
                Some((r, _)) if r == rotor => {}
                _ => self.evidence = Some((rotor, t)),
            },
            SampleClass::Omitted => {}
            SampleClass::Clear | SampleClass::Unavailable => self.evidence = None,
        }
        if let Some((_, start)) = self.evidence {
            self.longest_evidence = self.longest_evidence.max(t - start);
        }
    }

    fn track_statistics(&mut self, t: f64) {
        if t < self.statistics.from {
            return;
        }
        let iso = self.monitor.last_isolation();
        if let Outcome::Isolated { .. } | Outcome::Healthy = iso.outcome {
            let factors = self.monitor.model().factors();
            for (k, (&a, &f)) in iso.alphas.iter().zip(factors).enumerate() {
                if (0.0..=1.0).contains(&a) {
                    self.statistics.add(k, f * a);
                }
            }
        }
    }

    fn step(&mut self, t: f64, m: &Measurement, commanded: &[f64]) -> Result<Option<AllocationUpdate>, LoopFailure> {
        let dt = self.last_time.map_or(0.0, |p| t - p);
        self.last_time = Some(t);
        if !self.identify {
            return self.sequential_step(t, &m.angular_velocity, &m.specific_force, commanded);
        }
        // 1. R read at the same instant as v (translational channel).
        let r = m.attitude;
        let r_flat =
            [r[(0, 0)], r[(0, 1)], r[(0, 2)], r[(1, 0)], r[(1, 1)], r[(1, 2)], r[(2, 0)], r[(2, 1)], r[(2, 2)]];
        let rd = self.attitude_delay.push(&r_flat);
        let r_aligned = Matrix3::new(rd[0], rd[1], rd[2], rd[3], rd[4], rd[5], rd[6], rd[7], rd[8]);
        let omega: Vector3<f64> = m.angular_velocity;
        let chi = *self
            .identifier
            .step(dt, &omega, &m.velocity, &r_aligned)
            .map_err(|source| LoopFailure::Identification { time: t, source })?;
        // 2. The torque waits for the thrust.
        let tau = self.torque_delay.push(&chi[..3]);
        self.aligned_wrench[..3].copy_from_slice(tau);
        self.aligned_wrench[3] = self.thrust_delay.push(&chi[3..])[0];
        if self.detector.is_some() {
            return self.sequential_step(t, &omega, &m.specific_force, commanded);
        }
        // 3. The commanded effect through the motor model and the delay line.
        if self.settings.alignment == Alignment::Matched {
            for (s, w) in self.speed_command.iter_mut().zip(commanded) {
                *s = w.max(0.0).sqrt();
            }
            if dt == 0.0 {
                self.motors.set_steady(&self.speed_command);
            } else {
                self.motors.step(&self.speed_command, t);
            }
            self.motors.effect(&mut self.modelled_effect);
            let w = self.effect_delay.push(&self.modelled_effect);
            // 4. Both sides through the identifier's response (module docs).
            let (lag_tau, lag_thrust) = self.settings.identifier_lag;
            if !self.lag_started {
                self.lagged_effect.copy_from_slice(w);
                self.lagged_torque.copy_from_slice(&self.aligned_wrench[..3]);
                self.lag_started = true;
            }
            let gain = if lag_thrust > 0.0 { (dt / lag_thrust).min(1.0) } else { 1.0 };
            for (l, x) in self.lagged_effect.iter_mut().zip(w) {
                *l += gain * (x - *l);
            }
            self.aligned_effect.copy_from_slice(&self.lagged_effect);
            let lead = if lag_thrust > 0.0 { lag_tau / lag_thrust } else { 1.0 };
            for k in 0..3 {
                let x = self.aligned_wrench[k];
                self.lagged_torque[k] += gain * (x - self.lagged_torque[k]);
                self.aligned_wrench[k] = lead * x + (1.0 - lead) * self.lagged_torque[k];
            }
        } else {
            self.aligned_effect.copy_from_slice(commanded);
        }
        let settling = self.monitor.declarations().last().is_some_and(|d| t - d.time < self.settings.settle_time);
        if t < self.settings.start_time || settling {
            return Ok(None);
        }
        let declared = self
            .monitor
            .update(t, &self.aligned_wrench, &self.aligned_effect)
            .map_err(|source| LoopFailure::Monitor { time: t, source })?;
        self.track_evidence(t);
        self.track_statistics(t);
        if declared.is_some() {
            self.installed.copy_from_slice(self.monitor.model().factors());
            self.installed_at = t;
            return Ok(self.hand_over(self.monitor.model().matrix().clone()));
        }
        let estimates = self.monitor.alpha_estimates();
        let drifted = self.installed.iter().zip(estimates).any(|(i, e)| (i - e).abs() > self.settings.refine_tolerance);
        if drifted && t - self.installed_at >= self.settings.settle_time {
            self.installed.copy_from_slice(estimates);
            self.installed_at = t;
            return Ok(self.hand_over(self.model_allocation.with_fault_factors(&self.installed)));
        }
        Ok(None)
    }

    /// The decision of [`DetectorKind::Glr`] ([`GyroChannel`]), and the allocation
    /// reinstalled at a declaration, when the refined factor has moved by more than
    /// `refine_tolerance / 4`, and when it settles.
    fn sequential_step(
        &mut self,
        t: f64,
        omega: &Vector3<f64>,
        specific_force: &Vector3<f64>,
        commanded: &[f64],
    ) -> Result<Option<AllocationUpdate>, LoopFailure> {
        let Some(channel) = self.detector.as_mut() else { return Ok(None) };
        // From the first sample the detector learns; it decides from the start time on.
        let armed = t >= self.settings.start_time;
        let event = channel
            .update(t, omega, commanded, Some(specific_force), armed)
            .map_err(|source| LoopFailure::Detector { time: t, source })?;
        let detector = channel.detector();
        let reinstall = match event {
            DetectorEvent::None => false,
            DetectorEvent::Declared(_) | DetectorEvent::Settled { .. } | DetectorEvent::Withdrawn { .. } => true,
            DetectorEvent::Refined { rotor, factor } => {
                (factor - self.installed[rotor]).abs() > 0.25 * self.settings.refine_tolerance
            }
        };
        if !reinstall || self.installed == detector.factors() {
            return Ok(None);
        }
        let dead_below = detector.config().minimum_loss;
        self.installed.copy_from_slice(detector.factors());
        self.installed_at = t;
        let mut allocation = self.model_allocation.with_fault_factors(&self.installed);
        if self.mode != AttitudeMode::Reduced
            && mode_rule(self.mode_rule.as_ref(), self.settings.reduced_attitude, &allocation) == AttitudeMode::Reduced
        {
            // The reduced law is final (`hand_over`): no later estimate reaches the
            // allocation. A factor within the minimum loss of interest of 0 is installed
            // as 0, so that the rotor given up on is commanded nothing (a complete loss
            // declared at 0.05 would otherwise keep a twentieth of its column for good).
            for f in self.installed.iter_mut().filter(|f| **f <= dead_below) {
                *f = 0.0;
            }
            allocation = self.model_allocation.with_fault_factors(&self.installed);
        }
        Ok(self.hand_over(allocation))
    }

    /// The update handing `allocation` to the controller with the attitude law the rule
    /// of [`crate::allocation::reduced`] chooses for it at the model's hover (full when
    /// the model has no speed limits or mass, or the index cannot be computed, or the
    /// setting is off). Once the
    /// reduced law is installed it is final and no later allocation is handed over: the
    /// rotor it gave up on is commanded `W = 0` (its column is 0), so the evidence on it
    /// that follows carries no information about its factor.
    fn hand_over(&mut self, allocation: AllocationMatrix) -> Option<AllocationUpdate> {
        if self.mode == AttitudeMode::Reduced {
            return None;
        }
        self.mode = mode_rule(self.mode_rule.as_ref(), self.settings.reduced_attitude, &allocation);
        Some(AllocationUpdate { allocation, mode: self.mode })
    }

    /// The attitude law handed to the controller last.
    pub fn attitude_mode(&self) -> AttitudeMode {
        self.mode
    }
}

/// The rule of [`crate::allocation::reduced`] for `allocation` at the model's hover
/// (`rule`: its limits and hover wrench), full when off or not computable.
fn mode_rule(rule: Option<&(Vec<[f64; 2]>, [f64; 4])>, enabled: bool, allocation: &AllocationMatrix) -> AttitudeMode {
    rule.filter(|_| enabled)
        .and_then(|(limits, hover)| attitude_mode(allocation, limits, hover).ok())
        .unwrap_or(AttitudeMode::Full)
}

impl FaultTolerance for FaultTolerantLoop {
    /// One pass through Figure 1 (module docs). After a failure (a non-finite
    /// measurement when the vehicle has diverged, `Σ` no longer positive definite) the
    /// loop stops acting and [`FaultTolerantLoop::failure`] says why.
    fn update(&mut self, t: f64, measured: &Measurement, commanded_effect: &[f64]) -> Option<AllocationUpdate> {
        if self.failure.is_some() || commanded_effect.len() != self.aligned_effect.len() {
            return None;
        }
        match self.step(t, measured, commanded_effect) {
            Ok(update) => update,
            Err(failure) => {
                self.failure = Some(failure);
                None
            }
        }
    }

    fn identified_wrench(&self) -> Option<[f64; 4]> {
        self.identify.then(|| *self.identifier.wrench())
    }

    fn fault_factors(&self) -> Option<&[f64]> {
        match &self.detector {
            Some(d) => Some(d.detector().factors()),
            None => Some(self.monitor.alpha_estimates()),
        }
    }

    fn isolated_rotor(&self) -> Option<usize> {
        self.declarations().first().map(|d| d.rotor)
    }

    fn isolated_partner(&self) -> Option<usize> {
        self.declarations().first().and_then(|d| d.partner)
    }

    fn detection_time(&self) -> Option<f64> {
        self.declarations().first().map(|d| d.time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::flight::ToldSensors;
    use crate::simulation::world::sensors::Delays;

    #[test]
    fn the_delay_line_returns_what_was_pushed_delay_steps_ago() {
        let mut d = VectorDelay::new(2, 3);
        let out: Vec<f64> = (1..=8).map(|k| d.push(&[k as f64, -(k as f64)])[0]).collect();
        assert_eq!(out, vec![1.0, 1.0, 1.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        let mut none = VectorDelay::new(1, 0);
        assert_eq!(none.push(&[7.0]), &[7.0]);
        assert_eq!(none.push(&[8.0]), &[8.0]);
        assert_eq!(d.delay(), 3);
    }

    #[test]
    fn bad_settings_are_refused() {
        let model = crate::airframe::presets::paper_hexarotor().scaled(0.8);
        let timing = Timing {
            step: 1e-3,
            delays: Delays { angular_velocity: 0.02, attitude: 0.02, velocity: 0.1, position: 0.1 },
            motor_two_zeta: 1.414,
            motor_natural_frequency: 30.0,
        };
        let told = ToldSensors { gyro_noise: 0.001, accelerometer_noise: 0.02, accelerometer_delay: 0.02 };
        let belief = |timing: Timing| Belief::new(model.clone(), timing, told);
        let mut s = LoopSettings::tuned(5.0);
        s.settle_time = -1.0;
        assert!(matches!(
            FaultTolerantLoop::new(&belief(timing), s),
            Err(FtcError::Setting { name: "settle_time", .. })
        ));
        let mut s = LoopSettings::tuned(f64::NAN);
        s.identifier_lag = (0.1, 0.2);
        assert!(matches!(
            FaultTolerantLoop::new(&belief(timing), s),
            Err(FtcError::Setting { name: "start_time", .. })
        ));
        let s = LoopSettings { identifier_lag: (1.0, 0.5), ..LoopSettings::tuned(5.0) };
        assert!(matches!(
            FaultTolerantLoop::new(&belief(timing), s),
            Err(FtcError::Setting { name: "identifier_lag", .. })
        ));
        let t = Timing { step: 0.0, ..timing };
        assert!(matches!(
            FaultTolerantLoop::new(&belief(t), LoopSettings::tuned(5.0)),
            Err(FtcError::Setting { name: "step", .. })
        ));
        assert!(FaultTolerantLoop::new(&belief(timing), LoopSettings::tuned(5.0)).is_ok());
    }

    #[test]
    fn a_non_finite_measurement_stops_the_loop_without_panicking() {
        let model = crate::airframe::presets::paper_hexarotor().scaled(0.8);
        let timing = Timing { step: 1e-3, delays: Delays::PAPER, motor_two_zeta: 1.414, motor_natural_frequency: 30.0 };
        let told = ToldSensors { gyro_noise: 0.001, accelerometer_noise: 0.02, accelerometer_delay: 0.02 };
        let mut fl = FaultTolerantLoop::new(&Belief::new(model, timing, told), LoopSettings::tuned(0.0)).unwrap();
        let hover = vec![1.5e5; 6];
        let mut m = Measurement {
            time: 0.0,
            angular_velocity: Vector3::zeros(),
            attitude: Matrix3::identity(),
            velocity: Vector3::zeros(),
            position: Vector3::zeros(),
            specific_force: Vector3::new(0.0, 0.0, -9.81),
        };
        assert!(fl.update(0.0, &m, &hover).is_none());
        m.velocity.x = f64::NAN;
        assert!(fl.update(0.001, &m, &hover).is_none());
        assert!(matches!(fl.failure(), Some(LoopFailure::Identification { .. })));
        // Later samples are ignored, not acted on.
        m.velocity.x = 0.0;
        assert!(fl.update(0.002, &m, &hover).is_none());
        assert!(fl.declarations().is_empty());
    }
}
