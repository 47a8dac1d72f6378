//! Building the closed loop from a scenario: the plant from the truth, the flight
//! computer from the belief ([`crate::simulation::world`]).

use super::{Scenario, ScenarioError};
use crate::airframe::Airframe;
use crate::identification::RigidBodyModel;
use crate::simulation::flight::controller::Controller;
use crate::simulation::flight::trajectory::Trajectory;
use crate::simulation::flight::Timing;
use crate::simulation::flight::{Belief, ToldSensors};
use crate::simulation::runner::{Aerodynamics, FaultTolerance, Simulation, SimulationParts};
use crate::simulation::world::motors::{MotorError, Motors};
use crate::simulation::world::sensors::{Delays, Sensors};
use crate::simulation::world::wind::Wind;
use crate::simulation::world::{MotorModel, Truth, VehicleDraws};

impl Scenario {
    /// The airframe as the controller (and the identifier) believe it: each parameter
    /// scaled by its `[mismatch]` factor (`airframe.scaled(factor)` when uniform).
    pub fn model_airframe(&self) -> Airframe {
        let m = &self.mismatch;
        self.airframe.scaled_parameters(m.mass, m.inertia, m.thrust_coefficient, m.torque_coefficient)
    }

    /// What the plant is: the nominal airframe with this seed's manufacturing draws
    /// (`[mismatch] rotor_spread`, `com_offset`), the true motor model, sensors and
    /// disturbance (the scenario's `[motor]`, `[noise]`, `[delays]`, `[sensors]`,
    /// `[disturbance]`), the wind, the aerodynamics and the battery sag. Deterministic in
    /// the seed.
    pub fn truth(&self) -> Truth {
        let m = &self.mismatch;
        let draws = VehicleDraws::draw(self.seed, self.airframe.rotor_count(), m.rotor_spread, m.com_offset);
        Truth {
            airframe: draws.apply(&self.airframe),
            draws,
            motor: MotorModel { two_zeta: self.motor_two_zeta, natural_frequency: self.motor_natural_frequency },
            noise: self.noise,
            delays: self.delays,
            inertial: self.sensors,
            disturbance: self.disturbance,
            wind: self.wind,
            aero: self.aero,
            battery: self.battery,
        }
    }

    /// What the flight computer is told: the model airframe ([`Scenario::model_airframe`]),
    /// the step, the delays with the gyro's `+ gyro_delay` (held at 0 or more), the motor
    /// model with `ω_n × motor_bandwidth`, the gyro noise `× gyro_noise` and the
    /// accelerometer's noise and delay. It never depends on the manufacturing draws.
    ///
    /// ```
    /// use rotor_ftc::ftc::{FaultTolerantLoop, LoopSettings};
    /// use rotor_ftc::simulation::scenario::Scenario;
    /// let s = Scenario::load("paper-case1").unwrap();
    /// let belief = s.belief();
    /// assert!(FaultTolerantLoop::new(&belief, LoopSettings::tuned(5.0)).is_ok());
    /// ```
    pub fn belief(&self) -> Belief {
        let m = &self.mismatch;
        let d = self.delays;
        let timing = Timing {
            step: self.step,
            delays: Delays { angular_velocity: (d.angular_velocity + m.gyro_delay).max(0.0), ..d },
            motor_two_zeta: self.motor_two_zeta,
            motor_natural_frequency: self.motor_natural_frequency * m.motor_bandwidth,
        };
        let told = ToldSensors {
            gyro_noise: self.noise.angular_velocity * m.gyro_noise,
            accelerometer_noise: self.sensors.accelerometer_noise,
            accelerometer_delay: self.sensors.accelerometer_delay,
        };
        Belief::new(self.model_airframe(), timing, told)
    }

    /// Assemble the closed loop with the fault-tolerance hook `ftc`, after
    /// [`validate`](Self::validate) (the fields are public, so they are checked again):
    /// the rigid body, the true allocation, the motors and the sensors from
    /// [`Scenario::truth`]; the controller from [`Scenario::belief`].
    pub fn build<F: FaultTolerance>(&self, ftc: F) -> Result<Simulation<Trajectory, F>, ScenarioError> {
        self.validate()?;
        let truth = self.truth();
        let belief = self.belief();
        let origin = self.origin.clone();
        let field = |e: MotorError| ScenarioError::Field {
            origin: origin.clone(),
            field: "motor".into(),
            expected: e.to_string(),
        };
        // Invariant: `validate` refused airframes without mass and inertia, and
        // `Airframe::builder` (every airframe's validation) guarantees a positive mass and a positive definite inertia.
        let true_airframe = truth.airframe();
        let (mass, inertia) = match (true_airframe.mass(), true_airframe.inertia()) {
            (Some(m), Some(j)) => (m, j),
            _ => return Err(self.missing_body()),
        };
        let body = RigidBodyModel::new(mass, inertia).map_err(|_| self.missing_body())?;
        let (min, max) = self.speed_limits(true_airframe)?;
        let motor = truth.motor();
        let motors = Motors::new(
            min.clone(),
            max.clone(),
            self.step,
            motor.two_zeta,
            motor.natural_frequency,
            self.faults.clone(),
        )
        .and_then(|m| m.with_battery(truth.battery()))
        .map_err(field)?;
        let model = belief.model();
        let (model_min, model_max) = self.speed_limits(model)?;
        let (model_mass, model_inertia) = match (model.mass(), model.inertia()) {
            (Some(m), Some(j)) => (m, j),
            _ => return Err(self.missing_body()),
        };
        let controller =
            Controller::new(model_mass, model_inertia, model.allocation_matrix(), &model_min, &model_max, self.gains)
                .map_err(|source| ScenarioError::Allocation { origin: self.origin.clone(), source })?;
        let sensors = Sensors::with_errors(truth.noise(), truth.delays(), truth.inertial(), self.step, self.seed)
            .map_err(|e| ScenarioError::Field {
                origin: self.origin.clone(),
                field: "delays".into(),
                expected: e.to_string(),
            })?;
        Ok(Simulation::new(SimulationParts {
            body,
            true_allocation: true_airframe.allocation_matrix(),
            motors,
            sensors,
            controller,
            reference: self.trajectory.clone(),
            ftc,
            disturbance: truth.disturbance(),
            step: self.step,
            initial: self.initial,
            wind: Wind::new(truth.wind(), self.step, self.seed),
            aero: truth.aero().map(|coefficients| Aerodynamics {
                coefficients,
                positions: true_airframe.rotors().iter().map(|r| r.position).collect(),
            }),
        }))
    }

    /// Each rotor's `[min_speed, max_speed]`, rad/s.
    fn speed_limits(&self, airframe: &Airframe) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
        let min: Vec<f64> = airframe.rotors().iter().map(|r| r.min_speed).collect();
        let max: Vec<f64> = airframe
            .effect_limits()
            .map_err(|e| ScenarioError::Field {
                origin: self.origin.clone(),
                field: "airframe".into(),
                expected: format!("an airframe with speed limits ({e})"),
            })?
            .iter()
            .map(|[_, hi]| hi.sqrt())
            .collect();
        Ok((min, max))
    }

    pub(super) fn missing_body(&self) -> ScenarioError {
        ScenarioError::Field {
            origin: self.origin.clone(),
            field: "airframe".into(),
            expected: "an airframe with a positive mass and a positive definite inertia".into(),
        }
    }
}
