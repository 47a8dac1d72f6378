//! Tests that a plausible bug in the ACAI fails: a partial loss scales both limits (an
//! airframe with a minimum speed has `lo > 0`), and the index is the distance to the
//! nearest facet on both sides of every normal.

use super::*;

fn unit_box() -> AllocationMatrix {
    AllocationMatrix::from_columns([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ])
}

/// `α [lo, hi]` with `lo > 0`: both ends scale; other rotors are left alone and an
/// out-of-range rotor is refused.
#[test]
fn a_partial_loss_scales_the_lower_limit_too() {
    let limits = [[1.0, 2.0], [0.5, 4.0]];
    assert_eq!(with_loss(&limits, 0, 0.5), Ok(vec![[0.5, 1.0], [0.5, 4.0]]));
    assert_eq!(with_loss(&limits, 1, 0.0), Ok(vec![[1.0, 2.0], [0.0, 0.0]]));
    assert_eq!(with_loss(&limits, 2, 0.5), Err(AcaiError::RotorOutOfRange { rotor: 2, rotors: 2 }));
}

/// Ω = [1, 2]⁴ for A = I; rotor 4 keeping half its effect gives [0.5, 1] on the thrust
/// axis, so (1.5, 1.5, 1.5, 0.75) lies 0.25 inside (it would lie 0.25 outside [1, 1]).
/// Points near each face measure the distance to that face.
#[test]
fn the_index_of_a_box_with_a_minimum_speed_is_the_distance_to_its_nearest_face() {
    let a = unit_box();
    let limits = [[1.0, 2.0]; 4];
    let lost = with_loss(&limits, 3, 0.5).unwrap();
    assert!((acai(&a, &lost, &[1.5, 1.5, 1.5, 0.75]).unwrap() - 0.25).abs() < 1e-15);
    assert!((acai(&a, &limits, &[1.1, 1.5, 1.5, 1.5]).unwrap() - 0.1).abs() < 1e-15);
    assert!((acai(&a, &limits, &[1.5, 1.5, 1.8, 1.5]).unwrap() - 0.2).abs() < 1e-15);
    assert!((acai(&a, &limits, &[1.5, 1.5, 1.5, 0.7]).unwrap() + 0.3).abs() < 1e-15);
    let normals = FacetNormals::new(&a);
    assert_eq!(normals.len(), 4);
    assert!(!normals.is_empty());
    assert_eq!(
        normals.index(&limits[..3], &[1.5; 4]),
        Err(AcaiError::Length { expected: 4, got: 3 }),
        "one limit per rotor"
    );
    assert_eq!(hover_wrench(2.0), [0.0, 0.0, 0.0, 2.0 * crate::geometry::GRAVITY]);
}

/// Rank 2 (two columns): no facet normal, no index.
#[test]
fn a_rank_two_matrix_has_no_index() {
    let a = AllocationMatrix::from_columns([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]);
    assert!(FacetNormals::new(&a).is_empty());
    assert_eq!(acai(&a, &[[0.0, 1.0]; 2], &[0.5; 4]), Err(AcaiError::NoFacets));
}

/// `α [lo, hi]` is a product at both ends: with `lo = 2`, `α = 0.5` gives `[1, 2]`
/// (`α / lo` would give 0.25; with `lo = 1` or `α = 0` the two agree).
#[test]
fn a_partial_loss_multiplies_both_limits() {
    assert_eq!(with_loss(&[[2.0, 4.0], [3.0, 6.0]], 0, 0.5), Ok(vec![[1.0, 2.0], [3.0, 6.0]]));
    assert_eq!(with_loss(&[[2.0, 4.0]], 0, 0.25), Ok(vec![[0.5, 1.0]]));
}

/// `normalised` scales by the largest entry before it divides by the length, so tiny and
/// huge vectors come out as unit vectors too: `(3, 4, 0, 0) · 10^±200` is
/// `(0.6, 0.8, 0, 0)` (squaring `4 · 10^±200` would underflow to 0 or overflow to ∞).
#[test]
fn normalised_gives_a_unit_vector_at_any_scale() {
    for scale in [1.0, 1e-200, 1e200] {
        assert_eq!(normalised(&[3.0 * scale, 4.0 * scale, 0.0, 0.0]), Some([0.6, 0.8, 0.0, 0.0]), "scale {scale}");
    }
    assert_eq!(normalised(&[0.0, 0.0, -2e-300, 0.0]), Some([0.0, 0.0, -1.0, 0.0]));
    assert_eq!(normalised(&[0.0; 4]), None);
}
