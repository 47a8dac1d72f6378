//! PX4 flight logs (ULog, [`super::ulog`]) as the identifier's rows: body rates,
//! attitude, velocity, specific force and rotor speeds on one clock.
//!
//! Topics read (instance 0 of each):
//!
//! | quantity | topic, field | unit |
//! |---|---|---|
//! | body rates `ω` (FRD), **the row clock** | `vehicle_angular_velocity.xyz`, else `sensor_combined.gyro_rad` | rad/s |
//! | attitude `R` (body FRD → NED) | `vehicle_attitude.q` (w, x, y, z) | — |
//! | velocity (NED) | `vehicle_local_position.vx, vy, vz` | m/s |
//! | specific force (FRD), optional | `sensor_combined.accelerometer_m_s2`, else `vehicle_acceleration.xyz` | m/s² |
//! | motor outputs, optional | `actuator_motors.control` (0…1), else `actuator_outputs.output` (µs) | — |
//!
//! **Alignment** (no sample is invented, none interpolated): every topic keeps its own
//! clock, its messages' `timestamp` in µs since boot. The rate topic's samples are the
//! rows; row `k` at time `t_k` takes, of every other topic, its latest sample with
//! `timestamp ≤ t_k` (a zero-order hold of what the vehicle had published by then).
//! Rows before every required topic has a sample are left out (counted in
//! [`Px4Flight::rows_before_all_topics`]); a rate sample whose time does not increase
//! is left out (counted in [`Px4Flight::rates_out_of_order`]). The time of a row is
//! `t = (t_k − t_start) / 10⁶` s, `t_start` the header's timestamp (as pyulog and Flight
//! Review show it).
//!
//! Motor outputs become speeds through the airframe's `[motor]` table
//! ([`crate::airframe::motor_map`]): `input = "pwm"` reads `actuator_outputs`,
//! `input = "normalized"` reads `actuator_motors`; without a table, `actuator_motors` is
//! read as normalized with the log's `THR_MDL_FAC` and each rotor's `max_speed`, and
//! `actuator_outputs` is not read (µs say nothing about speed without the table).
//! Dropouts (`O` messages) are listed with their time; a file cut short is read up to
//! its last complete message ([`Px4Flight::truncated`]).

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use thiserror::Error;

use super::log::Row;
use super::ulog::{Layout, Message, Slot, UlogError, UlogReader};
use crate::airframe::motor_map::{MotorInput, ResolvedMotorMap, SpeedLaw};
use crate::airframe::Airframe;

/// Why a PX4 log could not be read for identification.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Px4LogError {
    /// The file is not a readable ULog.
    #[error(transparent)]
    Ulog(#[from] UlogError),
    /// A topic the identifier needs is not in the log.
    #[error("{path}: no `{topic}` samples in the log; expected them for {needed} (topics with samples: {present})")]
    MissingTopic {
        /// The path.
        path: String,
        /// The topic (or topics) looked for.
        topic: String,
        /// What it gives.
        needed: &'static str,
        /// The topics with at least one sample.
        present: String,
    },
    /// A topic lacks a field read from it.
    #[error("{path}: topic `{topic}` has no field `{field}`; expected {expected}")]
    MissingField {
        /// The path.
        path: String,
        /// The topic.
        topic: &'static str,
        /// The field.
        field: &'static str,
        /// What it is.
        expected: &'static str,
    },
    /// The motor outputs cannot be turned into speeds.
    #[error("{path}: motor outputs: {message}")]
    Motors {
        /// The path.
        path: String,
        /// Why.
        message: String,
    },
    /// No row has every required topic.
    #[error("{path}: no sample of `{rate_topic}` has a sample of every other topic at or before it; expected at least two rows")]
    NoRows {
        /// The path.
        path: String,
        /// The row clock's topic.
        rate_topic: &'static str,
    },
}

/// One aligned row (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FlightRow {
    /// Seconds since the log's start.
    pub t: f64,
    /// Body rates, rad/s (FRD).
    pub omega: Vector3<f64>,
    /// Velocity, m/s (NED).
    pub velocity: Vector3<f64>,
    /// Attitude, body → world.
    pub rotation: Matrix3<f64>,
    /// Specific force, m/s² (FRD), when the log has an accelerometer topic.
    pub specific_force: Option<Vector3<f64>>,
}

/// A stretch the logger lost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dropout {
    /// Seconds since the log's start of the last message before it.
    pub t: f64,
    /// Its length, s.
    pub duration: f64,
}

