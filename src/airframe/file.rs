//! The airframe file format (TOML). Top-level keys are defaults that a `[[rotor]]`
//! table may override:
//!
//! ```toml
//! name = "paper hexarotor (S900 class)"
//! mass = 6.05                                # kg (needed by simulate/identify)
//! inertia = [0.226249, 0.224466, 0.354769]   # kg m^2, principal; or a 3x3 array
//! thrust_coefficient = 6.5e-5                # N/(rad/s)^2
//! torque_coefficient = 1.7e-6                # N m/(rad/s)^2
//! min_speed = 0.0                            # rad/s
//! max_speed = 625.0                          # rad/s (optional: geometry-only files
//!                                            # are checked; simulate needs it)
//! [[rotor]]
//! position = [0.3897, 0.225, 0.0]            # m, body FRD
//! spin = "ccw"                               # seen from above
//! # axis = [0.0, 0.0, -1.0]                  # unit thrust direction (default up)
//! ```
//!
//! An optional `[aero]` table (before the `[[rotor]]` tables) gives the aerodynamic
//! coefficients of [`super::aero`]; each key left out takes its default from the size and
//! the rotors ([`AeroCoefficients::defaults_for`]):
//!
//! ```toml
//! [aero]
//! body_drag = [0.035, 0.035, 0.07]           # c_Dx, c_Dy, c_Dz, N/(m/s)^2
//! rotor_drag = 1.2e-3                        # k_d (H-force), N/(rad/s m/s)
//! rotor_drag_axial = 2.3e-3                  # k_z, N/(rad/s m/s)
//! translational_lift = 0.03                  # k_h, N/(m/s)^2
//! flapping = 1e-5                            # k_flap, N m/(rad/s m/s)
//! hub_height = 0.05                          # m above the centre of mass
//! ```
//!
//! Unknown keys are errors (a misspelt `thrust_coeficient` must not silently fall
//! back to a default). Every message names the file, the key (with the rotor
//! number) and what was expected.

use nalgebra::{Matrix3, Vector3};
use toml::{Table, Value};

use super::{rotor_field, validate_rotor, AeroCoefficients, Airframe, AirframeError, Rotor, Spin};

mod motor_table;

const TOP_KEYS: [&str; 10] = [
    "name",
    "mass",
    "inertia",
    "thrust_coefficient",
    "torque_coefficient",
    "min_speed",
    "max_speed",
    "aero",
    "motor",
    "rotor",
];
const AERO_KEYS: [&str; 6] =
    ["body_drag", "rotor_drag", "rotor_drag_axial", "translational_lift", "flapping", "hub_height"];
const ROTOR_KEYS: [&str; 7] =
    ["position", "axis", "spin", "thrust_coefficient", "torque_coefficient", "min_speed", "max_speed"];

/// Parse an airframe from TOML text; `origin` (the path) names it in error messages.
pub fn from_toml_str(text: &str, origin: &str) -> Result<Airframe, AirframeError> {
    let table: Table = text.parse().map_err(|e: toml::de::Error| AirframeError::Syntax {
        origin: origin.to_string(),
        format: "TOML",
        message: e.to_string().trim_end().to_string(),
    })?;
    from_table(&table, origin)
}

