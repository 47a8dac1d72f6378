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
//! [mismatch]       # factor = 0.8 (default): the controller's model is airframe.scaled(factor)
//! [motor]          # two_zeta = 1.414, natural_frequency = 30.0 (defaults)
//! [gains]          # position = 4, velocity = 3, attitude = 36, rate = 9.6, max_acceleration_g = 0.5,
//!                  # max_error_speed = 5.0, min_thrust_fraction = 0.25
//! [disturbance]    # force = [0,0,0] (N, world), torque = [0,0,0] (N m, body); default none
//! [ftc]            # enabled = false, start_time = 0.0 (defaults)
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
//! The built-in scenarios [`BUILT_IN`] ship under `scenarios/` and are selectable by name.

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
use crate::identification::RigidBodyModel;
use super::runner::{FaultTolerance, Reference, Simulation};
use super::sensors::{Delays, NoiseLevels, Sensors};
use super::trajectory::{self, Circle, MinimumSnap, ReferencePoint, TimeAllocation, Trajectory, TrajectoryError};
use crate::airframe::{Airframe, AirframeError};
use crate::allocation::AllocationError;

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
    /// Parameter mismatch factor of the controller's model.
    pub mismatch: f64,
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

struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: impl Into<String>, expected: impl Into<String>) -> ScenarioError {
        ScenarioError::Field { origin: self.origin.to_string(), field: field.into(), expected: expected.into() }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("a finite number > 0, got {v}")))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("a finite number >= 0, got {v}")))
        }
    }

    fn finite(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("a finite number, got {v}")))
        }
    }

    fn vector(&self, field: &str, v: V3) -> Result<Vector3<f64>, ScenarioError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(v3(v))
        } else {
            Err(self.err(field, format!("3 finite numbers, got {v:?}")))
        }
    }
}

impl Scenario {
    #[cfg(feature = "formats")]
    /// Load a built-in scenario by name ([`BUILT_IN`]) or a file.
    pub fn load(name_or_path: &str) -> Result<Scenario, ScenarioError> {
        let path = Path::new(name_or_path);
        if path.exists() {
            let text = std::fs::read_to_string(path)
                .map_err(|e| ScenarioError::Io { origin: name_or_path.to_string(), message: e.to_string() })?;
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            return Scenario::from_toml_str(&text, name_or_path, &stem, &dir);
        }
        match BUILT_IN.iter().find(|(n, _)| *n == name_or_path) {
            Some((name, text)) => Scenario::from_toml_str(text, &format!("built-in {name}"), name, Path::new("")),
            None => Err(ScenarioError::Unknown {
                name: name_or_path.to_string(),
                names: BUILT_IN.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
            }),
        }
    }

