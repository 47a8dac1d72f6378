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
//!                  # or per parameter (model = factor × truth; each defaults to `factor`):
//!                  # mass, inertia, thrust_coefficient, torque_coefficient
//! [motor]          # two_zeta = 1.414, natural_frequency = 30.0 (defaults)
//! [gains]          # position = 4, velocity = 3, attitude = 36, rate = 9.6, max_acceleration_g = 0.5,
//!                  # max_error_speed = 5.0, min_thrust_fraction = 0.25
//! [disturbance]    # force = [0,0,0] (N, world), torque = [0,0,0] (N m, body); default none
//! [ftc]            # enabled = false, start_time = 0.0, detector = "glr" | "paper" (defaults)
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
//! `paper-case2` (no fields: the paper's paths, see [`super::trajectory`]).
//! The built-in scenarios (`BUILT_IN`, feature `formats`) ship under `scenarios/` and are selectable by name.

// Without `formats`, only the validated `Scenario` and its `build` remain (no TOML).
#![cfg_attr(not(feature = "formats"), allow(unused_imports, dead_code))]

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Vector3};
#[cfg(feature = "formats")]
use serde::Deserialize;
use thiserror::Error;

use super::controller::{Controller, Gains};
use super::motors::{Fault, MotorError, Motors, MOTOR_NATURAL_FREQUENCY, MOTOR_TWO_ZETA};
use super::plant::{Disturbance, State};
use super::runner::{FaultTolerance, Reference, Simulation, SimulationParts};
use super::sensors::{Delays, NoiseLevels, Sensors};
use super::trajectory::{self, Circle, MinimumSnap, ReferencePoint, TimeAllocation, Trajectory, TrajectoryError};
use crate::airframe::{Airframe, AirframeError};
use crate::allocation::AllocationError;
use crate::identification::RigidBodyModel;
use crate::isolation::detector::{DetectorKind, DETECTOR_NAMES};

#[cfg(feature = "formats")]
/// The built-in scenarios: `(name, file text)`.
pub const BUILT_IN: [(&str, &str); 2] = [
    ("paper-case1", include_str!("../../scenarios/paper-case1.toml")),
    ("paper-case2", include_str!("../../scenarios/paper-case2.toml")),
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

#[cfg(feature = "formats")]
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    airframe: String,
    duration: f64,
    step: Option<f64>,
    seed: Option<u64>,
    output_rate: Option<f64>,
    trajectory: TrajectoryFile,
    #[serde(default)]
    initial: InitialFile,
    #[serde(default)]
    noise: ChannelsFile,
    #[serde(default)]
    delays: ChannelsFile,
    #[serde(default)]
    mismatch: MismatchFile,
    #[serde(default)]
    motor: MotorFile,
    #[serde(default)]
    gains: GainsFile,
    #[serde(default)]
    disturbance: DisturbanceFile,
    #[serde(default)]
    ftc: FtcFile,
    #[serde(default)]
    fault: Vec<FaultFile>,
}

#[cfg(feature = "formats")]
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrajectoryFile {
    kind: String,
    position: Option<V3>,
    yaw_deg: Option<f64>,
    center: Option<V3>,
    radius: Option<f64>,
    angular_rate: Option<f64>,
    phase_deg: Option<f64>,
    waypoints: Option<Vec<V3>>,
    segment_times: Option<Vec<f64>>,
    total_time: Option<f64>,
    allocation: Option<String>,
}

#[cfg(feature = "formats")]
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialFile {
    position: Option<V3>,
    velocity: Option<V3>,
    attitude_deg: Option<V3>,
    rotation: Option<[V3; 3]>,
    angular_velocity: Option<V3>,
}

/// One value per sensor channel: the `[noise]` (standard deviations) and `[delays]`
/// (seconds) tables.
#[cfg(feature = "formats")]
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChannelsFile {
    angular_velocity: Option<f64>,
    attitude: Option<f64>,
    velocity: Option<f64>,
    position: Option<f64>,
}

#[cfg(feature = "formats")]
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MismatchFile {
    factor: Option<f64>,
    mass: Option<f64>,
    inertia: Option<f64>,
    thrust_coefficient: Option<f64>,
    torque_coefficient: Option<f64>,
}

/// The controller's model as factors of the truth (`[mismatch]`): model = factor × truth.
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
}

impl Mismatch {
    /// The same factor on all four parameters (the paper's 0.8 of §4).
    pub fn uniform(factor: f64) -> Self {
        Mismatch { mass: factor, inertia: factor, thrust_coefficient: factor, torque_coefficient: factor }
    }

    /// `Some(factor)` when all four factors are equal (all NaN counts as equal, so a bad
    /// `factor` is reported as `mismatch.factor`, not as `mismatch.mass`).
    pub fn as_uniform(&self) -> Option<f64> {
        let f = self.mass;
        let same = |x: f64| x == f || (x.is_nan() && f.is_nan());
        (same(self.inertia) && same(self.thrust_coefficient) && same(self.torque_coefficient)).then_some(f)
    }
}

#[cfg(feature = "formats")]
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorFile {
    two_zeta: Option<f64>,
    natural_frequency: Option<f64>,
}

#[cfg(feature = "formats")]
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GainsFile {
    position: Option<f64>,
    velocity: Option<f64>,
    attitude: Option<f64>,
    rate: Option<f64>,
    max_acceleration_g: Option<f64>,
    max_error_speed: Option<f64>,
    min_thrust_fraction: Option<f64>,
}

#[cfg(feature = "formats")]
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DisturbanceFile {
    force: Option<V3>,
    torque: Option<V3>,
}

#[cfg(feature = "formats")]
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FtcFile {
    enabled: Option<bool>,
    start_time: Option<f64>,
    detector: Option<String>,
}

