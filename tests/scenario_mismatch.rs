//! Scenario keys of the robust fault decision: per-parameter `[mismatch]` factors and `[ftc] detector`.

use std::path::Path;

use rotor_ftc::ftc::fault_loop::DetectorKind;
use rotor_ftc::simulation::scenario::{Mismatch, Scenario, ScenarioError};

const BASE: &str =
    "airframe = \"paper-hexarotor\"\nduration = 1.0\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -5.0]\n";

fn parse(extra: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(&format!("{BASE}{extra}"), "test.toml", "test", Path::new(""))
}

#[test]
fn per_parameter_mismatch_factors_scale_the_model() {
    let s =
        parse("[mismatch]\nmass = 1.1\ninertia = 0.8\nthrust_coefficient = 0.9\ntorque_coefficient = 1.2\n").unwrap();
    assert_eq!(
        s.mismatch,
        Mismatch { mass: 1.1, inertia: 0.8, thrust_coefficient: 0.9, torque_coefficient: 1.2, ..Mismatch::NONE }
    );
    assert_eq!(s.mismatch.as_uniform(), None);
    let (truth, model) = (&s.airframe, s.model_airframe());
    assert!((model.mass().unwrap() - 1.1 * truth.mass().unwrap()).abs() < 1e-12);
    assert!((model.inertia().unwrap() - truth.inertia().unwrap() * 0.8).abs().max() < 1e-12);
    for (m, t) in model.rotors().iter().zip(truth.rotors()) {
        assert!((m.thrust_coefficient - 0.9 * t.thrust_coefficient).abs() < 1e-15);
        assert!((m.torque_coefficient - 1.2 * t.torque_coefficient).abs() < 1e-15);
    }
    // `factor` is the shorthand, and the default each parameter falls back to.
    let s = parse("[mismatch]\nfactor = 0.9\nmass = 1.0\n").unwrap();
    assert_eq!(
        s.mismatch,
        Mismatch { mass: 1.0, inertia: 0.9, thrust_coefficient: 0.9, torque_coefficient: 0.9, ..Mismatch::NONE }
    );
    assert_eq!(parse("").unwrap().mismatch.as_uniform(), Some(0.8));
    let e = parse("[mismatch]\ninertia = -1.0\n").unwrap_err().to_string();
    assert!(e.contains("test.toml") && e.contains("mismatch.inertia") && e.contains("> 0"), "{e}");
}

#[test]
fn the_detector_key_selects_the_decision_and_a_bad_name_is_refused() {
    assert_eq!(parse("").unwrap().ftc.detector, DetectorKind::Glr);
    assert_eq!(parse("[ftc]\ndetector = \"paper\"\n").unwrap().ftc.detector, DetectorKind::Paper);
    assert_eq!(parse("[ftc]\ndetector = \"glr\"\n").unwrap().ftc.detector, DetectorKind::Glr);
    let e = parse("[ftc]\ndetector = \"cusum\"\n").unwrap_err().to_string();
    assert!(
        e.contains("test.toml") && e.contains("ftc.detector") && e.contains("paper, glr") && e.contains("cusum"),
        "{e}"
    );
}