    #[cfg(feature = "formats")]
    /// Parse and validate a scenario. `origin` names it in messages; `default_name`
    /// is used without a `name` key; `dir` resolves a relative airframe path.
    pub fn from_toml_str(text: &str, origin: &str, default_name: &str, dir: &Path) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text)
            .map_err(|e| ScenarioError::Syntax { origin: origin.to_string(), message: one_line(text, &e) })?;
        let c = Checker { origin };

        let airframe = load_airframe(&file.airframe, dir)
            .map_err(|source| ScenarioError::Airframe { origin: origin.to_string(), source })?;
        if airframe.mass().is_none() || airframe.inertia().is_none() {
            return Err(c.err("airframe", format!("an airframe with mass and inertia; `{}` lacks them", file.airframe)));
        }
        let duration = c.positive("duration", file.duration)?;
        let step = c.positive("step", file.step.unwrap_or(0.001))?;
        if step > 0.01 {
            return Err(c.err("step", format!("at most 0.01 s (the loop runs at 100 Hz or faster), got {step}")));
        }
        let output_rate = c.positive("output_rate", file.output_rate.unwrap_or(100.0))?;
        let trajectory = build_trajectory(&c, &file.trajectory)?;

        let i = &file.initial;
        let start = trajectory.sample(0.0);
        let position = match i.position {
            Some(p) => c.vector("initial.position", p)?,
            None => start.position,
        };
        let attitude = match (i.attitude_deg, i.rotation) {
            (Some(_), Some(_)) => {
                return Err(c.err("initial.rotation", "either `attitude_deg` or `rotation`, not both"));
            }
            (Some(a), None) => {
                let a = c.vector("initial.attitude_deg", a)?;
                Rotation3::from_euler_angles(a.x.to_radians(), a.y.to_radians(), a.z.to_radians()).into_inner()
            }
            (None, Some(rows)) => {
                let m = Matrix3::from_row_slice(&rows.concat());
                if !m.iter().all(|x| x.is_finite())
                    || (m.transpose() * m - Matrix3::identity()).abs().max() > 1e-6
                    || (m.determinant() - 1.0).abs() > 1e-6
                {
                    return Err(c.err("initial.rotation", "a rotation matrix (orthonormal to 1e-6, determinant +1)"));
                }
                // Numbers typed with a few digits: put them exactly on SO(3) once, at
                // load time (the nearest rotation, from the polar decomposition).
                Rotation3::from_matrix_eps(&m, 1e-15, 100, Rotation3::identity()).into_inner()
            }
            (None, None) => Rotation3::from_euler_angles(0.0, 0.0, start.yaw).into_inner(),
        };
        let initial = State {
            position,
            velocity: c.vector("initial.velocity", i.velocity.unwrap_or([0.0; 3]))?,
            attitude,
            angular_velocity: c.vector("initial.angular_velocity", i.angular_velocity.unwrap_or([0.0; 3]))?,
        };

        let n = &file.noise;
        let d = NoiseLevels::PAPER;
        let noise = NoiseLevels {
            angular_velocity: c
                .non_negative("noise.angular_velocity", n.angular_velocity.unwrap_or(d.angular_velocity))?,
            attitude: c.non_negative("noise.attitude", n.attitude.unwrap_or(d.attitude))?,
            velocity: c.non_negative("noise.velocity", n.velocity.unwrap_or(d.velocity))?,
            position: c.non_negative("noise.position", n.position.unwrap_or(d.position))?,
        };
        let dl = &file.delays;
        let dd = Delays::PAPER;
        let delays = Delays {
            angular_velocity: c
                .non_negative("delays.angular_velocity", dl.angular_velocity.unwrap_or(dd.angular_velocity))?,
            attitude: c.non_negative("delays.attitude", dl.attitude.unwrap_or(dd.attitude))?,
            velocity: c.non_negative("delays.velocity", dl.velocity.unwrap_or(dd.velocity))?,
            position: c.non_negative("delays.position", dl.position.unwrap_or(dd.position))?,
        };
        let mismatch = c.positive("mismatch.factor", file.mismatch.factor.unwrap_or(0.8))?;
        let motor_two_zeta = c.positive("motor.two_zeta", file.motor.two_zeta.unwrap_or(MOTOR_TWO_ZETA))?;
        let motor_natural_frequency =
            c.positive("motor.natural_frequency", file.motor.natural_frequency.unwrap_or(MOTOR_NATURAL_FREQUENCY))?;
        let g = &file.gains;
        let gd = Gains::NOTES;
        let gains = Gains {
            position: c.positive("gains.position", g.position.unwrap_or(gd.position))?,
            velocity: c.positive("gains.velocity", g.velocity.unwrap_or(gd.velocity))?,
            attitude: c.positive("gains.attitude", g.attitude.unwrap_or(gd.attitude))?,
            rate: c.positive("gains.rate", g.rate.unwrap_or(gd.rate))?,
            max_acceleration_g: c
                .positive("gains.max_acceleration_g", g.max_acceleration_g.unwrap_or(gd.max_acceleration_g))?,
            max_error_speed: c.positive("gains.max_error_speed", g.max_error_speed.unwrap_or(gd.max_error_speed))?,
            min_thrust_fraction: c
                .non_negative("gains.min_thrust_fraction", g.min_thrust_fraction.unwrap_or(gd.min_thrust_fraction))?,
        };
        if gains.min_thrust_fraction >= 1.0 {
            return Err(c.err(
                "gains.min_thrust_fraction",
                format!("below 1 (a fraction of the weight), got {}", gains.min_thrust_fraction),
            ));
        }
        if gains.max_acceleration_g >= 1.0 {
            return Err(c.err(
                "gains.max_acceleration_g",
                format!("below 1 (the thrust must keep pointing up), got {}", gains.max_acceleration_g),
            ));
        }
        let disturbance = Disturbance {
            force: c.vector("disturbance.force", file.disturbance.force.unwrap_or([0.0; 3]))?,
            torque: c.vector("disturbance.torque", file.disturbance.torque.unwrap_or([0.0; 3]))?,
        };
        let ftc = FtcSettings {
            enabled: file.ftc.enabled.unwrap_or(false),
            start_time: c.non_negative("ftc.start_time", file.ftc.start_time.unwrap_or(0.0))?,
        };
        let rotors = airframe.rotor_count();
        let mut faults = Vec::with_capacity(file.fault.len());
        for (k, f) in file.fault.iter().enumerate() {
            let field = |x: &str| format!("fault[{}].{x}", k + 1);
            if f.rotor == 0 || f.rotor > rotors {
                return Err(c.err(field("rotor"), format!("a rotor number from 1 to {rotors}, got {}", f.rotor)));
            }
            if !(0.0..=1.0).contains(&f.alpha) {
                return Err(c.err(field("alpha"), format!("a fault factor in [0, 1], got {}", f.alpha)));
            }
            let time = c.non_negative(&field("time"), f.time)?;
            faults.push(Fault { rotor: f.rotor - 1, alpha: f.alpha, time });
        }
        Ok(Scenario {
            name: file.name.unwrap_or_else(|| default_name.to_string()),
            origin: origin.to_string(),
            airframe,
            trajectory,
            duration,
            step,
            seed: file.seed.unwrap_or(1),
            output_rate,
            initial,
            noise,
            delays,
            mismatch,
            motor_two_zeta,
            motor_natural_frequency,
            gains,
            disturbance,
            ftc,
            faults,
        })
    }

    /// The airframe as the controller (and the identifier) believe it:
    /// `airframe.scaled(mismatch)`.
    pub fn model_airframe(&self) -> Airframe {
        self.airframe.scaled(self.mismatch)
    }

    /// Assemble the closed loop with the fault-tolerance hook `ftc`.
    pub fn build<F: FaultTolerance>(&self, ftc: F) -> Result<Simulation<Trajectory, F>, ScenarioError> {
        let origin = self.origin.clone();
        let field = |e: MotorError| ScenarioError::Field {
            origin: origin.clone(),
            field: "motor".into(),
            expected: e.to_string(),
        };
        // Invariant: `from_toml_str` refused airframes without mass and inertia, and
        // `Airframe::new` guarantees a positive mass and a positive definite inertia.
        let (mass, inertia) = match (self.airframe.mass(), self.airframe.inertia()) {
            (Some(m), Some(j)) => (m, j),
            _ => return Err(self.missing_body()),
        };
        let body = RigidBodyModel::new(mass, inertia).map_err(|_| self.missing_body())?;
        let model = self.model_airframe();
        let (model_mass, model_inertia) = (mass * self.mismatch, inertia * self.mismatch);
        let min: Vec<f64> = self.airframe.rotors().iter().map(|r| r.min_speed).collect();
        let max: Vec<f64> = self.airframe.rotors().iter().map(|r| r.max_speed).collect();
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
        let sensors = Sensors::new(self.noise, self.delays, self.step, self.seed);
        Ok(Simulation::new(
            body,
            &self.airframe.allocation_matrix(),
            motors,
            sensors,
            controller,
            self.trajectory.clone(),
            ftc,
            self.disturbance,
            self.step,
            self.initial,
        ))
    }

    fn missing_body(&self) -> ScenarioError {
        ScenarioError::Field {
            origin: self.origin.clone(),
            field: "airframe".into(),
            expected: "an airframe with a positive mass and a positive definite inertia".into(),
        }
    }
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
    let yaw = c.finite("trajectory.yaw_deg", t.yaw_deg.unwrap_or(0.0))?.to_radians();
    let traj_err = |field: &str, e: TrajectoryError| c.err(format!("trajectory.{field}"), e.to_string());
    let need = |key: &str| c.err(format!("trajectory.{key}"), format!("a value (required for kind = \"{}\")", t.kind));
    match t.kind.as_str() {
        "hover" => {
            let p = c.vector("trajectory.position", t.position.ok_or_else(|| need("position"))?)?;
            Trajectory::hover(p, yaw).map_err(|e| traj_err("position", e))
        }
        "circle" => {
            let center = c.vector("trajectory.center", t.center.unwrap_or([0.0; 3]))?;
            let radius = t.radius.ok_or_else(|| need("radius"))?;
            let rate = t.angular_rate.ok_or_else(|| need("angular_rate"))?;
            let phase = c.finite("trajectory.phase_deg", t.phase_deg.unwrap_or(0.0))?.to_radians();
            Circle::new(center, radius, rate, phase, yaw)
                .map(Trajectory::Circle)
                .map_err(|e| traj_err("radius/angular_rate", e))
        }
        "minimum-snap" => {
            let w: Vec<Vector3<f64>> =
                t.waypoints.as_ref().ok_or_else(|| need("waypoints"))?.iter().map(|&a| v3(a)).collect();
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