#[cfg(feature = "formats")]
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultFile {
    rotor: usize,
    alpha: f64,
    time: f64,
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
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (for the default output directory and the summary).
    pub name: String,
    /// Where it came from (path or `built-in NAME`).
    pub origin: String,
    /// The true airframe.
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
    /// Sensor noise.
    pub noise: NoiseLevels,
    /// Sensor delays.
    pub delays: Delays,
    /// Parameter mismatch of the controller's model (model = factor × truth).
    pub mismatch: Mismatch,
    /// Motor model `2ζ`.
    pub motor_two_zeta: f64,
    /// Motor model `ω_n`, rad/s.
    pub motor_natural_frequency: f64,
    /// Controller gains.
    pub gains: Gains,
    /// Constant disturbance.
    pub disturbance: Disturbance,
    /// Fault-tolerance settings.
    pub ftc: FtcSettings,
    /// Injected faults (0-based rotors).
    pub faults: Vec<Fault>,
}

impl Reference for Trajectory {
    fn target(&self, t: f64) -> ReferencePoint {
        self.sample(t)
    }
}

fn v3(a: V3) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Limits every scenario is held to (a file or [`Scenario::builder`]), so that no run
/// can allocate without bound, loop for days or feed the models numbers they cannot
/// represent. The README lists them with their reasons.
pub mod limits {
    /// Longest simulated duration, s (about 28 h).
    pub const MAX_DURATION_S: f64 = 1e5;
    /// Smallest step, s (100 kHz; the motor model's fastest mode is at 30 rad/s).
    pub const MIN_STEP_S: f64 = 1e-5;
    /// Largest step, s (the loop runs at 100 Hz or faster).
    pub const MAX_STEP_S: f64 = 0.01;
    /// Most steps in one run, `duration / step`: 1e7 is 2.8 h at 1 kHz, a flight log of
    /// about 5 GB and a few minutes of computing.
    pub const MAX_STEPS: f64 = 1e7;
    /// Longest sensor delay, s (each delay line holds `delay / step + 1 ≤ 1e5 + 1`
    /// samples, at most 7.2 MB for the attitude).
    pub const MAX_DELAY_S: f64 = 1.0;
    /// Most time-series rows per simulated second (and at most one per step).
    pub const MAX_OUTPUT_RATE: f64 = 1000.0;
    /// Most rotors on a simulated airframe.
    pub const MAX_ROTORS: usize = 64;
    /// Largest coordinate of a position (initial, trajectory), m.
    pub const MAX_POSITION_M: f64 = 1e5;
    /// Largest velocity component (initial), m/s.
    pub const MAX_VELOCITY: f64 = 1e3;
    /// Largest body-rate component (initial), rad/s.
    pub const MAX_ANGULAR_VELOCITY: f64 = 1e3;
    /// Largest angle in degrees (attitude, yaw, phase).
    pub const MAX_ANGLE_DEG: f64 = 3600.0;
    /// Noise standard deviations: body rates (rad/s), attitude (rad), velocity (m/s),
    /// position (m).
    pub const MAX_NOISE: [f64; 4] = [100.0, std::f64::consts::PI, 100.0, 1000.0];
    /// Largest mismatch factor.
    pub const MAX_MISMATCH: f64 = 10.0;
    /// Largest motor `2ζ`.
    pub const MAX_TWO_ZETA: f64 = 100.0;
    /// Largest motor natural frequency, rad/s.
    pub const MAX_NATURAL_FREQUENCY: f64 = 1e4;
    /// Largest controller gain (and `max_error_speed`, m/s).
    pub const MAX_GAIN: f64 = 1e6;
    /// Largest disturbance component, N or N m.
    pub const MAX_DISTURBANCE: f64 = 1e6;
    /// Longest scenario name, characters.
    pub const MAX_NAME_LEN: usize = 100;
}

use limits::*;

struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: impl Into<String>, expected: impl Into<String>) -> ScenarioError {
        ScenarioError::Field { origin: self.origin.to_string(), field: field.into(), expected: expected.into() }
    }

    /// `v` finite and in `(0, max]` (`lo_open`) or `[0, max]`.
    fn range(&self, field: &str, v: f64, zero_allowed: bool, max: f64, unit: &str) -> Result<f64, ScenarioError> {
        let low_ok = if zero_allowed { v >= 0.0 } else { v > 0.0 };
        if v.is_finite() && low_ok && v <= max {
            Ok(v)
        } else {
            let low = if zero_allowed { ">= 0" } else { "> 0" };
            Err(self.err(field, format!("a finite number {low} and at most {}{unit}, got {}", num(max), num(v))))
        }
    }

    /// Each component finite with `|x| ≤ max`.
    fn bounded(&self, field: &str, v: &Vector3<f64>, max: f64, unit: &str) -> Result<(), ScenarioError> {
        if v.iter().all(|x| x.is_finite() && x.abs() <= max) {
            Ok(())
        } else {
            Err(self.err(
                field,
                format!("3 finite numbers within ±{}{unit}, got [{}, {}, {}]", num(max), num(v.x), num(v.y), num(v.z)),
            ))
        }
    }

    fn vector(&self, field: &str, v: V3, max: f64, unit: &str) -> Result<Vector3<f64>, ScenarioError> {
        let v = v3(v);
        self.bounded(field, &v, max, unit)?;
        Ok(v)
    }

    fn angle(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v.abs() <= MAX_ANGLE_DEG {
            Ok(v)
        } else {
            Err(self.err(field, format!("a finite angle within ±{MAX_ANGLE_DEG} degrees, got {}", num(v))))
        }
    }
}

