//! The sequential detector over a recorded flight: the loop `rotor-ftc identify` runs on
//! a log's rows (and `rotor_ftc.Detector` in Python), one row at a time.
//!
//! A log row holds the gyro's rate at `t` and the effect commanded at `t`, which drives
//! the motors until the next row; so row `k`'s rate is tested against the nominal motor
//! model driven by row `k − 1`'s command over the row's own step `t_k − t_{k−1}` (exact
//! zero-order hold at each step, so uneven steps are taken as they come), and the
//! modelled effect delayed by the gyro's delay in time (linear interpolation between the
//! rows around `t − d_ω`, a row's own value when `t − d_ω` falls on it, the first row's
//! before the log covers the delay). The first row is replayed (unarmed) at the second.
//!
//! Rows the decision cannot use are left out and counted: a step longer than
//! [`MAX_DECISION_STEP`] is a gap (no residual is formed across it; a log slower than
//! 100 Hz is all gaps, [`LogDetector::steps`] says so), and a gyro sample flat at its
//! range ([`crate::ftc::clipping`]) is neither tested nor learnt from
//! ([`LogDetector::clipped`]).
//!
//! A row may carry the accelerometer's specific force (FRD body frame, m/s², about
//! `(0, 0, −9.81)` at hover) read at the gyro's instant: the detector's thrust confirmation
//! (`isolation::detector`, "Thrust confirmation") then applies, when the airframe has a
//! mass. The airframe is checked at construction (no inertia, a rotor without a top
//! speed), and a refused row changes nothing.

use std::collections::VecDeque;

use nalgebra::Vector3;
use thiserror::Error;

use super::clipping::{ClipInterval, FlatTop};
use super::fault_loop::FtcError;
use crate::airframe::Airframe;
pub use crate::isolation::detector::MAX_DECISION_STEP;
use crate::isolation::detector::{
    check_sample, check_step, DetectorConfig, DetectorError, DetectorEvent, SequentialDetector,
};
use crate::isolation::monitor::Declaration;
use crate::simulation::world::motors::{Motors, MOTOR_NATURAL_FREQUENCY, MOTOR_TWO_ZETA};

/// Why a [`LogDetector`] could not be built or could not take a row.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LogDetectorError {
    /// A setting is out of range, or the airframe cannot carry the detector (no
    /// inertia, a rotor without a top speed).
    #[error(transparent)]
    Build(#[from] FtcError),
    /// The row was refused (non-finite, time not increasing, wrong effect length).
    #[error(transparent)]
    Row(#[from] DetectorError),
}

/// The longest gyro delay a log may be given, s.
pub const MAX_GYRO_DELAY_S: f64 = 1.0;

/// The steps of the rows seen so far ([`LogDetector::steps`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepStats {
    /// Steps seen (rows after the first).
    pub count: u64,
    /// The shortest and the longest, s (NaN before the second row).
    pub shortest: f64,
    /// See `shortest`.
    pub longest: f64,
    /// Steps longer than [`MAX_DECISION_STEP`]: gaps the decision is not made across.
    pub gaps: u64,
}

impl StepStats {
    /// True when the log has steps and every one is a gap: the decision could use none
    /// (a log slower than the rates it supports).
    pub fn all_gaps(&self) -> bool {
        self.count > 0 && self.gaps == self.count
    }
}

/// The sequential detector fed row by row from a flight log (module docs).
#[derive(Debug, Clone)]
pub struct LogDetector {
    config: DetectorConfig,
    gyro_delay: f64,
    detector: SequentialDetector,
    motors: Motors,
    /// The step the motor replica's transition is for (NaN before the second row).
    motor_step: f64,
    speeds: Vec<f64>,
    effect: Vec<f64>,
    /// The modelled effect at each recent row: times, and `n` entries per row.
    history_t: VecDeque<f64>,
    history_w: VecDeque<f64>,
    /// The modelled effect at `t − d_ω` (one buffer, reused row after row).
    delayed: Vec<f64>,
    started: bool,
    /// The previous row's time and rate (None before the first row).
    previous: Option<(f64, Vector3<f64>)>,
    /// The previous row's commanded effect (one buffer, reused row after row).
    previous_commanded: Vec<f64>,
    /// The previous row's specific force, if it had one.
    previous_force: Option<Vector3<f64>>,
    gyro_clip: FlatTop,
    steps: StepStats,
}

