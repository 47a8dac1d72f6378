//! The crate as a dependent meets it, under any feature set (this target needs none; CI
//! runs it with `--no-default-features` too): the prelude, the builder that replaces
//! `Airframe::new`, the index accessors' own panics, `Airframe::load` without `formats`,
//! and the design review's 0-based indices (1-based only in text and, with `serde`, JSON).

use std::panic::{catch_unwind, AssertUnwindSafe};

use rotor_ftc::airframe::presets;
use rotor_ftc::isolation::review::DesignReview;
use rotor_ftc::nalgebra::{Matrix3, Vector3};
use rotor_ftc::prelude::*;

/// The panic message of `f`, which must panic.
fn panic_message(f: impl FnOnce()) -> String {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = catch_unwind(AssertUnwindSafe(f));
    std::panic::set_hook(previous);
    let payload = result.expect_err("expected a panic");
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .expect("a text panic")
}

/// The detector, its settings and its events are in the prelude, and `Declaration` is at
/// `isolation::Declaration` (the old `isolation::monitor::Declaration` is the same type).
#[test]
fn the_prelude_has_the_detector_and_its_declaration() {
    let hex = presets::paper_hexarotor();
    let config: DetectorConfig = DetectorConfig::default();
    let det: SequentialDetector = SequentialDetector::new(&hex.allocation_matrix(), &hex.inertia().unwrap(), config)
        .expect("the hexarotor's detector");
    let declarations: &[Declaration] = det.declarations();
    let old_path: &[rotor_ftc::isolation::monitor::Declaration] = declarations;
    let new_path: &[rotor_ftc::isolation::Declaration] = old_path;
    assert!(new_path.is_empty());
    let event: Option<DetectorEvent> = None;
    assert!(event.is_none());
    let _: Option<DetectorError> = None;
}

fn rotor(x: f64, y: f64, spin: Spin) -> Rotor {
    Rotor::builder()
        .position(Vector3::new(x, y, 0.0))
        .spin(spin)
        .thrust_coefficient(6.5e-5)
        .torque_coefficient(1.7e-6)
        .max_speed(625.0)
        .build()
        .unwrap()
}

fn hexarotor_rotors() -> Vec<Rotor> {
    (0..6)
        .map(|k| {
            let a = (30.0 - 60.0 * k as f64).to_radians();
            rotor(0.45 * a.cos(), 0.45 * a.sin(), if k % 2 == 0 { Spin::Ccw } else { Spin::Cw })
        })
        .collect()
}

/// The builder names every part and validates as `Airframe::new` did; the deprecated
/// `Airframe::new` still compiles and gives the same airframe and the same errors.
#[test]
fn the_airframe_builder_replaces_new_with_the_same_checks() {
    let j = Matrix3::from_diagonal(&Vector3::new(0.1, 0.1, 0.2));
    let built =
        Airframe::builder("hexarotor").origin("my program").mass(6.05).inertia(j).rotors(hexarotor_rotors()).build();
    #[allow(deprecated)]
    let old = Airframe::new("my program", "hexarotor", Some(6.05), Some(j), hexarotor_rotors());
    let (built, old) = (built.unwrap(), old.unwrap());
    assert_eq!(built.name(), "hexarotor");
    assert_eq!(built.mass(), Some(6.05));
    assert_eq!(built.allocation_matrix().to_nalgebra(), old.allocation_matrix().to_nalgebra());
    assert_eq!(format!("{built:?}"), format!("{old:?}"));

    // The origin names the source in messages; by default it is the name.
    let bad = Airframe::builder("hexarotor").origin("my program").mass(-1.0).rotors(hexarotor_rotors()).build();
    #[allow(deprecated)]
    let bad_old = Airframe::new("my program", "hexarotor", Some(-1.0), None, hexarotor_rotors());
    let message = bad.unwrap_err().to_string();
    assert_eq!(message, bad_old.unwrap_err().to_string());
    assert!(message.starts_with("my program") && message.contains("`mass`"), "{message}");
    let unnamed = Airframe::builder("hexarotor").mass(-1.0).rotors(hexarotor_rotors()).build().unwrap_err();
    assert!(unnamed.to_string().starts_with("hexarotor"), "{unnamed}");
    // `rotors` appends, as `rotor` does: the order is the rotor numbering.
    let mut rs = hexarotor_rotors();
    let one_by_one = rs.drain(..).fold(Airframe::builder("h"), |b, r| b.rotor(r)).build().unwrap();
    let at_once = Airframe::builder("h").rotors(hexarotor_rotors()).build().unwrap();
    assert_eq!(one_by_one.allocation_matrix().to_nalgebra(), at_once.allocation_matrix().to_nalgebra());
    let first_two = Airframe::builder("h").rotors(hexarotor_rotors().into_iter().take(2)).build().unwrap();
    assert_eq!(first_two.rotors().len(), 2);
}