/// Builds a [`Scenario`] in code with the same validation as a file
/// ([`Scenario::validate`]): a value a file may not hold is refused with the same
/// message. Unset values take the file's defaults; `airframe`, `trajectory` and
/// `duration` are required.
///
/// ```
/// use nalgebra::Vector3;
/// use rotor_ftc::airframe::presets;
/// use rotor_ftc::simulation::scenario::Scenario;
/// use rotor_ftc::simulation::trajectory::Trajectory;
/// let hover = Trajectory::hover(Vector3::new(0.0, 0.0, -5.0), 0.0).unwrap();
/// let s = Scenario::builder("hover")
///     .airframe(presets::paper_hexarotor())
///     .trajectory(hover.clone())
///     .duration(2.0)
///     .build()
///     .unwrap();
/// assert_eq!(s.step, 0.001);
/// let e = Scenario::builder("hover")
///     .airframe(presets::paper_hexarotor())
///     .trajectory(hover)
///     .duration(2.0)
///     .step(0.5)
///     .build()
///     .unwrap_err();
/// assert!(e.to_string().contains("`step`: expected"), "{e}");
/// ```
#[derive(Debug, Clone)]
pub struct ScenarioBuilder {
    name: String,
    origin: String,
    airframe: Option<Airframe>,
    trajectory: Option<Trajectory>,
    duration: Option<f64>,
    step: f64,
    seed: u64,
    output_rate: f64,
    initial: Option<State>,
    noise: NoiseLevels,
    delays: Delays,
    mismatch: Mismatch,
    motor_two_zeta: f64,
    motor_natural_frequency: f64,
    gains: Gains,
    disturbance: Disturbance,
    ftc: FtcSettings,
    faults: Vec<Fault>,
}

impl ScenarioBuilder {
    /// Where the scenario comes from, for messages (default `scenario NAME (built in code)`).
    pub fn origin(mut self, origin: &str) -> Self {
        self.origin = origin.to_string();
        self
    }
    /// The true airframe (it must give mass and inertia).
    pub fn airframe(mut self, airframe: Airframe) -> Self {
        self.airframe = Some(airframe);
        self
    }
    /// The reference.
    pub fn trajectory(mut self, trajectory: Trajectory) -> Self {
        self.trajectory = Some(trajectory);
        self
    }
    /// Simulated duration, s.
    pub fn duration(mut self, duration: f64) -> Self {
        self.duration = Some(duration);
        self
    }
    /// Fixed step, s (default 0.001).
    pub fn step(mut self, step: f64) -> Self {
        self.step = step;
        self
    }
    /// Sensor-noise seed (default 1).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Time-series rows per second (default 100).
    pub fn output_rate(mut self, rate: f64) -> Self {
        self.output_rate = rate;
        self
    }
    /// Initial true state (default: at rest on the reference at `t = 0`, level, with its yaw).
    pub fn initial(mut self, state: State) -> Self {
        self.initial = Some(state);
        self
    }
    /// Sensor noise (default §4's).
    pub fn noise(mut self, noise: NoiseLevels) -> Self {
        self.noise = noise;
        self
    }
    /// Sensor delays (default §4's).
    pub fn delays(mut self, delays: Delays) -> Self {
        self.delays = delays;
        self
    }
    /// Mismatch of the controller's model, per parameter (default
    /// [`Mismatch::uniform`]`(0.8)`, §4).
    pub fn mismatch(mut self, mismatch: Mismatch) -> Self {
        self.mismatch = mismatch;
        self
    }
    /// Motor model `2ζ` and `ω_n` (rad/s) (defaults 1.414, 30).
    pub fn motor(mut self, two_zeta: f64, natural_frequency: f64) -> Self {
        self.motor_two_zeta = two_zeta;
        self.motor_natural_frequency = natural_frequency;
        self
    }
    /// Controller gains (default [`Gains::NOTES`]).
    pub fn gains(mut self, gains: Gains) -> Self {
        self.gains = gains;
        self
    }
    /// Constant disturbance (default none).
    pub fn disturbance(mut self, disturbance: Disturbance) -> Self {
        self.disturbance = disturbance;
        self
    }
    /// Fault-tolerance settings (default off, from 0 s).
    pub fn ftc(mut self, ftc: FtcSettings) -> Self {
        self.ftc = ftc;
        self
    }
    /// Add an injected fault (rotor 0-based).
    pub fn fault(mut self, fault: Fault) -> Self {
        self.faults.push(fault);
        self
    }

    /// The scenario, validated ([`Scenario::validate`]).
    pub fn build(self) -> Result<Scenario, ScenarioError> {
        let c = Checker { origin: &self.origin };
        let airframe = self.airframe.ok_or_else(|| c.err("airframe", "an airframe (required)"))?;
        let trajectory = self.trajectory.ok_or_else(|| c.err("trajectory", "a trajectory (required)"))?;
        let duration = self.duration.ok_or_else(|| c.err("duration", "a duration in s (required)"))?;
        let initial = self.initial.unwrap_or_else(|| {
            let start = trajectory.sample(0.0);
            State {
                position: start.position,
                velocity: Vector3::zeros(),
                attitude: Rotation3::from_euler_angles(0.0, 0.0, start.yaw).into_inner(),
                angular_velocity: Vector3::zeros(),
            }
        });
        let s = Scenario {
            name: self.name,
            origin: self.origin,
            airframe,
            trajectory,
            duration,
            step: self.step,
            seed: self.seed,
            output_rate: self.output_rate,
            initial,
            noise: self.noise,
            delays: self.delays,
            mismatch: self.mismatch,
            motor_two_zeta: self.motor_two_zeta,
            motor_natural_frequency: self.motor_natural_frequency,
            gains: self.gains,
            disturbance: self.disturbance,
            ftc: self.ftc,
            faults: self.faults,
        };
        s.validate()?;
        Ok(s)
    }
}