/// Build an airframe from an already parsed TOML table (as found inside a scenario).
pub fn from_table(table: &Table, origin: &str) -> Result<Airframe, AirframeError> {
    let ctx = Ctx { origin };
    ctx.no_unknown_keys(table, &TOP_KEYS, None)?;
    let name = match table.get("name") {
        None => std::path::Path::new(origin)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| origin.to_string()),
        Some(Value::String(s)) => s.clone(),
        Some(v) => return Err(ctx.err("`name`".into(), "a string", v)),
    };
    // Top-level defaults are checked where they are written, so that a bad default is
    // reported as `thrust_coefficient`, not as a field of the first rotor using it.
    let mut defaults = [None; 4];
    for (k, key) in DEFAULT_KEYS.iter().enumerate() {
        if let Some(v) = table.get(*key) {
            let x = ctx.number(v, format!("`{key}`"), unit(key))?;
            check_range(key, x).map_err(|e| AirframeError::field(origin, format!("`{key}`"), e))?;
            defaults[k] = Some(x);
        }
    }
    if let (Some(lo), Some(hi)) = (defaults[2], defaults[3]) {
        if hi <= lo {
            return Err(AirframeError::field(
                origin,
                "`max_speed`",
                format!("a speed above min_speed = {lo} rad/s, got {hi}"),
            ));
        }
    }
    let mass = table.get("mass").map(|v| ctx.number(v, "`mass`".into(), "the mass in kg")).transpose()?;
    let inertia = table.get("inertia").map(|v| ctx.inertia(v)).transpose()?;
    let rotors_v = match table.get("rotor") {
        None => {
            return Err(AirframeError::field(origin, "`rotor`", "at least one [[rotor]] table, found none"));
        }
        Some(Value::Array(a)) => a,
        Some(v) => return Err(ctx.err("`rotor`".into(), "an array of [[rotor]] tables", v)),
    };
    let mut rotors = Vec::with_capacity(rotors_v.len());
    for (i, rv) in rotors_v.iter().enumerate() {
        let Value::Table(rt) = rv else {
            return Err(ctx.err(format!("rotor {}", i + 1), "a [[rotor]] table", rv));
        };
        ctx.no_unknown_keys(rt, &ROTOR_KEYS, Some(i))?;
        // A rotor key overrides the top-level default of the same name.
        let pick_optional = |key: &str| -> Result<Option<f64>, AirframeError> {
            let (v, field) = match (rt.get(key), table.get(key)) {
                (Some(v), _) => (v, rotor_field(i, key)),
                (None, Some(v)) => (v, format!("`{key}` (default for rotor {})", i + 1)),
                (None, None) => return Ok(None),
            };
            ctx.number(v, field, unit(key)).map(Some)
        };
        let pick = |key: &str| -> Result<f64, AirframeError> {
            let (v, field) = match (rt.get(key), table.get(key)) {
                (Some(v), _) => (v, rotor_field(i, key)),
                (None, Some(v)) => (v, format!("`{key}` (default for rotor {})", i + 1)),
                (None, None) if key == "min_speed" => return Ok(0.0),
                (None, None) => {
                    return Err(AirframeError::field(
                        origin,
                        rotor_field(i, key),
                        format!("a number, given in the rotor or at the top level; it is missing ({})", unit(key)),
                    ))
                }
            };
            ctx.number(v, field, unit(key))
        };
        let position = match rt.get("position") {
            Some(v) => ctx.vec3(v, rotor_field(i, "position"), "m")?,
            None => {
                return Err(AirframeError::field(origin, rotor_field(i, "position"), "3 numbers (m); it is missing"))
            }
        };
        let axis = match rt.get("axis") {
            Some(v) => ctx.vec3(v, rotor_field(i, "axis"), "a direction")?,
            None => Vector3::new(0.0, 0.0, -1.0),
        };
        let spin = match rt.get("spin") {
            Some(Value::String(s)) if s == "ccw" => Spin::Ccw,
            Some(Value::String(s)) if s == "cw" => Spin::Cw,
            Some(v) => return Err(ctx.err(rotor_field(i, "spin"), "\"ccw\" or \"cw\"", v)),
            None => {
                return Err(AirframeError::field(origin, rotor_field(i, "spin"), "\"ccw\" or \"cw\"; it is missing"))
            }
        };
        rotors.push(Rotor {
            position,
            axis,
            spin,
            thrust_coefficient: pick("thrust_coefficient")?,
            torque_coefficient: pick("torque_coefficient")?,
            min_speed: pick("min_speed")?,
            max_speed: pick_optional("max_speed")?,
        });
    }
    let airframe = Airframe::validated(origin, name, mass, inertia, rotors)?;
    let airframe = match table.get("aero") {
        None => airframe,
        Some(Value::Table(t)) => {
            let aero = ctx.aero(t, airframe.aero())?.validated(origin)?;
            Airframe { aero, ..airframe }
        }
        Some(v) => return Err(ctx.err("`aero`".into(), "an [aero] table", v)),
    };
    match table.get("motor") {
        None => Ok(airframe),
        Some(Value::Table(t)) => {
            let map = motor_table::parse(t, origin, airframe.rotor_count())?;
            airframe.with_motor_map(map).map_err(|e| match e {
                AirframeError::Field { field, expected, .. } => AirframeError::field(origin, field, expected),
                other => other,
            })
        }
        Some(v) => Err(ctx.err("`motor`".into(), "a [motor] table", v)),
    }
}

