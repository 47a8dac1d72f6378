//! The flight log as a PX4 ULog (`flight_log.ulg`), at rates the scenario chooses
//! (its `[ulog]` table, [`UlogRates`]): the topics `identification::px4_log` (feature `formats`)
//! reads, under PX4's names, so that pyulog opens the file as it opens a vehicle's.
//!
//! Each topic is sampled from the flight-log rows (one per simulation step: the
//! measured, noisy and delayed rates, attitude, velocity and specific force, and the
//! commanded speeds). Topic `j` with rate `r_j` is written at the first row with
//! `t ≥ τ_j`, and its next time is `τ_j ← τ_j + (1 + ε U(−1, 1)) / r_j` (`ε` the jitter,
//! `U` uniform, drawn from a generator seeded by the scenario's seed; `τ_j` = the first
//! row's time at the start), so steps are whole simulation steps, uneven when `ε > 0`
//! (or when `1/r_j` is not a whole number of steps), with mean `1/r_j`. Timestamps are µs since a boot
//! [`START_TIMESTAMP_US`] before the run's `t = 0`, `round(t · 10⁶)` after the start.
//!
//! Written: `vehicle_angular_velocity` (`xyz`), `sensor_combined` (`gyro_rad`,
//! `accelerometer_m_s2`) at the rate; `vehicle_attitude` (`q`, w first, body FRD →
//! NED); `vehicle_local_position` (`vx, vy, vz`); `actuator_motors` (`control` = the
//! commanded speed over the rotor's `max_speed`, with `THR_MDL_FAC = 0`, so that
//! `ω = max_speed · u`) and `actuator_outputs` (`output` = `1000 + 1000 u` µs, with
//! `PWM_MAIN_MIN/MAX = 1000/2000`); the airframe as `CA_ROTOR*` parameters (PX4's
//! `CT` = `k_t / 10⁻⁵`, `KM` = `±k_d / k_t`, positive for ccw), as
//! [`crate::airframe::px4`] reads them back.

/// The log's boot time at the run's `t = 0`, µs (so `t = 0` is not boot itself).
pub const START_TIMESTAMP_US: u64 = 20_000_000;

/// The most rotors `actuator_motors` carries (PX4's 12).
pub const MAX_LOGGED_MOTORS: usize = 12;

pub use crate::simulation::scenario::ulog::UlogRates;

#[cfg(feature = "formats")]
pub use writer::UlogFlightLog;

#[cfg(feature = "formats")]
mod writer {
    use std::io::Write;

    use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::{UlogRates, MAX_LOGGED_MOTORS, START_TIMESTAMP_US};
    use crate::airframe::px4::PX4_CT_TO_SI;
    use crate::airframe::{Airframe, Spin};
    use crate::identification::ulog::{Format, UlogWriter};

    /// The topics written, in subscription order: (name, format).
    const FORMATS: [(&str, &str); 6] = [
        ("vehicle_angular_velocity", "uint64_t timestamp;uint64_t timestamp_sample;float[3] xyz;"),
        (
            "sensor_combined",
            "uint64_t timestamp;float[3] gyro_rad;uint32_t gyro_integral_dt;int32_t accelerometer_timestamp_relative;\
             float[3] accelerometer_m_s2;uint32_t accelerometer_integral_dt;",
        ),
        ("vehicle_attitude", "uint64_t timestamp;uint64_t timestamp_sample;float[4] q;"),
        ("vehicle_local_position", "uint64_t timestamp;uint64_t timestamp_sample;float vx;float vy;float vz;"),
        (
            "actuator_motors",
            "uint64_t timestamp;uint64_t timestamp_sample;float[12] control;uint16_t reversible_flags;",
        ),
        ("actuator_outputs", "uint64_t timestamp;uint32_t noutputs;float[16] output;"),
    ];

    /// Streams flight-log rows into a ULog (module docs).
    pub struct UlogFlightLog<W: Write> {
        out: UlogWriter<W>,
        rates: UlogRates,
        rng: StdRng,
        /// Next due time per topic group: rates, attitude, velocity, motors.
        due: [f64; 4],
        /// Last time written per group (for `*_integral_dt`), µs.
        last: [Option<u64>; 4],
        max_speed: Vec<f64>,
        next_sync: f64,
        buffer: Vec<u8>,
    }

    fn f32s(buffer: &mut Vec<u8>, values: impl IntoIterator<Item = f64>) {
        for v in values {
            buffer.extend_from_slice(&(v as f32).to_le_bytes());
        }
    }

