//! The scenario file: its TOML tables, read strictly; `--set` overrides; the built-in
//! scenarios.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Deserialize;

use super::limits::*;
use super::ulog::UlogRates;
use super::validate::Checker;
use super::WorldPreset;
use super::{is_rotation, num, v3, FtcSettings, Mismatch, Scenario, ScenarioError, BUILT_IN, V3};
use crate::airframe::{Airframe, AirframeError};
use crate::isolation::detector::{DetectorKind, DETECTOR_NAMES};
use crate::simulation::flight::controller::Gains;
use crate::simulation::flight::trajectory::{self, Circle, MinimumSnap, TimeAllocation, Trajectory, TrajectoryError};
use crate::simulation::world::aero::AeroCoefficients;
use crate::simulation::world::battery::BatterySag;
use crate::simulation::world::motors::{Fault, MOTOR_NATURAL_FREQUENCY, MOTOR_TWO_ZETA};
use crate::simulation::world::plant::{Disturbance, State};
use crate::simulation::world::sensors::{Delays, InertialErrors, NoiseLevels};
use crate::simulation::world::wind::WindSettings;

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
    world: Option<String>,
    #[serde(default)]
    sensors: SensorsFile,
    #[serde(default)]
    wind: WindFile,
    #[serde(default)]
    aero: AeroFile,
    #[serde(default)]
    battery: BatteryFile,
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
    ulog: Option<UlogFile>,
}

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
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChannelsFile {
    angular_velocity: Option<f64>,
    attitude: Option<f64>,
    velocity: Option<f64>,
    position: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MismatchFile {
    factor: Option<f64>,
    mass: Option<f64>,
    inertia: Option<f64>,
    thrust_coefficient: Option<f64>,
    torque_coefficient: Option<f64>,
    rotor_spread: Option<f64>,
    com_offset: Option<f64>,
    motor_bandwidth: Option<f64>,
    gyro_delay: Option<f64>,
    gyro_noise: Option<f64>,
}

/// `[wind]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct WindFile {
    mean: Option<f64>,
    direction_deg: Option<f64>,
    turbulence: Option<f64>,
    altitude: Option<f64>,
    gust_amplitude: Option<f64>,
    gust_duration: Option<f64>,
    gust_interval: Option<f64>,
}

/// `[aero]`: on or off, and any coefficient to replace its default for the airframe.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct AeroFile {
    enabled: Option<bool>,
    body_drag: Option<V3>,
    rotor_drag: Option<f64>,
    rotor_drag_axial: Option<f64>,
    translational_lift: Option<f64>,
    flapping: Option<f64>,
    hub_height: Option<f64>,
}

/// `[battery]`: the thrust fraction lost and over how long (truth only).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct BatteryFile {
    sag: Option<f64>,
    over: Option<f64>,
}

/// `[sensors]`: the inertial-sensor errors beyond §4.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsFile {
    gyro_bias: Option<f64>,
    gyro_bias_walk: Option<f64>,
    vibration: Option<f64>,
    accelerometer_noise: Option<f64>,
    accelerometer_bias: Option<f64>,
    accelerometer_delay: Option<f64>,
}

