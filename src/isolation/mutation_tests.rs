//! Tests that a plausible bug in the isolator's precomputation fails: `nearest` is never
//! the rotor itself, also when every rival ties (a dead rotor, whose cosines are all 0),
//! and an exact tie goes to the highest-numbered rival.

use super::*;

/// A dead rotor 1 (zero column) beside the four unit axes: its cosines with every rival
/// are exactly 0, so all four tie; the live rotors' cosines are exactly 0 too. Each
/// `nearest` is another rotor, the highest-numbered of the tie; the dead rotor's
/// separation and noise margin are 0, its margin's rival another rotor.
#[test]
fn nearest_is_another_rotor_when_every_rival_ties() {
    let a = AllocationMatrix::from_columns([
        [0.0; 4],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    let iso = Isolator::new(&a).unwrap();
    let nearest: Vec<usize> = (0..5).map(|i| iso.nearest(i)).collect();
    assert_eq!(nearest, vec![4, 4, 4, 4, 3]);
    assert_eq!(iso.leverage(0), 0.0);
    assert_eq!(iso.separation(0), 0.0);
    let margin = iso.noise_margin(0).unwrap();
    assert_eq!((margin.relative, margin.rival), (0.0, 4));
    for i in 1..5 {
        assert!((iso.separation(i) - 1.0).abs() < 1e-12, "rotor {} separation {}", i + 1, iso.separation(i));
    }
}

/// PX4's omnicopter: rotor 8's fault direction is exactly as close to rotor 6's as to
/// rotor 7's (`cos² θ` 0.306015661382729620 both, to the last bit); the tie goes to
/// rotor 7 (0-based 6). Every `nearest` maximises `cos² θ`.
#[cfg(feature = "formats")]
#[test]
fn an_exact_tie_goes_to_the_highest_numbered_rival() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/px4/10019_omnicopter");
    let a = crate::airframe::Airframe::load(path).unwrap().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    let n = iso.rotor_count();
    let cos2 = |i: usize, j: usize| iso.projector[i * n + j].powi(2) / (iso.leverage[i] * iso.leverage[j]);
    assert_eq!(cos2(7, 5), cos2(7, 6), "the tie is exact");
    assert!((cos2(7, 6) - 0.306015661382729620).abs() < 1e-12);
    assert_eq!(iso.nearest(7), 6);
    for i in 0..n {
        let j = iso.nearest(i);
        assert_ne!(i, j);
        assert!((0..n).filter(|&k| k != i).all(|k| cos2(i, k) <= cos2(i, j)), "rotor {}", i + 1);
        assert!((iso.separation(i) - (1.0 - cos2(i, j))).abs() < 1e-15);
    }
}
