//! PX4 control-allocation parameters as airframes: an airframe script
//! (`param set-default CA_ROTOR0_PX 0.15` lines) or a QGroundControl `.params` file
//! (`1<TAB>1<TAB>CA_ROTOR0_PX<TAB>0.15<TAB>9` lines).
//!
//! PX4's rotor `k` (0-based) becomes rotor `k + 1`. Parameters read, with PX4's
//! defaults when absent: `CA_ROTOR_COUNT` (required), `CA_ROTORk_PX/PY/PZ` (0 m),
//! `CA_ROTORk_AX/AY/AZ` (0, 0, −1), `CA_ROTORk_KM` (0.05), `CA_ROTORk_CT` (6.5).
//! PX4's `KM` is the torque-to-thrust ratio with its sign giving the spin
//! (`KM > 0`: ccw), so `k_d = |KM| k_t`. PX4's `CT` is normalised, not SI, so the
//! thrust coefficient here is `CT · 1e-5` N/(rad/s)²: the geometry and the
//! ratios are PX4's, the absolute scale is nominal (it cancels in `rotor-ftc check`,
//! whose rank decisions are scale-free). Mass, inertia and the top speed are not PX4
//! parameters and stay unset (a geometry-only airframe: `check` reads it, `simulate`
//! asks for the missing fields; `rotor-ftc import-px4` writes a TOML file to complete).
//!
//! Strict like the TOML reader: a `param set` line without a value, a `CA_ROTOR…` name
//! other than `CA_ROTOR_COUNT` and `CA_ROTORk_{PX,PY,PZ,AX,AY,AZ,KM,CT}`, an index `k` at
//! or above `CA_ROTOR_COUNT`, or a parameter given twice is an error naming the line and
//! the parameter. A zero-padded index (`CA_ROTOR00_PX`) is not PX4's and is refused,
//! not read as a rotor at the origin. Other `CA_*` parameters (servos, control surfaces) are ignored.

use std::collections::BTreeMap;

use nalgebra::Vector3;

use super::{Airframe, AirframeError, Rotor, Spin, MAX_ROTORS};

/// Scale from PX4's normalised `CT` to the nominal SI thrust coefficient used here.
pub const PX4_CT_TO_SI: f64 = 1e-5;
/// The per-rotor parameter suffixes read: `CA_ROTORk_PX`, …
pub const ROTOR_SUFFIXES: [&str; 8] = ["PX", "PY", "PZ", "AX", "AY", "AZ", "KM", "CT"];

/// Parse PX4 parameters (either format); `origin` names the file in messages.
pub fn from_px4_str(text: &str, origin: &str) -> Result<Airframe, AirframeError> {
    let params = parse_params(text, origin)?;
    let syntax =
        |message: String| AirframeError::Syntax { origin: origin.to_string(), format: "PX4 parameters", message };
    let max = MAX_ROTORS as f64;
    let count = match params.get("CA_ROTOR_COUNT") {
        Some(&(c, _)) if c.fract() == 0.0 && (1.0..=max).contains(&c) => c as usize,
        Some(&(c, line)) => {
            return Err(AirframeError::field(
                origin,
                format!("`CA_ROTOR_COUNT` (line {line})"),
                format!("a whole number of rotors from 1 to {MAX_ROTORS}, got {c}"),
            ))
        }
        None => return Err(syntax("no CA_ROTOR_COUNT parameter: not a PX4 multirotor parameter set".into())),
    };
    for (name, &(_, line)) in params.range("CA_ROTOR".to_string()..) {
        let Some(rest) = name.strip_prefix("CA_ROTOR") else { break };
        if rest == "_COUNT" {
            continue;
        }
        let field = format!("`{name}` (line {line})");
        let parsed = rest.split_once('_').and_then(|(k, suffix)| {
            // PX4 writes the index without leading zeros: `CA_ROTOR00_PX` is not rotor 0's.
            let plain = k.bytes().all(|b| b.is_ascii_digit()) && (k == "0" || !k.starts_with('0'));
            let k: usize = k.parse().ok().filter(|_| plain)?;
            ROTOR_SUFFIXES.contains(&suffix).then_some(k)
        });
        match parsed {
            None => {
                return Err(AirframeError::field(
                    origin,
                    field,
                    format!(
                        "a known rotor parameter (CA_ROTOR_COUNT or CA_ROTORk_ with k a rotor index written \
                         without leading zeros, as PX4 does, and one of {}); this name is unknown",
                        ROTOR_SUFFIXES.join(", ")
                    ),
                ))
            }
            Some(k) if k >= count => {
                return Err(AirframeError::field(
                    origin,
                    field,
                    format!("a rotor index below CA_ROTOR_COUNT = {count} (0-based), got {k}"),
                ))
            }
            Some(_) => {}
        }
    }
    let get =
        |k: usize, suffix: &str, default: f64| params.get(&format!("CA_ROTOR{k}_{suffix}")).map_or(default, |p| p.0);
    let mut rotors = Vec::with_capacity(count);
    for k in 0..count {
        let km = get(k, "KM", 0.05);
        let kt = get(k, "CT", 6.5) * PX4_CT_TO_SI;
        let rotor = Rotor {
            position: Vector3::new(get(k, "PX", 0.0), get(k, "PY", 0.0), get(k, "PZ", 0.0)),
            axis: Vector3::new(get(k, "AX", 0.0), get(k, "AY", 0.0), get(k, "AZ", -1.0)),
            spin: if km < 0.0 { Spin::Cw } else { Spin::Ccw },
            thrust_coefficient: kt,
            torque_coefficient: km.abs() * kt,
            min_speed: 0.0,
            max_speed: None,
        };
        // The airframe's checks, on a copy (the rotor itself is checked again, unchanged,
        // by `Airframe::new`), so that a refusal names the PX4 parameters and their lines,
        // not the derived TOML field and value.
        if let Err(e) = super::validate_rotor(&mut rotor.clone()) {
            return Err(px4_rotor_error(origin, &params, k, e.field));
        }
        rotors.push(rotor);
    }
    let name = std::path::Path::new(origin)
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| origin.to_string());
    Airframe::validated(origin, name, None, None, rotors)
}

