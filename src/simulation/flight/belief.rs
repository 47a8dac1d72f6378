//! What the flight computer is told ([`Belief`]): the model airframe, the timing
//! (step, sensor delays, motor model) and the sensors' noise, the only input of the
//! controller, the allocation, the identifier and the fault decision (the table in
//! [`crate::simulation::world::truth`]).

use crate::airframe::Airframe;
use crate::simulation::signals::Delays;

/// What the flight computer is told about its sensors beyond the timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToldSensors {
    /// Gyro noise σ, rad/s.
    pub gyro_noise: f64,
    /// Accelerometer noise σ, m/s².
    pub accelerometer_noise: f64,
    /// Accelerometer delay, s.
    pub accelerometer_delay: f64,
}

/// What the flight computer is told (module docs): the only input of the controller and
/// the fault-tolerant loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    model: Airframe,
    timing: Timing,
    sensors: ToldSensors,
}

impl Belief {
    /// A belief from its parts: the model airframe, the told timing (step, delays, motor
    /// model) and the told sensors. A scenario makes its own with
    /// [`Scenario::belief`](crate::simulation::scenario::Scenario::belief); this is for a flight
    /// computer without a simulated truth (a flight log, a test of the loop alone).
    pub fn new(model: Airframe, timing: Timing, sensors: ToldSensors) -> Self {
        Belief { model, timing, sensors }
    }
    /// The model airframe (mass, inertia, allocation the controller uses).
    pub fn model(&self) -> &Airframe {
        &self.model
    }
    /// The told step, delays and motor model.
    pub fn timing(&self) -> Timing {
        self.timing
    }
    /// The told sensor noise and accelerometer delay.
    pub fn sensors(&self) -> ToldSensors {
        self.sensors
    }
}

/// What the flight computer believes about the vehicle's timing (what the loop needs to
/// know) about the vehicle's timing: the step, the sensor delays
/// and the nominal motor model.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Timing {
    /// Fixed step, s.
    pub step: f64,
    /// Sensor delays, s.
    pub delays: Delays,
    /// Motor model `2ζ`.
    pub motor_two_zeta: f64,
    /// Motor model `ω_n`, rad/s.
    pub motor_natural_frequency: f64,
}
