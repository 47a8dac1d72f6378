//! The simulated world: what the vehicle is and what acts on it, built from a
//! [`Truth`] only (the table of [`truth`]). Nothing here is read by the flight computer
//! ([`super::flight`]) except through the sensors' [`Measurement`](super::signals::Measurement).
//!
//! [`plant`] is eq. (1) and its integrator, [`motors`] the rotors' second-order
//! response, saturation and faults, [`aero`] the aerodynamic wrench, [`wind`] mean wind,
//! Dryden turbulence and gusts, [`battery`] the thrust sag, [`sensors`] the noisy,
//! delayed, biased readings, [`draws`] the per-seed random streams and manufacturing
//! draws, [`truth`] what the plant is.

pub mod aero;
pub mod battery;
pub mod draws;
pub mod motors;
pub mod plant;
pub mod sensors;
pub mod truth;
pub mod wind;

pub use draws::{world_rng, Stream, VehicleDraws};
pub use truth::{MotorModel, Truth};

// The earlier layout's paths of the belief and the presets, kept for one release.
#[deprecated(since = "0.2.0", note = "moved to `simulation::flight::Belief`")]
pub use crate::simulation::flight::Belief;
#[deprecated(since = "0.2.0", note = "moved to `simulation::flight::Timing`")]
pub use crate::simulation::flight::Timing;
#[deprecated(since = "0.2.0", note = "moved to `simulation::flight::ToldSensors`")]
pub use crate::simulation::flight::ToldSensors;
#[deprecated(since = "0.2.0", note = "moved to `simulation::scenario::WorldPreset`")]
pub use crate::simulation::scenario::WorldPreset;