/// `[ulog]`: write the flight log as `flight_log.ulg` too, at these rates (Hz).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct UlogFile {
    rate: f64,
    attitude_rate: Option<f64>,
    velocity_rate: Option<f64>,
    motor_rate: Option<f64>,
    jitter: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorFile {
    two_zeta: Option<f64>,
    natural_frequency: Option<f64>,
}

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
    yaw_last: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DisturbanceFile {
    force: Option<V3>,
    torque: Option<V3>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FtcFile {
    enabled: Option<bool>,
    start_time: Option<f64>,
    detector: Option<String>,
    reduced_attitude: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultFile {
    rotor: usize,
    alpha: f64,
    time: f64,
}

impl Scenario {
    /// Load a built-in scenario by name ([`BUILT_IN`]) or a file.
    pub fn load(name_or_path: &str) -> Result<Scenario, ScenarioError> {
        let source = ScenarioSource::locate(name_or_path)?;
        Scenario::from_toml_str(&source.text, &source.origin, &source.default_name, &source.dir)
    }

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
        // The overrides in order, each on top of those before it: the first whose
        // addition fails is responsible, and the error is the one of the file as it is
        // then (so `--set aero.enabled=true --set aero.rotor_drag=-1` is told about the
        // drag, as the same two keys in a file would be, not that aero is off).
        let mut last = plain;
        for k in 0..overrides.len() {
            let e = match source.with_overrides(&overrides[..=k]) {
                Ok(s) => {
                    last = s;
                    continue;
                }
                Err(e) => e,
            };
            let (key, value) = &overrides[k];
            if k == 0 || source.with_overrides(std::slice::from_ref(&overrides[k])).is_err() {
                return Err(override_error(key, value, e));
            }
            // Fine on its own, wrong with the ones before it: name them all.
            let mut keys: String = overrides[..k].iter().map(|(k, v)| format!("{k}={v} --set ")).collect();
            keys.push_str(key);
            return Err(override_error(&keys, value, e));
        }
        Ok(last)
    }

    /// Parse and validate a scenario. `origin` names it in messages; `default_name`
    /// is used without a `name` key; `dir` resolves a relative airframe path. The
    /// values go through [`ScenarioBuilder::build`](super::ScenarioBuilder::build), so a file and code are held to the
    /// same limits with the same messages.
    pub fn from_toml_str(text: &str, origin: &str, default_name: &str, dir: &Path) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text)
            .map_err(|e| ScenarioError::Syntax { origin: origin.to_string(), message: one_line(text, &e) })?;
        if file.trajectory.kind == "minimum-snap" && file.trajectory.total_time.is_some() {
            // Searching the split is the one slow step of a load (up to a second): first
            // validate everything else with the path's start standing in for it (the
            // same initial state), then solve.
            Scenario::from_file(&file, origin, default_name, dir, PathSolve::Later)?;
        }
        Scenario::from_file(&file, origin, default_name, dir, PathSolve::Now)
    }

    fn from_file(
        file: &ScenarioFile,
        origin: &str,
        default_name: &str,
        dir: &Path,
        solve: PathSolve,
    ) -> Result<Scenario, ScenarioError> {
        let c = Checker { origin };

        let airframe = load_airframe(&file.airframe, dir)
            .map_err(|source| ScenarioError::Airframe { origin: origin.to_string(), source })?;
        if airframe.mass().is_none() || airframe.inertia().is_none() {
            return Err(c.err("airframe", format!("an airframe with mass and inertia; `{}` lacks them", file.airframe)));
        }
        let trajectory = build_trajectory(&c, &file.trajectory, solve)?;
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
        let preset = match file.world.as_deref() {
            None => WorldPreset::Paper,
            Some(name) => WorldPreset::from_name(name)
                .ok_or_else(|| c.err("world", format!("one of {}, got \"{name}\"", WorldPreset::NAMES)))?,
        };
        let pm = preset.mismatch();
        let mf = &file.mismatch;
        let factor = mf.factor;
        b = b
            .mismatch(Mismatch {
                mass: mf.mass.or(factor).unwrap_or(pm.mass),
                inertia: mf.inertia.or(factor).unwrap_or(pm.inertia),
                thrust_coefficient: mf.thrust_coefficient.or(factor).unwrap_or(pm.thrust_coefficient),
                torque_coefficient: mf.torque_coefficient.or(factor).unwrap_or(pm.torque_coefficient),
                rotor_spread: mf.rotor_spread.unwrap_or(pm.rotor_spread),
                com_offset: mf.com_offset.unwrap_or(pm.com_offset),
                motor_bandwidth: mf.motor_bandwidth.unwrap_or(pm.motor_bandwidth),
                gyro_delay: mf.gyro_delay.unwrap_or(pm.gyro_delay),
                gyro_noise: mf.gyro_noise.unwrap_or(pm.gyro_noise),
            })
            .motor(
                file.motor.two_zeta.unwrap_or(MOTOR_TWO_ZETA),
                file.motor.natural_frequency.unwrap_or(MOTOR_NATURAL_FREQUENCY),
            );
        let sf = &file.sensors;
        let sd = preset.sensors();
        b = b.sensors(InertialErrors {
            gyro_bias: sf.gyro_bias.unwrap_or(sd.gyro_bias),
            gyro_bias_walk: sf.gyro_bias_walk.unwrap_or(sd.gyro_bias_walk),
            vibration: sf.vibration.unwrap_or(sd.vibration),
            accelerometer_noise: sf.accelerometer_noise.unwrap_or(sd.accelerometer_noise),
            accelerometer_bias: sf.accelerometer_bias.unwrap_or(sd.accelerometer_bias),
            accelerometer_delay: sf.accelerometer_delay.unwrap_or(sd.accelerometer_delay),
        });
        let wf = &file.wind;
        // The wind acts only through the aerodynamics: without them the preset's wind is
        // dropped (calm air, which is what the vehicle then flies in), and a wind key set
        // is refused by `Scenario::validate`.
        let wd = if file.aero.enabled.unwrap_or(preset.aero()) { preset.wind() } else { WindSettings::CALM };
        b = b.wind(WindSettings {
            mean: wf.mean.unwrap_or(wd.mean),
            direction_deg: wf.direction_deg.unwrap_or(wd.direction_deg),
            turbulence: wf.turbulence.unwrap_or(wd.turbulence),
            altitude: wf.altitude.unwrap_or(wd.altitude),
            gust_amplitude: wf.gust_amplitude.unwrap_or(wd.gust_amplitude),
            gust_duration: wf.gust_duration.unwrap_or(wd.gust_duration),
            gust_interval: wf.gust_interval.unwrap_or(wd.gust_interval),
        });
        let af = &file.aero;
        let aero = if af.enabled.unwrap_or(preset.aero()) {
            // The airframe's coefficients (its file's `[aero]` table, or the defaults of its
            // size); a key of the scenario's `[aero]` wins.
            let d = b.airframe.as_ref().map_or(AeroCoefficients::PAPER_HEXAROTOR, Airframe::aero);
            Some(AeroCoefficients {
                body_drag: af.body_drag.unwrap_or(d.body_drag),
                rotor_drag: af.rotor_drag.unwrap_or(d.rotor_drag),
                rotor_drag_axial: af.rotor_drag_axial.unwrap_or(d.rotor_drag_axial),
                translational_lift: af.translational_lift.unwrap_or(d.translational_lift),
                flapping: af.flapping.unwrap_or(d.flapping),
                hub_height: af.hub_height.unwrap_or(d.hub_height),
            })
        } else {
            let given = [
                af.body_drag.is_some(),
                af.rotor_drag.is_some(),
                af.rotor_drag_axial.is_some(),
                af.translational_lift.is_some(),
                af.flapping.is_some(),
                af.hub_height.is_some(),
            ];
            if given.iter().any(|&g| g) {
                return Err(c.err("aero", "coefficients only with `enabled = true` (or `world = \"realistic\"`)"));
            }
            None
        };
        b = b.aero(aero);
        let bd = preset.battery();
        b = b.battery(BatterySag {
            sag: file.battery.sag.unwrap_or(bd.sag),
            over: file.battery.over.unwrap_or(bd.over),
        });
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
            yaw_last: g.yaw_last.unwrap_or(preset.yaw_last()),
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
            reduced_attitude: file.ftc.reduced_attitude.unwrap_or(true),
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
        if let Some(u) = &file.ulog {
            b = b.ulog(UlogRates {
                rate: u.rate,
                attitude_rate: u.attitude_rate.unwrap_or(u.rate),
                velocity_rate: u.velocity_rate.unwrap_or(u.rate),
                motor_rate: u.motor_rate.unwrap_or(u.rate),
                jitter: u.jitter.unwrap_or(0.0),
            });
        }
        b.build()
    }
}

