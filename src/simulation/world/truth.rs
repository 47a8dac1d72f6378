//! The simulated world, in two halves kept apart by type:
//!
//! - [`Truth`]: what the plant *is* — the true airframe (each rotor's own `k_t`, `k_d`,
//!   the rotors' positions about the true centre of mass), the true motor model, the
//!   true sensor noise and delays. Only [`Scenario::build`](crate::simulation::scenario::Scenario::build)
//!   reads it, to make the plant, motors and sensors.
//! - [`Belief`](crate::simulation::flight::Belief): what the flight computer is *told* — the model airframe
//!   (`factor × nominal`), the told delays, motor model and sensor noise. The controller,
//!   the allocation, the identifier and the fault decision are built from it only
//!   ([`FaultTolerantLoop::new`](crate::ftc::FaultTolerantLoop::new) takes a `&Belief`).
//!
//! Neither converts into the other, and a `Truth` cannot be made outside this crate: a
//! scenario makes both from its nominal values and its `[mismatch]` table
//! ([`Scenario::truth`](crate::simulation::scenario::Scenario::truth),
//! [`Scenario::belief`](crate::simulation::scenario::Scenario::belief)). A `Truth` handed to the
//! loop does not compile:
//!
//! ```compile_fail
//! use rotor_ftc::ftc::{FaultTolerantLoop, LoopSettings};
//! use rotor_ftc::simulation::scenario::Scenario;
//! let s = Scenario::load("paper-case1").unwrap();
//! let truth = s.truth();
//! let _ = FaultTolerantLoop::new(&truth, LoopSettings::tuned(5.0));
//! ```
//!
//! ## The mismatch (`[mismatch]`)
//! With the nominal airframe `N` (the airframe file) and the nominal sensors and motor
//! (the `[noise]`, `[delays]`, `[motor]` tables):
//!
//! | key | the belief | the truth |
//! |---|---|---|
//! | `mass`, `inertia`, `thrust_coefficient`, `torque_coefficient` (or `factor`) | factor × N | N |
//! | `rotor_spread` = σ | N | rotor i: `k_t,i = k_t (1 + σ ε_i)`, `k_d,i = k_d (1 + σ η_i)` |
//! | `com_offset` = σ (m) | rotors at `r_i` about the CoM | CoM at `c ~ N(0, σ² I)`: rotors at `r_i − c` |
//! | `motor_bandwidth` = b | `ω_n,model = b ω_n` | `ω_n` |
//! | `gyro_delay` = δ (s) | `d_ω + δ` | `d_ω` |
//! | `gyro_noise` = g | `σ_ω,model = g σ_ω` | `σ_ω` |
//!
//! `ε_i, η_i ~ N(0, 1)` clipped to `[−3, 3]` (so a factor stays ≥ `1 − 3 σ_max` = 0.1
//! with the limit `rotor_spread ≤ 0.3`), and `c`, are drawn from their own seeded stream
//! ([`world_rng`](super::draws::world_rng) of the scenario's seed): the same seed gives the same vehicle, and the
//! sensor-noise stream of §4 is not touched, so a scenario without spread flies as before
//! to the bit. The inertia about the displaced centre of mass is kept (a 3 mm offset on
//! the 6 kg hexarotor changes it by `m |c|² ≈ 5·10⁻⁵` kg·m², 0.02 %).

use super::aero::AeroCoefficients;
use super::battery::BatterySag;
use super::draws::VehicleDraws;
use super::plant::Disturbance;
use super::sensors::{Delays, InertialErrors, NoiseLevels};
use super::wind::WindSettings;
use crate::airframe::Airframe;

/// The motor model `ω_n² / (s² + 2ζ ω_n s + ω_n²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct MotorModel {
    /// `2ζ`.
    pub two_zeta: f64,
    /// `ω_n`, rad/s.
    pub natural_frequency: f64,
}

/// What the plant is (module docs). Made only by a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub(crate) airframe: Airframe,
    pub(crate) draws: VehicleDraws,
    pub(crate) motor: MotorModel,
    pub(crate) noise: NoiseLevels,
    pub(crate) delays: Delays,
    pub(crate) inertial: InertialErrors,
    pub(crate) disturbance: Disturbance,
    pub(crate) wind: WindSettings,
    pub(crate) aero: Option<AeroCoefficients>,
    pub(crate) battery: BatterySag,
}

impl Truth {
    /// The true airframe (per-rotor coefficients, hubs about the true centre of mass).
    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }
    /// The manufacturing draws that made it from the nominal airframe.
    pub fn draws(&self) -> &VehicleDraws {
        &self.draws
    }
    /// The true motor model.
    pub fn motor(&self) -> MotorModel {
        self.motor
    }
    /// The true sensor noise of §4's channels.
    pub fn noise(&self) -> NoiseLevels {
        self.noise
    }
    /// The true sensor delays.
    pub fn delays(&self) -> Delays {
        self.delays
    }
    /// The true inertial-sensor errors (`[sensors]`).
    pub fn inertial(&self) -> InertialErrors {
        self.inertial
    }
    /// The constant disturbance.
    pub fn disturbance(&self) -> Disturbance {
        self.disturbance
    }
    /// The wind.
    pub fn wind(&self) -> WindSettings {
        self.wind
    }
    /// The aerodynamic coefficients (`None`: off).
    pub fn aero(&self) -> Option<AeroCoefficients> {
        self.aero
    }
    /// The battery sag (the flight computer is not told).
    pub fn battery(&self) -> BatterySag {
        self.battery
    }
}