/// Write an airframe in the TOML format above (per-rotor coefficients spelt out).
pub fn to_toml_string(airframe: &Airframe) -> String {
    let mut s = format!("name = {:?}\n", airframe.name());
    if let Some(m) = airframe.mass() {
        s += &format!("mass = {m:?}\n");
    }
    if let Some(j) = airframe.inertia() {
        let rows: Vec<String> =
            (0..3).map(|r| format!("[{:?}, {:?}, {:?}]", j[(r, 0)], j[(r, 1)], j[(r, 2)])).collect();
        s += &format!("inertia = [{}]\n", rows.join(", "));
    }
    let c = airframe.aero();
    s += &format!(
        "\n[aero]\nbody_drag = [{:?}, {:?}, {:?}]\nrotor_drag = {:?}\nrotor_drag_axial = {:?}\n\
         translational_lift = {:?}\nflapping = {:?}\nhub_height = {:?}\n",
        c.body_drag[0],
        c.body_drag[1],
        c.body_drag[2],
        c.rotor_drag,
        c.rotor_drag_axial,
        c.translational_lift,
        c.flapping,
        c.hub_height,
    );
    if let Some(map) = airframe.motor_map() {
        s += &motor_table::to_toml(map);
    }
    for r in airframe.rotors() {
        s += &format!(
            "\n[[rotor]]\nposition = [{:?}, {:?}, {:?}]\naxis = [{:?}, {:?}, {:?}]\nspin = \"{}\"\n\
             thrust_coefficient = {:?}\ntorque_coefficient = {:?}\nmin_speed = {:?}\n",
            r.position.x,
            r.position.y,
            r.position.z,
            r.axis.x,
            r.axis.y,
            r.axis.z,
            r.spin.as_str(),
            r.thrust_coefficient,
            r.torque_coefficient,
            r.min_speed,
        );
        if let Some(max) = r.max_speed {
            s += &format!("max_speed = {max:?}\n");
        }
    }
    s
}

/// The keys that may be given at the top level as defaults for every rotor.
const DEFAULT_KEYS: [&str; 4] = ["thrust_coefficient", "torque_coefficient", "min_speed", "max_speed"];

/// The range of a rotor coefficient or speed limit: exactly [`validate_rotor`]'s rule and
/// message, applied to a rotor that differs from a valid one only in `key`.
fn check_range(key: &str, x: f64) -> Result<(), String> {
    let mut r = Rotor {
        position: Vector3::zeros(),
        axis: Vector3::new(0.0, 0.0, -1.0),
        spin: Spin::Ccw,
        thrust_coefficient: 1.0,
        torque_coefficient: 0.0,
        min_speed: 0.0,
        max_speed: None,
    };
    match key {
        "thrust_coefficient" => r.thrust_coefficient = x,
        "torque_coefficient" => r.torque_coefficient = x,
        "min_speed" => r.min_speed = x,
        _ => r.max_speed = Some(x),
    }
    validate_rotor(&mut r).map_err(|e| e.expected)
}

fn unit(key: &str) -> &'static str {
    match key {
        "thrust_coefficient" => "N/(rad/s)^2",
        "torque_coefficient" => "N m/(rad/s)^2",
        _ => "rad/s",
    }
}

fn type_name(v: &Value) -> String {
    match v {
        Value::String(s) => format!("the string {s:?}"),
        Value::Integer(i) => format!("the integer {i}"),
        Value::Float(f) => format!("the number {f}"),
        Value::Boolean(b) => format!("the boolean {b}"),
        Value::Datetime(d) => format!("the date {d}"),
        Value::Array(a) => format!("an array of {} entries", a.len()),
        Value::Table(_) => "a table".to_string(),
    }
}

