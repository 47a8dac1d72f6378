//! `Scenario::load_with_overrides` (`--set KEY=VALUE`): an override gives the scenario the
//! file would give with that value, and a bad one fails as the file would, naming the key.

use rotor_ftc::campaign::grid::{GridFault, RunSpec};
use rotor_ftc::campaign::run::run_scenario;
use rotor_ftc::simulation::scenario::{Scenario, ScenarioError};
use rotor_ftc::simulation::world::motors::Fault;

fn set(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

#[test]
fn an_override_equals_the_file_with_that_value() {
    let plain = Scenario::load("paper-case1").unwrap();
    let s =
        Scenario::load_with_overrides("paper-case1", &set(&[("noise.velocity", "0.04"), ("mismatch.factor", "0.9")]))
            .unwrap();
    assert_eq!(s.noise.velocity, 0.04);
    assert_eq!(s.mismatch, rotor_ftc::simulation::scenario::Mismatch::uniform(0.9));
    assert_eq!(s.noise.position, plain.noise.position);
    assert_eq!(s.duration, plain.duration);
    // The same text edited by hand reads the same.
    let text = include_str!("../scenarios/paper-case1.toml")
        .replace("velocity = 0.02", "velocity = 0.04")
        .replace("[gains]", "[mismatch]\nfactor = 0.9\n\n[gains]");
    let by_hand = Scenario::from_toml_str(&text, "edited", "paper-case1", std::path::Path::new("")).unwrap();
    assert_eq!(format!("{:?}", s.noise), format!("{:?}", by_hand.noise));
    assert_eq!(s.mismatch, by_hand.mismatch);
    // Integers are numbers, indexed faults, whole fault lists, new tables.
    let s =
        Scenario::load_with_overrides("paper-case1", &set(&[("duration", "12"), ("fault[1].alpha", "0.5")])).unwrap();
    assert_eq!(s.duration, 12.0);
    assert_eq!(s.faults, vec![Fault { rotor: 0, alpha: 0.5, time: 10.0 }]);
    let s = Scenario::load_with_overrides(
        "paper-case1",
        &set(&[("fault", "[{rotor = 4, alpha = 0, time = 8}]"), ("disturbance.force", "[1.0, 0, 0]")]),
    )
    .unwrap();
    assert_eq!(s.faults, vec![Fault { rotor: 3, alpha: 0.0, time: 8.0 }]);
    assert_eq!(s.disturbance.force.x, 1.0);
    assert!(Scenario::load_with_overrides("paper-case1", &set(&[("fault", "[]")])).unwrap().faults.is_empty());
    // A campaign run's scenario is simulate's with `--set seed=… --set fault=[…]`.
    let base = Scenario::load_with_overrides("paper-case1", &set(&[("duration", "12")])).unwrap();
    let spec = RunSpec { settings: 0, seed: 7, fault: Some(GridFault { rotor: 3, alpha: 0.0, onset: 8.0 }) };
    let by_set = Scenario::load_with_overrides(
        "paper-case1",
        &set(&[("duration", "12"), ("seed", "7"), ("fault", "[{rotor = 4, alpha = 0.0, time = 8.0}]")]),
    )
    .unwrap();
    let run = run_scenario(&base, &spec);
    assert_eq!((run.seed, &run.faults, run.duration), (by_set.seed, &by_set.faults, by_set.duration));
}

#[test]
fn a_bad_override_fails_as_the_file_would_and_names_the_key() {
    type Case<'a> = (&'a [(&'a str, &'a str)], &'a str, &'a [&'a str]);
    let cases: [Case; 9] = [
        (&[("noise.velocity", "-1")], "noise.velocity", &["--set noise.velocity=-1", "`noise.velocity`", ">= 0"]),
        (&[("noise.velocty", "0.04")], "noise.velocty", &["unknown field `velocty`"]),
        (&[("duration", "abc")], "duration", &["duration", "string"]),
        // A number that overflows f64 is named as one, not as a string of the wrong type.
        (&[("duration", "1e400")], "duration", &["`duration`", "within the range of f64", "`1e400`"]),
        (&[("wind.turbulence", "-2e999")], "wind.turbulence", &["`wind.turbulence`", "overflows"]),
        (&[("fault[3].alpha", "0.5")], "fault[3].alpha", &["has 1 entries, no [3]"]),
        (&[("fault[1].alpha", "2")], "fault[1].alpha", &["fault[1].alpha", "[0, 1]"]),
        (&[("name.first", "1")], "name.first", &["`name` is not a table"]),
        (&[("mismatch.factor", "0.9"), ("gains.position", "0")], "gains.position", &["gains.position", "> 0"]),
    ];
    for (pairs, key, needles) in cases {
        let e = Scenario::load_with_overrides("paper-case1", &set(pairs)).unwrap_err();
        match &e {
            ScenarioError::Override { key: k, .. } => assert_eq!(k, key, "{e}"),
            other => panic!("{pairs:?}: not an override error: {other}"),
        }
        let message = e.to_string();
        for n in needles {
            assert!(message.contains(n), "{pairs:?}: `{n}` not in: {message}");
        }
    }
    // Without overrides the file's own errors come through unchanged.
    assert!(matches!(Scenario::load_with_overrides("no-such-scenario", &[]), Err(ScenarioError::Unknown { .. })));
}
