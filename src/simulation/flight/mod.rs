//! The flight computer: what runs on the vehicle, built from a [`Belief`] only (what it
//! is told), reading the world through the sensors' [`Measurement`](super::signals::Measurement)
//! alone. Nothing here names a module of [`super::world`] (`tests/module_layers.rs`).
//!
//! [`controller`] is the geometric tracking controller with its allocation,
//! [`reduced_attitude`] the law that gives up yaw after a loss of yaw authority,
//! [`reference_attitude`] the attitude a thrust direction makes and its flatness
//! feed-forward, [`trajectory`] the reference paths (hover, circle, minimum snap, the
//! paper's), [`belief`] what the flight computer is told.

pub mod belief;
pub mod controller;
pub mod reduced_attitude;
pub mod reference_attitude;
pub mod trajectory;

pub use belief::{Belief, Timing, ToldSensors};
