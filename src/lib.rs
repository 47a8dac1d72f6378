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
//!
//! ## Rotor numbering: 0-based in the library, 1-based for people
//! Every rotor index the library takes or returns is **0-based**: column `i` of the
//! allocation matrix, `Outcome::Isolated { rotor }`, `Declaration.rotor`, `Fault.rotor`,
//! the rotor of a `FaultModel`, the pairs of the checker. What people read — the CLI's
//! text, JSON (`summary.json`, `report.json`, `check --json`) and CSV column names
//! (`speed_1`, `alpha_hat_1`, …) and the airframe/scenario files (`[[fault]] rotor = 1`)
//! — is **1-based**, converted once at that boundary ("rotor 1" is index 0).
//! `tests/numbering.rs` walks the writers and the public result types and checks this.
//!
//! ## Quick start
//! An airframe built in code (the paper's hexarotor, eq. 35), checked against the
//! paper's assumptions, a fault isolated from the wrench it produces (Algorithm 1),
//! and the allocation reconstructed (eq. 34):
//!
//! ```
//! use rotor_ftc::prelude::*;
//! use rotor_ftc::nalgebra::{DVector, Vector3};
//!
//! // Six rotors at radius 0.45 m, 30° off the nose, alternating spins (eq. 35).
//! let angles_deg: [f64; 6] = [30.0, -30.0, -90.0, -150.0, 150.0, 90.0];
//! let rotors = angles_deg
//!     .iter()
//!     .enumerate()
//!     .map(|(i, deg)| Rotor {
//!         position: Vector3::new(0.45 * deg.to_radians().cos(), 0.45 * deg.to_radians().sin(), 0.0),
//!         axis: Vector3::new(0.0, 0.0, -1.0), // thrust up (body z points down)
//!         spin: if i % 2 == 0 { Spin::Ccw } else { Spin::Cw },
//!         thrust_coefficient: 6.5e-5, // N/(rad/s)²
//!         torque_coefficient: 1.7e-6, // N·m/(rad/s)²
//!         min_speed: 0.0,
//!         max_speed: Some(625.0),
//!     })
//!     .collect();
//! let airframe = Airframe::new("quick start", "hexarotor", Some(6.05), None, rotors)?;
//! let a = airframe.allocation_matrix(); // A, eq. (3)
//!
//! // Theorem 1: surjective and pairwise independent columns => every single fault isolable.
//! let report = check(&a)?;
//! assert!(report.isolable && report.surjective && report.rank == 4);
//!
//! // Rotor index 1 ("rotor 2" for people) keeps 40 % of its effect.
//! let commanded = [1.5e5; 6]; // W̄, rad²/s²
//! let mut actual = commanded;
//! actual[1] *= 0.4;
//! let wrench = a.to_nalgebra() * DVector::from_row_slice(&actual); // χ = A Λ W̄ (eq. 5)
//! let isolator = Isolator::new(&a)?;
//! let mut out = isolator.new_result();
//! isolator.isolate(&commanded, &[wrench[0], wrench[1], wrench[2], wrench[3]], &mut out)?;
//! let (rotor, alpha) = out.isolated().expect("a single fault of an isolable airframe");
//! assert_eq!(rotor, 1);
//! assert!((alpha - 0.4).abs() < 1e-9);
//!
//! // Â = A Λ̂ (eq. 34) explains the faulty wrench from the commanded effect.
//! let mut model = FaultModel::new(&a)?;
//! model.apply(rotor, alpha)?;
//! let explained = model.matrix().to_nalgebra() * DVector::from_row_slice(&commanded);
//! assert!((explained - wrench).norm() <= 1e-9 * wrench.norm());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Features
//! | feature | default | what it adds | dependencies |
//! |---|---|---|---|
//! | (none) | — | the math core: airframe (in code, presets, PX4 parameters), allocation, isolation, identification, the simulator and the FTC loop | faer, nalgebra, thiserror; rand, rand_distr (seeded sensor noise) |
//! | `serde` | yes | `Serialize`/`Deserialize` on the result types | serde |
//! | `formats` | yes | TOML airframes (`airframe::file`) and scenarios (`simulation::scenario::Scenario::load`), CSV flight logs (`identification::log`), JSON summaries; implies `serde` | toml, csv, serde_json |
//! | `plots` | yes | SVG plots (`simulation::plots`; with `formats`, `simulation::output`) | plotters (SVG backend only) |
//! | `parallel` | yes | the paper's cases in parallel (`ftc::paper`, with `formats` and `plots`) | rayon |
//! | `cli` | yes | the `rotor-ftc` binary; implies the four above | clap, indicatif |
//! | `proptest` | no | public strategies for downstream property tests (`rotor_ftc::proptest`) | proptest |
//!
//! MSRV: Rust 1.87 (`rust-version` in `Cargo.toml`; 1.88 with the `proptest` feature), the
//! highest `rust-version` among the locked dependencies (checked by `tests/msrv.rs`).
#![warn(missing_docs)]

/// Standard gravity `g` of eq. (1), m/s², along world `+z` (which points down).
pub const GRAVITY: f64 = 9.80665;

pub mod airframe;
pub mod allocation;
#[cfg(feature = "campaign")]
pub mod campaign;
pub mod files;
pub mod ftc;
pub mod geometry;
pub mod identification;
pub mod isolation;
#[cfg(feature = "proptest")]
pub mod proptest;
pub mod simulation;

/// The linear algebra crates of the public API, re-exported so that a dependent uses
/// the same versions: `rotor_ftc::nalgebra::Vector3`, `rotor_ftc::faer::Mat`.
pub use faer;
pub use nalgebra;

/// The types of a typical use, one `use rotor_ftc::prelude::*;` away: airframe,
/// allocation matrix and checker, isolator and reconstruction, identifier, simulator
/// and the fault-tolerant loop, with their error types.
pub mod prelude {
    pub use crate::airframe::{Airframe, AirframeError, Rotor, Spin};
    pub use crate::allocation::assumptions::{check, AssumptionReport};
    pub use crate::allocation::{AllocationError, AllocationMatrix, Factorization};
    pub use crate::ftc::{FaultTolerantLoop, FtcError, LoopSettings};
    pub use crate::identification::{IdentificationError, Identifier, RiccatiParams, RigidBodyModel};
    pub use crate::isolation::monitor::{Declaration, FaultMonitor, MonitorConfig};
    pub use crate::isolation::reconstruction::FaultModel;
    pub use crate::isolation::{Isolation, IsolationError, Isolator, IsolatorSettings, Outcome};
    pub use crate::simulation::runner::{RunOutcome, Simulation, SimulationError};
    pub use crate::simulation::scenario::{Scenario, ScenarioError};
}
