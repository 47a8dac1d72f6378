//! The fault decision rule: from a stream of `(t, χ̂, W̄)`, run the isolator on every
//! sample and declare a fault when the evidence holds long enough.
//!
//! The paper gives no detection rule (only "fault factors outside `[0, 1]` are omitted",
//! §4.1). This one, with every threshold in [`MonitorConfig`]:
//!
//! 1. Each sample is classified from the isolator's output on the current model `Â`:
//!    - **candidate** for rotor `i`: outcome [`Outcome::Isolated`] with
//!      `0 ≤ α̂ < alpha_threshold` and `confidence ≥ min_confidence`;
//!    - **omitted**: outcome `Isolated` with `α̂ < 0` or `α̂ > 1` (not physical, §4.1): the
//!      sample neither supports nor breaks the evidence;
//!    - **clear**: anything else (`α̂` near 1, low confidence, healthy, ambiguous, not
//!      identifiable): the evidence is reset.
//! 2. A *run* starts at the first candidate for rotor `i` and continues while the samples
//!    are candidates for `i` or omitted; a candidate for another rotor restarts it.
//! 3. A fault of rotor `i` is **declared** at the first sample with `t − t_start ≥
//!    hold_time` that supports the run: a candidate for `i`, or an omitted sample for `i`
//!    with `α̂ < 0` (more than all of it lost: a total failure with noise). Its relative factor is the run's estimate: a first-order
//!    low-pass with time constant `hold_time / 3` of the `α̂` of every sample of the run
//!    whose best rotor is `i` (omitted ones included, so that a total failure, whose
//!    samples scatter around 0, is not biased upwards; the start of the window, where the
//!    identifier is still converging, weighs `e⁻³ ≈ 5 %`), clamped to `[0, 1]`. The
//!    model is reconstructed (`Â ← Â Λ_i(α̂)`, eq. 34) and the isolator
//!    rebuilt on `Â`, so a **second fault** is looked for relative to the new model
//!    (see [`super::reconstruction`]). Rebuilding allocates, once per declared fault;
//!    an ordinary update does not allocate.
//! 4. After a declaration the **running estimate** of each declared rotor's cumulative
//!    factor follows a first-order low-pass (time constant `alpha_time_constant`) of
//!    `factor_i · α̂_i`, `α̂_i` the isolator's hypothesis-`i` factor on `Â` (paused while a
//!    run for another rotor is in progress; reported clamped to `[0, 1]`). The model
//!    `Â` itself changes only at declarations: a model off by more than
//!    `1 − alpha_threshold` (relative) is corrected by a further declaration on the same rotor.
//!
//! Defaults: `alpha_threshold = 0.85`, `min_confidence = 0.2` (an exact-wrench fault on
//! the paper's hexarotor or the X8 gives confidence 0.75, the rotors' separation),
//! `hold_time = 0.3 s`, `alpha_time_constant = 1 s`. They are starting points for tuning
//! in closed loop; the tests show no false alarm on a 60 s fault-free stream with the
//! noise stated there.

use thiserror::Error;

use super::reconstruction::FaultModel;
use super::{Isolation, IsolationError, Isolator, IsolatorSettings, Outcome};
use crate::allocation::AllocationMatrix;

/// Thresholds of the decision rule (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct MonitorConfig {
    /// A sample is a candidate when `0 ≤ α̂ < alpha_threshold`. In `(0, 1)`; default 0.85.
    pub alpha_threshold: f64,
    /// ... and `confidence ≥ min_confidence`. In `[0, 1]`; default 0.2.
    pub min_confidence: f64,
    /// Seconds of consistent evidence before a declaration. `≥ 0`; default 0.3.
    pub hold_time: f64,
    /// Time constant of the running `α̂` after a declaration, s. `> 0`; default 1.
    pub alpha_time_constant: f64,
    /// Time constant of a first-order low-pass applied to both inputs (`χ̂` and `W̄`)
    /// before the isolator, s; `0` (the default) feeds them as given. On raw 1 kHz
    /// flight logs per-sample noise breaks evidence runs before the hold time; a
    /// filter on both sides keeps them consistent. The FTC loop aligns its inputs
    /// itself and leaves this at 0. `≥ 0`.
    pub input_time_constant: f64,
    /// Tolerances of the isolator itself.
    pub isolator: IsolatorSettings,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        MonitorConfig {
            alpha_threshold: 0.85,
            min_confidence: 0.2,
            hold_time: 0.3,
            alpha_time_constant: 1.0,
            input_time_constant: 0.0,
            isolator: IsolatorSettings::default(),
        }
    }
}