/// The refusal of PX4 rotor `k` whose derived `field` (a `[[rotor]]` key, as
/// [`super::validate_rotor`] names it) fails the airframe's checks, in PX4's terms: the
/// parameters it comes from, each with its value and line (or PX4's default), and what
/// they must be.
fn px4_rotor_error(origin: &str, params: &BTreeMap<String, (f64, usize)>, k: usize, field: &str) -> AirframeError {
    // Large and tiny values in exponent form, as a parameter file would write them.
    let number = |v: f64| if v != 0.0 && !(1e-4..1e6).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") };
    let shown = |suffix: &str, default: f64| {
        let name = format!("CA_ROTOR{k}_{suffix}");
        match params.get(&name) {
            Some(&(v, line)) => format!("`{name}` = {} (line {line})", number(v)),
            None => format!("`{name}` = {default} (PX4's default)"),
        }
    };
    let (names, expected) = match field {
        "position" => {
            let bad = ["PX", "PY", "PZ"].into_iter().find(|s| {
                let v = params.get(&format!("CA_ROTOR{k}_{s}")).map_or(0.0, |p| p.0);
                !(v.is_finite() && v.abs() <= super::MAX_POSITION_M)
            });
            (
                shown(bad.unwrap_or("PX"), 0.0),
                format!("a position component (m) of magnitude at most {:e}", super::MAX_POSITION_M),
            )
        }
        "axis" => (
            format!("{}, {}, {}", shown("AX", 0.0), shown("AY", 0.0), shown("AZ", -1.0)),
            "a thrust axis of non-zero length (AX, AY, AZ not all zero)".to_string(),
        ),
        "thrust_coefficient" => (
            shown("CT", 6.5),
            format!(
                "a thrust coefficient CT > 0 with CT x {PX4_CT_TO_SI:e} (the rotor's k_t, N/(rad/s)^2) at most {:e}",
                super::MAX_COEFFICIENT
            ),
        ),
        _ => (
            format!("{}, {}", shown("KM", 0.05), shown("CT", 6.5)),
            format!(
                "a torque ratio KM with |KM| x CT x {PX4_CT_TO_SI:e} (the rotor's k_d, N m/(rad/s)^2) at most {:e}",
                super::MAX_COEFFICIENT
            ),
        ),
    };
    AirframeError::field(origin, format!("rotor {} ({names})", k + 1), expected)
}