/// Where a truncated file ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truncation {
    /// Byte offset of the incomplete last message.
    pub offset: u64,
    /// Seconds since the start of the last complete data message.
    pub last_t: f64,
}

/// A PX4 log read and aligned (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Px4Flight {
    /// The rows.
    pub rows: Vec<FlightRow>,
    /// Rotor speeds (rad/s) per row, row-major (`rows.len() × n`), when the log's motor
    /// outputs were mapped; empty otherwise.
    pub speeds: Vec<f64>,
    /// The topic whose samples are the rows.
    pub rate_topic: &'static str,
    /// The topic the speeds come from, and the law used.
    pub motor_topic: Option<&'static str>,
    /// Why there are no speeds, when there are none.
    pub motors_off: Option<String>,
    /// The header's timestamp, µs since boot.
    pub start_timestamp: u64,
    /// Every parameter (`P` messages, the last value of each).
    pub parameters: BTreeMap<String, f64>,
    /// Dropouts, in order.
    pub dropouts: Vec<Dropout>,
    /// Set when the file was cut short.
    pub truncated: Option<Truncation>,
    /// Rate samples left out because some required topic had no sample yet.
    pub rows_before_all_topics: usize,
    /// Rate samples left out because their time did not increase.
    pub rates_out_of_order: usize,
    /// Samples read per topic.
    pub samples: BTreeMap<&'static str, usize>,
}

impl Px4Flight {
    /// Row `k` as the identifier's [`Row`] (`None` past the last): a
    /// [`Row::Missing`] naming the first topic field without a finite value (the rate
    /// topic's, `vehicle_local_position.vx`, `vehicle_attitude.q`), else a
    /// [`Row::Sample`]. When the log's motor outputs were mapped, `commanded` (length n)
    /// becomes that row's commanded effect `W̄_i = ω_i²`; otherwise it is left as it is.
    pub fn log_row(&self, k: usize, commanded: &mut [f64]) -> Option<Row> {
        let row = self.rows.get(k)?;
        let n = commanded.len();
        if let Some(s) = self.speeds.get(k * n..(k + 1) * n) {
            for (c, s) in commanded.iter_mut().zip(s) {
                *c = s * s;
            }
        }
        let missing = |column: String| Some(Row::Missing { t: row.t, column });
        if !row.omega.iter().all(|x| x.is_finite()) {
            missing(format!("{}.xyz", self.rate_topic))
        } else if !row.velocity.iter().all(|x| x.is_finite()) {
            missing("vehicle_local_position.vx".into())
        } else if !row.rotation.iter().all(|x| x.is_finite()) {
            missing("vehicle_attitude.q".into())
        } else {
            Some(Row::Sample { t: row.t, omega: row.omega, velocity: row.velocity, rotation: row.rotation })
        }
    }
}

/// The topics read, with the fields kept (in order) and their widths.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Topic {
    AngularVelocity,
    SensorCombined,
    Attitude,
    LocalPosition,
    Acceleration,
    Motors,
    Outputs,
}

const TOPICS: [Topic; 7] = [
    Topic::AngularVelocity,
    Topic::SensorCombined,
    Topic::Attitude,
    Topic::LocalPosition,
    Topic::Acceleration,
    Topic::Motors,
    Topic::Outputs,
];

impl Topic {
    fn name(self) -> &'static str {
        match self {
            Topic::AngularVelocity => "vehicle_angular_velocity",
            Topic::SensorCombined => "sensor_combined",
            Topic::Attitude => "vehicle_attitude",
            Topic::LocalPosition => "vehicle_local_position",
            Topic::Acceleration => "vehicle_acceleration",
            Topic::Motors => "actuator_motors",
            Topic::Outputs => "actuator_outputs",
        }
    }

    /// `(field, element count to read, what it is)`; a count of 0 reads the whole array.
    fn fields(self) -> &'static [(&'static str, usize, &'static str)] {
        match self {
            Topic::AngularVelocity => &[("xyz", 3, "the body rates in rad/s")],
            Topic::SensorCombined => &[
                ("gyro_rad", 3, "the gyro's body rates in rad/s"),
                ("accelerometer_m_s2", 3, "the accelerometer's specific force in m/s^2"),
            ],
            Topic::Attitude => &[("q", 4, "the attitude quaternion (w, x, y, z)")],
            Topic::LocalPosition => &[
                ("vx", 1, "the north velocity in m/s"),
                ("vy", 1, "the east velocity in m/s"),
                ("vz", 1, "the down velocity in m/s"),
            ],
            Topic::Acceleration => &[("xyz", 3, "the specific force in m/s^2")],
            Topic::Motors => &[("control", 0, "the normalized motor commands")],
            Topic::Outputs => &[("output", 0, "the output pulses in µs")],
        }
    }
}