impl MonitorConfig {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), MonitorError> {
        let bad = |name, value, expected| Err(MonitorError::InvalidConfig { name, value, expected });
        if !(self.alpha_threshold > 0.0 && self.alpha_threshold < 1.0) {
            return bad("alpha_threshold", self.alpha_threshold, "a number in (0, 1)");
        }
        if !(0.0..=1.0).contains(&self.min_confidence) {
            return bad("min_confidence", self.min_confidence, "a number in [0, 1]");
        }
        if !(self.hold_time >= 0.0 && self.hold_time.is_finite()) {
            return bad("hold_time", self.hold_time, "a finite number of seconds >= 0");
        }
        if !(self.alpha_time_constant > 0.0 && self.alpha_time_constant.is_finite()) {
            return bad("alpha_time_constant", self.alpha_time_constant, "a finite number of seconds > 0");
        }
        if !(self.input_time_constant >= 0.0 && self.input_time_constant.is_finite()) {
            return bad("input_time_constant", self.input_time_constant, "a finite number of seconds >= 0");
        }
        Ok(())
    }
}

/// Why the monitor could not be built or updated.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MonitorError {
    /// From the isolator or the reconstruction.
    #[error(transparent)]
    Isolation(#[from] IsolationError),
    /// A configuration field is out of range.
    #[error("monitor setting `{name}` is {value}, expected {expected}")]
    InvalidConfig {
        /// The field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// Time must be finite and strictly increasing.
    #[error("monitor: time {got} s does not follow {previous} s (expected finite, strictly increasing time)")]
    TimeNotIncreasing {
        /// The previous sample's time (NaN for none).
        previous: f64,
        /// The time given.
        got: f64,
    },
}

/// A declared fault.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Declaration {
    /// 0-based rotor.
    pub rotor: usize,
    /// Time of the declaration, s.
    pub time: f64,
    /// Time of the first candidate of the run, s (the estimated onset).
    pub onset: f64,
    /// The relative factor declared (the run's low-passed `α̂`, relative to the model then).
    pub alpha: f64,
    /// The rotor's cumulative factor relative to the healthy airframe after this fault.
    pub factor: f64,
    /// The rotor declared together with `rotor` when their columns are parallel
    /// (`a_partner = t a_rotor`, `t > 0`): which of the two lost the effect cannot be
    /// known, and both carry `factor` (`proofs/detector_parallel_pair.md`). `None` for a
    /// single rotor (always, for the paper's decision).
    pub partner: Option<usize>,
}

impl Declaration {
    /// The declared rotors, 1-based, as `runs.csv` and `identify` write them
    /// ([`rotors_label`]): `3`, or `6|8` for a parallel pair.
    pub fn rotors_label(&self) -> String {
        rotors_label(self.rotor, self.partner)
    }
}

/// `rotor` (0-based) and its parallel `partner`, 1-based: `3`, or `6|8` (smaller first).
pub fn rotors_label(rotor: usize, partner: Option<usize>) -> String {
    match partner {
        Some(p) => format!("{}|{}", rotor.min(p) + 1, rotor.max(p) + 1),
        None => (rotor + 1).to_string(),
    }
}

/// How the last sample was classified (module docs, step 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SampleClass {
    /// Evidence for a fault of `rotor` with factor `alpha`.
    Candidate {
        /// 0-based rotor.
        rotor: usize,
        /// The sample's `α̂`.
        alpha: f64,
    },
    /// `α̂` outside `[0, 1]`: ignored.
    Omitted,
    /// No evidence: the run is reset.
    Clear,
    /// No isolator (the model is not isolable): nothing is evaluated.
    Unavailable,
}

#[derive(Debug, Clone, Copy)]
struct Run {
    rotor: usize,
    start: f64,
    estimate: f64,
}