impl Scenario {
    /// A builder for a scenario named `name` (a plain name: it names the output folder),
    /// with the file's defaults and validation.
    pub fn builder(name: &str) -> ScenarioBuilder {
        ScenarioBuilder {
            name: name.to_string(),
            origin: format!("scenario {name} (built in code)"),
            airframe: None,
            trajectory: None,
            duration: None,
            step: 0.001,
            seed: 1,
            output_rate: 100.0,
            initial: None,
            noise: NoiseLevels::PAPER,
            delays: Delays::PAPER,
            mismatch: Mismatch::uniform(0.8),
            motor_two_zeta: MOTOR_TWO_ZETA,
            motor_natural_frequency: MOTOR_NATURAL_FREQUENCY,
            gains: Gains::NOTES,
            disturbance: Disturbance { force: Vector3::zeros(), torque: Vector3::zeros() },
            ftc: FtcSettings { enabled: false, start_time: 0.0, detector: DetectorKind::Glr },
            faults: Vec::new(),
        }
    }

    #[cfg(feature = "formats")]
    /// Load a built-in scenario by name ([`BUILT_IN`]) or a file.
    pub fn load(name_or_path: &str) -> Result<Scenario, ScenarioError> {
        let source = ScenarioSource::locate(name_or_path)?;
        Scenario::from_toml_str(&source.text, &source.origin, &source.default_name, &source.dir)
    }

    #[cfg(feature = "formats")]
    /// Load like [`Scenario::load`] with `overrides` (`(dotted key, value)` pairs, the
    /// command line's `--set KEY=VALUE`) applied to the file's TOML first, then the same
    /// strict reading and validation as the file: a bad override fails exactly as a bad
    /// file does, and the error ([`ScenarioError::Override`]) names the override. A key is
    /// dotted (`noise.velocity`, `mismatch.factor`; `fault[2].alpha` for the second
    /// `[[fault]]`); a value is read as a TOML value (`0.04`, `true`, `[1, 2, 3]`,
    /// `[{rotor = 1, alpha = 0.3, time = 10.0}]`), or else taken as a string.
    pub fn load_with_overrides(name_or_path: &str, overrides: &[(String, String)]) -> Result<Scenario, ScenarioError> {
        let source = ScenarioSource::locate(name_or_path)?;
        // The file on its own first: its own errors are reported as they are.
        let plain = Scenario::from_toml_str(&source.text, &source.origin, &source.default_name, &source.dir)?;
        if overrides.is_empty() {
            return Ok(plain);
        }
        match source.with_overrides(overrides) {
            Ok(s) => Ok(s),
            Err(e) => {
                // Name the override responsible: the first that fails on its own.
                for o in overrides {
                    if let Err(single) = source.with_overrides(std::slice::from_ref(o)) {
                        return Err(override_error(&o.0, &o.1, single));
                    }
                }
                // Only the combination fails: name every override.
                let (last, rest) = overrides.split_last().unwrap_or((&overrides[0], &[]));
                let mut key: String = rest.iter().map(|(k, v)| format!("{k}={v} --set ")).collect();
                key.push_str(&last.0);
                Err(override_error(&key, &last.1, e))
            }
        }
    }

