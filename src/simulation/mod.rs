//! The closed-loop simulator of §4, in four parts kept apart by what each is:
//!
//! - [`world`]: what the vehicle **is** and what acts on it (the truth): the rigid body
//!   of eq. (1) ([`world::plant`]), the motors with their saturation ([`world::motors`]),
//!   the aerodynamics, wind and battery, the noisy delayed sensors ([`world::sensors`]),
//!   the per-seed draws and [`world::Truth`];
//! - [`flight`]: what the flight computer **does**, built from a [`flight::Belief`] only:
//!   the geometric tracking controller and its allocation ([`flight::controller`]), the
//!   reduced-attitude law after a loss of yaw authority, and the reference trajectories
//!   ([`flight::trajectory`]);
//! - [`signals`]: what passes between the two (the sensors' [`signals::Measurement`] and
//!   its [`signals::Delays`]); the flight computer reads nothing else of the world;
//! - [`runner`]: the 1 kHz loop that joins them, with the fault-tolerance hook;
//! - [`scenario`]: what a run is **asked** (the TOML format, its validation and limits,
//!   the world presets, building the truth, the belief and the loop);
//! - [`output`]: what a run **writes** (the recorder, the output files with the features
//!   `formats` and `plots`, the SVG plots with `plots`).
//!
//! The `use` graph between these parts has no circle: `signals` below `world` and
//! `flight` (neither of which uses the other), then `runner`, `scenario`, `output`
//! (`tests/module_layers.rs` checks it file by file).
//!
//! The paths of the earlier flat layout (`simulation::world::plant`, `simulation::flight::controller`,
//! `simulation::output::record`, …) still resolve for one release, as deprecated re-exports.

pub mod flight;
pub mod output;
pub mod runner;
pub mod scenario;
pub mod signals;
pub mod world;

// The earlier flat layout's paths, kept for one release.
#[deprecated(since = "0.2.0", note = "moved to `simulation::flight::controller`")]
pub use flight::controller;
#[deprecated(since = "0.2.0", note = "moved to `simulation::flight::reduced_attitude`")]
pub use flight::reduced_attitude;
#[deprecated(since = "0.2.0", note = "moved to `simulation::flight::trajectory`")]
pub use flight::trajectory;
#[cfg(feature = "plots")]
#[cfg_attr(docsrs, doc(cfg(feature = "plots")))]
#[deprecated(since = "0.2.0", note = "moved to `simulation::output::plots`")]
pub use output::plots;
#[deprecated(since = "0.2.0", note = "moved to `simulation::output::record`")]
pub use output::record;
#[deprecated(since = "0.2.0", note = "moved to `simulation::world::aero`")]
pub use world::aero;
#[deprecated(since = "0.2.0", note = "moved to `simulation::world::battery`")]
pub use world::battery;
#[deprecated(since = "0.2.0", note = "moved to `simulation::world::motors`")]
pub use world::motors;
#[deprecated(since = "0.2.0", note = "moved to `simulation::world::plant`")]
pub use world::plant;
#[deprecated(since = "0.2.0", note = "moved to `simulation::world::sensors`")]
pub use world::sensors;
#[deprecated(since = "0.2.0", note = "moved to `simulation::world::wind`")]
pub use world::wind;