    impl<W: Write> UlogFlightLog<W> {
        /// Start the log on `out` for `airframe` (every rotor needs a `max_speed`, at most
        /// [`MAX_LOGGED_MOTORS`] rotors), `seed` seeding the jitter; `label` goes into the
        /// log's first text message.
        pub fn new(out: W, airframe: &Airframe, rates: UlogRates, seed: u64, label: &str) -> std::io::Result<Self> {
            let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
            let n = airframe.rotor_count();
            if n > MAX_LOGGED_MOTORS {
                return Err(invalid(format!(
                    "a ULog flight log carries at most {MAX_LOGGED_MOTORS} motors (actuator_motors); the airframe has {n}"
                )));
            }
            let max_speed = airframe
                .rotors()
                .iter()
                .enumerate()
                .map(|(i, r)| r.max_speed.ok_or_else(|| invalid(format!("rotor {} has no max_speed", i + 1))))
                .collect::<Result<Vec<f64>, _>>()?;
            let mut w = UlogWriter::new(out, START_TIMESTAMP_US)?;
            for (name, fields) in FORMATS {
                w.format(&Format::parse(&format!("{name}:{fields}")).map_err(invalid)?)?;
            }
            w.info_text("sys_name", "rotor-ftc simulate")?;
            w.parameter_float("THR_MDL_FAC", 0.0)?;
            w.parameter_int("PWM_MAIN_MIN", 1000)?;
            w.parameter_int("PWM_MAIN_MAX", 2000)?;
            w.parameter_int("CA_ROTOR_COUNT", n as i32)?;
            for (k, r) in airframe.rotors().iter().enumerate() {
                let km = r.torque_coefficient / r.thrust_coefficient;
                let km = if r.spin == Spin::Cw { -km } else { km };
                for (suffix, v) in [
                    ("PX", r.position.x),
                    ("PY", r.position.y),
                    ("PZ", r.position.z),
                    ("AX", r.axis.x),
                    ("AY", r.axis.y),
                    ("AZ", r.axis.z),
                    ("KM", km),
                    ("CT", r.thrust_coefficient / PX4_CT_TO_SI),
                ] {
                    w.parameter_float(&format!("CA_ROTOR{k}_{suffix}"), v as f32)?;
                }
            }
            for (id, (name, _)) in FORMATS.iter().enumerate() {
                w.add_logged(0, id as u16, name)?;
            }
            w.logging(b'6', START_TIMESTAMP_US, label)?;
            Ok(UlogFlightLog {
                out: w,
                rates,
                rng: StdRng::seed_from_u64(seed ^ 0x554C_6F67_4A69_7474),
                due: [f64::NEG_INFINITY; 4],
                last: [None; 4],
                max_speed,
                next_sync: 1.0,
                buffer: Vec::with_capacity(128),
            })
        }

        fn next_due(&mut self, t: f64, rate: f64) -> f64 {
            let u: f64 = self.rng.random_range(-1.0..=1.0);
            t + (1.0 + self.rates.jitter * u) / rate
        }

        /// One flight-log row: `t, ω (3), v (3), R (9, row-major), cmd (n), f (3)`
        /// ([`crate::simulation::output::record::flight_log_columns`]).
        pub fn row(&mut self, row: &[f64]) -> std::io::Result<()> {
            let n = self.max_speed.len();
            if row.len() != 16 + n + 3 {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    "a flight-log row of the wrong length",
                ));
            }
            let t = row[0];
            // Half a microsecond of slack: times are sums of steps.
            let ready = |due: f64| t >= due - 5e-7;
            let ts = START_TIMESTAMP_US + (t * 1e6).round().max(0.0) as u64;
            let rates = [self.rates.rate, self.rates.attitude_rate, self.rates.velocity_rate, self.rates.motor_rate];
            for group in 0..4 {
                if !ready(self.due[group]) {
                    continue;
                }
                // From the previous due time, not from t: the mean step stays 1/r however the
                // simulation steps round it.
                let base = if self.due[group].is_finite() { self.due[group] } else { t };
                self.due[group] = self.next_due(base, rates[group]);
                let dt = self.last[group].map_or(0, |l| (ts - l) as u32);
                self.last[group] = Some(ts);
                let b = &mut self.buffer;
                match group {
                    0 => {
                        b.clear();
                        b.extend_from_slice(&ts.to_le_bytes());
                        b.extend_from_slice(&ts.to_le_bytes());
                        f32s(b, row[1..4].iter().copied());
                        self.out.data(0, b)?;
                        let b = &mut self.buffer;
                        b.clear();
                        b.extend_from_slice(&ts.to_le_bytes());
                        f32s(b, row[1..4].iter().copied());
                        b.extend_from_slice(&dt.to_le_bytes());
                        b.extend_from_slice(&0i32.to_le_bytes());
                        f32s(b, row[16 + n..19 + n].iter().copied());
                        b.extend_from_slice(&dt.to_le_bytes());
                        self.out.data(1, b)?;
                    }
                    1 => {
                        let r = Matrix3::from_row_slice(&row[7..16]);
                        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
                        b.clear();
                        b.extend_from_slice(&ts.to_le_bytes());
                        b.extend_from_slice(&ts.to_le_bytes());
                        f32s(b, [q.w, q.i, q.j, q.k]);
                        self.out.data(2, b)?;
                    }
                    2 => {
                        b.clear();
                        b.extend_from_slice(&ts.to_le_bytes());
                        b.extend_from_slice(&ts.to_le_bytes());
                        f32s(b, row[4..7].iter().copied());
                        self.out.data(3, b)?;
                    }
                    _ => {
                        let max = &self.max_speed;
                        let u = |i: usize| (i < n).then(|| row[16 + i] / max[i]);
                        b.clear();
                        b.extend_from_slice(&ts.to_le_bytes());
                        b.extend_from_slice(&ts.to_le_bytes());
                        f32s(b, (0..MAX_LOGGED_MOTORS).map(|i| u(i).unwrap_or(f64::NAN)));
                        b.extend_from_slice(&0u16.to_le_bytes());
                        self.out.data(4, b)?;
                        let b = &mut self.buffer;
                        b.clear();
                        b.extend_from_slice(&ts.to_le_bytes());
                        b.extend_from_slice(&(n as u32).to_le_bytes());
                        f32s(b, (0..16).map(|i| u(i).map_or(0.0, |u| 1000.0 + 1000.0 * u)));
                        self.out.data(5, b)?;
                    }
                }
            }
            if t >= self.next_sync {
                self.out.sync()?;
                self.next_sync += 1.0;
            }
            Ok(())
        }

        /// Flush and hand back the output.
        pub fn finish(self) -> std::io::Result<W> {
            self.out.finish()
        }
    }
}
