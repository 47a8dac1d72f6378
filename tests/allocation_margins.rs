//! The checker's margins near failure: accurate (no `√ε` cancellation) and coherent
//! (eq. 14 and eq. 18 fail together, at the same tolerance), against the reference
//! linear algebra of `allocation_reference.rs`.

use faer::MatRef;
use nalgebra::{DMatrix, Vector4};
use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::{assumptions, AllocationMatrix, RANK_TOLERANCE};

#[path = "allocation_reference.rs"]
mod linalg;

fn allocation(a: &DMatrix<f64>) -> AllocationMatrix {
    AllocationMatrix::from_faer(MatRef::from_column_major_slice(a.as_slice(), 4, a.ncols())).unwrap()
}

fn hexarotor() -> DMatrix<f64> {
    let a = presets::paper_hexarotor().allocation_matrix();
    DMatrix::from_fn(4, 6, |r, c| a.get(r, c))
}

/// The hexarotor with column 4 replaced by column 1 turned by the angle `delta` (in
/// the row-equilibrated coordinates of the hexarotor) towards a direction orthogonal
/// to it: the pair (1, 4) is then at an angle of order `δ` (not exactly `δ`: the new
/// column changes the row norms, hence `D`).
fn hexarotor_with_near_parallel_pair(delta: f64) -> DMatrix<f64> {
    let a = hexarotor();
    let norms: Vec<f64> = (0..4).map(|r| a.row(r).norm()).collect();
    let da = DMatrix::from_fn(4, 6, |r, c| a[(r, c)] / norms[r]);
    let u: Vector4<f64> = da.column(0).normalize().fixed_rows::<4>(0).into_owned();
    // A unit vector orthogonal to u: Gram–Schmidt on e_1 (twice).
    let mut w = Vector4::new(1.0, 0.0, 0.0, 0.0);
    for _ in 0..2 {
        w -= u * u.dot(&w);
    }
    let w = w.normalize();
    let v = (u * delta.cos() + w * delta.sin()) * da.column(3).norm();
    let mut out = a.clone();
    for r in 0..4 {
        out[(r, 3)] = v[r] * norms[r];
    }
    out
}

/// σ_min over all (n−2)-row submatrices of an orthonormal null basis of `D A`
/// (Householder completion, Jacobi singular values: `allocation_reference.rs`).
fn reference_row_deletion(a: &DMatrix<f64>) -> f64 {
    let n = a.ncols();
    let null = linalg::null_basis(&linalg::equilibrate(a));
    let mut best = f64::INFINITY;
    for i in 0..n {
        for j in i + 1..n {
            let kept: Vec<usize> = (0..n).filter(|&r| r != i && r != j).collect();
            let s = linalg::singular_values(&null.select_rows(&kept));
            best = best.min(*s.last().unwrap());
        }
    }
    best
}

/// `sin θ` between columns `i` and `j` of `D A`, from the reference: for unit `u, v` the
/// singular values of `[u v]` are `√(1 ± cos θ)`, so `sin θ = σ₁σ₂`.
fn reference_sine(a: &DMatrix<f64>, i: usize, j: usize) -> f64 {
    let da = linalg::equilibrate(a);
    let pair = DMatrix::from_columns(&[da.column(i).normalize(), da.column(j).normalize()]);
    let s = linalg::singular_values(&pair);
    s[0] * s[1]
}

#[test]
fn margins_are_accurate_near_a_parallel_pair() {
    for delta in [1e-2f64, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12] {
        let a = hexarotor_with_near_parallel_pair(delta);
        let report = assumptions::check(&allocation(&a)).unwrap();
        let m = &report.margins;
        // Both references are accurate to a few ε/ρ absolute (ρ = the rank margin);
        // the old √(1 − λ_max) formula for eq. (18) was off by up to ~1e-8 absolute.
        let tol = 16.0 * f64::EPSILON / m.rank;
        assert_eq!(m.pairwise_worst, Some([0, 3]), "δ = {delta}");
        let sine = reference_sine(&a, 0, 3);
        assert!((m.pairwise - sine).abs() <= tol, "δ = {delta}: {} vs reference {sine}", m.pairwise);
        assert!(sine > 0.5 * delta && sine < 2.0 * delta, "construction: δ = {delta}, sin θ = {sine}");
        let reference = reference_row_deletion(&a);
        assert!((m.row_deletion - reference).abs() <= tol, "δ = {delta}: {} vs reference {reference}", m.row_deletion);
        assert_eq!(m.row_deletion_worst, Some([0, 3]));
    }
}

