//! The scenario's `[ulog]` table: at which rates `simulate` writes its flight log as a
//! PX4 ULog (`flight_log.ulg`, written by [`crate::simulation::output::ulog_log`] with the
//! features `formats` and `plots`), and how uneven the steps are.

/// The topic rates of `flight_log.ulg`, Hz, and the step jitter (the writer's docs, `simulation::output::ulog_log`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UlogRates {
    /// `vehicle_angular_velocity` and `sensor_combined`: the rows of a reader.
    pub rate: f64,
    /// `vehicle_attitude`.
    pub attitude_rate: f64,
    /// `vehicle_local_position`.
    pub velocity_rate: f64,
    /// `actuator_motors` and `actuator_outputs`.
    pub motor_rate: f64,
    /// `ε ∈ [0, 0.5]`: each step is `(1 + ε U(−1, 1)) / rate`, rounded up to whole
    /// simulation steps.
    pub jitter: f64,
}

impl UlogRates {
    /// Every topic at `rate`, no jitter.
    pub fn uniform(rate: f64) -> UlogRates {
        UlogRates { rate, attitude_rate: rate, velocity_rate: rate, motor_rate: rate, jitter: 0.0 }
    }

    /// `Err((key, expected))` for the first setting out of range with simulation step `step`:
    /// rates in (0, 1/step], jitter in [0, 0.5].
    pub fn check(&self, step: f64) -> Result<(), (&'static str, String)> {
        let max = 1.0 / step * (1.0 + 1e-9);
        for (key, r) in [
            ("ulog.rate", self.rate),
            ("ulog.attitude_rate", self.attitude_rate),
            ("ulog.velocity_rate", self.velocity_rate),
            ("ulog.motor_rate", self.motor_rate),
        ] {
            if !(r.is_finite() && r > 0.0 && r <= max) {
                return Err((
                    key,
                    format!("a rate in (0, {}] Hz (one sample a simulation step at most), got {r}", 1.0 / step),
                ));
            }
        }
        if !(0.0..=0.5).contains(&self.jitter) {
            return Err(("ulog.jitter", format!("a fraction of the step in [0, 0.5], got {}", self.jitter)));
        }
        Ok(())
    }
}
