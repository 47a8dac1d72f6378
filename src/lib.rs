//! # rotor-ftc
//!
//! Fault-tolerant control of multirotor aircraft with redundant actuators, after
//! Yu and Dong, *Global Fault-Tolerant Control of Underactuated Aerial Vehicles with
//! Redundant Actuators*, Int. J. Aerospace Eng. 2019 (doi 10.1155/2019/9754981).
//!
//! The modules follow the method:
//!
//! | module | what | paper |
//! |---|---|---|
//! | [`airframe`] | rotors, mass, inertia; presets and TOML/PX4 files | §2.1, §4 |
//! | [`allocation`] | the allocation matrix `A`, its null space and pseudo-inverse, the assumption checker | eqs. (3), (13)–(18) |
//! | [`isolation`] | Algorithm 1: which rotor lost effectiveness and by how much | eqs. (19)–(34) |
//! | [`identification`] | the H∞ identifier of thrust and torque | eqs. (6)–(12) |
//! | [`simulation`] | plant (1), motors, sensors, controller, trajectories, scenarios | eq. (1), §4 |
//! | [`ftc`] | the fault-tolerant loop of Figure 1; the paper's two cases and their report | Figure 1, §4 |
//! | [`files`] | safe output files: atomic writes, a folder lock, a manifest, inputs never overwritten | — |
//! | [`campaign`] | fault campaigns: every rotor × α × onset × seed, the rows and their statistics | §4 generalised |
//!
//! Conventions: world frame z down (gravity `+z`), body frame front-right-down,
//! SI units, actuator effect `W_i` = squared rotor speed (rad²/s²).
#![warn(missing_docs)]

/// Standard gravity `g` of eq. (1), m/s², along world `+z` (which points down).
pub const GRAVITY: f64 = 9.80665;

pub mod airframe;
pub mod allocation;
pub mod campaign;
pub mod files;
pub mod ftc;
pub mod geometry;
pub mod identification;
pub mod isolation;
pub mod simulation;
