//! The sequential detector over a recorded flight: the loop `rotor-ftc identify` runs on
//! a log's rows (and `rotor_ftc.Detector` in Python), one row at a time.
//!
//! A log row holds the gyro's rate at `t` and the effect commanded at `t`, which drives
//! the motors until the next row; so row `k`'s rate is fed to the [`GyroChannel`] with
//! row `k − 1`'s command. The channel (nominal motor model and gyro delay line) is built
//! at the second row, when the log's step `t₁ − t₀` is known, and replays the first row
//! (unarmed) before the second.

use nalgebra::Vector3;
use thiserror::Error;

use super::fault_loop::{FtcError, GyroChannel};
use crate::airframe::Airframe;
use crate::isolation::detector::{DetectorConfig, DetectorError, DetectorEvent, SequentialDetector};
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
        Ok(LogDetector {
            airframe: airframe.clone(),
            config,
            gyro_delay,
            channel: None,
            previous: None,
            previous_commanded: Vec::with_capacity(airframe.rotor_count()),
        })
    }

    /// One row: time `t`, the gyro's `ω`, the effect `W̄` commanded at `t`; the detector
    /// decides only when `armed`. Returns the declaration this row made, if any.
    pub fn update(
        &mut self,
        t: f64,
        omega: &Vector3<f64>,
        commanded: &[f64],
        armed: bool,
    ) -> Result<Option<Declaration>, LogDetectorError> {
        let n = self.airframe.rotor_count();
        if commanded.len() != n {
            return Err(DetectorError::EffectLength { expected: n, got: commanded.len() }.into());
        }
        if !(t.is_finite() && omega.iter().all(|w| w.is_finite())) {
            return Err(DetectorError::NotFinite { input: "angular velocity", time: t }.into());
        }
        let Some((t0, omega0)) = self.previous else {
            self.remember(t, omega, commanded);
            return Ok(None);
        };
        if self.channel.is_none() {
            let timing = Timing {
                step: t - t0,
                delays: Delays { angular_velocity: self.gyro_delay, ..Delays::NONE },
                motor_two_zeta: MOTOR_TWO_ZETA,
                motor_natural_frequency: MOTOR_NATURAL_FREQUENCY,
            };
            let mut channel = GyroChannel::new(&self.airframe, timing, self.config)?;
            channel.update(t0, &omega0, &self.previous_commanded, None, false)?;
            self.channel = Some(channel);
        }
        // Invariant: set just above.
        let Some(channel) = self.channel.as_mut() else { return Ok(None) };
        let event = channel.update(t, omega, &self.previous_commanded, None, armed)?;
        self.remember(t, omega, commanded);
        Ok(match event {
            DetectorEvent::Declared(d) => Some(d),
            _ => None,
        })
    }

    fn remember(&mut self, t: f64, omega: &Vector3<f64>, commanded: &[f64]) {
        self.previous = Some((t, *omega));
        self.previous_commanded.clear();
        self.previous_commanded.extend_from_slice(commanded);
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
