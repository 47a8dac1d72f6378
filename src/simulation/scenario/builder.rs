//! [`ScenarioBuilder`]: a scenario in code, with a file's defaults and validation.

use nalgebra::{Rotation3, Vector3};

use super::ulog::UlogRates;
use super::validate::Checker;
use super::{FtcSettings, Mismatch, Scenario, ScenarioError};
use crate::airframe::Airframe;
use crate::isolation::detector::DetectorKind;
use crate::simulation::flight::controller::Gains;
use crate::simulation::flight::trajectory::Trajectory;
use crate::simulation::world::aero::AeroCoefficients;
use crate::simulation::world::battery::BatterySag;
use crate::simulation::world::motors::{Fault, MOTOR_NATURAL_FREQUENCY, MOTOR_TWO_ZETA};
use crate::simulation::world::plant::{Disturbance, State};
use crate::simulation::world::sensors::{Delays, InertialErrors, NoiseLevels};
use crate::simulation::world::wind::WindSettings;

/// Builds a [`Scenario`] in code with the same validation as a file
/// ([`Scenario::validate`]): a value a file may not hold is refused with the same
/// message. Unset values take the file's defaults; `airframe`, `trajectory` and
/// `duration` are required.
///
/// ```
/// use nalgebra::Vector3;
/// use rotor_ftc::airframe::presets;
/// use rotor_ftc::simulation::scenario::Scenario;
/// use rotor_ftc::simulation::flight::trajectory::Trajectory;
/// let hover = Trajectory::hover(Vector3::new(0.0, 0.0, -5.0), 0.0).unwrap();
/// let s = Scenario::builder("hover")
///     .airframe(presets::paper_hexarotor())
///     .trajectory(hover.clone())
///     .duration(2.0)
///     .build()
///     .unwrap();
/// assert_eq!(s.step, 0.001);
/// let e = Scenario::builder("hover")
///     .airframe(presets::paper_hexarotor())
///     .trajectory(hover)
///     .duration(2.0)
///     .step(0.5)
///     .build()
///     .unwrap_err();
/// assert!(e.to_string().contains("`step`: expected"), "{e}");
/// ```
#[derive(Debug, Clone)]
pub struct ScenarioBuilder {
    name: String,
    origin: String,
    pub(super) airframe: Option<Airframe>,
    trajectory: Option<Trajectory>,
    duration: Option<f64>,
    step: f64,
    seed: u64,
    output_rate: f64,
    initial: Option<State>,
    noise: NoiseLevels,
    delays: Delays,
    sensors: InertialErrors,
    mismatch: Mismatch,
    wind: WindSettings,
    aero: Option<AeroCoefficients>,
    battery: BatterySag,
    motor_two_zeta: f64,
    motor_natural_frequency: f64,
    gains: Gains,
    disturbance: Disturbance,
    ftc: FtcSettings,
    faults: Vec<Fault>,
    ulog: Option<UlogRates>,
}

impl ScenarioBuilder {
    /// Where the scenario comes from, for messages (default `scenario NAME (built in code)`).
    pub fn origin(mut self, origin: &str) -> Self {
        self.origin = origin.to_string();
        self
    }
    /// The true airframe (it must give mass and inertia).
    pub fn airframe(mut self, airframe: Airframe) -> Self {
        self.airframe = Some(airframe);
        self
    }
    /// The reference.
    pub fn trajectory(mut self, trajectory: Trajectory) -> Self {
        self.trajectory = Some(trajectory);
        self
    }
    /// Simulated duration, s.
    pub fn duration(mut self, duration: f64) -> Self {
        self.duration = Some(duration);
        self
    }
    /// Fixed step, s (default 0.001).
    pub fn step(mut self, step: f64) -> Self {
        self.step = step;
        self
    }
    /// Sensor-noise seed (default 1).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Time-series rows per second (default 100).
    pub fn output_rate(mut self, rate: f64) -> Self {
        self.output_rate = rate;
        self
    }
    /// Initial true state (default: at rest on the reference at `t = 0`, level, with its yaw).
    pub fn initial(mut self, state: State) -> Self {
        self.initial = Some(state);
        self
    }
    /// Sensor noise (default §4's).
    pub fn noise(mut self, noise: NoiseLevels) -> Self {
        self.noise = noise;
        self
    }
    /// Sensor delays (default §4's).
    pub fn delays(mut self, delays: Delays) -> Self {
        self.delays = delays;
        self
    }
    /// True inertial-sensor errors beyond §4 (default [`InertialErrors::PAPER`]).
    pub fn sensors(mut self, sensors: InertialErrors) -> Self {
        self.sensors = sensors;
        self
    }
    /// The wind (default calm).
    pub fn wind(mut self, wind: WindSettings) -> Self {
        self.wind = wind;
        self
    }
    /// The aerodynamics (default off).
    pub fn aero(mut self, aero: Option<AeroCoefficients>) -> Self {
        self.aero = aero;
        self
    }