/// A scenario's text and where it came from (a file or a built-in).
struct ScenarioSource {
    text: String,
    origin: String,
    default_name: String,
    dir: PathBuf,
}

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
            override_value(value).and_then(|v| set_dotted(&mut table, key, v)).map_err(|message| {
                ScenarioError::Field { origin: self.origin.clone(), field: key.clone(), expected: message }
            })?;
        }
        let edited = toml::to_string(&table).map_err(|e| syntax(e.to_string()))?;
        let origin = format!("{} with the overrides", self.origin);
        Scenario::from_toml_str(&edited, &origin, &self.default_name, &self.dir)
    }
}

fn override_error(key: &str, value: &str, source: ScenarioError) -> ScenarioError {
    ScenarioError::Override { key: key.to_string(), value: value.to_string(), source: Box::new(source) }
}

/// An override's value: a TOML value if it reads as one (`0.04`, `true`, `[1, 2]`,
/// `{ x = 1 }`), otherwise the text as a string; `Err` for a number written out that does
/// not fit in f64 (`1e400`: TOML refuses it, and as a string it would be reported as the
/// wrong type).
pub(crate) fn override_value(text: &str) -> Result<toml::Value, String> {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) if t.len() == 1 => Ok(t.remove("v").unwrap_or_else(|| toml::Value::String(text.to_string()))),
        _ => match text.trim().parse::<f64>() {
            Ok(v) if v.is_infinite() && !text.to_ascii_lowercase().contains("inf") => {
                Err(format!("a number within the range of f64 (this one overflows), got `{text}`"))
            }
            _ => Ok(toml::Value::String(text.to_string())),
        },
    }
}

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

fn load_airframe(name: &str, dir: &Path) -> Result<Airframe, AirframeError> {
    if crate::airframe::presets::by_name(name).is_some() {
        return Airframe::load(name);
    }
    let p = Path::new(name);
    let resolved: PathBuf = if p.is_relative() { dir.join(p) } else { p.to_path_buf() };
    Airframe::load(&resolved.to_string_lossy())
}