impl LogDetector {
    /// The detector for logs of `airframe` (its allocation, inertia and top speeds, the
    /// nominal model) with `config`, the gyro's delay `gyro_delay ∈ [0, 1]` s.
    pub fn new(airframe: &Airframe, config: DetectorConfig, gyro_delay: f64) -> Result<LogDetector, LogDetectorError> {
        if !(gyro_delay.is_finite() && (0.0..=MAX_GYRO_DELAY_S).contains(&gyro_delay)) {
            let expected = "a delay in [0, 1] s";
            return Err(FtcError::Setting { name: "gyro_delay", value: gyro_delay, expected }.into());
        }
        config.validate().map_err(FtcError::from)?;
        let n = airframe.rotor_count();
        let detector = super::fault_loop::model_detector(airframe, config)?;
        let min: Vec<f64> = airframe.rotors().iter().map(|r| r.min_speed).collect();
        let max = super::fault_loop::top_speeds(airframe)?;
        // The step is set at each row (`Motors::set_step`); 1 ms until then.
        let motors =
            Motors::new(min, max, 1e-3, MOTOR_TWO_ZETA, MOTOR_NATURAL_FREQUENCY, Vec::new()).map_err(FtcError::from)?;
        Ok(LogDetector {
            config,
            gyro_delay,
            detector,
            motors,
            motor_step: f64::NAN,
            speeds: vec![0.0; n],
            effect: vec![0.0; n],
            history_t: VecDeque::new(),
            history_w: VecDeque::new(),
            delayed: vec![0.0; n],
            started: false,
            previous: None,
            previous_commanded: Vec::with_capacity(n),
            previous_force: None,
            gyro_clip: FlatTop::gyro(),
            steps: StepStats { count: 0, shortest: f64::NAN, longest: f64::NAN, gaps: 0 },
        })
    }

    /// One row: time `t`, the gyro's `ω`, the effect `W̄` commanded at `t`; the detector
    /// decides only when `armed`. Returns the declaration this row made, if any
    /// ([`LogDetector::step`] returns every event).
    pub fn update(
        &mut self,
        t: f64,
        omega: &Vector3<f64>,
        commanded: &[f64],
        armed: bool,
    ) -> Result<Option<Declaration>, LogDetectorError> {
        Ok(match self.step(t, omega, commanded, None, armed)? {
            DetectorEvent::Declared(d) => Some(d),
            _ => None,
        })
    }