    /// The battery sag (default none).
    pub fn battery(mut self, battery: BatterySag) -> Self {
        self.battery = battery;
        self
    }
    /// Mismatch of the controller's model, per parameter (default
    /// [`Mismatch::uniform`]`(0.8)`, §4).
    pub fn mismatch(mut self, mismatch: Mismatch) -> Self {
        self.mismatch = mismatch;
        self
    }
    /// Motor model `2ζ` and `ω_n` (rad/s) (defaults 1.414, 30).
    pub fn motor(mut self, two_zeta: f64, natural_frequency: f64) -> Self {
        self.motor_two_zeta = two_zeta;
        self.motor_natural_frequency = natural_frequency;
        self
    }
    /// Controller gains (default [`Gains::NOTES`]).
    pub fn gains(mut self, gains: Gains) -> Self {
        self.gains = gains;
        self
    }
    /// Constant disturbance (default none).
    pub fn disturbance(mut self, disturbance: Disturbance) -> Self {
        self.disturbance = disturbance;
        self
    }
    /// Fault-tolerance settings (default off, from 0 s).
    pub fn ftc(mut self, ftc: FtcSettings) -> Self {
        self.ftc = ftc;
        self
    }
    /// Also write the flight log as `flight_log.ulg` at `rates` (default: not written).
    pub fn ulog(mut self, rates: UlogRates) -> Self {
        self.ulog = Some(rates);
        self
    }
    /// Add an injected fault (rotor 0-based).
    pub fn fault(mut self, fault: Fault) -> Self {
        self.faults.push(fault);
        self
    }

    /// The scenario, validated ([`Scenario::validate`]).
    pub fn build(self) -> Result<Scenario, ScenarioError> {
        let c = Checker { origin: &self.origin };
        let airframe = self.airframe.ok_or_else(|| c.err("airframe", "an airframe (required)"))?;
        let trajectory = self.trajectory.ok_or_else(|| c.err("trajectory", "a trajectory (required)"))?;
        let duration = self.duration.ok_or_else(|| c.err("duration", "a duration in s (required)"))?;
        let initial = self.initial.unwrap_or_else(|| {
            let start = trajectory.sample(0.0);
            State {
                position: start.position,
                velocity: Vector3::zeros(),
                attitude: Rotation3::from_euler_angles(0.0, 0.0, start.yaw).into_inner(),
                angular_velocity: Vector3::zeros(),
            }
        });
        if let Some(r) = &self.ulog {
            r.check(self.step).map_err(|(key, expected)| c.err(key, expected))?;
        }
        let s = Scenario {
            name: self.name,
            origin: self.origin,
            airframe,
            trajectory,
            duration,
            step: self.step,
            seed: self.seed,
            output_rate: self.output_rate,
            initial,
            noise: self.noise,
            delays: self.delays,
            sensors: self.sensors,
            mismatch: self.mismatch,
            wind: self.wind,
            aero: self.aero,
            battery: self.battery,
            motor_two_zeta: self.motor_two_zeta,
            motor_natural_frequency: self.motor_natural_frequency,
            gains: self.gains,
            disturbance: self.disturbance,
            ftc: self.ftc,
            faults: self.faults,
            ulog: self.ulog,
        };
        s.validate()?;
        Ok(s)
    }
}

impl Scenario {
    /// A builder for a scenario named `name` (a plain name: it names the output folder),
    /// with the file's defaults and validation.
    pub fn builder(name: &str) -> ScenarioBuilder {
        ScenarioBuilder {
            name: name.to_string(),
            origin: format!("scenario {name} (built in code)"),
            airframe: None,
            trajectory: None,
            duration: None,
            step: 0.001,
            seed: 1,
            output_rate: 100.0,
            initial: None,
            noise: NoiseLevels::PAPER,
            delays: Delays::PAPER,
            sensors: InertialErrors::PAPER,
            mismatch: Mismatch::uniform(0.8),
            wind: WindSettings::CALM,
            aero: None,
            battery: BatterySag::NONE,
            motor_two_zeta: MOTOR_TWO_ZETA,
            motor_natural_frequency: MOTOR_NATURAL_FREQUENCY,
            gains: Gains::NOTES,
            disturbance: Disturbance { force: Vector3::zeros(), torque: Vector3::zeros() },
            ftc: FtcSettings { enabled: false, start_time: 0.0, detector: DetectorKind::Glr, reduced_attitude: true },
            faults: Vec::new(),
            ulog: None,
        }
    }
}