/// Case 1's reference ([`trajectory::paper_case1`]), solved once per process: its
/// time-allocation search costs tens of milliseconds, a flight of case 1 not many more, and
/// [`Scenario::load_with_overrides`] reads the file twice (on its own, then with the
/// overrides). The solution depends on constants only, so every copy is the same.
fn paper_case1_once() -> Trajectory {
    static CASE1: std::sync::OnceLock<Trajectory> = std::sync::OnceLock::new();
    CASE1.get_or_init(trajectory::paper_case1).clone()
}

/// Whether [`build_trajectory`] solves a minimum-snap path with `total_time` now, or
/// only checks its input and stands in a hover at its first waypoint (the path's start:
/// the same initial state) so that the rest of the scenario is validated first.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PathSolve {
    Now,
    Later,
}

fn build_trajectory(c: &Checker<'_>, t: &TrajectoryFile, solve: PathSolve) -> Result<Trajectory, ScenarioError> {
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
            let given = t.waypoints.as_ref().ok_or_else(|| need("waypoints"))?;
            if given.len() > trajectory::MAX_WAYPOINTS {
                let e = TrajectoryError::TooManyWaypoints {
                    given: given.len(),
                    max: trajectory::MAX_WAYPOINTS,
                    what: "on a minimum-snap path (its linear system is solved densely)",
                };
                return Err(traj_err("waypoints", e));
            }
            let mut w: Vec<Vector3<f64>> = Vec::new();
            for (k, &p) in given.iter().enumerate() {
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
                    if solve == PathSolve::Later {
                        trajectory::check_allocation_input(&w, total, rule).map_err(|e| traj_err("waypoints", e))?;
                        return Trajectory::hover(w[0], yaw).map_err(|e| traj_err("waypoints", e));
                    }
                    MinimumSnap::with_time_allocation(&w, total, rule).map_err(|e| traj_err("waypoints", e))?
                }
                (None, None) => return Err(need("segment_times")),
            };
            Ok(Trajectory::MinimumSnap(path.with_yaw(yaw)))
        }
        "paper-case1" => Ok(paper_case1_once()),
        _ => Ok(trajectory::paper_case2()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::flight::trajectory::SEARCHES;

    /// A minimum-snap scenario through `n` waypoints with `total_time` (`top` holds
    /// top-level keys).
    fn path(n: usize, top: &str) -> String {
        let w: Vec<String> = (0..n).map(|k| format!("[{k}.0, {}.0, -1.0]", k % 2)).collect();
        format!(
            "airframe = \"paper-hexarotor\"\nduration = 1.0\n{top}\n[trajectory]\nkind = \"minimum-snap\"\n\
             waypoints = [{}]\ntotal_time = {}.0\n",
            w.join(", "),
            2 * n
        )
    }

    fn load(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_str(text, "t.toml", "t", Path::new(""))
    }

    #[test]
    fn the_path_is_solved_last_and_once() {
        let searches = || SEARCHES.with(|n| n.get());
        // Every other value is checked before the split search: a bad step costs none.
        let e = load(&path(16, "step = 1.0")).unwrap_err().to_string();
        assert!(e.contains("`step`"), "{e}");
        assert_eq!(searches(), 0);
        let e = load(&path(17, "")).unwrap_err().to_string();
        assert!(e.contains("`trajectory.waypoints`") && e.contains("at most 16 waypoints"), "{e}");
        assert_eq!(searches(), 0);
        // The file and each of its overrides load the same path: one search.
        let file = std::env::temp_dir().join(format!("rotor-ftc-path-once-{}.toml", std::process::id()));
        std::fs::write(&file, path(6, "")).unwrap();
        let name = file.display().to_string();
        let sets = |list: &[(&str, &str)]| list.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect::<Vec<_>>();
        Scenario::load_with_overrides(&name, &sets(&[("duration", "2.0"), ("seed", "3")])).unwrap();
        assert_eq!(searches(), 1);
        let e = Scenario::load_with_overrides(&name, &sets(&[("seed", "4"), ("step", "1.0")])).unwrap_err().to_string();
        assert!(e.contains("--set step=1.0") && e.contains("`step`"), "{e}");
        assert_eq!(searches(), 1);
        let _ = std::fs::remove_file(&file);
    }

    #[test]
    fn a_minimum_snap_path_has_at_most_100_waypoints() {
        let w: Vec<String> = (0..101).map(|k| format!("[{k}.0, 0.0, -1.0]")).collect();
        let times = vec!["1.0"; 100].join(", ");
        let text = format!(
            "airframe = \"paper-hexarotor\"\nduration = 1.0\n[trajectory]\nkind = \"minimum-snap\"\n\
             waypoints = [{}]\nsegment_times = [{times}]\n",
            w.join(", ")
        );
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains("`trajectory.waypoints`") && e.contains("at most 100 waypoints"), "{e}");
    }
}
