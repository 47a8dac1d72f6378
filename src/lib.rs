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
//! | [`simulation`] | the world (plant (1), motors, aero, wind, sensors: the truth), the flight computer (controller, reduced attitude, trajectories: built from the belief), the loop, scenarios, outputs | eq. (1), §4 |
//! | [`design`] | the design search: spin pattern, rotor tilt and reversible motors for the best worst-case control after any single loss | — |
//! | [`ftc`] | the fault-tolerant loop of Figure 1; the paper's two cases and their report | Figure 1, §4 |
//! | [`files`] | safe output files: atomic writes, a folder lock, a manifest, inputs never overwritten | — |
//! | [`text`] | how numbers are written in messages and tables | — |
//! | `campaign` (feature `campaign`) | fault campaigns: every rotor × α × onset × seed, the rows and their statistics | §4 generalised |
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
//!     .map(|(i, deg)| {
//!         Rotor::builder()
//!             .position(Vector3::new(0.45 * deg.to_radians().cos(), 0.45 * deg.to_radians().sin(), 0.0))
//!             .axis(Vector3::new(0.0, 0.0, -1.0)) // thrust up (body z points down), the default
//!             .spin(if i % 2 == 0 { Spin::Ccw } else { Spin::Cw })
//!             .thrust_coefficient(6.5e-5) // N/(rad/s)²
//!             .torque_coefficient(1.7e-6) // N·m/(rad/s)²
//!             .max_speed(625.0) // rad/s
//!             .build()
//!     })
//!     .collect::<Result<Vec<_>, _>>()?;
//! let airframe = Airframe::builder("hexarotor").mass(6.05).rotors(rotors).build()?;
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
//! | `plots` | yes | SVG plots (`simulation::output::plots`; with `formats`, `simulation::output`) | plotters (SVG backend only) |
//! | `parallel` | yes | the paper's cases in parallel (`ftc::paper`, with `formats` and `plots`) | rayon |
//! | `campaign` | yes | fault campaigns (`campaign`): the run grid, its statistics, `runs.csv` and the report with its figures, flown in parallel; implies `formats`, `plots`, `parallel` | — |
//! | `cli` | yes | the `rotor-ftc` binary; implies the five above | clap, indicatif |
//! | `proptest` | no | public strategies for downstream property tests (`rotor_ftc::proptest`) | proptest |
//! | `internals` | no | test-only entry points of the identifier for the crate's own tests and benches; no API promise | — |
//!
//! MSRV: **Rust 1.89** (`rust-version` in `Cargo.toml`) under every feature set, the math
//! core included: the crate's own code needs it for the output folder's lock
//! (`std::fs::File::try_lock`, stable since 1.89) in [`files`], which the core compiles
//! too (the scenario checks use its file-name rule). The dependencies alone need less:
//! 1.87 for the core and the default build (nalgebra 0.34), 1.88 with `proptest`.
//! `tests/msrv.rs` checks the dependencies' floors.
//!
//! ## The paper's equations, item by item
//!
//! | paper | what | item |
//! |---|---|---|
//! | eq. (1) | rigid-body model: `$\dot p = v$`, `$\dot v = g e_3 - R e_3 T/m$`, `$\dot R = R\hat\omega$`, `$M\dot\omega = \tau - \omega\times M\omega$` | [`simulation::world::plant`], [`GRAVITY`] |
//! | eq. (2) | the hat map `$\hat w u = w \times u$` | [`geometry::hat`], [`geometry::vee`] |
//! | eq. (3) | allocation matrix `$A$`, column `$i$`: `$[k_t r_i\times a_i - s_i k_d a_i;\ -k_t a_{iz}]$` | [`airframe::Airframe::allocation_matrix`], [`allocation::AllocationMatrix`] |
//! | eq. (5) | the faulty wrench `$[\tau; T] = A\Lambda_i\bar W$` | [`allocation::AllocationMatrix::with_fault_factors`] |
//! | eqs. (6)–(7) | identification model `$\dot x = a(y)\chi + b(y)$` | [`identification::RigidBodyModel`], [`identification::Regressor`] |
//! | eqs. (10)–(12) | the H∞ identifier: estimator (10), Riccati equation (11), `$\Sigma$` (12) | [`identification::estimator`], [`identification::riccati`] |
//! | eqs. (13)–(18) | rank, pairwise independence, null space and row deletion | [`allocation::assumptions::check`], [`allocation::AllocationMatrix::factorize`] |
//! | Theorem 1 | every single fault isolable | [`allocation::assumptions::AssumptionReport`] (`isolable`) |
//! | eqs. (19)–(33), Algorithm 1 | which rotor, and its factor `$\alpha_i$` | [`isolation::Isolator`] (closed form), [`isolation::isolate_reference`] (literal) |
//! | eq. (34), Remarks 4–5 | reconstruction `$\hat A = A\hat\Lambda$`, sequential faults | [`isolation::reconstruction::FaultModel`] |
//! | §4, the decision | threshold and hold time (the paper gives none) | [`isolation::monitor::FaultMonitor`]; the sequential detector [`isolation::detector::SequentialDetector`] |
//! | Figure 1 | the fault-tolerant loop | [`ftc::FaultTolerantLoop`] |
//! | §4, the simulations | motors, sensors, controller, trajectories, scenarios | [`simulation::world::motors`], [`simulation::world::sensors`], [`simulation::flight::controller`], [`simulation::flight::trajectory`], [`simulation::scenario`] |
//! | eqs. (35)–(36) | the paper's hexarotor and octorotor | [`airframe::presets`] |
//!
//! The proofs of every claim the code relies on are in `proofs/` (index `proofs/README.md`).
#![warn(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

