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
