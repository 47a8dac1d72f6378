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

/// The asymmetric frame has one linear relation among at most four of its columns,
/// `a₀ + 2 a₁ − a₄ = 0` (the other columns are random: any four of `a₀, a₁, a₂, a₃, a₅`
/// are independent, and so is any four-set holding `a₄` but not both of `a₀, a₁`). So a
/// pair is ambiguous exactly when it holds two of the rotors `{0, 1, 4}` (0-based), and
/// each such pair is ambiguous both ways:
/// * `{0, 1}`: `c₀ a₀ + c₁ a₁ = c₄ a₄` with `c₀ = c₄`, `c₁ = 2 c₄` (all positive);
/// * `{0, 4}`: `c₀ a₀ + c₄ a₄ = (c₀ + c₄) a₀ + 2 c₄ a₁`, the set `{0, 1}`; before it the
///   single set `{1}` matches only with mixed signs (`c₀ = −c₄`, `c₁ = 2 c₄`): algebraic;
/// * `{1, 4}`: `c₁ a₁ + c₄ a₄ = c₄ a₀ + (c₁ + 2 c₄) a₁`, the set `{0, 1}`; `{0}` before it
///   with mixed signs.
///
/// No pair `{i, i}` is ever considered, and a mixed-sign match found first does not stop
/// the search for a positive one.
#[test]
fn the_asymmetric_frames_ambiguous_pairs_are_those_of_its_one_relation() {
    let d = double_faults(&asymmetric_frame()).unwrap();
    let expected = vec![[0, 1], [0, 4], [1, 4]];
    assert_eq!(d.physical, expected, "{d:?}");
    assert_eq!(d.algebraic, expected, "{d:?}");
    let sets: Vec<&Vec<usize>> = d.witnesses.iter().map(|w| &w.1).collect();
    assert_eq!(sets, vec![&vec![4], &vec![0, 1], &vec![0, 1]]);
}

/// Two dead rotors (zero columns) beside the four unit axes. A dead rotor's loss changes
/// nothing, so any pair holding one is ambiguous (`c_k a_k + c · 0 = c_k a_k`: the single
/// set `{k}`), the two dead rotors together too (`{4}` alone: every matrix `M_S` is then
/// zero, its null space everything); two live axes never are (a sum `c_i e_i + c_j e_j`
/// needs both axes). Every witness coefficient is finite and positive.
#[test]
fn a_pair_with_a_dead_rotor_is_ambiguous_and_two_live_axes_are_not() {
    let e = |k: usize| std::array::from_fn::<f64, 4, _>(|r| f64::from(r == k));
    let a = AllocationMatrix::from_columns([e(0), e(1), e(2), e(3), [0.0; 4], [0.0; 4]]);
    let d = double_faults(&a).unwrap();
    let expected = vec![[0, 4], [0, 5], [1, 4], [1, 5], [2, 4], [2, 5], [3, 4], [3, 5], [4, 5]];
    assert_eq!(d.physical, expected, "{d:?}");
    assert_eq!(d.algebraic, d.physical);
    // A dead rotor's coefficient is left as found (its column has no length to undo).
    for (pair, set, c) in &d.witnesses {
        assert!(c.iter().all(|x| x.is_finite() && *x > 0.0), "{pair:?} {set:?} {c:?}");
    }
    let (_, set, _) = d.witnesses.iter().find(|w| w.0 == [4, 5]).unwrap();
    assert_eq!(set, &vec![4]);
}

/// The boundaries the module docs state: a null-space row of norm exactly
/// `RANK_TOLERANCE` counts as a zero coordinate ("norm above"), and a vertex whose
/// smallest entry is exactly `RANK_TOLERANCE` times its largest is not positive
/// ("exceeds").
#[test]
fn the_tolerances_are_strict_at_their_boundaries() {
    let t = RANK_TOLERANCE;
    assert_eq!((t * t).sqrt(), t, "the row norm of (1, t) is exactly t");
    assert!(!null_avoids_coordinate_planes(&[vec![1.0, t]], 2));
    assert!(null_avoids_coordinate_planes(&[vec![1.0, 2.0 * t]], 2));
    // span{(t, 1)}: the vertex from the first row is y = (t / t, 1 / t): smallest t · largest.
    assert!(positive_point(&[vec![t, 1.0]], 2).is_none());
    let y = positive_point(&[vec![2.0 * t, 1.0]], 2).expect("smallest twice the bound");
    assert!((y[0] - 2.0 * t).abs() < 1e-23 && y[1] == 1.0, "{y:?}");
}

/// `solve` by elimination with partial pivoting (two row swaps here: the pivots 7, then
/// 6/7 over 3/7): `[[1, 2, 3], [4, 5, 6], [7, 8, 10]] x = (6, 12, 21)` has the solution
/// `x = (1, −2, 3)` (checked by hand: 1 − 4 + 9, 4 − 10 + 18, 7 − 16 + 30). A pivot at
/// most `10⁻¹²` of the largest entry is no unique vertex, nor is a zero matrix.
#[test]
fn solve_pivots_eliminates_and_refuses_a_negligible_pivot() {
    let a = vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0], vec![7.0, 8.0, 10.0]];
    let x = solve(a, vec![6.0, 12.0, 21.0]).expect("regular");
    for (got, want) in x.iter().zip([1.0, -2.0, 3.0]) {
        assert!((got - want).abs() < 1e-12, "{x:?}");
    }
    assert_eq!(solve(vec![vec![2.0]], vec![3.0]), Some(vec![1.5]));
    assert_eq!(solve(vec![vec![0.0, 0.0], vec![0.0, 0.0]], vec![1.0, 1.0]), None);
    assert_eq!(solve(vec![vec![1.0, 2.0], vec![2.0, 4.0]], vec![1.0, 1.0]), None);
    // Largest entry 100: a pivot of 10⁻¹¹ is below 10⁻¹² · 100, one of 10⁻⁹ is not.
    assert_eq!(solve(vec![vec![100.0, 0.0], vec![0.0, 1e-11]], vec![1.0, 1.0]), None);
    let x = solve(vec![vec![100.0, 0.0], vec![0.0, 1e-9]], vec![1.0, 1.0]).expect("pivot above the bound");
    assert!((x[0] - 0.01).abs() < 1e-18 && (x[1] - 1e9).abs() < 1e-3, "{x:?}");
}