/// Every `CA_*` parameter with its value and 1-based line. A UTF-8 byte-order mark
/// before the first line is dropped; a line that names a `CA_` parameter in neither
/// format (a QGroundControl line of 4 or 6 fields) is an error naming it.
fn parse_params(text: &str, origin: &str) -> Result<BTreeMap<String, (f64, usize)>, AirframeError> {
    let mut out = BTreeMap::new();
    // Editors on Windows may start a file with a byte-order mark: not part of the first line.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (lineno, line) in text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())) {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let (name, value) = match words.as_slice() {
            ["param", "set-default" | "set", name, value, ..] => (*name, *value),
            ["param", "set-default" | "set", name] if name.starts_with("CA_") => {
                return Err(AirframeError::field(
                    origin,
                    format!("`{name}` (line {lineno})"),
                    "a value after the parameter name (`param set NAME VALUE`); it is missing",
                ))
            }
            [_, _, name, value, _] if !name.is_empty() => (*name, *value),
            // The start of a QGroundControl line (vehicle and component ids, a `CA_` name)
            // with a field too few or too many: refused, never read as an absent parameter.
            [vehicle, component, name, ..]
                if name.starts_with("CA_")
                    && [vehicle, component].iter().all(|w| w.bytes().all(|b| b.is_ascii_digit())) =>
            {
                return Err(AirframeError::field(
                    origin,
                    format!("`{name}` (line {lineno})"),
                    format!(
                        "a QGroundControl line of 5 fields (vehicle, component, name, value, type); this one has {}",
                        words.len()
                    ),
                ))
            }
            _ => continue,
        };
        if !name.starts_with("CA_") {
            continue;
        }
        let v: f64 = value.parse().map_err(|_| {
            AirframeError::field(origin, format!("`{name}` (line {lineno})"), format!("a number, got {value:?}"))
        })?;
        if !v.is_finite() {
            return Err(AirframeError::field(
                origin,
                format!("`{name}` (line {lineno})"),
                format!("a finite number, got {v}"),
            ));
        }
        if let Some(&(_, first)) = out.get(name) {
            return Err(AirframeError::field(
                origin,
                format!("`{name}` (line {lineno})"),
                format!("each parameter once; it was already set on line {first}"),
            ));
        }
        out.insert(name.to_string(), (v, lineno));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_formats_agree() {
        let script = "param set-default CA_ROTOR_COUNT 2\nparam set-default CA_ROTOR0_PX 0.5\n\
                      param set-default CA_ROTOR1_PX -0.5\nparam set-default CA_ROTOR1_KM -0.05\n";
        let params = "# header\n1\t1\tCA_ROTOR_COUNT\t2\t6\n1\t1\tCA_ROTOR0_PX\t0.5\t9\n\
                      1\t1\tCA_ROTOR1_PX\t-0.5\t9\n1\t1\tCA_ROTOR1_KM\t-0.05\t9\n";
        let a = from_px4_str(script, "x").unwrap();
        let b = from_px4_str(params, "x").unwrap();
        assert_eq!(a, b);
        assert_eq!(a.rotors()[1].spin, Spin::Cw);
        assert_eq!(a.rotors()[0].spin, Spin::Ccw);
        assert!((a.rotors()[1].torque_coefficient - 0.05 * 6.5e-5).abs() < 1e-20);
        assert_eq!(a.rotors()[0].max_speed, None);
    }

    fn refusal(text: &str) -> String {
        from_px4_str(text, "f.px4").unwrap_err().to_string()
    }

    /// Each strictness rule, with the exact message (line and parameter named).
    #[test]
    fn strict_reader_names_line_and_parameter() {
        let head = "param set-default CA_ROTOR_COUNT 2\n";
        assert_eq!(
            refusal(&format!("{head}param set CA_ROTOR0_PX\n")),
            "f.px4: `CA_ROTOR0_PX` (line 2): expected a value after the parameter name (`param set NAME VALUE`); \
             it is missing"
        );
        assert_eq!(
            refusal(&format!("{head}param set CA_ROTOR0_PQ 1\n")),
            "f.px4: `CA_ROTOR0_PQ` (line 2): expected a known rotor parameter (CA_ROTOR_COUNT or CA_ROTORk_ with k a \
             rotor index written without leading zeros, as PX4 does, and one of PX, PY, PZ, AX, AY, AZ, KM, CT); this \
             name is unknown"
        );
        // Zero-padded indices are not PX4's: refused, never read as rotor 0 at the origin.
        for padded in ["CA_ROTOR00_PX", "CA_ROTOR01_PY"] {
            assert!(refusal(&format!("{head}param set {padded} 1\n")).contains(&format!("`{padded}` (line 2)")));
        }
        assert!(from_px4_str(&format!("{head}param set CA_ROTOR0_PX 1\nparam set CA_ROTOR1_PX 2\n"), "f.px4").is_ok());
        assert!(refusal(&format!("{head}param set CA_ROTORX_PX 1\n")).contains("`CA_ROTORX_PX` (line 2)"));
        assert!(refusal(&format!("{head}param set CA_ROTOR+1_PX 1\n")).contains("this name is unknown"));
        assert_eq!(
            refusal(&format!("{head}param set CA_ROTOR2_PX 1\n")),
            "f.px4: `CA_ROTOR2_PX` (line 2): expected a rotor index below CA_ROTOR_COUNT = 2 (0-based), got 2"
        );
        assert_eq!(
            refusal(&format!("{head}param set CA_ROTOR1_PX 1\nparam set CA_ROTOR1_PX 2\n")),
            "f.px4: `CA_ROTOR1_PX` (line 3): expected each parameter once; it was already set on line 2"
        );
        // An index just below the count and other CA_ parameters are fine.
        let ok = format!("{head}param set CA_ROTOR1_PX 1\nparam set CA_AIRFRAME 0\nparam set CA_SV_CS0_TYPE 1\n");
        assert_eq!(from_px4_str(&ok, "f.px4").unwrap().rotor_count(), 2);
    }
}
