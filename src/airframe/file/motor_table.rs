//! The airframe file's `[motor]` table ([`crate::airframe::motor_map`]):
//!
//! ```toml
//! [motor]
//! input = "pwm"            # or "normalized"
//! pwm_min = 1000.0         # µs (default: the log's PWM_MAIN_MIN)
//! pwm_max = 2000.0         # µs (default: the log's PWM_MAIN_MAX)
//! deadband = 0.05          # fraction of the range below which the rotor stands still
//! speed_offset = 80.0      # rad/s at the bottom of the range
//! speed_per_unit = 850.0   # rad/s over the full range
//! outputs = [1, 2, 3, 4]   # output channel of each rotor (default: channel i → rotor i)
//! ```
//!
//! `input = "normalized"` takes `thrust_model_factor` (PX4's `THR_MDL_FAC`, default the
//! log's) and `max_speed` (rad/s, default each rotor's) instead.

use toml::{Table, Value};

use crate::airframe::motor_map::{MotorInput, MotorMap};
use crate::airframe::{AirframeError, MAX_ROTORS};

const PWM_KEYS: [&str; 7] = ["input", "pwm_min", "pwm_max", "deadband", "speed_offset", "speed_per_unit", "outputs"];
const NORMALIZED_KEYS: [&str; 4] = ["input", "thrust_model_factor", "max_speed", "outputs"];

fn number(
    t: &Table,
    origin: &str,
    key: &str,
    expected: &str,
    ok: impl Fn(f64) -> bool,
) -> Result<Option<f64>, AirframeError> {
    let field = format!("`motor.{key}`");
    match t.get(key) {
        None => Ok(None),
        Some(Value::Float(x)) if ok(*x) => Ok(Some(*x)),
        Some(Value::Integer(i)) if ok(*i as f64) => Ok(Some(*i as f64)),
        Some(v) => Err(AirframeError::field(origin, field, format!("{expected}, got {v}"))),
    }
}

/// Parse the `[motor]` table of an airframe with `rotors` rotors.
pub(super) fn parse(t: &Table, origin: &str, rotors: usize) -> Result<MotorMap, AirframeError> {
    let input = match t.get("input") {
        Some(Value::String(s)) if s == "pwm" || s == "normalized" => s.as_str(),
        Some(v) => {
            return Err(AirframeError::field(origin, "`motor.input`", format!("\"pwm\" or \"normalized\", got {v}")))
        }
        None => return Err(AirframeError::field(origin, "`motor.input`", "\"pwm\" or \"normalized\"; it is missing")),
    };
    let keys: &[&str] = if input == "pwm" { &PWM_KEYS } else { &NORMALIZED_KEYS };
    for key in t.keys() {
        if !keys.contains(&key.as_str()) {
            return Err(AirframeError::field(
                origin,
                format!("`motor.{key}`"),
                format!("one of the keys of input = \"{input}\" ({}); this key is unknown", keys.join(", ")),
            ));
        }
    }
    let finite = |x: f64| x.is_finite();
    let input = if input == "pwm" {
        let pwm_min =
            number(t, origin, "pwm_min", "a pulse width in µs within [0, 1e5]", |x| (0.0..=1e5).contains(&x))?;
        let pwm_max =
            number(t, origin, "pwm_max", "a pulse width in µs within [0, 1e5]", |x| (0.0..=1e5).contains(&x))?;
        if let (Some(lo), Some(hi)) = (pwm_min, pwm_max) {
            if hi <= lo {
                return Err(AirframeError::field(
                    origin,
                    "`motor.pwm_max`",
                    format!("a pulse above pwm_min = {lo} µs, got {hi}"),
                ));
            }
        }
        let speed_per_unit = number(t, origin, "speed_per_unit", "a speed gain > 0 rad/s", |x| finite(x) && x > 0.0)?
            .ok_or_else(|| {
            AirframeError::field(
                origin,
                "`motor.speed_per_unit`",
                "the speed gained over the PWM range, rad/s; it is missing",
            )
        })?;
        MotorInput::Pwm {
            pwm_min,
            pwm_max,
            deadband: number(t, origin, "deadband", "a fraction in [0, 1)", |x| (0.0..1.0).contains(&x))?
                .unwrap_or(0.0),
            speed_offset: number(t, origin, "speed_offset", "a speed >= 0 rad/s", |x| finite(x) && x >= 0.0)?
                .unwrap_or(0.0),
            speed_per_unit,
        }
    } else {
        MotorInput::Normalized {
            thrust_model_factor: number(t, origin, "thrust_model_factor", "PX4's THR_MDL_FAC, in [0, 1]", |x| {
                (0.0..=1.0).contains(&x)
            })?,
            max_speed: number(t, origin, "max_speed", "a top speed > 0 rad/s", |x| finite(x) && x > 0.0)?,
        }
    };
    let outputs = match t.get("outputs") {
        None => None,
        Some(Value::Array(a)) => {
            let expected = format!("{rotors} distinct output channels from 1 to {MAX_ROTORS}, one per rotor");
            let mut out = Vec::with_capacity(a.len());
            for v in a {
                match v {
                    Value::Integer(c) if (1..=MAX_ROTORS as i64).contains(c) && !out.contains(&((*c - 1) as usize)) => {
                        out.push((*c - 1) as usize)
                    }
                    v => return Err(AirframeError::field(origin, "`motor.outputs`", format!("{expected}, got {v}"))),
                }
            }
            if out.len() != rotors {
                return Err(AirframeError::field(
                    origin,
                    "`motor.outputs`",
                    format!("{expected}, got {} entries", out.len()),
                ));
            }
            Some(out)
        }
        Some(v) => {
            return Err(AirframeError::field(origin, "`motor.outputs`", format!("an array of channels, got {v}")))
        }
    };
    Ok(MotorMap { input, outputs })
}