struct Ctx<'a> {
    origin: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: String, expected: &str, got: &Value) -> AirframeError {
        AirframeError::field(self.origin, field, format!("{expected}, got {}", type_name(got)))
    }

    fn no_unknown_keys(&self, t: &Table, known: &[&str], rotor: Option<usize>) -> Result<(), AirframeError> {
        for key in t.keys() {
            if !known.contains(&key.as_str()) {
                let field = match rotor {
                    Some(i) => rotor_field(i, key),
                    None => format!("`{key}`"),
                };
                return Err(AirframeError::field(
                    self.origin,
                    field,
                    format!("one of the known keys ({}); this key is unknown", known.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// A finite number (TOML integers are accepted as numbers).
    fn number(&self, v: &Value, field: String, what: &str) -> Result<f64, AirframeError> {
        let x = match v {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            _ => return Err(self.err(field, &format!("a number ({what})"), v)),
        };
        if !x.is_finite() {
            return Err(AirframeError::field(self.origin, field, format!("a finite number ({what}), got {x}")));
        }
        Ok(x)
    }

    fn numbers(&self, v: &Value, field: &str, len: usize, what: &str) -> Result<Vec<f64>, AirframeError> {
        let expected = format!("an array of {len} numbers ({what})");
        let Value::Array(a) = v else {
            return Err(self.err(field.to_string(), &expected, v));
        };
        if a.len() != len {
            return Err(AirframeError::field(self.origin, field, format!("{expected}, got {} entries", a.len())));
        }
        a.iter().enumerate().map(|(k, x)| self.number(x, format!("{field} entry {}", k + 1), what)).collect()
    }

    fn vec3(&self, v: &Value, field: String, what: &str) -> Result<Vector3<f64>, AirframeError> {
        let x = self.numbers(v, &field, 3, what)?;
        Ok(Vector3::new(x[0], x[1], x[2]))
    }

    /// The `[aero]` table: each key given replaces its entry of `defaults`.
    fn aero(&self, t: &Table, defaults: AeroCoefficients) -> Result<AeroCoefficients, AirframeError> {
        let mut c = defaults;
        for key in t.keys() {
            if !AERO_KEYS.contains(&key.as_str()) {
                return Err(AirframeError::field(
                    self.origin,
                    format!("`aero.{key}`"),
                    format!("one of the known keys ({}); this key is unknown", AERO_KEYS.join(", ")),
                ));
            }
        }
        let number = |key: &str, unit: &str| -> Result<Option<f64>, AirframeError> {
            t.get(key).map(|v| self.number(v, format!("`aero.{key}`"), unit)).transpose()
        };
        if let Some(v) = t.get("body_drag") {
            let d = self.vec3(v, "`aero.body_drag`".into(), "N/(m/s)^2")?;
            c.body_drag = [d.x, d.y, d.z];
        }
        c.rotor_drag = number("rotor_drag", "N/(rad/s m/s)")?.unwrap_or(c.rotor_drag);
        c.rotor_drag_axial = number("rotor_drag_axial", "N/(rad/s m/s)")?.unwrap_or(c.rotor_drag_axial);
        c.translational_lift = number("translational_lift", "N/(m/s)^2")?.unwrap_or(c.translational_lift);
        c.flapping = number("flapping", "N m/(rad/s m/s)")?.unwrap_or(c.flapping);
        c.hub_height = number("hub_height", "m")?.unwrap_or(c.hub_height);
        Ok(c)
    }

    /// `[Jxx, Jyy, Jzz]` or a 3×3 array of arrays.
    fn inertia(&self, v: &Value) -> Result<Matrix3<f64>, AirframeError> {
        let field = "`inertia`";
        let expected = "3 principal moments [Jxx, Jyy, Jzz] or a 3x3 array (kg m^2)";
        match v {
            Value::Array(a) if a.len() == 3 && a.iter().all(|r| matches!(r, Value::Array(_))) => {
                let mut m = Matrix3::zeros();
                for (r, row) in a.iter().enumerate() {
                    let x = self.numbers(row, &format!("{field} row {}", r + 1), 3, "kg m^2")?;
                    for c in 0..3 {
                        m[(r, c)] = x[c];
                    }
                }
                Ok(m)
            }
            Value::Array(a) if a.len() == 3 => {
                let x = self.numbers(v, field, 3, "kg m^2")?;
                Ok(Matrix3::from_diagonal(&Vector3::new(x[0], x[1], x[2])))
            }
            Value::Array(a) => {
                Err(AirframeError::field(self.origin, field, format!("{expected}, got {} entries", a.len())))
            }
            _ => Err(self.err(field.to_string(), expected, v)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    #[test]
    fn presets_round_trip_through_toml() {
        for name in presets::NAMES {
            let a = presets::by_name(name).unwrap();
            let b = from_toml_str(&to_toml_string(&a), name).unwrap();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn rotor_values_override_top_level_defaults() {
        let text = "thrust_coefficient = 1e-5\ntorque_coefficient = 1e-7\nmax_speed = 100\n\
                    [[rotor]]\nposition = [1, 0, 0]\nspin = \"cw\"\nthrust_coefficient = 2e-5\n\
                    [[rotor]]\nposition = [-1, 0, 0]\nspin = \"ccw\"\naxis = [0, 0, -2]\n";
        let a = from_toml_str(text, "t.toml").unwrap();
        assert_eq!(a.name(), "t");
        assert_eq!(a.rotors()[0].thrust_coefficient, 2e-5);
        assert_eq!(a.rotors()[1].thrust_coefficient, 1e-5);
        assert_eq!(a.rotors()[1].axis, Vector3::new(0.0, 0.0, -1.0));
        assert_eq!(a.rotors()[0].min_speed, 0.0);
    }

    /// Two rotors 0.9 m from the centre with `k_t = 1.3·10⁻⁴`, and `table` (TOML) between
    /// the top-level keys and the `[[rotor]]` tables.
    fn two_rotors(table: &str) -> String {
        format!(
            "thrust_coefficient = 1.3e-4\ntorque_coefficient = 1e-6\nmax_speed = 100\n{table}\
             [[rotor]]\nposition = [0.9, 0, 0]\nspin = \"cw\"\n\
             [[rotor]]\nposition = [-0.9, 0, 0]\nspin = \"ccw\"\n"
        )
    }

    /// Without an `[aero]` table the coefficients follow the law of the size and `k_t`
    /// (radius 0.9 m: 4× the reference body drag; `k_t` 2× the reference: 2× the rotor
    /// terms); each key of the table replaces its default, the others stay.
    #[test]
    fn the_aero_table_replaces_only_the_keys_it_gives() {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        let plain = from_toml_str(&two_rotors(""), "t.toml").unwrap().aero();
        assert!(close(plain.body_drag[0], 0.14) && close(plain.body_drag[2], 0.28), "{plain:?}");
        assert!(close(plain.rotor_drag, 2.4e-3) && close(plain.flapping, 2e-5), "{plain:?}");
        let text = two_rotors("[aero]\nrotor_drag = 5e-3\nbody_drag = [0.1, 0.2, 0.3]\nhub_height = -0.02\n");
        let c = from_toml_str(&text, "t.toml").unwrap().aero();
        assert_eq!((c.rotor_drag, c.body_drag, c.hub_height), (5e-3, [0.1, 0.2, 0.3], -0.02));
        assert_eq!((c.rotor_drag_axial, c.translational_lift), (plain.rotor_drag_axial, plain.translational_lift));
        assert_eq!(c.flapping, plain.flapping);
    }

    #[test]
    fn a_bad_aero_table_is_refused_naming_the_key() {
        for (table, key) in [
            ("[aero]\nrotor_drg = 1e-3\n", "`aero.rotor_drg`"),
            ("[aero]\nflapping = -1e-5\n", "`aero.flapping`"),
            ("[aero]\nbody_drag = [0.1, 0.2]\n", "`aero.body_drag`"),
            ("[aero]\nbody_drag = [0.1, -0.2, 0.1]\n", "`aero.body_drag[2]`"),
            ("[aero]\nhub_height = 2.0\n", "`aero.hub_height`"),
            ("[aero]\ntranslational_lift = \"big\"\n", "`aero.translational_lift`"),
            ("aero = 1.0\n", "`aero`"),
        ] {
            let e = from_toml_str(&two_rotors(table), "t.toml").unwrap_err();
            assert!(e.to_string().contains(&format!("t.toml: {key}: expected")), "{table}: {e}");
        }
    }

    /// `to_toml_string` writes the coefficients, so an airframe with its own `[aero]`
    /// reads back equal (`presets_round_trip_through_toml` covers the defaults).
    #[test]
    fn given_aero_coefficients_round_trip_through_toml() {
        let text = two_rotors("[aero]\nrotor_drag = 5e-3\nflapping = 0.0\n");
        let a = from_toml_str(&text, "t.toml").unwrap();
        let b = from_toml_str(&to_toml_string(&a), "t.toml").unwrap();
        assert_eq!(a.aero(), b.aero());
        assert_eq!(a, b);
    }
}