/// Declares an item that the crate's own integration tests and benches reach but that
/// is not part of the API: `pub` with the feature `internals` (which only the crate's
/// dev-dependency on itself enables), `pub(crate)` without it.
macro_rules! internal {
    ($(#[$meta:meta])* item: $($item:tt)*) => {
        $(#[$meta])*
        #[cfg(feature = "internals")]
        #[cfg_attr(docsrs, doc(cfg(feature = "internals")))]
        pub $($item)*
        $(#[$meta])*
        #[cfg(not(feature = "internals"))]
        #[allow(dead_code)]
        pub(crate) $($item)*
    };
}

pub use geometry::GRAVITY;

pub mod airframe;
pub mod allocation;
#[cfg(feature = "campaign")]
#[cfg_attr(docsrs, doc(cfg(feature = "campaign")))]
pub mod campaign;
pub mod design;
pub mod files;
pub mod ftc;
pub mod geometry;
pub mod identification;
pub mod isolation;
#[cfg(feature = "proptest")]
#[cfg_attr(docsrs, doc(cfg(feature = "proptest")))]
pub mod proptest;
pub mod simulation;
pub mod text;

/// The linear algebra crates of the public API, re-exported so that a dependent uses
/// the same versions: `rotor_ftc::nalgebra::Vector3`, `rotor_ftc::faer::Mat`.
pub use faer;
pub use nalgebra;

/// The types of a typical use, one `use rotor_ftc::prelude::*;` away: airframe,
/// allocation matrix and checker, isolator and reconstruction, the two fault decisions
/// (the sequential detector and the paper's monitor, with their [`Declaration`](isolation::Declaration)),
/// identifier, simulator and the fault-tolerant loop, with their error types.
pub mod prelude {
    pub use crate::airframe::{Airframe, AirframeBuilder, AirframeError, Rotor, Spin};
    pub use crate::allocation::assumptions::{check, AssumptionReport};
    pub use crate::allocation::{AllocationError, AllocationMatrix, Factorization};
    pub use crate::ftc::{FaultTolerantLoop, FtcError, LoopSettings};
    pub use crate::identification::{IdentificationError, Identifier, RiccatiParams, RigidBodyModel};
    pub use crate::isolation::detector::{DetectorConfig, DetectorError, DetectorEvent, SequentialDetector};
    pub use crate::isolation::monitor::{FaultMonitor, MonitorConfig};
    pub use crate::isolation::reconstruction::FaultModel;
    pub use crate::isolation::{Declaration, Isolation, IsolationError, Isolator, IsolatorSettings, Outcome};
    pub use crate::simulation::runner::{RunOutcome, Simulation, SimulationError};
    pub use crate::simulation::scenario::{Scenario, ScenarioError};
}
