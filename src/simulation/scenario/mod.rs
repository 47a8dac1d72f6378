//! Scenario files: everything a run needs, in TOML, read strictly (an unknown key or a
//! bad value is an error naming the file and the field).
//!
//! ```toml
//! name = "hover-demo"          # optional; default: the file's stem
//! airframe = "paper-hexarotor" # a preset, or a path relative to this file
//! duration = 20.0              # s
//! step = 0.001                 # s (default 0.001)
//! seed = 1                     # sensor-noise seed (default 1)
//! output_rate = 100.0          # rows of timeseries.csv per second (default 100)
//! world = "paper"              # or "realistic": the defaults of [mismatch], [sensors], [wind],
//!                              # [aero], [battery], gains.yaw_last (simulation::scenario::WorldPreset);
//!                              # every key still wins
//!
//! [trajectory]                 # kind = hover | circle | minimum-snap | paper-case1 | paper-case2
//! kind = "hover"
//! position = [0.0, 0.0, -5.0]  # m, z down
//! yaw_deg = 0.0
//!
//! [initial]                    # all optional; position defaults to the reference at t = 0
//! position = [0.0, 0.0, 0.0]
//! velocity = [0.0, 0.0, 0.0]
//! attitude_deg = [0.0, 0.0, 0.0]     # roll, pitch, yaw (Z-Y-X); or `rotation = [[..],[..],[..]]`
//!                                    # (rows; orthonormal to 1e-6, then put exactly on SO(3))
//! angular_velocity = [0.0, 0.0, 0.0] # rad/s, body
//!
//! [noise]          # standard deviations; defaults = §4 (0.001, 0.01, 0.02, 0.1); 0 turns a channel off
//! [delays]         # s; defaults = §4 (0.02, 0.02, 0.1, 0.1)
//! [mismatch]       # factor = 0.8 (default): the controller's model is airframe.scaled(factor);
//!                  # or per parameter (model = factor × nominal; each defaults to `factor`):
//!                  # mass, inertia, thrust_coefficient, torque_coefficient; and
//!                  # rotor_spread, com_offset (per-seed truth), motor_bandwidth,
//!                  # gyro_delay, gyro_noise (told ≠ true), see crate::simulation::world
//! [sensors]        # gyro_bias, gyro_bias_walk, vibration, accelerometer_noise,
//!                  # accelerometer_bias, accelerometer_delay (crate::simulation::world::sensors)
//! [wind]           # mean, direction_deg, turbulence, altitude, gust_amplitude,
//!                  # gust_duration, gust_interval (crate::simulation::world::wind)
//! [aero]           # enabled; body_drag, rotor_drag, rotor_drag_axial, translational_lift,
//!                  # flapping, hub_height replace the airframe's (crate::airframe::aero)
//! [battery]        # sag, over: thrust fraction lost over seconds (crate::simulation::world::battery)
//! [motor]          # two_zeta = 1.414, natural_frequency = 30.0 (defaults)
//! [gains]          # position = 4, velocity = 3, attitude = 36, rate = 9.6, max_acceleration_g = 0.5,
//!                  # max_error_speed = 5.0, min_thrust_fraction = 0.25, yaw_last = false
//! [disturbance]    # force = [0,0,0] (N, world), torque = [0,0,0] (N m, body); default none
//! [ftc]            # enabled = false, start_time = 0.0, detector = "glr" | "paper",
//!                  # reduced_attitude = true (give up yaw when the loss leaves no yaw authority) (defaults)
//!
//! [ulog]           # optional: also write flight_log.ulg (PX4 ULog), rate = Hz of the rate topics;
//!                  # attitude_rate, velocity_rate, motor_rate (default: rate), jitter = 0.0
//!                  # (crate::simulation::output::ulog_log)
//!
//! [[fault]]        # any number; rotor is 1-based
//! rotor = 1
//! alpha = 0.3
//! time = 10.0
//! ```
//!
//! The trajectory kinds: `hover` (`position`, `yaw_deg`); `circle` (`center`,
//! `radius`, `angular_rate` rad/s, `phase_deg`, `yaw_deg`); `minimum-snap`
//! (`waypoints`, and either `segment_times` or `total_time` with
//! `allocation = "minimum-snap-cost" | "distance"`, `yaw_deg`); `paper-case1` and
//! `paper-case2` (no fields: the paper's paths, see [`super::flight::trajectory`]).
//! The built-in scenarios (`BUILT_IN`, feature `formats`) ship under `scenarios/` and are selectable by name.

