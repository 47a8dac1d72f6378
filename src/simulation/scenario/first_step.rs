//! A scenario that validates but cannot be flown: its state is not finite after the
//! first step (an extreme believed model, `mismatch.thrust_coefficient = 1e-300`, puts
//! an overflow into the controller's allocation). [`Scenario::check_first_step`] flies
//! that one step before anything is written, and names the key whose default makes it
//! finite.

use nalgebra::Vector3;

use super::{Scenario, ScenarioError};
use crate::simulation::flight::controller::Gains;
use crate::simulation::runner::NoFaultTolerance;
use crate::simulation::world::motors::{MOTOR_NATURAL_FREQUENCY, MOTOR_TWO_ZETA};

/// A scenario key and how to put it back to its default (a perfect model for the
/// mismatch factors).
type Reset = (&'static str, fn(&mut Scenario));

/// The keys tried, in the order they are named.
const RESETS: [Reset; 20] = [
    ("mismatch.factor", |s| {
        let m = &mut s.mismatch;
        (m.mass, m.inertia, m.thrust_coefficient, m.torque_coefficient) = (1.0, 1.0, 1.0, 1.0);
    }),
    ("mismatch.mass", |s| s.mismatch.mass = 1.0),
    ("mismatch.inertia", |s| s.mismatch.inertia = 1.0),
    ("mismatch.thrust_coefficient", |s| s.mismatch.thrust_coefficient = 1.0),
    ("mismatch.torque_coefficient", |s| s.mismatch.torque_coefficient = 1.0),
    ("mismatch.motor_bandwidth", |s| s.mismatch.motor_bandwidth = 1.0),
    ("gains.position", |s| s.gains.position = Gains::NOTES.position),
    ("gains.velocity", |s| s.gains.velocity = Gains::NOTES.velocity),
    ("gains.attitude", |s| s.gains.attitude = Gains::NOTES.attitude),
    ("gains.rate", |s| s.gains.rate = Gains::NOTES.rate),
    ("gains.max_acceleration_g", |s| s.gains.max_acceleration_g = Gains::NOTES.max_acceleration_g),
    ("gains.max_error_speed", |s| s.gains.max_error_speed = Gains::NOTES.max_error_speed),
    ("gains.min_thrust_fraction", |s| s.gains.min_thrust_fraction = Gains::NOTES.min_thrust_fraction),
    ("motor.two_zeta", |s| s.motor_two_zeta = MOTOR_TWO_ZETA),
    ("motor.natural_frequency", |s| s.motor_natural_frequency = MOTOR_NATURAL_FREQUENCY),
    ("initial.velocity", |s| s.initial.velocity = Vector3::zeros()),
    ("initial.angular_velocity", |s| s.initial.angular_velocity = Vector3::zeros()),
    ("disturbance.force", |s| s.disturbance.force = Vector3::zeros()),
    ("disturbance.torque", |s| s.disturbance.torque = Vector3::zeros()),
    ("aero", |s| s.aero = None),
];

impl Scenario {
    /// Fly the first step (baseline controller, no fault tolerance: the loop acts only
    /// later) and refuse the scenario ([`ScenarioError::NotFlyable`]) when the state is
    /// not finite after it, naming the keys whose default alone makes that step finite.
    /// Cheap (one step, and a few more only on failure); `simulate` and `campaign` call
    /// it before writing anything, so such a scenario leaves no file, row or folder.
    pub fn check_first_step(&self) -> Result<(), ScenarioError> {
        if self.first_step_is_finite()? {
            return Ok(());
        }
        let m = &self.mismatch;
        // The four model factors alike are the `factor` shorthand: named as such, not
        // one by one (and a non-uniform set one by one, not as `factor`).
        let uniform =
            [m.inertia, m.thrust_coefficient, m.torque_coefficient].iter().all(|x| x.to_bits() == m.mass.to_bits());
        let shorthand = |key: &str| {
            matches!(
                key,
                "mismatch.mass" | "mismatch.inertia" | "mismatch.thrust_coefficient" | "mismatch.torque_coefficient"
            )
        };
        let mut culprits = Vec::new();
        for (key, reset) in RESETS {
            if (uniform && shorthand(key)) || (!uniform && key == "mismatch.factor") {
                continue;
            }
            let mut s = self.clone();
            reset(&mut s);
            if s.first_step_is_finite().unwrap_or(false) {
                culprits.push(format!("`{key}`"));
            }
        }
        Err(ScenarioError::NotFlyable { origin: self.origin.clone(), step: self.step, culprits: culprits.join(", ") })
    }

    fn first_step_is_finite(&self) -> Result<bool, ScenarioError> {
        let mut sim = self.build(NoFaultTolerance)?;
        Ok(sim.step().is_ok() && sim.state().is_finite() && sim.position_error().is_finite())
    }
}
