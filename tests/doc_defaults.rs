//! Doc comments match the code: every default a settings struct's field documents
//! ("default 7", "Default `1e-9`", "Default `(0.24, 0.87)`", "`0` (the default)") is
//! read from the source file's doc comments and compared, exactly, with the value the
//! code really uses (`Default::default()`, or the constructor the docs name), read
//! from its `Debug` form. A default changed in one place only fails here.

use std::collections::BTreeMap;
use std::fmt::Debug;

use rotor_ftc::ftc::LoopSettings;
use rotor_ftc::isolation::detector::DetectorConfig;
use rotor_ftc::isolation::monitor::MonitorConfig;
use rotor_ftc::isolation::IsolatorSettings;

/// `field → documented default` of `pub struct name` in `path` (relative to the crate).
fn documented_defaults(path: &str, name: &str) -> BTreeMap<String, String> {
    let file = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{file}: {e}"));
    let start = text.find(&format!("pub struct {name} {{")).unwrap_or_else(|| panic!("{path}: no `pub struct {name}`"));
    let body = &text[start..];
    let end = body.find("\n}").expect("the struct's closing brace");
    let mut out = BTreeMap::new();
    let mut doc = String::new();
    for line in body[..end].lines().skip(1) {
        let line = line.trim();
        if let Some(d) = line.strip_prefix("///") {
            doc.push(' ');
            doc.push_str(d.trim());
        } else if let Some(field) = line.strip_prefix("pub ") {
            let field = field.split(':').next().expect("a field name").trim().to_string();
            if let Some(v) = default_in(&doc) {
                out.insert(field, v);
            }
            doc.clear();
        }
    }
    out
}

/// The default a doc comment states, if any: a number (or a parenthesised tuple of
/// numbers), possibly in backticks, after "default", or before "(the default)".
fn default_in(doc: &str) -> Option<String> {
    let lower = doc.to_lowercase();
    if let Some(i) = lower.find("(the default)") {
        let before = doc[..i].trim_end().trim_end_matches('`');
        let start = before.rfind('`').map(|j| j + 1)?;
        return number_at(&before[start..]);
    }
    let mut from = 0;
    while let Some(i) = lower[from..].find("default") {
        let rest = doc[from + i + "default".len()..].trim_start_matches([' ', ':', '`']);
        if let Some(v) = number_at(rest) {
            return Some(v);
        }
        from += i + 1;
    }
    None
}

/// The number or tuple of numbers at the start of `s`.
fn number_at(s: &str) -> Option<String> {
    if s.starts_with('(') {
        let close = s.find(')')?;
        let inner = &s[1..close];
        return inner.split(',').all(|p| p.trim().parse::<f64>().is_ok()).then(|| s[..=close].to_string());
    }
    let token: String =
        s.chars().take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+')).collect();
    let token = token.trim_end_matches('.');
    token.parse::<f64>().ok().map(|_| token.to_string())
}

/// The top-level fields of a struct's `Debug` form: `Name { a: 1.0, b: (0.2, 0.8), .. }`.
fn debug_fields(value: &impl Debug) -> BTreeMap<String, String> {
    let text = format!("{value:?}");
    let open = text.find('{').expect("a struct");
    let inner = text[open + 1..text.len() - 1].trim();
    let (mut out, mut depth, mut part) = (BTreeMap::new(), 0i32, String::new());
    let mut flush = |part: &mut String| {
        if let Some((k, v)) = part.split_once(':') {
            out.insert(k.trim().to_string(), v.trim().to_string());
        }
        part.clear();
    };
    for c in inner.chars() {
        match c {
            '{' | '(' | '[' => depth += 1,
            '}' | ')' | ']' => depth -= 1,
            ',' if depth == 0 => {
                flush(&mut part);
                continue;
            }
            _ => {}
        }
        part.push(c);
    }
    flush(&mut part);
    out
}

/// The numbers of a value (`7.0`, `(0.24, 0.87)`).
fn numbers(v: &str) -> Vec<f64> {
    v.trim_matches(['(', ')'])
        .split(',')
        .map(|p| p.trim().parse::<f64>().unwrap_or_else(|_| panic!("not a number: {v}")))
        .collect()
}