    /// One row, as [`LogDetector::update`], with the accelerometer's specific force `f`
    /// (FRD body frame, m/s²) read at the gyro's instant, if the log has one (the thrust
    /// confirmation uses its z component); returns what the detector did at this row
    /// (declared, refined, withdrawn, settled or nothing). Refused, with the state
    /// unchanged: a wrong effect length and what [`check_sample`] refuses (a time that is
    /// not finite within its range, a non-finite rate or effect, a negative effect) at
    /// this row, and what [`check_step`] refuses (a time that does not follow the previous
    /// row's, or too long a step).
    pub fn step(
        &mut self,
        t: f64,
        omega: &Vector3<f64>,
        commanded: &[f64],
        specific_force: Option<&Vector3<f64>>,
        armed: bool,
    ) -> Result<DetectorEvent, LogDetectorError> {
        let n = self.speeds.len();
        if commanded.len() != n {
            return Err(DetectorError::EffectLength { expected: n, got: commanded.len() }.into());
        }
        check_sample(t, omega, commanded)?;
        let force = specific_force.filter(|f| f.iter().all(|x| x.is_finite())).copied();
        let Some((t0, omega0)) = self.previous else {
            self.gyro_clip.update(t, omega);
            self.remember(t, omega, commanded, force);
            return Ok(DetectorEvent::None);
        };
        // Checked before anything steps: a refused row changes nothing.
        check_step(t0, t)?;
        let clipped = self.gyro_clip.update(t, omega);
        let h = t - t0;
        self.count_step(h);
        for (s, w) in self.speeds.iter_mut().zip(&self.previous_commanded) {
            *s = w.max(0.0).sqrt();
        }
        if !self.started {
            // The first row, replayed unarmed: the motors at rest at its command.
            self.motors.set_steady(&self.speeds);
            self.motors.effect(&mut self.effect);
            self.push_history(t0);
            self.delay_to(t0, h);
            self.detector.arm(false);
            if let Some(f) = self.previous_force {
                self.detector.observe_specific_force(f.z);
            }
            self.detector.update(t0, &omega0, &self.delayed)?;
            self.started = true;
        }
        // The motor replica over this row's own step (a new transition only when the step
        // changes by more than rounding, as the detector's forgetting factors).
        if !((h - self.motor_step).abs() <= 1e-9 * self.motor_step) {
            self.motors.set_step(h, MOTOR_TWO_ZETA, MOTOR_NATURAL_FREQUENCY).map_err(FtcError::from)?;
            self.motor_step = h;
        }
        self.motors.step(&self.speeds, t);
        self.motors.effect(&mut self.effect);
        self.push_history(t);
        self.delay_to(t, h);
        self.detector.arm(armed);
        let event = if clipped {
            // A flat-topped gyro (module docs): nothing is tested or learnt from it.
            self.detector.skip();
            DetectorEvent::None
        } else {
            // The log's specific force is read at the gyro's instant, so it lines up with
            // the rate without a further delay.
            if let Some(f) = force {
                self.detector.observe_specific_force(f.z);
            }
            self.detector.update(t, omega, &self.delayed)?
        };
        self.remember(t, omega, commanded, force);
        Ok(event)
    }

    fn count_step(&mut self, h: f64) {
        let s = &mut self.steps;
        s.count += 1;
        s.shortest = if s.shortest.is_nan() { h } else { s.shortest.min(h) };
        s.longest = if s.longest.is_nan() { h } else { s.longest.max(h) };
        if h > MAX_DECISION_STEP {
            s.gaps += 1;
        }
    }

    /// Keep the modelled effect at `t`.
    fn push_history(&mut self, t: f64) {
        self.history_t.push_back(t);
        self.history_w.extend(self.effect.iter().copied());
    }

    /// `delayed` ← the modelled effect at `t − d_ω` (module docs), dropping the rows no
    /// later time needs; `h` the current step sets the tolerance of "falls on a row".
    fn delay_to(&mut self, t: f64, h: f64) {
        let n = self.effect.len();
        let at = t - self.gyro_delay;
        let tolerance = 1e-6 * h;
        while self.history_t.len() > 1 && self.history_t[1] <= at + tolerance {
            self.history_t.pop_front();
            self.history_w.drain(..n);
        }
        let t_first = self.history_t[0];
        let next = self.history_t.get(1).copied();
        match next {
            Some(t_next) if at > t_first + tolerance => {
                let u = (at - t_first) / (t_next - t_first);
                for (k, d) in self.delayed.iter_mut().enumerate() {
                    let (a, b) = (self.history_w[k], self.history_w[n + k]);
                    *d = a + (b - a) * u;
                }
            }
            _ => {
                for (k, d) in self.delayed.iter_mut().enumerate() {
                    *d = self.history_w[k];
                }
            }
        }
    }

    fn remember(&mut self, t: f64, omega: &Vector3<f64>, commanded: &[f64], force: Option<Vector3<f64>>) {
        self.previous = Some((t, *omega));
        self.previous_commanded.clear();
        self.previous_commanded.extend_from_slice(commanded);
        self.previous_force = force;
    }

    /// Every declaration so far (rotors 0-based).
    pub fn declarations(&self) -> &[Declaration] {
        if self.started {
            self.detector.declarations()
        } else {
            &[]
        }
    }

    /// The declarations withdrawn so far (later evidence contradicted them).
    pub fn withdrawn(&self) -> &[Declaration] {
        if self.started {
            self.detector.withdrawn()
        } else {
            &[]
        }
    }