/// One topic's samples: times (µs since boot) and values, row-major.
#[derive(Debug, Default, Clone)]
struct Series {
    time: Vec<u64>,
    values: Vec<f64>,
    width: usize,
}

impl Series {
    fn len(&self) -> usize {
        self.time.len()
    }

    fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }

    /// Sorted by time, equal times kept in file order.
    fn sorted(mut self) -> Series {
        if self.time.windows(2).all(|w| w[0] <= w[1]) {
            return self;
        }
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&k| self.time[k]);
        let time = order.iter().map(|&k| self.time[k]).collect();
        let values = order.iter().flat_map(|&k| self.row(k).to_vec()).collect();
        self.time = time;
        self.values = values;
        self
    }
}

/// A subscription being decoded.
struct Decoder {
    topic: Topic,
    timestamp: Slot,
    slots: Vec<Slot>,
}

/// Every parameter of a ULog file (`P` messages; the last value of each), read without
/// the data: what `import-px4` takes from a flight log.
pub fn read_ulog_parameters(path: &str) -> Result<BTreeMap<String, f64>, UlogError> {
    let mut reader = UlogReader::open(path)?;
    let mut out = BTreeMap::new();
    while let Some(m) = reader.next_message()? {
        match m {
            Message::Parameter { name, value } => {
                out.insert(name.to_string(), value);
            }
            Message::Data { .. } => break,
            _ => {}
        }
    }
    Ok(out)
}