/// The fault decision rule over a stream of samples (module docs).
#[derive(Debug, Clone)]
pub struct FaultMonitor {
    config: MonitorConfig,
    model: FaultModel,
    isolator: Option<Isolator>,
    unavailable: Option<String>,
    result: Isolation,
    run: Option<Run>,
    last_time: Option<f64>,
    last_class: SampleClass,
    declarations: Vec<Declaration>,
    estimates: Vec<f64>,
    filtered: Vec<f64>,
    declared: Vec<bool>,
    /// Low-passed inputs ([`MonitorConfig::input_time_constant`]), from the first sample.
    smoothed_wrench: [f64; 4],
    smoothed_commanded: Vec<f64>,
}

impl FaultMonitor {
    /// A monitor for the healthy airframe `a`. An airframe on which a fault is not
    /// isolable is accepted: the monitor then never declares, and
    /// [`FaultMonitor::unavailable`] says why.
    pub fn new(a: &AllocationMatrix, config: MonitorConfig) -> Result<Self, MonitorError> {
        config.validate()?;
        let model = FaultModel::new(a)?;
        let n = a.rotor_count();
        let (isolator, unavailable) = match model.isolator(config.isolator) {
            Ok(iso) => (Some(iso), None),
            Err(IsolationError::NotIsolable { reason }) => (None, Some(reason)),
            Err(e @ IsolationError::NotSurjective { .. }) => (None, Some(e.to_string())),
            Err(e) => return Err(e.into()),
        };
        let result = match &isolator {
            Some(iso) => iso.new_result(),
            None => Isolation::empty(n),
        };
        Ok(FaultMonitor {
            config,
            model,
            isolator,
            unavailable,
            result,
            run: None,
            last_time: None,
            last_class: SampleClass::Unavailable,
            declarations: Vec::with_capacity(2 * n),
            estimates: vec![1.0; n],
            filtered: vec![1.0; n],
            declared: vec![false; n],
            smoothed_wrench: [0.0; 4],
            smoothed_commanded: vec![0.0; n],
        })
    }

    /// Feed one sample: time `t` (s), identified wrench `χ̂ = [τx, τy, τz, T]`, commanded
    /// effect `W̄` (after saturation). Returns the fault declared at this sample, if any.
    pub fn update(
        &mut self,
        t: f64,
        wrench: &[f64; 4],
        commanded: &[f64],
    ) -> Result<Option<Declaration>, MonitorError> {
        let previous = self.last_time;
        if !t.is_finite() || previous.is_some_and(|p| t <= p) {
            return Err(MonitorError::TimeNotIncreasing { previous: previous.unwrap_or(f64::NAN), got: t });
        }
        let Some(isolator) = &self.isolator else {
            self.last_time = Some(t);
            self.last_class = SampleClass::Unavailable;
            return Ok(None);
        };
        if self.config.input_time_constant > 0.0 {
            if commanded.len() != self.smoothed_commanded.len() {
                let expected = self.smoothed_commanded.len();
                return Err(IsolationError::CommandedLength { expected, got: commanded.len() }.into());
            }
            // A non-finite input would poison the filter state: refuse it first.
            for (input, values) in [("wrench", &wrench[..]), ("commanded", commanded)] {
                if let Some((index, &value)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                    return Err(IsolationError::NotFinite { input, index, value }.into());
                }
            }
            // Euler step of τ ẏ = u − y; the first sample starts the filter.
            let gain = previous.map_or(1.0, |p| ((t - p) / self.config.input_time_constant).min(1.0));
            for (y, u) in self.smoothed_wrench.iter_mut().zip(wrench) {
                *y += gain * (u - *y);
            }
            for (y, u) in self.smoothed_commanded.iter_mut().zip(commanded) {
                *y += gain * (u - *y);
            }
            isolator.isolate(&self.smoothed_commanded, &self.smoothed_wrench, &mut self.result)?;
        } else {
            isolator.isolate(commanded, wrench, &mut self.result)?;
        }
        self.last_time = Some(t);

        let class = match self.result.outcome {
            Outcome::Isolated { alpha, .. } if !(0.0..=1.0).contains(&alpha) => SampleClass::Omitted,
            Outcome::Isolated { rotor, alpha }
                if alpha < self.config.alpha_threshold && self.result.confidence >= self.config.min_confidence =>
            {
                SampleClass::Candidate { rotor, alpha }
            }
            _ => SampleClass::Clear,
        };
        self.last_class = class;
        let run_gain = previous.map_or(1.0, |p| ((t - p) * 3.0 / self.config.hold_time).min(1.0));
        let mut supports_run = matches!(class, SampleClass::Candidate { .. });
        match class {
            SampleClass::Candidate { rotor, alpha } => match &mut self.run {
                Some(run) if run.rotor == rotor => run.estimate += run_gain * (alpha - run.estimate),
                _ => self.run = Some(Run { rotor, start: t, estimate: alpha }),
            },
            SampleClass::Omitted => {
                if let (Some(run), Outcome::Isolated { rotor, alpha }) = (&mut self.run, self.result.outcome) {
                    if run.rotor == rotor {
                        run.estimate += run_gain * (alpha - run.estimate);
                        supports_run = alpha < 0.0;
                    }
                }
            }
            SampleClass::Clear => self.run = None,
            SampleClass::Unavailable => {}
        }

        // Running estimates of the declared rotors (step 4).
        if let Some(p) = previous {
            let gain = ((t - p) / self.config.alpha_time_constant).min(1.0);
            for k in 0..self.declared.len() {
                let other_run = self.run.is_some_and(|r| r.rotor != k);
                if self.declared[k] && !other_run {
                    let sample = self.model.factors()[k] * self.result.alphas[k];
                    self.filtered[k] += gain * (sample - self.filtered[k]);
                    self.estimates[k] = self.filtered[k].clamp(0.0, 1.0);
                }
            }
        }

        match self.run {
            Some(run) if supports_run && t - run.start >= self.config.hold_time => self.declare(t, run).map(Some),
            _ => Ok(None),
        }
    }