/// Every documented default of `name` in `path` equals the field of `actual`; at least
/// `expected_count` defaults are documented (so a parser that finds none fails).
fn assert_documented_defaults(path: &str, name: &str, actual: &impl Debug, expected_count: usize) {
    let documented = documented_defaults(path, name);
    let fields = debug_fields(actual);
    assert!(
        documented.len() >= expected_count,
        "{path}: `{name}` documents {} defaults ({documented:?}), expected at least {expected_count}",
        documented.len()
    );
    for (field, doc) in &documented {
        let code = fields.get(field).unwrap_or_else(|| panic!("{name}::{field}: not in {fields:?}"));
        assert_eq!(
            numbers(doc),
            numbers(code),
            "{path}: `{name}::{field}` documents default {doc}, the code uses {code}"
        );
    }
}

#[test]
fn detector_config_defaults_match_their_docs() {
    assert_documented_defaults("src/isolation/detector.rs", "DetectorConfig", &DetectorConfig::default(), 7);
}

#[test]
fn monitor_config_defaults_match_their_docs() {
    assert_documented_defaults("src/isolation/monitor.rs", "MonitorConfig", &MonitorConfig::default(), 5);
}

#[test]
fn isolator_settings_defaults_match_their_docs() {
    assert_documented_defaults("src/isolation/mod.rs", "IsolatorSettings", &IsolatorSettings::default(), 3);
}

/// `LoopSettings` has no `Default`: its documented defaults are those of
/// `LoopSettings::tuned`, the constructor the loop and the scenarios use.
#[test]
fn loop_settings_defaults_match_their_docs() {
    assert_documented_defaults("src/ftc/fault_loop.rs", "LoopSettings", &LoopSettings::tuned(0.0), 3);
}

/// The reader itself: each documented form is found, and text without a number is not
/// taken for a default.
#[test]
fn the_doc_reader_finds_each_form() {
    assert_eq!(default_in("`> 0`; default 7, for which").as_deref(), Some("7"));
    assert_eq!(default_in("Default `1e-9`: an exactly").as_deref(), Some("1e-9"));
    assert_eq!(default_in("Default `(0.24, 0.87)`: the 63 %").as_deref(), Some("(0.24, 0.87)"));
    assert_eq!(default_in("before the isolator, s; `0` (the default) feeds").as_deref(), Some("0"));
    assert_eq!(default_in("Default 1 s.").as_deref(), Some("1"));
    assert_eq!(default_in("(default: the paper's `P₀ = I`)"), None);
    assert_eq!(numbers("(0.24, 0.87)"), vec![0.24, 0.87]);
    let f = debug_fields(&MonitorConfig::default());
    assert_eq!(f.get("alpha_threshold").map(String::as_str), Some("0.85"));
}

// ---------------------------------------------------------------------------------------
// The numbers the guide (docs/src/*.md) states about the defaults, compared with the code:
// a setting exactly, a computed figure at the precision the guide writes it ("0.101" is any
// value in [0.1005, 0.1015]).
// Each claim is found by the words before it, so a sentence reworded without its number
// being checked again fails here too.

use rotor_ftc::airframe::{presets, Airframe};
use rotor_ftc::allocation::acai::hover_wrench;
use rotor_ftc::isolation::detector::{
    expected_false_alarms, SequentialDetector, MINIMUM_LOSS, NUISANCE_LAG, NUISANCE_SIGNIFICANCE,
};
use rotor_ftc::isolation::Isolator;