/// Read the PX4 log at `path` for `airframe` (its `[motor]` table and rotors) and align
/// its topics (module docs).
pub fn read_px4_log(path: &str, airframe: &Airframe) -> Result<Px4Flight, Px4LogError> {
    let mut reader = UlogReader::open(path)?;
    let start = reader.start_timestamp();
    let mut formats = HashMap::new();
    let mut decoders: HashMap<u16, Decoder> = HashMap::new();
    let mut series: HashMap<&'static str, Series> = HashMap::new();
    let mut present: Vec<String> = Vec::new();
    // Subscriptions without a sample yet (for the list of topics with samples).
    let mut subscriptions: HashMap<u16, String> = HashMap::new();
    let mut parameters = BTreeMap::new();
    let mut dropouts = Vec::new();
    let mut last_time = start;
    let seconds = |ts: u64| (ts as f64 - start as f64) * 1e-6;
    while let Some(m) = reader.next_message()? {
        match m {
            Message::Format(f) => {
                formats.insert(f.name.clone(), f);
            }
            Message::Parameter { name, value } => {
                parameters.insert(name.to_string(), value);
            }
            Message::AddLogged { multi_id, msg_id, topic } => {
                subscriptions.insert(msg_id, topic.to_string());
                let Some(&t) = TOPICS.iter().find(|t| t.name() == topic) else { continue };
                if multi_id != 0 {
                    continue;
                }
                let layout = Layout::of(&formats, topic).map_err(|message| UlogError::Malformed {
                    path: path.into(),
                    offset: reader.message_offset(),
                    message,
                })?;
                let missing = |field: &'static str, expected: &'static str| Px4LogError::MissingField {
                    path: path.into(),
                    topic: t.name(),
                    field,
                    expected,
                };
                let timestamp = layout.slot("timestamp").ok_or_else(|| missing("timestamp", "the time in µs"))?;
                let mut slots = Vec::new();
                for &(field, count, expected) in t.fields() {
                    let mut slot = layout.slot(field).ok_or_else(|| missing(field, expected))?;
                    if count > 0 && slot.len < count {
                        return Err(missing(field, expected));
                    }
                    if count > 0 {
                        slot.len = count;
                    }
                    slots.push(slot);
                }
                let width = slots.iter().map(|s| s.len).sum();
                series.insert(t.name(), Series { width, ..Series::default() });
                decoders.insert(msg_id, Decoder { topic: t, timestamp, slots });
            }
            Message::Data { msg_id, data } => {
                if let Some(topic) = subscriptions.remove(&msg_id) {
                    if !present.contains(&topic) {
                        present.push(topic);
                    }
                }
                let Some(d) = decoders.get(&msg_id) else { continue };
                let Some(ts) = d.timestamp.get(data, 0) else { continue };
                let ts = ts as u64;
                let s = series.entry(d.topic.name()).or_default();
                // A message shorter than its fields (PX4 drops trailing padding only) is
                // read as far as it goes: the rest is NaN.
                s.time.push(ts);
                for slot in &d.slots {
                    for k in 0..slot.len {
                        s.values.push(slot.get(data, k).unwrap_or(f64::NAN));
                    }
                }
                last_time = last_time.max(ts);
            }
            Message::Dropout { duration_ms } => {
                dropouts.push(Dropout { t: seconds(last_time), duration: duration_ms as f64 * 1e-3 })
            }
            _ => {}
        }
    }
    let truncated = reader.truncated_at().map(|offset| Truncation { offset, last_t: seconds(last_time) });
    let samples: BTreeMap<&'static str, usize> = series.iter().map(|(k, s)| (*k, s.len())).collect();
    let mut take = |t: Topic| series.remove(t.name()).filter(|s| s.len() > 0).map(Series::sorted);
    let present_list = if present.is_empty() { "no topics".to_string() } else { present.join(", ") };
    let no_topic = |topic: &str, needed: &'static str| Px4LogError::MissingTopic {
        path: path.into(),
        topic: topic.into(),
        needed,
        present: present_list.clone(),
    };
    let sensor_combined = take(Topic::SensorCombined);
    let (rate_topic, rates, rate_offset) = match (take(Topic::AngularVelocity), &sensor_combined) {
        (Some(s), _) => (Topic::AngularVelocity.name(), s, 0),
        (None, Some(s)) => (Topic::SensorCombined.name(), s.clone(), 0),
        (None, None) => {
            return Err(no_topic("vehicle_angular_velocity` or `sensor_combined", "the body rates (the row clock)"))
        }
    };
    let attitude = take(Topic::Attitude).ok_or_else(|| no_topic("vehicle_attitude", "the attitude"))?;
    let position = take(Topic::LocalPosition).ok_or_else(|| no_topic("vehicle_local_position", "the velocity"))?;
    let (accel, accel_offset) = match (&sensor_combined, take(Topic::Acceleration)) {
        (Some(s), _) => (Some(s.clone()), 3),
        (None, Some(a)) => (Some(a), 0),
        (None, None) => (None, 0),
    };
    let (motors, motor_topic, map, motors_off) =
        motor_source(path, airframe, &parameters, take(Topic::Motors), take(Topic::Outputs))?;

    let n = airframe.rotor_count();
    let mut rows = Vec::with_capacity(rates.len());
    let mut speeds = Vec::new();
    let mut cursors = [0usize; 4];
    let mut before = 0;
    let mut out_of_order = 0;
    let mut last_row: Option<u64> = None;
    let mut buffer = vec![0.0; n];
    for k in 0..rates.len() {
        let tk = rates.time[k];
        if last_row.is_some_and(|l| tk <= l) {
            out_of_order += 1;
            continue;
        }
        // The latest sample at or before t_k of each other topic (cursors only advance:
        // the rows' times increase).
        let latest = |series: &Series, cursor: &mut usize| -> Option<usize> {
            while *cursor < series.len() && series.time[*cursor] <= tk {
                *cursor += 1;
            }
            cursor.checked_sub(1)
        };
        let a = latest(&attitude, &mut cursors[0]);
        let p = latest(&position, &mut cursors[1]);
        let f = accel.as_ref().map(|s| latest(s, &mut cursors[2]));
        let m = motors.as_ref().map(|s| latest(s, &mut cursors[3]));
        let (Some(a), Some(p)) = (a, p) else {
            before += 1;
            continue;
        };
        if f == Some(None) || m == Some(None) {
            before += 1;
            continue;
        }
        let w = &rates.row(k)[rate_offset..rate_offset + 3];
        let q = attitude.row(a);
        let v = position.row(p);
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])).to_rotation_matrix();
        let specific_force = match (f, &accel) {
            (Some(Some(i)), Some(s)) => {
                let x = &s.row(i)[accel_offset..accel_offset + 3];
                Some(Vector3::new(x[0], x[1], x[2]))
            }
            _ => None,
        };
        if let (Some(Some(i)), Some(s), Some(map)) = (m, &motors, &map) {
            map.speeds(s.row(i), &mut buffer);
            speeds.extend_from_slice(&buffer);
        }
        last_row = Some(tk);
        rows.push(FlightRow {
            t: seconds(tk),
            omega: Vector3::new(w[0], w[1], w[2]),
            velocity: Vector3::new(v[0], v[1], v[2]),
            rotation: *rotation.matrix(),
            specific_force,
        });
    }
    if rows.is_empty() {
        return Err(Px4LogError::NoRows { path: path.into(), rate_topic });
    }
    Ok(Px4Flight {
        rows,
        speeds,
        rate_topic,
        motor_topic,
        motors_off,
        start_timestamp: start,
        parameters,
        dropouts,
        truncated,
        rows_before_all_topics: before,
        rates_out_of_order: out_of_order,
        samples,
    })
}