// Without `formats`, only the validated `Scenario` and its `build` remain (no TOML).
#![cfg_attr(not(feature = "formats"), allow(unused_imports, dead_code))]

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use super::flight::controller::Gains;
use super::flight::trajectory::{ReferencePoint, Trajectory};
use super::runner::Reference;
use super::world::aero::AeroCoefficients;
use super::world::battery::BatterySag;
use super::world::motors::Fault;
use super::world::plant::{Disturbance, State};
use super::world::sensors::{Delays, InertialErrors, NoiseLevels};
use super::world::wind::WindSettings;
use crate::airframe::{Airframe, AirframeError};
use crate::allocation::AllocationError;
use crate::isolation::detector::DetectorKind;

mod build;
mod builder;
#[cfg(feature = "formats")]
mod file;
mod first_step;
pub mod presets;
pub mod ulog;
mod validate;

pub use builder::ScenarioBuilder;
/// How a `--set` override's text is read (campaigns compare sweep values this way).
#[cfg(feature = "campaign")]
pub(crate) use file::override_value;
pub use presets::WorldPreset;
pub use validate::limits;

#[cfg(feature = "formats")]
/// The built-in scenarios: `(name, file text)`.
pub const BUILT_IN: [(&str, &str); 2] = [
    ("paper-case1", include_str!("../../../scenarios/paper-case1.toml")),
    ("paper-case2", include_str!("../../../scenarios/paper-case2.toml")),
];

/// Why a scenario could not be read or built. Messages name the file and the field.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{origin}: cannot read the file: {message}")]
    Io {
        /// The path.
        origin: String,
        /// The system's message.
        message: String,
    },
    /// Not valid TOML, an unknown key, or a value of the wrong type.
    #[error("{origin}: {message}")]
    Syntax {
        /// The path.
        origin: String,
        /// The TOML parser's message (with the line and the key).
        message: String,
    },
    /// A field with a bad value.
    #[error("{origin}: `{field}`: expected {expected}")]
    Field {
        /// The path.
        origin: String,
        /// The field, e.g. `noise.position` or `fault[2].rotor`.
        field: String,
        /// What was expected and what was found.
        expected: String,
    },
    /// Neither a built-in scenario nor an existing file.
    #[error("`{name}` is neither a built-in scenario ({names}) nor an existing file")]
    Unknown {
        /// What was given.
        name: String,
        /// The built-in names.
        names: String,
    },
    /// The airframe could not be loaded.
    #[error("{origin}: `airframe`: {source}")]
    Airframe {
        /// The scenario path.
        origin: String,
        /// Why.
        source: AirframeError,
    },
    /// The allocation matrix could not be factorised.
    #[error("{origin}: `airframe`: {source}")]
    Allocation {
        /// The scenario path.
        origin: String,
        /// Why.
        source: AllocationError,
    },
    /// The scenario validates, but its state is not finite after the first step
    /// ([`Scenario::check_first_step`]).
    #[error("{origin}: the state is not finite after the first step ({step} s), so the run cannot be flown; {}", if culprits.is_empty() { "no single key's default makes it finite: check the believed model (`mismatch.*`), `gains.*`, `motor.*`, `initial.*` and `disturbance.*`".to_string() } else { format!("set back to its default, {culprits} makes it finite: the value given is beyond what the model can fly") })]
    NotFlyable {
        /// The scenario.
        origin: String,
        /// The step, s.
        step: f64,
        /// The keys whose default alone makes the first step finite, quoted, comma-separated.
        culprits: String,
    },
    /// A `--set KEY=VALUE` override made the scenario invalid (the error it caused).
    #[error("--set {key}={value}: {source}")]
    Override {
        /// The dotted key (or every override, when only their combination fails).
        key: String,
        /// The value as given.
        value: String,
        /// The error the scenario gave with the override applied.
        source: Box<ScenarioError>,
    },
}

type V3 = [f64; 3];

/// How the flight computer's belief differs from the truth (`[mismatch]`; the table of
/// [`crate::simulation::world`]): model = factor × nominal for the four parameters, a
/// per-seed manufacturing spread of the true vehicle, and told motor, gyro delay and gyro
/// noise that differ from the true ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mismatch {
    /// Mass factor.
    pub mass: f64,
    /// Inertia factor.
    pub inertia: f64,
    /// Thrust-coefficient (`k_t`) factor.
    pub thrust_coefficient: f64,
    /// Torque-coefficient (`k_d`) factor.
    pub torque_coefficient: f64,
    /// σ of each rotor's true `k_t` and `k_d` around the nominal, relative (drawn per seed).
    pub rotor_spread: f64,
    /// σ per axis of the true centre of mass about the nominal one, m (drawn per seed).
    pub com_offset: f64,
    /// Model ÷ true motor natural frequency.
    pub motor_bandwidth: f64,
    /// Model − true gyro delay, s.
    pub gyro_delay: f64,
    /// Model ÷ true gyro noise σ.
    pub gyro_noise: f64,
}

