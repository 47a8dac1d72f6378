//! The signals between the simulated vehicle and its flight computer: what the sensors
//! deliver at each step ([`Measurement`]) and how late ([`Delays`]). The world's
//! sensors ([`super::world::sensors`]) make them; the flight computer
//! ([`super::flight`]) reads them and nothing else of the world.

use nalgebra::{Matrix3, Vector3};

/// Delay of each channel, s.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Delays {
    /// On `ω`, s.
    pub angular_velocity: f64,
    /// On `R`, s.
    pub attitude: f64,
    /// On `v`, s.
    pub velocity: f64,
    /// On `p`, s.
    pub position: f64,
}

impl Delays {
    /// The delays of §4.
    pub const PAPER: Delays = Delays { angular_velocity: 0.02, attitude: 0.02, velocity: 0.1, position: 0.1 };
    /// No delay.
    pub const NONE: Delays = Delays { angular_velocity: 0.0, attitude: 0.0, velocity: 0.0, position: 0.0 };
}

/// What the controller (and the fault-tolerance loop) sees at one step: the noisy,
/// delayed readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time at which the reading is delivered, s (the samples are older by the delays).
    pub time: f64,
    /// `ω̃`, rad/s (body).
    pub angular_velocity: Vector3<f64>,
    /// `R̃ ∈ SO(3)`.
    pub attitude: Matrix3<f64>,
    /// `ṽ`, m/s (world).
    pub velocity: Vector3<f64>,
    /// `p̃`, m (world).
    pub position: Vector3<f64>,
    /// `f̃`, m/s² (body): the accelerometer's specific force `Rᵀ(v̇ − g e₃)` with its
    /// bias and noise, delayed (module docs).
    pub specific_force: Vector3<f64>,
}