type MotorSource = (Option<Series>, Option<&'static str>, Option<ResolvedMotorMap>, Option<String>);

/// Which motor topic is read, and the map to speeds (module docs).
fn motor_source(
    path: &str,
    airframe: &Airframe,
    parameters: &BTreeMap<String, f64>,
    motors: Option<Series>,
    outputs: Option<Series>,
) -> Result<MotorSource, Px4LogError> {
    let err = |message: String| Px4LogError::Motors { path: path.into(), message };
    let n = airframe.rotor_count();
    let map = airframe.motor_map();
    let channels = map.and_then(|m| m.outputs.clone()).unwrap_or_else(|| (0..n).collect());
    let normalized = |f: Option<f64>, max: Option<f64>| -> Result<SpeedLaw, Px4LogError> {
        let f = f.or_else(|| parameters.get("THR_MDL_FAC").copied()).unwrap_or(0.0);
        if !(0.0..=1.0).contains(&f) {
            return Err(err(format!("the log's THR_MDL_FAC = {f}; expected a thrust model factor in [0, 1]")));
        }
        let max_speed = (0..n)
            .map(|i| {
                max.or(airframe.rotors()[i].max_speed).ok_or_else(|| {
                    err(format!(
                        "rotor {} has no max_speed and the [motor] table gives none; expected the top speed in rad/s \
                         to turn actuator_motors into speeds",
                        i + 1
                    ))
                })
            })
            .collect::<Result<Vec<f64>, _>>()?;
        Ok(SpeedLaw::Normalized { thrust_model_factor: f, max_speed })
    };
    match map.map(|m| &m.input) {
        None => match motors {
            Some(s) => {
                let law = normalized(None, None)?;
                Ok((Some(s), Some("actuator_motors"), Some(ResolvedMotorMap { law, outputs: channels }), None))
            }
            None => {
                let why = if outputs.is_some() {
                    "the log has actuator_outputs (µs) but the airframe has no [motor] table to turn them into speeds"
                } else {
                    "the log has neither actuator_motors nor actuator_outputs"
                };
                Ok((None, None, None, Some(why.into())))
            }
        },
        Some(MotorInput::Normalized { thrust_model_factor, max_speed }) => {
            let s = motors.ok_or_else(|| {
                err("the [motor] table says input = \"normalized\" but the log has no actuator_motors topic".into())
            })?;
            let law = normalized(*thrust_model_factor, *max_speed)?;
            Ok((Some(s), Some("actuator_motors"), Some(ResolvedMotorMap { law, outputs: channels }), None))
        }
        Some(MotorInput::Pwm { pwm_min, pwm_max, deadband, speed_offset, speed_per_unit }) => {
            let s = outputs.ok_or_else(|| {
                err("the [motor] table says input = \"pwm\" but the log has no actuator_outputs topic".into())
            })?;
            let bound = |given: Option<f64>, name: &str, key: &str| {
                given.or_else(|| parameters.get(name).copied()).ok_or_else(|| {
                    err(format!(
                        "no `motor.{key}` in the airframe and no {name} parameter in the log; expected the pulse in µs"
                    ))
                })
            };
            let lo = bound(*pwm_min, "PWM_MAIN_MIN", "pwm_min")?;
            let hi = bound(*pwm_max, "PWM_MAIN_MAX", "pwm_max")?;
            if !(hi > lo) {
                return Err(err(format!("pwm_max = {hi} µs is not above pwm_min = {lo} µs")));
            }
            let law = SpeedLaw::Pwm {
                pwm_min: lo,
                pwm_max: hi,
                deadband: *deadband,
                speed_offset: *speed_offset,
                speed_per_unit: *speed_per_unit,
            };
            Ok((Some(s), Some("actuator_outputs"), Some(ResolvedMotorMap { law, outputs: channels }), None))
        }
    }
}

/// The PX4 parameter lines (`param set NAME VALUE`) of a log's `CA_*` parameters, for
/// [`crate::airframe::px4::from_px4_str`].
pub fn control_allocation_script(parameters: &BTreeMap<String, f64>) -> String {
    parameters
        .iter()
        .filter(|(k, _)| k.starts_with("CA_"))
        .map(|(k, v)| format!("param set {k} {}\n", *v as f32))
        .collect()
}