impl Mismatch {
    /// The same factor on all four parameters (the paper's 0.8 of §4), and the told
    /// motor, gyro delay and noise equal to the truth, no manufacturing spread.
    pub fn uniform(factor: f64) -> Self {
        Mismatch {
            mass: factor,
            inertia: factor,
            thrust_coefficient: factor,
            torque_coefficient: factor,
            ..Mismatch::NONE
        }
    }

    /// No mismatch at all: the flight computer is told the nominal vehicle, which is the truth.
    pub const NONE: Mismatch = Mismatch {
        mass: 1.0,
        inertia: 1.0,
        thrust_coefficient: 1.0,
        torque_coefficient: 1.0,
        rotor_spread: 0.0,
        com_offset: 0.0,
        motor_bandwidth: 1.0,
        gyro_delay: 0.0,
        gyro_noise: 1.0,
    };

    /// `Some(factor)` when all four factors are equal (all NaN counts as equal, so a bad
    /// `factor` is reported as `mismatch.factor`, not as `mismatch.mass`).
    pub fn as_uniform(&self) -> Option<f64> {
        let f = self.mass;
        let same = |x: f64| x == f || (x.is_nan() && f.is_nan());
        (same(self.inertia) && same(self.thrust_coefficient) && same(self.torque_coefficient)).then_some(f)
    }
}

/// When and whether the fault-tolerance loop runs (`[ftc]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtcSettings {
    /// Run the loop (unless the command line says `--no-ftc`).
    pub enabled: bool,
    /// From when it may act, s (5 s in case 1, 7 s in case 2).
    pub start_time: f64,
    /// Which fault decision runs (`detector = "glr"`, the default, or `"paper"`).
    pub detector: DetectorKind,
    /// Whether the loop may give up yaw after a loss that leaves no yaw authority
    /// (`reduced_attitude = true`, the default; [`crate::allocation::reduced`]), which it
    /// does only with `[aero]` on (the rotor drag damps the spin); `false` keeps the full
    /// attitude law whatever the reconstructed allocation.
    pub reduced_attitude: bool,
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (for the default output directory and the summary).
    pub name: String,
    /// Where it came from (path or `built-in NAME`).
    pub origin: String,
    /// The nominal airframe (the airframe file): the truth before its per-seed
    /// manufacturing spread ([`Scenario::truth`]), the model after the `[mismatch]`
    /// factors ([`Scenario::belief`]).
    pub airframe: Airframe,
    /// The reference.
    pub trajectory: Trajectory,
    /// Simulated duration, s.
    pub duration: f64,
    /// Fixed step, s.
    pub step: f64,
    /// Sensor-noise seed.
    pub seed: u64,
    /// Time-series rows per second.
    pub output_rate: f64,
    /// Initial true state.
    pub initial: State,
    /// True sensor noise (§4's channels).
    pub noise: NoiseLevels,
    /// True sensor delays.
    pub delays: Delays,
    /// True inertial-sensor errors beyond §4 (`[sensors]`).
    pub sensors: InertialErrors,
    /// How the belief differs from the truth (`[mismatch]`).
    pub mismatch: Mismatch,
    /// The wind (`[wind]`; it acts through the aerodynamics).
    pub wind: WindSettings,
    /// The aerodynamics (`[aero]`; `None`: off, as in the paper).
    pub aero: Option<AeroCoefficients>,
    /// The battery sag (`[battery]`; truth only, none in the paper's world).
    pub battery: BatterySag,
    /// True motor model `2ζ`.
    pub motor_two_zeta: f64,
    /// True motor model `ω_n`, rad/s.
    pub motor_natural_frequency: f64,
    /// Controller gains.
    pub gains: Gains,
    /// Constant disturbance.
    pub disturbance: Disturbance,
    /// Fault-tolerance settings.
    pub ftc: FtcSettings,
    /// Injected faults (0-based rotors).
    pub faults: Vec<Fault>,
    /// `[ulog]`: the rates of `flight_log.ulg`, if `simulate` writes it
    /// ([`crate::simulation::output::ulog_log`]).
    pub ulog: Option<ulog::UlogRates>,
}

impl Reference for Trajectory {
    fn target(&self, t: f64) -> ReferencePoint {
        self.sample(t)
    }
}

fn v3(a: V3) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// A number for a message: plain for ordinary magnitudes, `1e-300` style otherwise.
fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Finite, orthonormal to 1e-6 and of determinant +1.
fn is_rotation(m: &Matrix3<f64>) -> bool {
    m.iter().all(|x| x.is_finite())
        && (m.transpose() * m - Matrix3::identity()).abs().max() <= 1e-6
        && (m.determinant() - 1.0).abs() <= 1e-6
}