    #[cfg(feature = "formats")]
    /// Parse and validate a scenario. `origin` names it in messages; `default_name`
    /// is used without a `name` key; `dir` resolves a relative airframe path. The
    /// values go through [`ScenarioBuilder::build`], so a file and code are held to the
    /// same limits with the same messages.
    pub fn from_toml_str(text: &str, origin: &str, default_name: &str, dir: &Path) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text)
            .map_err(|e| ScenarioError::Syntax { origin: origin.to_string(), message: one_line(text, &e) })?;
        let c = Checker { origin };

        let airframe = load_airframe(&file.airframe, dir)
            .map_err(|source| ScenarioError::Airframe { origin: origin.to_string(), source })?;
        if airframe.mass().is_none() || airframe.inertia().is_none() {
            return Err(c.err("airframe", format!("an airframe with mass and inertia; `{}` lacks them", file.airframe)));
        }
        let trajectory = build_trajectory(&c, &file.trajectory)?;
        let mut b = Scenario::builder(file.name.as_deref().unwrap_or(default_name))
            .origin(origin)
            .airframe(airframe)
            .duration(file.duration);
        if let Some(step) = file.step {
            b = b.step(step);
        }
        if let Some(seed) = file.seed {
            b = b.seed(seed);
        }
        if let Some(rate) = file.output_rate {
            b = b.output_rate(rate);
        }

        let i = &file.initial;
        let start = trajectory.sample(0.0);
        let position = match i.position {
            Some(p) => c.vector("initial.position", p, MAX_POSITION_M, " m")?,
            None => start.position,
        };
        let attitude = match (i.attitude_deg, i.rotation) {
            (Some(_), Some(_)) => {
                return Err(c.err("initial.rotation", "either `attitude_deg` or `rotation`, not both"));
            }
            (Some(a), None) => {
                for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
                    c.angle(&format!("initial.attitude_deg ({axis})"), a[k])?;
                }
                Rotation3::from_euler_angles(a[0].to_radians(), a[1].to_radians(), a[2].to_radians()).into_inner()
            }
            (None, Some(rows)) => {
                let m = Matrix3::from_row_slice(&rows.concat());
                if !is_rotation(&m) {
                    return Err(c.err("initial.rotation", "a rotation matrix (orthonormal to 1e-6, determinant +1)"));
                }
                // Numbers typed with a few digits: put them exactly on SO(3) once, at
                // load time (the nearest rotation, from the polar decomposition).
                Rotation3::from_matrix_eps(&m, 1e-15, 100, Rotation3::identity()).into_inner()
            }
            (None, None) => Rotation3::from_euler_angles(0.0, 0.0, start.yaw).into_inner(),
        };
        b = b.trajectory(trajectory).initial(State {
            position,
            velocity: v3(i.velocity.unwrap_or([0.0; 3])),
            attitude,
            angular_velocity: v3(i.angular_velocity.unwrap_or([0.0; 3])),
        });

        let n = &file.noise;
        let d = NoiseLevels::PAPER;
        b = b.noise(NoiseLevels {
            angular_velocity: n.angular_velocity.unwrap_or(d.angular_velocity),
            attitude: n.attitude.unwrap_or(d.attitude),
            velocity: n.velocity.unwrap_or(d.velocity),
            position: n.position.unwrap_or(d.position),
        });
        let dl = &file.delays;
        let dd = Delays::PAPER;
        b = b.delays(Delays {
            angular_velocity: dl.angular_velocity.unwrap_or(dd.angular_velocity),
            attitude: dl.attitude.unwrap_or(dd.attitude),
            velocity: dl.velocity.unwrap_or(dd.velocity),
            position: dl.position.unwrap_or(dd.position),
        });
        let mf = &file.mismatch;
        let factor = mf.factor.unwrap_or(0.8);
        b = b
            .mismatch(Mismatch {
                mass: mf.mass.unwrap_or(factor),
                inertia: mf.inertia.unwrap_or(factor),
                thrust_coefficient: mf.thrust_coefficient.unwrap_or(factor),
                torque_coefficient: mf.torque_coefficient.unwrap_or(factor),
            })
            .motor(
                file.motor.two_zeta.unwrap_or(MOTOR_TWO_ZETA),
                file.motor.natural_frequency.unwrap_or(MOTOR_NATURAL_FREQUENCY),
            );
        let g = &file.gains;
        let gd = Gains::NOTES;
        b = b.gains(Gains {
            position: g.position.unwrap_or(gd.position),
            velocity: g.velocity.unwrap_or(gd.velocity),
            attitude: g.attitude.unwrap_or(gd.attitude),
            rate: g.rate.unwrap_or(gd.rate),
            max_acceleration_g: g.max_acceleration_g.unwrap_or(gd.max_acceleration_g),
            max_error_speed: g.max_error_speed.unwrap_or(gd.max_error_speed),
            min_thrust_fraction: g.min_thrust_fraction.unwrap_or(gd.min_thrust_fraction),
        });
        b = b.disturbance(Disturbance {
            force: v3(file.disturbance.force.unwrap_or([0.0; 3])),
            torque: v3(file.disturbance.torque.unwrap_or([0.0; 3])),
        });
        let detector = match file.ftc.detector.as_deref() {
            None => DetectorKind::Glr,
            Some(name) => DetectorKind::from_name(name)
                .ok_or_else(|| c.err("ftc.detector", format!("one of {DETECTOR_NAMES}, got \"{name}\"")))?,
        };
        b = b.ftc(FtcSettings {
            enabled: file.ftc.enabled.unwrap_or(false),
            start_time: file.ftc.start_time.unwrap_or(0.0),
            detector,
        });
        for (k, f) in file.fault.iter().enumerate() {
            if f.rotor == 0 {
                let rotors = b.airframe.as_ref().map_or(0, Airframe::rotor_count);
                return Err(
                    c.err(format!("fault[{}].rotor", k + 1), format!("a rotor number from 1 to {rotors}, got 0"))
                );
            }
            b = b.fault(Fault { rotor: f.rotor - 1, alpha: f.alpha, time: f.time });
        }
        b.build()
    }

    /// Check every value against [`limits`] and the models' own conditions; an error
    /// names the field as a scenario file spells it. [`ScenarioBuilder::build`] and
    /// [`Scenario::build`] call it, so a scenario changed in code after loading is
    /// checked again before it runs.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let c = Checker { origin: &self.origin };
        if self.name.chars().count() > MAX_NAME_LEN || !crate::files::is_plain_name(&self.name) {
            return Err(c.err(
                "name",
                format!(
                    "a plain name of at most {MAX_NAME_LEN} characters (it names the output folder: no `/`, `\\`, `..` or leading `.`), got \"{}\"",
                    self.name.escape_debug()
                ),
            ));
        }
        if self.airframe.mass().is_none() || self.airframe.inertia().is_none() {
            return Err(self.missing_body());
        }
        if let Err(e) = self.airframe.effect_limits() {
            return Err(c.err("airframe", format!("an airframe with speed limits ({e})")));
        }
        let rotors = self.airframe.rotor_count();
        if rotors > MAX_ROTORS {
            return Err(c.err("airframe", format!("at most {MAX_ROTORS} rotors, got {rotors}")));
        }
        let duration = c.range("duration", self.duration, false, MAX_DURATION_S, " s")?;
        let step = self.step;
        if !(step.is_finite() && (MIN_STEP_S..=MAX_STEP_S).contains(&step)) {
            return Err(c.err(
                "step",
                format!(
                    "a step from {} to {MAX_STEP_S} s (the loop runs at 100 Hz to 100 kHz), got {}",
                    num(MIN_STEP_S),
                    num(step)
                ),
            ));
        }
        if duration < step {
            return Err(c.err("duration", format!("at least one step ({} s), got {} s", num(step), num(duration))));
        }
        if duration / step > MAX_STEPS {
            return Err(c.err(
                "duration",
                format!(
                    "at most {MAX_STEPS:e} steps (duration / step), got {} s / {} s = {:.3e}",
                    num(duration),
                    num(step),
                    duration / step
                ),
            ));
        }
        let max_rate = MAX_OUTPUT_RATE.min(1.0 / step);
        if !(self.output_rate.is_finite() && self.output_rate > 0.0 && self.output_rate <= max_rate * (1.0 + 1e-9)) {
            return Err(c.err(
                "output_rate",
                format!(
                    "a rate > 0 and at most {} rows/s ({MAX_OUTPUT_RATE} and one row per step), got {}",
                    num(max_rate),
                    num(self.output_rate)
                ),
            ));
        }
        self.validate_trajectory(&c)?;
        let x = &self.initial;
        c.bounded("initial.position", &x.position, MAX_POSITION_M, " m")?;
        c.bounded("initial.velocity", &x.velocity, MAX_VELOCITY, " m/s")?;
        c.bounded("initial.angular_velocity", &x.angular_velocity, MAX_ANGULAR_VELOCITY, " rad/s")?;
        if !is_rotation(&x.attitude) {
            return Err(c.err("initial.rotation", "a rotation matrix (orthonormal to 1e-6, determinant +1)"));
        }
        let n = &self.noise;
        let noise = [n.angular_velocity, n.attitude, n.velocity, n.position];
        let d = &self.delays;
        let delays = [d.angular_velocity, d.attitude, d.velocity, d.position];
        let channels = ["angular_velocity", "attitude", "velocity", "position"];
        let units = [" rad/s", " rad", " m/s", " m"];
        for k in 0..4 {
            c.range(&format!("noise.{}", channels[k]), noise[k], true, MAX_NOISE[k], units[k])?;
        }
        let max_delay = MAX_DELAY_S.min(duration);
        for k in 0..4 {
            c.range(&format!("delays.{}", channels[k]), delays[k], true, max_delay, " s (and at most the duration)")?;
        }
        let m = &self.mismatch;
        // Uniform (the `factor` shorthand) when all four are the same bits, NaN included, so
        // that a bad `factor` is named as such.
        let same = |x: f64| x.to_bits() == m.mass.to_bits();
        let uniform = (same(m.inertia) && same(m.thrust_coefficient) && same(m.torque_coefficient)).then_some(m.mass);
        match uniform {
            Some(factor) => {
                c.range("mismatch.factor", factor, false, MAX_MISMATCH, "")?;
            }
            None => {
                for (key, v) in [
                    ("mass", m.mass),
                    ("inertia", m.inertia),
                    ("thrust_coefficient", m.thrust_coefficient),
                    ("torque_coefficient", m.torque_coefficient),
                ] {
                    c.range(&format!("mismatch.{key}"), v, false, MAX_MISMATCH, "")?;
                }
            }
        }
        c.range("motor.two_zeta", self.motor_two_zeta, false, MAX_TWO_ZETA, "")?;
        c.range("motor.natural_frequency", self.motor_natural_frequency, false, MAX_NATURAL_FREQUENCY, " rad/s")?;
        let g = &self.gains;
        for (key, v) in [
            ("position", g.position),
            ("velocity", g.velocity),
            ("attitude", g.attitude),
            ("rate", g.rate),
            ("max_error_speed", g.max_error_speed),
        ] {
            c.range(&format!("gains.{key}"), v, false, MAX_GAIN, "")?;
        }
        if !(g.max_acceleration_g.is_finite() && g.max_acceleration_g > 0.0 && g.max_acceleration_g < 1.0) {
            return Err(c.err(
                "gains.max_acceleration_g",
                format!("a number > 0 and below 1 (the thrust must keep pointing up), got {}", g.max_acceleration_g),
            ));
        }
        if !(g.min_thrust_fraction.is_finite() && g.min_thrust_fraction >= 0.0 && g.min_thrust_fraction < 1.0) {
            return Err(c.err(
                "gains.min_thrust_fraction",
                format!("a number >= 0 and below 1 (a fraction of the weight), got {}", g.min_thrust_fraction),
            ));
        }
        c.bounded("disturbance.force", &self.disturbance.force, MAX_DISTURBANCE, " N")?;
        c.bounded("disturbance.torque", &self.disturbance.torque, MAX_DISTURBANCE, " N m")?;
        c.range("ftc.start_time", self.ftc.start_time, true, MAX_DURATION_S, " s")?;
        for (k, f) in self.faults.iter().enumerate() {
            let field = |x: &str| format!("fault[{}].{x}", k + 1);
            if f.rotor >= rotors {
                return Err(c.err(
                    field("rotor"),
                    format!("a rotor number from 1 to {rotors}, got {}", f.rotor.saturating_add(1)),
                ));
            }
            if !(0.0..=1.0).contains(&f.alpha) {
                return Err(c.err(field("alpha"), format!("a fault factor in [0, 1], got {}", num(f.alpha))));
            }
            c.range(&field("time"), f.time, true, MAX_DURATION_S, " s")?;
        }
        Ok(())
    }

    /// The reference must stay finite and within [`MAX_POSITION_M`] (sampled at the
    /// start, every tenth of the run and the end).
    fn validate_trajectory(&self, c: &Checker<'_>) -> Result<(), ScenarioError> {
        for k in 0..=10 {
            let t = self.duration * k as f64 / 10.0;
            let r = self.trajectory.sample(t);
            let finite = r.position.iter().chain(r.velocity.iter()).chain(r.acceleration.iter()).all(|x| x.is_finite());
            if !finite || r.position.amax() > MAX_POSITION_M || !r.yaw.is_finite() {
                return Err(c.err(
                    "trajectory",
                    format!(
                        "a reference within ±{MAX_POSITION_M} m; at t = {t} s it is at [{}, {}, {}]",
                        r.position.x, r.position.y, r.position.z
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The airframe as the controller (and the identifier) believe it: each parameter
    /// scaled by its `[mismatch]` factor (`airframe.scaled(factor)` when uniform).
    pub fn model_airframe(&self) -> Airframe {
        let m = &self.mismatch;
        self.airframe.scaled_parameters(m.mass, m.inertia, m.thrust_coefficient, m.torque_coefficient)
    }

    /// Assemble the closed loop with the fault-tolerance hook `ftc`, after
    /// [`validate`](Self::validate) (the fields are public, so they are checked again).
    pub fn build<F: FaultTolerance>(&self, ftc: F) -> Result<Simulation<Trajectory, F>, ScenarioError> {
        self.validate()?;
        let origin = self.origin.clone();
        let field = |e: MotorError| ScenarioError::Field {
            origin: origin.clone(),
            field: "motor".into(),
            expected: e.to_string(),
        };
        // Invariant: `validate` refused airframes without mass and inertia, and
        // `Airframe::new` guarantees a positive mass and a positive definite inertia.
        let (mass, inertia) = match (self.airframe.mass(), self.airframe.inertia()) {
            (Some(m), Some(j)) => (m, j),
            _ => return Err(self.missing_body()),
        };
        let body = RigidBodyModel::new(mass, inertia).map_err(|_| self.missing_body())?;
        let model = self.model_airframe();
        let (model_mass, model_inertia) = (mass * self.mismatch.mass, inertia * self.mismatch.inertia);
        let min: Vec<f64> = self.airframe.rotors().iter().map(|r| r.min_speed).collect();
        let max: Vec<f64> = self
            .airframe
            .effect_limits()
            .map_err(|e| ScenarioError::Field {
                origin: self.origin.clone(),
                field: "airframe".into(),
                expected: format!("an airframe with speed limits ({e})"),
            })?
            .iter()
            .map(|[_, hi]| hi.sqrt())
            .collect();
        let motors = Motors::new(
            min.clone(),
            max.clone(),
            self.step,
            self.motor_two_zeta,
            self.motor_natural_frequency,
            self.faults.clone(),
        )
        .map_err(field)?;
        let controller = Controller::new(model_mass, model_inertia, model.allocation_matrix(), &min, &max, self.gains)
            .map_err(|source| ScenarioError::Allocation { origin: self.origin.clone(), source })?;
        let sensors = Sensors::new(self.noise, self.delays, self.step, self.seed).map_err(|e| {
            ScenarioError::Field { origin: self.origin.clone(), field: "delays".into(), expected: e.to_string() }
        })?;
        Ok(Simulation::new(SimulationParts {
            body,
            true_allocation: self.airframe.allocation_matrix(),
            motors,
            sensors,
            controller,
            reference: self.trajectory.clone(),
            ftc,
            disturbance: self.disturbance,
            step: self.step,
            initial: self.initial,
        }))
    }

    fn missing_body(&self) -> ScenarioError {
        ScenarioError::Field {
            origin: self.origin.clone(),
            field: "airframe".into(),
            expected: "an airframe with a positive mass and a positive definite inertia".into(),
        }
    }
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

#[cfg(feature = "formats")]
/// A scenario's text and where it came from (a file or a built-in).
struct ScenarioSource {
    text: String,
    origin: String,
    default_name: String,
    dir: PathBuf,
}

#[cfg(feature = "formats")]
impl ScenarioSource {
    fn locate(name_or_path: &str) -> Result<ScenarioSource, ScenarioError> {
        let path = Path::new(name_or_path);
        if path.exists() {
            let text = crate::files::read_text(path, crate::files::MAX_TEXT_BYTES)
                .map_err(|e| ScenarioError::Io { origin: name_or_path.to_string(), message: e.to_string() })?;
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            return Ok(ScenarioSource { text, origin: name_or_path.to_string(), default_name: stem, dir });
        }
        match BUILT_IN.iter().find(|(n, _)| *n == name_or_path) {
            Some((name, text)) => Ok(ScenarioSource {
                text: text.to_string(),
                origin: format!("built-in {name}"),
                default_name: name.to_string(),
                dir: PathBuf::new(),
            }),
            None => Err(ScenarioError::Unknown {
                name: name_or_path.to_string(),
                names: BUILT_IN.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
            }),
        }
    }

    /// The text with `overrides` set, read and validated as a file (its line numbers are
    /// those of the edited text, so the origin says so).
    fn with_overrides(&self, overrides: &[(String, String)]) -> Result<Scenario, ScenarioError> {
        let syntax = |message: String| ScenarioError::Syntax { origin: self.origin.clone(), message };
        let mut table: toml::Table = toml::from_str(&self.text).map_err(|e| syntax(one_line(&self.text, &e)))?;
        for (key, value) in overrides {
            set_dotted(&mut table, key, override_value(value)).map_err(|message| ScenarioError::Field {
                origin: self.origin.clone(),
                field: key.clone(),
                expected: message,
            })?;
        }
        let edited = toml::to_string(&table).map_err(|e| syntax(e.to_string()))?;
        let origin = format!("{} with the overrides", self.origin);
        Scenario::from_toml_str(&edited, &origin, &self.default_name, &self.dir)
    }
}

#[cfg(feature = "formats")]
fn override_error(key: &str, value: &str, source: ScenarioError) -> ScenarioError {
    ScenarioError::Override { key: key.to_string(), value: value.to_string(), source: Box::new(source) }
}

#[cfg(feature = "formats")]
/// An override's value: a TOML value if it reads as one (`0.04`, `true`, `[1, 2]`,
/// `{ x = 1 }`), otherwise the text as a string.
fn override_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) if t.len() == 1 => t.remove("v").unwrap_or_else(|| toml::Value::String(text.to_string())),
        _ => toml::Value::String(text.to_string()),
    }
}

#[cfg(feature = "formats")]
/// Set the dotted `key` (`a.b.c`, `fault[2].alpha` with a 1-based index into an array of
/// tables) in `table`, creating missing tables; `Err` says why the key cannot be set.
fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.trim().is_empty()) {
        return Err(format!("a dotted key such as `noise.velocity`, got `{key}`"));
    }
    let mut here = table;
    for (k, part) in parts.iter().enumerate() {
        let (name, index) = match part.split_once('[') {
            Some((name, rest)) => {
                let i: usize = rest
                    .strip_suffix(']')
                    .and_then(|n| n.parse().ok())
                    .filter(|&i| i >= 1)
                    .ok_or_else(|| format!("an index from 1 in `{part}`"))?;
                (name, Some(i))
            }
            None => (*part, None),
        };
        let last = k + 1 == parts.len();
        let slot = match index {
            None if last => {
                here.insert(name.to_string(), value);
                return Ok(());
            }
            None => here.entry(name.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new())),
            Some(i) => {
                let list = match here.get_mut(name) {
                    Some(toml::Value::Array(list)) => list,
                    _ => return Err(format!("a list `{name}` in the scenario (there is none)")),
                };
                let len = list.len();
                let item = list
                    .get_mut(i - 1)
                    .ok_or_else(|| format!("an existing entry, but `{name}` has {len} entries, no [{i}]"))?;
                if last {
                    *item = value;
                    return Ok(());
                }
                item
            }
        };
        here = match slot {
            toml::Value::Table(t) => t,
            _ => return Err(format!("a key inside a table, but `{}` is not a table", parts[..=k].join("."))),
        };
    }
    Ok(())
}