    /// Each rotor's believed factor relative to the healthy airframe (None before the
    /// second row).
    pub fn factors(&self) -> Option<&[f64]> {
        self.started.then(|| self.detector.factors())
    }

    /// The sequential detector (None before the second row).
    pub fn detector(&self) -> Option<&SequentialDetector> {
        self.started.then_some(&self.detector)
    }

    /// The intervals in which the gyro was flat at its range (module docs): no row in
    /// them was tested or learnt from, except each one's first.
    pub fn clipped(&self) -> &[ClipInterval] {
        self.gyro_clip.intervals()
    }

    /// The steps of the rows so far, and how many were gaps the decision was not made
    /// across (module docs).
    pub fn steps(&self) -> StepStats {
        self.steps
    }

    /// The settings.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    fn hexa() -> Airframe {
        presets::paper_hexarotor()
    }

    /// An airframe without an inertia is refused when the detector is built, not at the
    /// second row.
    #[test]
    fn an_airframe_without_inertia_is_refused_at_construction() {
        let full = hexa();
        let bare = full.rotors().iter().fold(Airframe::builder("no inertia").mass(6.0), |b, r| b.rotor(r.clone()));
        let bare = bare.build().unwrap();
        assert!(bare.inertia().is_none());
        let e = LogDetector::new(&bare, DetectorConfig::default(), 0.02).unwrap_err();
        assert!(matches!(e, LogDetectorError::Build(FtcError::Setting { name: "inertia", .. })), "{e}");
        LogDetector::new(&hexa(), DetectorConfig::default(), 0.02).unwrap();
    }

    /// Bad rows are refused at the row that carries them, with the detector's own errors,
    /// and change nothing: the next good row goes on from the last good one.
    #[test]
    fn bad_rows_are_refused_at_their_row_and_change_nothing() {
        let mut d = LogDetector::new(&hexa(), DetectorConfig::default(), 0.02).unwrap();
        let (w, ok) = (Vector3::zeros(), [1.5e5; 6]);
        let e = d.update(f64::NAN, &w, &ok, true).unwrap_err();
        assert!(matches!(e, LogDetectorError::Row(DetectorError::TimeOutOfRange { got }) if got.is_nan()), "{e}");
        assert!(e.to_string().starts_with("detector: time NaN s, expected a finite time"), "{e}");
        let e = d.update(1e300, &w, &ok, true).unwrap_err();
        assert!(matches!(e, LogDetectorError::Row(DetectorError::TimeOutOfRange { .. })), "{e}");
        let mut negative = ok;
        negative[5] = -2.0;
        let e = d.update(0.0, &w, &negative, true).unwrap_err();
        assert_eq!(e, LogDetectorError::Row(DetectorError::NegativeEffect { rotor: 5, value: -2.0, time: 0.0 }));
        assert!(e.to_string().contains("rotor 6 is -2"), "{e}");
        d.update(0.0, &w, &ok, true).unwrap();
        assert!(d.factors().is_none(), "one row: no channel yet");
        // Refused at the second row too: the channel is not built from a refused row.
        let e = d.update(0.001, &w, &negative, true).unwrap_err();
        assert!(matches!(e, LogDetectorError::Row(DetectorError::NegativeEffect { .. })), "{e}");
        let e = d.update(0.5, &w, &ok, true).unwrap_err();
        assert!(matches!(e, LogDetectorError::Row(DetectorError::StepTooLong { .. })), "{e}");
        assert!(d.factors().is_none());
        d.update(0.001, &w, &ok, true).unwrap();
        let e = d.update(0.001, &w, &ok, true).unwrap_err();
        assert!(matches!(e, LogDetectorError::Row(DetectorError::TimeNotIncreasing { .. })), "{e}");
        let e = d.update(0.002, &Vector3::new(0.0, f64::NAN, 0.0), &ok, true).unwrap_err();
        assert!(matches!(e, LogDetectorError::Row(DetectorError::NotFinite { input: "angular velocity", .. })));
        d.update(0.002, &w, &ok, true).unwrap();
        assert_eq!(d.factors(), Some(&[1.0; 6][..]));
    }
}