/// The guide's page `name`, whitespace (line breaks included) collapsed to single spaces.
fn guide(name: &str) -> String {
    let file = format!("{}/docs/src/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{file}: {e}"));
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The number written right after the (whitespace-collapsed) words `before` in `text`:
/// `0.0011`, `7`, `3.7·10⁻⁴`, `1.52·10⁵`.
fn number_after<'t>(text: &'t str, before: &str) -> &'t str {
    let before = before.split_whitespace().collect::<Vec<_>>().join(" ");
    let at = text.find(&before).unwrap_or_else(|| panic!("the guide no longer says {before:?}"));
    let rest = text[at + before.len()..].trim_start();
    let mut end = rest.char_indices().find(|(_, c)| !(c.is_ascii_digit() || *c == '.')).map_or(rest.len(), |(i, _)| i);
    if rest[end..].starts_with("·10") {
        let exp = &rest[end + "·10".len()..];
        let len: usize = exp.chars().take_while(|c| "⁻⁰¹²³⁴⁵⁶⁷⁸⁹".contains(*c)).map(char::len_utf8).sum();
        end += "·10".len() + len;
    }
    let token = rest[..end].trim_end_matches('.');
    assert!(!token.is_empty(), "no number after {before:?}: {:?}", rest.chars().take(40).collect::<String>());
    token
}