#[cfg(feature = "formats")]
/// The parser's message on one line, with the line number and the offending line:
/// `line 6 (`durration = 3.0`): unknown field `durration`, expected one of …`.
fn one_line(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let line_no = text[..start].matches('\n').count() + 1;
            let line = text.lines().nth(line_no - 1).unwrap_or("").trim();
            format!("line {line_no} (`{line}`): {message}")
        }
        None => message,
    }
}

#[cfg(feature = "formats")]
fn load_airframe(name: &str, dir: &Path) -> Result<Airframe, AirframeError> {
    if crate::airframe::presets::by_name(name).is_some() {
        return Airframe::load(name);
    }
    let p = Path::new(name);
    let resolved: PathBuf = if p.is_relative() { dir.join(p) } else { p.to_path_buf() };
    Airframe::load(&resolved.to_string_lossy())
}

#[cfg(feature = "formats")]
fn build_trajectory(c: &Checker<'_>, t: &TrajectoryFile) -> Result<Trajectory, ScenarioError> {
    let allowed: &[&str] = match t.kind.as_str() {
        "hover" => &["position", "yaw_deg"],
        "circle" => &["center", "radius", "angular_rate", "phase_deg", "yaw_deg"],
        "minimum-snap" => &["waypoints", "segment_times", "total_time", "allocation", "yaw_deg"],
        "paper-case1" | "paper-case2" => &[],
        other => {
            return Err(c.err(
                "trajectory.kind",
                format!("one of hover, circle, minimum-snap, paper-case1, paper-case2; got \"{other}\""),
            ))
        }
    };
    let given = [
        ("position", t.position.is_some()),
        ("yaw_deg", t.yaw_deg.is_some()),
        ("center", t.center.is_some()),
        ("radius", t.radius.is_some()),
        ("angular_rate", t.angular_rate.is_some()),
        ("phase_deg", t.phase_deg.is_some()),
        ("waypoints", t.waypoints.is_some()),
        ("segment_times", t.segment_times.is_some()),
        ("total_time", t.total_time.is_some()),
        ("allocation", t.allocation.is_some()),
    ];
    for (key, present) in given {
        if present && !allowed.contains(&key) {
            return Err(c.err(
                format!("trajectory.{key}"),
                format!("no such field for kind = \"{}\" (its fields: {})", t.kind, allowed.join(", ")),
            ));
        }
    }
    let yaw = c.angle("trajectory.yaw_deg", t.yaw_deg.unwrap_or(0.0))?.to_radians();
    let traj_err = |field: &str, e: TrajectoryError| c.err(format!("trajectory.{field}"), e.to_string());
    let need = |key: &str| c.err(format!("trajectory.{key}"), format!("a value (required for kind = \"{}\")", t.kind));
    match t.kind.as_str() {
        "hover" => {
            let p =
                c.vector("trajectory.position", t.position.ok_or_else(|| need("position"))?, MAX_POSITION_M, " m")?;
            Trajectory::hover(p, yaw).map_err(|e| traj_err("position", e))
        }
        "circle" => {
            let center = c.vector("trajectory.center", t.center.unwrap_or([0.0; 3]), MAX_POSITION_M, " m")?;
            let radius =
                c.range("trajectory.radius", t.radius.ok_or_else(|| need("radius"))?, true, MAX_POSITION_M, " m")?;
            let rate = t.angular_rate.ok_or_else(|| need("angular_rate"))?;
            if !(rate.is_finite() && rate.abs() <= MAX_ANGULAR_VELOCITY) {
                return Err(c.err(
                    "trajectory.angular_rate",
                    format!("a finite rate within ±{MAX_ANGULAR_VELOCITY} rad/s, got {}", num(rate)),
                ));
            }
            let phase = c.angle("trajectory.phase_deg", t.phase_deg.unwrap_or(0.0))?.to_radians();
            Circle::new(center, radius, rate, phase, yaw)
                .map(Trajectory::Circle)
                .map_err(|e| traj_err("radius/angular_rate", e))
        }
        "minimum-snap" => {
            let mut w: Vec<Vector3<f64>> = Vec::new();
            for (k, &p) in t.waypoints.as_ref().ok_or_else(|| need("waypoints"))?.iter().enumerate() {
                w.push(c.vector(&format!("trajectory.waypoints[{}]", k + 1), p, MAX_POSITION_M, " m")?);
            }
            let path = match (&t.segment_times, t.total_time) {
                (Some(_), Some(_)) => {
                    return Err(c.err("trajectory.total_time", "either `segment_times` or `total_time`, not both"))
                }
                (Some(times), None) => {
                    if t.allocation.is_some() {
                        return Err(c.err("trajectory.allocation", "only with `total_time`"));
                    }
                    MinimumSnap::new(&w, times).map_err(|e| traj_err("segment_times", e))?
                }
                (None, Some(total)) => {
                    let rule = match t.allocation.as_deref().unwrap_or("minimum-snap-cost") {
                        "minimum-snap-cost" => TimeAllocation::MinimumSnapCost,
                        "distance" => TimeAllocation::ProportionalToDistance,
                        other => {
                            return Err(c.err(
                                "trajectory.allocation",
                                format!("\"minimum-snap-cost\" or \"distance\", got \"{other}\""),
                            ))
                        }
                    };
                    MinimumSnap::with_time_allocation(&w, total, rule).map_err(|e| traj_err("waypoints", e))?
                }
                (None, None) => return Err(need("segment_times")),
            };
            Ok(Trajectory::MinimumSnap(path.with_yaw(yaw)))
        }
        "paper-case1" => Ok(trajectory::paper_case1()),
        _ => Ok(trajectory::paper_case2()),
    }
}