/// `subsets` lists every `k`-subset of `0..m` once, increasing, in lexicographic order.
#[test]
fn subsets_are_the_increasing_k_subsets_in_order() {
    assert_eq!(subsets(4, 2), vec![vec![0, 1], vec![0, 2], vec![0, 3], vec![1, 2], vec![1, 3], vec![2, 3]]);
    assert_eq!(subsets(3, 3), vec![vec![0, 1, 2]]);
    assert_eq!(subsets(3, 1), vec![vec![0], vec![1], vec![2]]);
    assert_eq!(subsets(2, 0), vec![Vec::<usize>::new()]);
}

/// Three columns whose elimination swaps rows at the second step (the Schur complement's
/// off-diagonal `−0.48` beats its diagonal `0.36`), scaled by 2, −3 and 5: the sine
/// volume is `|det [(1, 0, 0), (0.8, 0.6, 0), (0, 0.8, 0.6)]| = 0.36` whatever the scales,
/// and a fourth orthogonal column leaves it 0.36.
#[test]
fn the_volume_keeps_its_sign_through_row_swaps() {
    let cols = [[2.0, 0.0, 0.0, 0.0], [-2.4, -1.8, 0.0, 0.0], [0.0, 4.0, 3.0, 0.0]];
    assert!((volume(&cols) - 0.36).abs() < 1e-12, "{}", volume(&cols));
    let four = [cols[0], cols[1], cols[2], [0.0, 0.0, 0.0, -7.0]];
    assert!((volume(&four) - 0.36).abs() < 1e-12, "{}", volume(&four));
    assert_eq!(volume(&[cols[0], [0.0; 4]]), 0.0);
}

/// The rank is decided relative to the largest singular value: the unit columns `e₁` and
/// `(1, δ, 0, 0)` have `σ₁ ≈ √2` and `σ₂ ≈ δ / √2`. At `δ = √2 · 10⁻⁹` (`σ₂ ≈ 10⁻⁹`, below
/// `RANK_TOLERANCE · σ₁ ≈ 1.41 · 10⁻⁹`) they are dependent, with the null vector
/// `±(1, −1)/√2`; at `δ = 4 · 10⁻⁹` (`σ₂ ≈ 2.8 · 10⁻⁹`) independent.
#[test]
fn the_null_space_rank_is_relative_to_the_largest_singular_value() {
    let pair = |d: f64| [[1.0, 0.0, 0.0, 0.0], [1.0, d, 0.0, 0.0]];
    let null = null_space(&pair(2f64.sqrt() * 1e-9)).unwrap();
    assert_eq!(null.len(), 1, "{null:?}");
    let s = 0.5f64.sqrt();
    assert!((null[0][0].abs() - s).abs() < 1e-6 && (null[0][0] + null[0][1]).abs() < 1e-6, "{null:?}");
    assert!(null_space(&pair(4e-9)).unwrap().is_empty());
}

/// Three columns nearly dependent, `a₂ = a₀ + a₁ + 3.37 · 10⁻⁷ w`, beside a fourth: no
/// four of them and no three are dependent (in exact arithmetic `a₂ − a₀ − a₁ ≠ 0`, and
/// at the tolerance: their sine volume is above `INDEPENDENT_VOLUME`, so by its bound
/// `σ_min > 2 · RANK_TOLERANCE · σ_max`), so no pair is ambiguous either way. The
/// volume shortcut is what keeps it so: computed through the SVD, the null space of a
/// set sharing a rotor (`[a₀ a₁ −a₀ −a₂]`: the two copies of `a₀`) has its zero
/// coordinates only to rounding, about `ε σ₁ / σ_min ≈ 4 · 10⁻⁹`, above the `10⁻⁹` of the
/// coordinate and orthant tests, and this frame's pair of rotors 1 and 2 (0-based
/// {0, 1}) then came out ambiguous (found by a search over random frames).
#[test]
fn a_nearly_dependent_triple_above_the_volume_bound_is_no_ambiguity() {
    let a0 = [-0.77, 0.32, -0.19, -0.85];
    let a1 = [0.98, 0.73, 0.91, 0.16];
    let w = [-0.45, -0.35, -0.22, -0.94];
    let a2: [f64; 4] = std::array::from_fn(|r| a0[r] + a1[r] + 3.37e-7 * w[r]);
    let a = AllocationMatrix::from_columns([a0, a1, a2, [0.23, 0.77, -0.8, -0.53]]);
    let da = a.equilibrated();
    let col = |c: usize| [da[(0, c)], da[(1, c)], da[(2, c)], da[(3, c)]];
    let v = volume(&[col(0), col(1), col(2)]);
    assert!(v > INDEPENDENT_VOLUME && v < 2.0 * INDEPENDENT_VOLUME, "{v}");
    let d = double_faults(&a).unwrap();
    assert_eq!(d, DoubleFaults::default());
}
