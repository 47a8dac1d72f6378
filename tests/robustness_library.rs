//! The library as a dependency (round two): constructors run the crate's own
//! validation, and each refusal names its own cause (not a neighbouring one).

use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::acai::{self, AcaiError, FacetNormals};
use rotor_ftc::allocation::{AllocationError, AllocationMatrix};
use rotor_ftc::isolation::reconstruction::FaultModel;
use rotor_ftc::isolation::IsolationError;

const BOX: [[f64; 4]; 4] = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

#[test]
fn from_columns_refuses_what_from_faer_refuses() {
    let mut nan = BOX;
    nan[1][3] = f64::NAN;
    assert!(matches!(AllocationMatrix::try_from_columns(nan), Err(AllocationError::NotFinite { row: 3, col: 1, .. })));
    let none: [[f64; 4]; 0] = [];
    assert_eq!(AllocationMatrix::try_from_columns(none), Err(AllocationError::Shape { rows: 4, cols: 0 }));
    assert_eq!(AllocationMatrix::try_from_columns(BOX).unwrap(), AllocationMatrix::from_columns(BOX));
    assert!(std::panic::catch_unwind(|| AllocationMatrix::from_columns(nan)).is_err());
}

#[test]
fn fault_factors_never_give_a_non_finite_matrix() {
    let a = AllocationMatrix::from_columns(BOX);
    let e = a.try_with_fault_factors(&[1.0, f64::INFINITY, 1.0, 1.0]).unwrap_err();
    assert_eq!(e, AllocationError::NotFiniteFactor { rotor: 1, value: f64::INFINITY });
    // Finite factors whose product overflows.
    let big = AllocationMatrix::from_columns([[1e300, 0.0, 0.0, 0.0], BOX[1], BOX[2], BOX[3]]);
    assert!(matches!(
        big.try_with_fault_factors(&[1e10, 1.0, 1.0, 1.0]),
        Err(AllocationError::NotFinite { col: 0, .. })
    ));
    assert!(std::panic::catch_unwind(|| a.with_fault_factors(&[1.0, f64::NAN, 1.0, 1.0])).is_err());
    assert_eq!(a.with_fault_factors(&[0.5, 1.0, 1.0, 1.0]).get(0, 0), 0.5);
}

#[test]
fn scaling_an_airframe_refuses_what_validation_refuses() {
    let hex = presets::paper_hexarotor();
    for bad in [-1.0, 0.0, f64::NAN, f64::INFINITY] {
        let e = hex.try_scaled_parameters(bad, 1.0, 1.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("mass") && e.contains("> 0"), "{bad}: {e}");
        let e = hex.try_scaled_parameters(1.0, 1.0, 1.0, bad).unwrap_err().to_string();
        assert!(e.contains("torque_coefficient"), "{bad}: {e}");
    }
    assert!(hex.try_scaled_parameters(1e308, 1.0, 1.0, 1.0).is_err(), "6 kg × 1e308 overflows");
    let scaled = hex.scaled(0.8);
    assert!((scaled.mass().unwrap() - 0.8 * hex.mass().unwrap()).abs() < 1e-12);
    assert!(std::panic::catch_unwind(|| hex.scaled(-1.0)).is_err());
}

#[test]
fn a_fault_model_of_the_wrong_length_names_the_fault_factors() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let e = FaultModel::with_factors(&a, &[1.0; 3]).unwrap_err();
    assert_eq!(e, IsolationError::Allocation(AllocationError::Length { what: "fault factors", expected: 6, got: 3 }));
    assert!(e.to_string().contains("fault factors") && !e.to_string().contains("commanded"), "{e}");
}

#[test]
fn acai_names_each_cause_and_with_loss_refuses_a_missing_rotor() {
    let a = AllocationMatrix::from_columns(BOX);
    let limits = [[0.0, 2.0]; 4];
    let g = [1.0, 1.0, 1.0, 0.5];
    assert!((acai::acai(&a, &limits, &g).unwrap() - 0.5).abs() < 1e-15);
    assert_eq!(acai::acai(&a, &limits[..3], &g), Err(AcaiError::Length { expected: 4, got: 3 }));
    let flat = AllocationMatrix::from_columns([BOX[0], BOX[1], BOX[0], BOX[1]]);
    assert_eq!(FacetNormals::new(&flat).index(&limits, &g), Err(AcaiError::NoFacets));
    assert_eq!(acai::with_loss(&limits, 4, 0.0), Err(AcaiError::RotorOutOfRange { rotor: 4, rotors: 4 }));
    assert_eq!(acai::with_loss(&limits, 0, 1.5), Err(AcaiError::AlphaOutOfRange { rotor: 0, alpha: 1.5 }));
    assert_eq!(acai::with_loss(&limits, 3, 0.5).unwrap()[3], [0.0, 1.0]);
    assert_eq!(acai::hover_wrench(2.0)[3], 2.0 * rotor_ftc::GRAVITY);
}