/// A written number's value and half its last digit's unit: `3.7·10⁻⁴` → (3.7e-4, 0.05e-4).
fn written(token: &str) -> (f64, f64) {
    let (mantissa, exponent) = match token.split_once("·10") {
        Some((m, e)) => {
            let digits: String = e
                .chars()
                .map(|c| match c {
                    '⁻' => '-',
                    c => char::from_digit(
                        "⁰¹²³⁴⁵⁶⁷⁸⁹".chars().position(|d| d == c).expect("a superscript digit") as u32,
                        10,
                    )
                    .expect("a digit"),
                })
                .collect();
            (m, digits.parse::<i32>().expect("an exponent"))
        }
        None => (token, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let scale = 10f64.powi(exponent);
    (mantissa.parse::<f64>().expect("a number") * scale, 0.5 * 10f64.powi(-decimals) * scale)
}

/// How a stated number must match the code's.
#[derive(Clone, Copy)]
enum Match {
    /// A setting: the number written is the value (to 1e-12 relative, for `30 ms` = 0.03 s).
    Exact,
    /// A computed figure: the value rounds to the number written (`0.101`: [0.1005, 0.1015]).
    Rounded,
}

/// The guide's `page` writes the setting `value` after `before`, exactly.
fn assert_guide_states(page: &str, before: &str, value: f64) {
    assert_guide_states_in_order(page, &[(before, value, Match::Exact)]);
}

/// The guide's `page` writes each `value` after its `before`, in this order (each
/// searched for after the previous number: one sentence can name several).
fn assert_guide_states_in_order(page: &str, claims: &[(&str, f64, Match)]) {
    let text = guide(page);
    let mut rest = text.as_str();
    for &(before, value, how) in claims {
        let token = number_after(rest, before);
        let (doc, half) = written(token);
        let tolerance = match how {
            Match::Exact => 1e-12 * value.abs(),
            Match::Rounded => half * (1.0 + 1e-9),
        };
        assert!(
            (doc - value).abs() <= tolerance,
            "docs/src/{page}: after {before:?} the guide says {token}, the code gives {value}"
        );
        let end = token.as_ptr() as usize - rest.as_ptr() as usize + token.len();
        rest = &rest[end..];
    }
}

/// Each rotor's effect at hover, `A⁺ [0, 0, 0, m g]` (rad²/s²).
fn hover_effect(airframe: &Airframe) -> Vec<f64> {
    let iso = Isolator::new(&airframe.allocation_matrix()).unwrap();
    let g = hover_wrench(airframe.mass().unwrap());
    iso.pseudo_inverse_rows().iter().map(|r| (0..4).map(|k| r[k] * g[k]).sum()).collect()
}

/// `SequentialDetector::minimum_detectable_loss` of rotor 1 (index 0) at hover, 1 kHz.
fn smallest_loss(airframe: &Airframe, config: DetectorConfig) -> f64 {
    let det = SequentialDetector::new(&airframe.allocation_matrix(), &airframe.inertia().unwrap(), config).unwrap();
    det.minimum_detectable_loss(0, hover_effect(airframe)[0], 1e-3).unwrap()
}

#[test]
fn the_detector_page_states_the_defaults_of_the_code() {
    let c = DetectorConfig::default();
    let page = "detector.md";
    assert_guide_states(page, "1. *detection*: an exponentially weighted (", c.window * 1e3);
    assert_guide_states(page, "a detection when some `z_i ≥", c.threshold);
    // The bound's conditions are words: they must still read so.
    assert!(guide(page).contains("expected false alarms in 10 flight-hours of an 8-rotor vehicle at 1 kHz"));
    let bound = expected_false_alarms(c.threshold, 8, 1e-3, 36_000.0);
    assert_guide_states_in_order(page, &[("Union bound: at most `K n Φ̄(7)` =", bound, Match::Rounded)]);
    assert_guide_states(page, "smaller than every other loss hypothesis's by", c.isolation_margin);
    assert_guide_states(page, "significant (explained ≥", c.threshold * c.threshold);
    assert_guide_states(page, "3. *refinement*: for", c.refine_time);
    assert_guide_states(page, "It is estimated as a nuisance (", c.nuisance_window);
    assert_guide_states(page, "exponentially weighted fit per axis, prior 1 ±", c.nuisance_prior_sd);
    assert_guide_states(page, "soft-thresholded at", NUISANCE_SIGNIFICANCE);
    assert_guide_states(page, "learned from samples", NUISANCE_LAG);
    assert_guide_states(page, "`--gyro-noise`, default", c.gyro_noise);
}

/// The smallest detectable loss the guide states, with the default configuration and
/// with `minimum_loss = 0` (the plain statistic's own limit), on both airframes it names,
/// at the hover effect it names.
#[test]
fn the_smallest_detectable_loss_the_guide_states_is_the_functions_with_the_defaults() {
    let (hex, x8) = (presets::paper_hexarotor(), presets::x8_octorotor());
    let default = DetectorConfig::default();
    let mut plain = default;
    plain.minimum_loss = 0.0;
    for page in ["detector.md", "campaigns.md"] {
        assert_guide_states_in_order(
            page,
            &[
                ("with the default configuration: 1 − α =", smallest_loss(&hex, default), Match::Rounded),
                ("on the hexarotor and", smallest_loss(&x8, default), Match::Rounded),
                ("the minimum loss of interest β_min =", MINIMUM_LOSS, Match::Exact),
                ("with `minimum_loss = 0` the function gives 1 − α =", smallest_loss(&hex, plain), Match::Rounded),
                ("on the hexarotor and", smallest_loss(&x8, plain), Match::Rounded),
            ],
        );
    }
    assert_guide_states_in_order(
        "detector.md",
        &[
            ("the hexarotor's rotors run at W =", hover_effect(&hex)[0], Match::Rounded),
            ("the X8's at W =", hover_effect(&x8)[0], Match::Rounded),
        ],
    );
    // The reader is not blind: the defaults' figure is not the plain statistic's.
    assert!(smallest_loss(&hex, default) - smallest_loss(&hex, plain) > 0.09);
}

/// The paper's monitor and the minimum loss's flag, as the guide states them.
#[test]
fn the_isolation_and_decision_pages_state_the_defaults_of_the_code() {
    let m = MonitorConfig::default();
    assert_guide_states_in_order(
        "isolation.md",
        &[
            ("The library defaults (`alpha_threshold`", m.alpha_threshold, Match::Exact),
            ("`min_confidence`", m.min_confidence, Match::Exact),
            ("`hold_time`", m.hold_time, Match::Exact),
            ("`alpha_time_constant`", m.alpha_time_constant, Match::Exact),
        ],
    );
    assert_guide_states("decision.md", "(`--min-loss`, default", DetectorConfig::default().minimum_loss);
}

#[test]
fn the_guide_number_reader_reads_each_form() {
    let text = "a (30 ms) b = 3.7·10⁻⁴ c (W = 1.52·10⁵ rad) d 0.0011.";
    assert_eq!(number_after(text, "a ("), "30");
    let close = |(v, half): (f64, f64), (v0, half0): (f64, f64)| {
        assert!((v - v0).abs() <= 1e-12 * v0.abs() && (half - half0).abs() <= 1e-12 * half0, "{v} ± {half}")
    };
    close(written(number_after(text, "b =")), (3.7e-4, 0.5e-5));
    close(written(number_after(text, "c (W =")), (1.52e5, 500.0));
    close(written(number_after(text, "rad) d")), (0.0011, 0.00005));
}