/// `a.column(6)` on six rotors panics with the crate's message naming the index and the
/// count (no faer or slice message), and `try_column` returns the error.
#[test]
fn index_accessors_panic_with_the_index_and_the_rotor_count() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let expected = "rotor index 6 is out of range for 6 rotors (0-based, 0 to 5)";
    assert_eq!(
        panic_message(|| {
            let _ = a.column(6);
        }),
        format!("AllocationMatrix::column: {expected}")
    );
    assert_eq!(
        panic_message(|| {
            let _ = a.get(0, 6);
        }),
        format!("AllocationMatrix::get: {expected}")
    );
    assert_eq!(
        panic_message(|| {
            let _ = a.get(4, 0);
        }),
        "AllocationMatrix::get: row index 4 is out of range for 4 rows (0-based, 0 to 3)"
    );
    assert_eq!(a.column(5), a.try_column(5).unwrap());
    assert!(matches!(a.try_column(6), Err(AllocationError::OutOfRange { index: 6, limit: 6, .. })));

    let iso = Isolator::new(&a).unwrap();
    assert_eq!(
        panic_message(|| {
            let _ = iso.separation(6);
        }),
        format!("Isolator::separation: {expected}")
    );
    assert_eq!(
        panic_message(|| {
            let _ = iso.nearest(6);
        }),
        format!("Isolator::nearest: {expected}")
    );
    assert_eq!(
        panic_message(|| {
            let _ = iso.leverage(7);
        }),
        "Isolator::leverage: rotor index 7 is out of range for 6 rotors (0-based, 0 to 5)"
    );
    assert!(matches!(iso.try_separation(6), Err(IsolationError::RotorOutOfRange { rotor: 6, rotors: 6 })));
    assert_eq!(iso.separation(5), iso.try_separation(5).unwrap());
    assert_eq!(iso.nearest(5), iso.try_nearest(5).unwrap());
    assert_eq!(iso.leverage(5), iso.try_leverage(5).unwrap());
}

/// Without `formats`, loading a `.toml` airframe says that the feature is off (not that
/// the file is bad TOML); with it, the same file loads.
#[test]
fn loading_a_toml_airframe_names_the_formats_feature_when_it_is_off() {
    let file = format!("{}/airframes/paper-hexarotor.toml", env!("CARGO_MANIFEST_DIR"));
    let loaded = Airframe::load(&file);
    #[cfg(feature = "formats")]
    assert_eq!(loaded.unwrap().rotors().len(), 6);
    #[cfg(not(feature = "formats"))]
    {
        let e = loaded.unwrap_err();
        assert!(matches!(e, AirframeError::FeatureOff { feature: "formats", .. }), "{e:?}");
        let m = e.to_string();
        assert!(m.starts_with(&file) && m.contains("`formats` feature, which is off in this build"), "{m}");
        assert!(!m.contains("not valid"), "{m}");
    }
}

/// A tilted, duplicated-rotor airframe whose every list in the review is non-empty.
fn tilted_coaxial() -> Airframe {
    let mut rotors = hexarotor_rotors();
    // Rotor index 2 tilted; index 5 moved onto index 4's hub (a coaxial pair).
    rotors[2].axis = Vector3::new(0.2, 0.0, -1.0).normalize();
    rotors[5].position = rotors[4].position;
    Airframe::builder("tilted coaxial").mass(2.0).rotors(rotors).build().unwrap()
}

/// The review's indices are 0-based in memory like the rest of the library, in every
/// field; its notes (text) name rotors 1-based; it needs no feature (this target has none).
#[test]
fn the_design_review_is_zero_based_in_memory() {
    let hex = presets::paper_hexarotor();
    let review = DesignReview::new(&hex, "preset", None).unwrap();
    let f = &review.figures;
    // The PNPNPN hexarotor's opposite rotors: 0-3, 1-4, 2-5.
    assert_eq!(f.double_fault_ambiguous_pairs, vec![[0, 3], [1, 4], [2, 5]]);
    assert!(f.double_fault_algebraic_pairs.iter().all(|&[i, j]| i < j && j < 6));
    assert!(f.double_fault_algebraic_pairs.contains(&[0, 1]), "{:?}", f.double_fault_algebraic_pairs);
    let nearest = f.nearest_rotor.as_ref().unwrap();
    let iso = Isolator::new(&hex.allocation_matrix()).unwrap();
    assert_eq!(*nearest, (0..6).map(|i| iso.nearest(i)).collect::<Vec<_>>());
    assert!(nearest.iter().all(|&j| j < 6) && nearest.contains(&0), "{nearest:?}");
    assert!(review.tilted_rotors.is_empty() && review.coincident_rotors.is_empty());

    let odd = tilted_coaxial();
    let review = DesignReview::new(&odd, "in code", None).unwrap();
    assert_eq!(review.tilted_rotors, vec![2]);
    assert_eq!(review.coincident_rotors, vec![[4, 5]]);
    let text = review.notes.join("\n");
    assert!(text.contains("rotors 3 have tilted thrust axes"), "{text}");
    assert!(text.contains("rotors [5, 6] share a position"), "{text}");
}

/// With `serde` (here through `formats`, which brings serde_json), the review serialises every rotor index 1-based (what `check --json`
/// and Python's `check` show), while memory stays 0-based.
#[cfg(feature = "formats")]
#[test]
fn the_design_review_serialises_rotors_one_based() {
    let review = DesignReview::new(&tilted_coaxial(), "in code", None).unwrap();
    let json = serde_json_value(&review);
    assert_eq!(json["tilted_rotors"], serde_json::json!([3]));
    assert_eq!(json["coincident_rotors"], serde_json::json!([[5, 6]]));
    let hex = DesignReview::new(&presets::paper_hexarotor(), "preset", None).unwrap();
    let json = serde_json_value(&hex);
    assert_eq!(json["double_fault_ambiguous_pairs"], serde_json::json!([[1, 4], [2, 5], [3, 6]]));
    let nearest: Vec<usize> = hex.figures.nearest_rotor.clone().unwrap().iter().map(|j| j + 1).collect();
    assert_eq!(json["nearest_rotor"], serde_json::json!(nearest));
    let algebraic: Vec<[usize; 2]> =
        hex.figures.double_fault_algebraic_pairs.iter().map(|[i, j]| [i + 1, j + 1]).collect();
    assert_eq!(json["double_fault_algebraic_pairs"], serde_json::json!(algebraic));
}

#[cfg(feature = "formats")]
fn serde_json_value(review: &DesignReview) -> serde_json::Value {
    serde_json::to_value(review).unwrap()
}
