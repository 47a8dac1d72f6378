//! The sequential detector over a recorded flight: the loop `rotor-ftc identify` runs on
//! a log's rows (and `rotor_ftc.Detector` in Python), one row at a time.
//!
//! A log row holds the gyro's rate at `t` and the effect commanded at `t`, which drives
//! the motors until the next row; so row `k`'s rate is fed to the [`GyroChannel`] with
//! row `k − 1`'s command. The channel (nominal motor model and gyro delay line) is built
//! at the second row, when the log's step `t₁ − t₀` is known, and replays the first row
//! (unarmed) before the second; the airframe is checked at construction (a channel is
//! built once at a nominal 1 kHz step), so that one without an inertia or a rotor without
//! a top speed is refused before the first row.
//!
//! A row may carry the accelerometer's specific force (FRD body frame, m/s², about
//! `(0, 0, −9.81)` at hover) read at the gyro's instant: the detector's thrust confirmation
//! (`isolation::detector`, "Thrust confirmation") then applies, when the airframe has a
//! mass.

use nalgebra::Vector3;
use thiserror::Error;

use super::fault_loop::{FtcError, GyroChannel};
use crate::airframe::Airframe;
use crate::isolation::detector::{
    check_sample, check_step, DetectorConfig, DetectorError, DetectorEvent, SequentialDetector,
};
use crate::isolation::monitor::Declaration;
use crate::simulation::flight::Timing;
use crate::simulation::world::motors::{MOTOR_NATURAL_FREQUENCY, MOTOR_TWO_ZETA};
use crate::simulation::world::sensors::Delays;

/// Why a [`LogDetector`] could not be built or could not take a row.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LogDetectorError {
    /// A setting is out of range, or the airframe cannot carry the detector (no
    /// inertia, a rotor without a top speed): at construction or at the second row, when
    /// the log's step is known.
    #[error(transparent)]
    Build(#[from] FtcError),
    /// The row was refused (non-finite, time not increasing, wrong effect length).
    #[error(transparent)]
    Row(#[from] DetectorError),
}

/// The longest gyro delay a log may be given, s.
pub const MAX_GYRO_DELAY_S: f64 = 1.0;

/// The sequential detector fed row by row from a flight log (module docs).
#[derive(Debug, Clone)]
pub struct LogDetector {
    airframe: Airframe,
    config: DetectorConfig,
    gyro_delay: f64,
    channel: Option<GyroChannel>,
    /// The previous row's time and rate (None before the first row).
    previous: Option<(f64, Vector3<f64>)>,
    /// The previous row's commanded effect (one buffer, reused row after row).
    previous_commanded: Vec<f64>,
    /// The previous row's specific force, if it had one.
    previous_force: Option<Vector3<f64>>,
}

/// The timing of the channel for a log of step `step` and gyro delay `gyro_delay`.
fn timing(step: f64, gyro_delay: f64) -> Timing {
    Timing {
        step,
        delays: Delays { angular_velocity: gyro_delay, ..Delays::NONE },
        motor_two_zeta: MOTOR_TWO_ZETA,
        motor_natural_frequency: MOTOR_NATURAL_FREQUENCY,
    }
}

/// The step of the channel built at construction to check the airframe, s.
const CHECK_STEP_S: f64 = 1e-3;

impl LogDetector {
    /// The detector for logs of `airframe` (its allocation, inertia and top speeds, the
    /// nominal model) with `config`, the gyro's delay `gyro_delay ∈ [0, 1]` s.
    pub fn new(airframe: &Airframe, config: DetectorConfig, gyro_delay: f64) -> Result<LogDetector, LogDetectorError> {
        if !(gyro_delay.is_finite() && (0.0..=MAX_GYRO_DELAY_S).contains(&gyro_delay)) {
            let expected = "a delay in [0, 1] s";
            return Err(FtcError::Setting { name: "gyro_delay", value: gyro_delay, expected }.into());
        }
        config.validate().map_err(FtcError::from)?;
        // The airframe's inertia and top speeds, checked now rather than at the second row.
        GyroChannel::new(airframe, timing(CHECK_STEP_S, gyro_delay), config)?;
        Ok(LogDetector {
            airframe: airframe.clone(),
            config,
            gyro_delay,
            channel: None,
            previous: None,
            previous_commanded: Vec::with_capacity(airframe.rotor_count()),
            previous_force: None,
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
        let n = self.airframe.rotor_count();
        if commanded.len() != n {
            return Err(DetectorError::EffectLength { expected: n, got: commanded.len() }.into());
        }
        check_sample(t, omega, commanded)?;
        let force = specific_force.filter(|f| f.iter().all(|x| x.is_finite())).copied();
        let Some((t0, omega0)) = self.previous else {
            self.remember(t, omega, commanded, force);
            return Ok(DetectorEvent::None);
        };
        // Checked here too, before the motor replicas step: a refused row changes nothing.
        check_step(t0, t)?;
        if self.channel.is_none() {
            let timing = timing(t - t0, self.gyro_delay);
            let mut channel = GyroChannel::new(&self.airframe, timing, self.config)?;
            // The log's specific force is read at the gyro's instant: delayed as the gyro.
            channel.align_accelerometer(timing, self.gyro_delay);
            channel.update(t0, &omega0, &self.previous_commanded, self.previous_force.as_ref(), false)?;
            self.channel = Some(channel);
        }
        // Invariant: set just above.
        let Some(channel) = self.channel.as_mut() else { return Ok(DetectorEvent::None) };
        let event = channel.update(t, omega, &self.previous_commanded, force.as_ref(), armed)?;
        self.remember(t, omega, commanded, force);
        Ok(event)
    }

    fn remember(&mut self, t: f64, omega: &Vector3<f64>, commanded: &[f64], force: Option<Vector3<f64>>) {
        self.previous = Some((t, *omega));
        self.previous_commanded.clear();
        self.previous_commanded.extend_from_slice(commanded);
        self.previous_force = force;
    }

    /// Every declaration so far (rotors 0-based).
    pub fn declarations(&self) -> &[Declaration] {
        self.channel.as_ref().map_or(&[], |c| c.detector().declarations())
    }

    /// The declarations withdrawn so far (later evidence contradicted them).
    pub fn withdrawn(&self) -> &[Declaration] {
        self.channel.as_ref().map_or(&[], |c| c.detector().withdrawn())
    }

    /// Each rotor's believed factor relative to the healthy airframe (None before the
    /// second row).
    pub fn factors(&self) -> Option<&[f64]> {
        self.channel.as_ref().map(|c| c.detector().factors())
    }

    /// The sequential detector (None before the second row).
    pub fn detector(&self) -> Option<&SequentialDetector> {
        self.channel.as_ref().map(GyroChannel::detector)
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