    fn declare(&mut self, t: f64, run: Run) -> Result<Declaration, MonitorError> {
        // Not acted on outside [0, 1] (§4.1): the estimate is clamped.
        let alpha = run.estimate.clamp(0.0, 1.0);
        self.model.apply(run.rotor, alpha)?;
        let factor = self.model.factors()[run.rotor];
        self.estimates[run.rotor] = factor;
        self.filtered[run.rotor] = factor;
        self.declared[run.rotor] = true;
        match self.model.isolator(self.config.isolator) {
            Ok(iso) => self.isolator = Some(iso),
            Err(IsolationError::NotIsolable { reason }) => {
                self.isolator = None;
                self.unavailable = Some(reason);
            }
            Err(e @ IsolationError::NotSurjective { .. }) => {
                self.isolator = None;
                self.unavailable = Some(e.to_string());
            }
            Err(e) => return Err(e.into()),
        }
        self.run = None;
        let d = Declaration { rotor: run.rotor, time: t, onset: run.start, alpha, factor, partner: None };
        self.declarations.push(d);
        Ok(d)
    }

    /// The configuration in use.
    pub fn config(&self) -> &MonitorConfig {
        &self.config
    }

    /// The faults declared so far, in order.
    pub fn declarations(&self) -> &[Declaration] {
        &self.declarations
    }

    /// The running estimate of every rotor's cumulative fault factor (1 for a rotor
    /// never declared).
    pub fn alpha_estimates(&self) -> &[f64] {
        &self.estimates
    }

    /// The reconstructed model `Â` (eq. 34) after the declared faults; its
    /// [`FaultModel::pseudo_inverse_rows`] is the allocation the controller should use.
    pub fn model(&self) -> &FaultModel {
        &self.model
    }

    /// The isolator's output on the last sample.
    pub fn last_isolation(&self) -> &Isolation {
        &self.result
    }

    /// How the last sample was classified.
    pub fn last_class(&self) -> SampleClass {
        self.last_class
    }

    /// Why no (further) fault can be isolated, when that is so (Remark 5).
    pub fn unavailable(&self) -> Option<&str> {
        self.unavailable.as_deref()
    }
}