#[test]
fn eq_14_and_eq_18_fail_together_at_the_same_tolerance() {
    // Well above the tolerance: both pass (the old √tolerance threshold of eq. 18
    // rejected δ = 1e-7 while eq. 14 accepted it).
    for delta in [1e-5f64, 1e-7, 3e-9] {
        let r = assumptions::check(&allocation(&hexarotor_with_near_parallel_pair(delta))).unwrap();
        assert!(r.pairwise_independent && r.row_deletion_full_rank && r.isolable, "δ = {delta}: {r:?}");
        assert!(r.margins.pairwise > RANK_TOLERANCE && r.margins.row_deletion > RANK_TOLERANCE);
    }
    // Below: both fail, naming the same pair.
    for delta in [3e-10f64, 1e-12, 0.0] {
        let r = assumptions::check(&allocation(&hexarotor_with_near_parallel_pair(delta))).unwrap();
        assert!(!r.pairwise_independent && !r.row_deletion_full_rank && !r.isolable, "δ = {delta}: {r:?}");
        assert_eq!(r.parallel_pairs, vec![[0, 3]]);
        assert_eq!(r.rank_deficient_row_deletions, vec![[0, 3]]);
    }
}

/// Scaling a row of A (N·m to N·mm, or flipping the sign convention of an axis)
/// changes no margin: `proofs/row_equilibration.md`.
#[test]
fn a_change_of_units_changes_no_margin() {
    let a = presets::x8_octorotor().allocation_matrix();
    let base = assumptions::check(&a).unwrap();
    for (row, factor) in [(0usize, 1e3), (1, -1.0), (2, 1e-6), (3, 1e8)] {
        let mut cols: Vec<[f64; 4]> = (0..8).map(|c| a.column(c)).collect();
        for c in &mut cols {
            c[row] *= factor;
        }
        let r = assumptions::check(&AllocationMatrix::from_columns(cols)).unwrap();
        assert_eq!((r.rank, r.isolable, &r.parallel_pairs), (base.rank, base.isolable, &base.parallel_pairs));
        for (x, y) in [
            (r.margins.rank, base.margins.rank),
            (r.margins.pairwise, base.margins.pairwise),
            (r.margins.row_deletion, base.margins.row_deletion),
        ] {
            assert!((x - y).abs() <= 1e-14, "row {row} × {factor}: {x} vs {y}");
        }
    }
}

/// Without equilibration a fixed tolerance on σ(A) would call the yaw row (k_d ≈ 1.7e-6,
/// 20 times smaller than roll) negligible in other units: here the thrust row in
/// micronewtons makes σ₄(A)/σ₁(A) ≈ 1e-8 while the equilibrated margin is unchanged.
#[test]
fn the_raw_matrix_would_make_the_verdict_depend_on_units() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let mut cols: Vec<[f64; 4]> = (0..6).map(|c| a.column(c)).collect();
    for c in &mut cols {
        c[3] *= 1e6; // N → µN
        c[2] *= 1e-3; // N·m → kN·m
    }
    let raw = DMatrix::from_fn(4, 6, |r, c| cols[c][r]);
    let s = linalg::singular_values(&raw);
    let (smax, smin) = (s[0], s[3]);
    assert!(smin / smax < RANK_TOLERANCE, "raw ratio {}", smin / smax);
    let r = assumptions::check(&AllocationMatrix::from_columns(cols)).unwrap();
    assert_eq!(r.rank, 4);
    assert!(r.isolable);
    assert!((r.margins.rank - 1.0).abs() < 1e-12);
}
