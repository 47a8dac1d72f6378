//! Tests that a plausible bug in the double-fault check fails: a null vector on the
//! boundary of the orthant to rounding is not positive, and every witness satisfies its
//! equation `c_i a_i + c_j a_j = Σ_{k∈S} c_k a_k` on the columns of `A` itself (an
//! asymmetric frame, whose columns differ in length, shows a witness left in the scaled
//! coordinates).

use super::*;

/// `(s, s, 10⁻¹¹)`: every entry positive, but the smallest is below `RANK_TOLERANCE`
/// times the largest: not a positive point. `(s, s, 10⁻⁶)` is one.
#[test]
fn a_null_vector_on_the_orthants_boundary_to_rounding_is_not_positive() {
    let s = 1.0 / 2f64.sqrt();
    assert!(positive_point(&[vec![s, s, 1e-11]], 3).is_none());
    let y = positive_point(&[vec![s, s, 1e-6]], 3).expect("clearly positive");
    assert!((y[0] - 1.0).abs() < 1e-12 && (y[1] - 1.0).abs() < 1e-12 && (y[2] - 1e-6 / s).abs() < 1e-15);
}

/// Random-looking columns `a₀ … a₃` (independent), `a₄ = a₀ + 2 a₁` and a fifth free
/// column, in units far apart (torques ~0.1, thrust ~10): the pair {1, 2} (0-based
/// {0, 1}) loses `c₀ = c₄`, `c₁ = 2 c₄` and looks like rotor 5 alone.
fn asymmetric_frame() -> AllocationMatrix {
    let a0 = [0.12, -0.05, 0.013, -9.0];
    let a1 = [-0.03, 0.21, -0.008, -11.0];
    let a2 = [0.07, 0.09, 0.02, -7.5];
    let a3 = [-0.15, -0.02, -0.017, -10.0];
    let a4: [f64; 4] = std::array::from_fn(|r| a0[r] + 2.0 * a1[r]);
    let a5 = [0.01, -0.13, 0.006, -8.0];
    AllocationMatrix::from_columns([a0, a1, a2, a3, a4, a5])
}

#[test]
fn every_witness_holds_on_the_columns_of_a() {
    let a = asymmetric_frame();
    let d = double_faults(&a).unwrap();
    assert!(d.physical.contains(&[0, 1]), "{d:?}");
    assert_eq!(d.physical.len(), d.witnesses.len());
    for (pair, set, c) in &d.witnesses {
        assert_eq!(c.len(), 2 + set.len());
        assert!(c.iter().all(|&x| x > 0.0), "{pair:?} {set:?} {c:?}");
        let mut residual = [0.0; 4];
        let mut scale = 0.0f64;
        for (k, (&rotor, &ck)) in pair.iter().chain(set).zip(c).enumerate() {
            let col = a.column(rotor);
            let sign = if k < 2 { 1.0 } else { -1.0 };
            for r in 0..4 {
                residual[r] += sign * ck * col[r];
                scale = scale.max((ck * col[r]).abs());
            }
        }
        for (r, x) in residual.iter().enumerate() {
            assert!(x.abs() <= 1e-9 * scale, "{pair:?} {set:?} {c:?}: row {r} leaves {x}");
        }
    }
    let (_, set, c) = d.witnesses.iter().find(|w| w.0 == [0, 1]).unwrap();
    assert_eq!(set, &vec![4]);
    assert!((c[0] / c[2] - 1.0).abs() < 1e-9 && (c[1] / c[2] - 2.0).abs() < 1e-9, "{c:?}");
}

/// The independence test assumes columns scaled to unit length (`σ_max ≤ 2` in the bound
/// of `INDEPENDENT_VOLUME`): `unit_columns` gives length 1 whatever the sign and size of
/// the entries, and `volume` is then the sine volume, independent of the lengths: 1 for
/// orthogonal columns, `sin 30° = ½` for two at 30°, below the threshold for parallel ones.
#[test]
fn the_independence_volume_is_that_of_unit_columns() {
    assert_eq!(norm(&[3.0, -4.0, 0.0, 0.0]), 5.0);
    for c in unit_columns(&[[-3.0, 0.0, -4.0, 0.0], [0.0, 1e-3, 0.0, -1e-3], [0.0; 4]]) {
        let l = norm(&c);
        assert!(l == 0.0 || (l - 1.0).abs() < 1e-15, "{c:?}");
    }
    let (s, c) = (0.5f64, 3f64.sqrt() / 2.0);
    assert!((volume(&[[-7.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, -1e-3]]) - 1.0).abs() < 1e-15);
    assert!((volume(&[[-2.0, 0.0, 0.0, 0.0], [-5.0 * c, -5.0 * s, 0.0, 0.0]]) - 0.5).abs() < 1e-12);
    assert!(volume(&[[1.0, -2.0, 0.5, 3.0], [-2.0, 4.0, -1.0, -6.0]]) < INDEPENDENT_VOLUME);
}
