//! `rotor-ftc isolate` through the binary.

use std::process::{Command, Output};

use rotor_ftc::airframe::presets;
use serde_json::Value;

fn isolate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).arg("isolate").args(args).output().unwrap()
}

fn list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(",")
}

/// The commanded effect and the exact wrench of a fault of `rotor` (0-based) with `alpha`,
/// from the preset's allocation matrix.
fn faulty(name: &str, rotor: usize, alpha: f64) -> (Vec<f64>, Vec<f64>) {
    let a = presets::by_name(name).unwrap().allocation_matrix();
    let w: Vec<f64> = (0..a.rotor_count()).map(|k| 1.5e5 + 2e3 * k as f64).collect();
    let mut actual = w.clone();
    actual[rotor] *= alpha;
    (w, a.wrench(&actual).to_vec())
}

fn json(args: &[&str]) -> Value {
    let out = isolate(args);
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn json_names_the_faulty_rotor_one_based() {
    let (w, chi) = faulty("paper-hexarotor", 0, 0.3);
    let v = json(&["paper-hexarotor", "--commanded", &list(&w), "--wrench", &list(&chi), "--json"]);
    assert_eq!(v["outcome"], "isolated");
    assert_eq!(v["rotor"], 1);
    assert!((v["alpha"].as_f64().unwrap() - 0.3).abs() < 1e-9, "{v}");
    assert_eq!(v["residuals"].as_array().unwrap().len(), 6);
    let effect: Vec<f64> = v["effect"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    for k in 0..6 {
        let truth = if k == 0 { 0.3 * w[0] } else { w[k] };
        assert!((effect[k] - truth).abs() < 1e-9 * 1.5e5, "effect {effect:?}");
    }
    assert!((v["confidence"].as_f64().unwrap() - 0.75).abs() < 1e-9, "{v}");
}

#[test]
fn table_is_the_default() {
    let (w, chi) = faulty("x8-octorotor", 4, 0.5);
    let out = isolate(&["x8-octorotor", "--commanded", &list(&w), "--wrench", &list(&chi)]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("isolated: rotor 5, alpha = 0.500000"), "{text}");
    assert!(text.contains("   5*"), "{text}");
}

#[test]
fn parallel_pair_of_the_printed_octorotor_is_ambiguous() {
    // Eq. (36) as printed: columns 6 and 8 are equal.
    let (w, chi) = faulty("paper-octorotor", 5, 0.4);
    let v = json(&["paper-octorotor", "--commanded", &list(&w), "--wrench", &list(&chi), "--json"]);
    assert_eq!(v["outcome"], "ambiguous");
    assert_eq!(v["rotor"], Value::Null);
    assert_eq!(v["candidates"], serde_json::json!([6, 8]));
}

#[test]
fn healthy_and_negative_numbers() {
    let (w, chi) = faulty("paper-hexarotor", 2, 1.0);
    let v = json(&["paper-hexarotor", "--commanded", &list(&w), "--wrench", &list(&chi), "--json"]);
    assert_eq!(v["outcome"], "healthy");
    assert_eq!(v["rotor"], Value::Null);
    // A wrench with a negative first entry is a value, not an option.
    let v = json(&["paper-hexarotor", "--commanded", &list(&w), "--wrench", "-0.5,0,0,58", "--json"]);
    assert!(v["best"].as_u64().is_some());
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let out = isolate(args);
    assert_eq!(out.status.code(), Some(2), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8(out.stderr).unwrap();
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

#[test]
fn bad_input_exits_2_naming_the_option() {
    let w6 = "1,1,1,1,1,1";
    fails_with(
        &["paper-hexarotor", "--commanded", "1,1,1,1,1", "--wrench", "0,0,0,1"],
        &["--commanded", "expected 6 comma-separated numbers", "got 5"],
    );
    fails_with(&["paper-hexarotor", "--commanded", w6, "--wrench", "0,0,1"], &["--wrench", "expected 4", "got 3"]);
    fails_with(
        &["paper-hexarotor", "--commanded", w6, "--wrench", "0,NaN,0,1"],
        &["--wrench", "entry 2 is NaN", "finite"],
    );
    fails_with(
        &["paper-hexarotor", "--commanded", "1,1,abc,1,1,1", "--wrench", "0,0,0,1"],
        &["--commanded", "entry 3 is 'abc'", "expected a number"],
    );
    fails_with(&["paper-hexarotor", "--commanded", "1,1,inf,1,1,1", "--wrench", "0,0,0,1"], &["entry 3 is inf"]);
    fails_with(&["no-such-airframe", "--commanded", w6, "--wrench", "0,0,0,1"], &["no-such-airframe"]);
}