/// The `[motor]` table of `map`, as [`parse`] reads it.
pub(super) fn to_toml(map: &MotorMap) -> String {
    let mut s = String::from("\n[motor]\n");
    let opt = |s: &mut String, key: &str, v: Option<f64>| {
        if let Some(v) = v {
            *s += &format!("{key} = {v:?}\n");
        }
    };
    match &map.input {
        MotorInput::Pwm { pwm_min, pwm_max, deadband, speed_offset, speed_per_unit } => {
            s += "input = \"pwm\"\n";
            opt(&mut s, "pwm_min", *pwm_min);
            opt(&mut s, "pwm_max", *pwm_max);
            s += &format!(
                "deadband = {deadband:?}\nspeed_offset = {speed_offset:?}\nspeed_per_unit = {speed_per_unit:?}\n"
            );
        }
        MotorInput::Normalized { thrust_model_factor, max_speed } => {
            s += "input = \"normalized\"\n";
            opt(&mut s, "thrust_model_factor", *thrust_model_factor);
            opt(&mut s, "max_speed", *max_speed);
        }
    }
    if let Some(o) = &map.outputs {
        s += &format!("outputs = [{}]\n", o.iter().map(|c| (c + 1).to_string()).collect::<Vec<_>>().join(", "));
    }
    s
}

#[cfg(test)]
mod tests {
    use crate::airframe::file::from_toml_str;
    use crate::airframe::motor_map::{MotorInput, MotorMap};

    fn quad(motor: &str) -> String {
        let mut s = format!("mass = 1.0\ninertia = [0.01, 0.01, 0.02]\nthrust_coefficient = 1e-5\ntorque_coefficient = 1e-7\nmax_speed = 900.0\n{motor}\n");
        for (x, y, spin) in [(1.0, 1.0, "ccw"), (-1.0, -1.0, "ccw"), (1.0, -1.0, "cw"), (-1.0, 1.0, "cw")] {
            s += &format!("[[rotor]]\nposition = [{x}, {y}, 0.0]\nspin = \"{spin}\"\n");
        }
        s
    }

    #[test]
    fn a_motor_table_is_read_and_written_back() {
        let text = quad("[motor]\ninput = \"pwm\"\npwm_min = 1100\npwm_max = 1900.0\ndeadband = 0.05\nspeed_offset = 80.0\nspeed_per_unit = 800.0\noutputs = [2, 1, 4, 3]\n");
        let a = from_toml_str(&text, "q.toml").unwrap();
        let expected = MotorMap {
            input: MotorInput::Pwm {
                pwm_min: Some(1100.0),
                pwm_max: Some(1900.0),
                deadband: 0.05,
                speed_offset: 80.0,
                speed_per_unit: 800.0,
            },
            outputs: Some(vec![1, 0, 3, 2]),
        };
        assert_eq!(a.motor_map(), Some(&expected));
        let back = from_toml_str(&crate::airframe::file::to_toml_string(&a), "b.toml").unwrap();
        assert_eq!(back.motor_map(), Some(&expected));
        let n = from_toml_str(&quad("[motor]\ninput = \"normalized\"\nthrust_model_factor = 0.3\n"), "q.toml").unwrap();
        assert_eq!(
            n.motor_map(),
            Some(&MotorMap {
                input: MotorInput::Normalized { thrust_model_factor: Some(0.3), max_speed: None },
                outputs: None
            })
        );
        assert_eq!(from_toml_str(&quad(""), "q.toml").unwrap().motor_map(), None);
    }

    #[test]
    fn a_bad_motor_table_is_refused_naming_the_key() {
        for (table, expected) in [
            ("input = \"dshot\"", "q.toml: `motor.input`: expected \"pwm\" or \"normalized\", got \"dshot\""),
            ("input = \"pwm\"", "q.toml: `motor.speed_per_unit`: expected the speed gained over the PWM range, rad/s; it is missing"),
            ("input = \"pwm\"\nspeed_per_unit = 800\npwm_min = 2000\npwm_max = 1000", "q.toml: `motor.pwm_max`: expected a pulse above pwm_min = 2000 µs, got 1000"),
            ("input = \"pwm\"\nspeed_per_unit = 800\ndeadband = 1.0", "q.toml: `motor.deadband`: expected a fraction in [0, 1), got 1.0"),
            ("input = \"pwm\"\nspeed_per_unit = 0", "q.toml: `motor.speed_per_unit`: expected a speed gain > 0 rad/s, got 0"),
            ("input = \"normalized\"\nthrust_model_factor = 1.5", "q.toml: `motor.thrust_model_factor`: expected PX4's THR_MDL_FAC, in [0, 1], got 1.5"),
            ("input = \"normalized\"\nspeed_per_unit = 3", "q.toml: `motor.speed_per_unit`: expected one of the keys of input = \"normalized\" (input, thrust_model_factor, max_speed, outputs); this key is unknown"),
            ("input = \"normalized\"\noutputs = [1, 2, 3]", "q.toml: `motor.outputs`: expected 4 distinct output channels from 1 to 64, one per rotor, got 3 entries"),
            ("input = \"normalized\"\noutputs = [1, 2, 2, 3]", "q.toml: `motor.outputs`: expected 4 distinct output channels from 1 to 64, one per rotor, got 2"),
            ("input = \"normalized\"\noutputs = [0, 1, 2, 3]", "q.toml: `motor.outputs`: expected 4 distinct output channels from 1 to 64, one per rotor, got 0"),
        ] {
            let e = from_toml_str(&quad(&format!("[motor]\n{table}\n")), "q.toml").unwrap_err().to_string();
            assert_eq!(e, expected);
        }
    }
}
