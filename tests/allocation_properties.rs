//! Property tests of the allocation core against a brute-force reference written
//! here, independently of the library: Jacobi SVDs (`allocation_reference.rs`) and a
//! Gaussian elimination with full pivoting on the row-equilibrated matrix, every column pair and every
//! `(n−2)`-row submatrix of the null-space basis enumerated.
//!
//! Matrices: random 4×n, n = 5..12, generic (entries in [−1, 1], rows optionally
//! scaled to multirotor magnitudes 1e-6..1e-4), multirotor-shaped (random positions,
//! axes and spins, `k_t ≈ 6.5e-5`, `k_d ≈ 1.7e-6`), and built to fail (a duplicated,
//! scaled or negated column, a zero column, a coaxial rotor pair, rank 3 as
//! `U diag(s) Vᵀ` with a zero singular value).
//!
//! Checked (`proofs/pairwise_rank_iff_row_deletion.md`, `proofs/row_equilibration.md`):
//! the checker agrees with the reference on rank, eq. (14), eq. (18), the offending
//! pairs and the three margins; (14) ⇔ (18), pair by pair, on every case of rank 4;
//! `A N ≈ 0`, `NᵀN = I`, the four Penrose conditions of `A⁺`; scaling rows of `A`
//! changes no verdict and no margin.

use faer::MatRef;
use nalgebra::{DMatrix, Vector3};
use proptest::prelude::*;
use rotor_ftc::airframe::{Rotor, Spin};
use rotor_ftc::allocation::{assumptions, AllocationMatrix};

#[path = "allocation_reference.rs"]
mod linalg;

/// The checker's tolerance, restated (the reference decides with the same number).
const TOL: f64 = 1e-9;

// ---------------------------------------------------------------------------------
// The reference.
// ---------------------------------------------------------------------------------

use linalg::{equilibrate, singular_values};

/// Gaussian elimination with full pivoting to reduced row echelon form; returns the
/// rank (pivots above `TOL` times the first) and a basis of the null space (not
/// orthonormal), one column per free variable.
fn gauss_null_space(m: &DMatrix<f64>) -> (usize, DMatrix<f64>) {
    let (rows, cols) = m.shape();
    let mut a = m.clone();
    let mut perm: Vec<usize> = (0..cols).collect();
    let mut rank = 0;
    let mut first_pivot = 0.0;
    while rank < rows.min(cols) {
        let (mut pr, mut pc, mut best) = (rank, rank, 0.0);
        for r in rank..rows {
            for c in rank..cols {
                if a[(r, c)].abs() > best {
                    (pr, pc, best) = (r, c, a[(r, c)].abs());
                }
            }
        }
        if rank == 0 {
            first_pivot = best;
        }
        if best <= TOL * first_pivot || best == 0.0 {
            break;
        }
        a.swap_rows(rank, pr);
        a.swap_columns(rank, pc);
        perm.swap(rank, pc);
        let p = a[(rank, rank)];
        for c in 0..cols {
            a[(rank, c)] /= p;
        }
        for r in 0..rows {
            if r != rank {
                let f = a[(r, rank)];
                for c in 0..cols {
                    a[(r, c)] -= f * a[(rank, c)];
                }
            }
        }
        rank += 1;
    }
    // a = [I F; 0 0] in permuted columns: x_free = e_f, x_pivot = −F e_f.
    let mut basis = DMatrix::zeros(cols, cols - rank);
    for f in 0..cols - rank {
        basis[(perm[rank + f], f)] = 1.0;
        for p in 0..rank {
            basis[(perm[p], f)] = -a[(p, rank + f)];
        }
    }
    (rank, basis)
}

#[derive(Debug)]
struct Reference {
    rank: usize,
    rank_margin: f64,
    parallel_pairs: Vec<[usize; 2]>,
    pairwise_margin: f64,
    deficient_deletions: Vec<[usize; 2]>,
    row_deletion_margin: f64,
}

fn reference(a: &DMatrix<f64>) -> Reference {
    let n = a.ncols();
    let da = equilibrate(a);
    let s = singular_values(&da);
    let rank = s.iter().filter(|&&x| x > TOL * s[0]).count();
    let (gauss_rank, null) = gauss_null_space(&da);
    assert_eq!(gauss_rank, rank, "reference: elimination and SVD disagree on the rank");

    // Eq. (14): for unit u, v the singular values of [u v] are √(1 ± cos θ), so
    // σ₁σ₂ = sin θ.
    let mut parallel_pairs = Vec::new();
    let mut pairwise_margin = 1.0f64;
    for i in 0..n {
        for j in i + 1..n {
            let (ci, cj) = (da.column(i), da.column(j));
            let sin = if ci.norm() <= TOL * s[0] || cj.norm() <= TOL * s[0] {
                0.0
            } else {
                let pair = DMatrix::from_columns(&[ci.normalize(), cj.normalize()]);
                let ps = singular_values(&pair);
                ps[0] * ps[1]
            };
            if sin <= TOL {
                parallel_pairs.push([i, j]);
            }
            pairwise_margin = pairwise_margin.min(sin);
        }
    }

    // Eq. (18): orthonormalise the elimination basis, delete every pair of rows.
    let mut deficient_deletions = Vec::new();
    let mut row_deletion_margin = 0.0;
    if rank == 4 && n > 4 {
        let q = null.qr().q();
        assert_eq!(q.ncols(), n - 4);
        row_deletion_margin = f64::INFINITY;
        for i in 0..n {
            for j in i + 1..n {
                let kept: Vec<usize> = (0..n).filter(|&r| r != i && r != j).collect();
                let sub = q.select_rows(&kept);
                let smin = *singular_values(&sub).last().unwrap();
                if smin <= TOL {
                    deficient_deletions.push([i, j]);
                }
                row_deletion_margin = f64::min(row_deletion_margin, smin);
            }
        }
    }
    Reference {
        rank,
        rank_margin: if s.len() >= 4 { s[3] / s[0] } else { 0.0 },
        parallel_pairs,
        pairwise_margin,
        deficient_deletions,
        row_deletion_margin,
    }
}

// ---------------------------------------------------------------------------------
// Helpers and generators.
// ---------------------------------------------------------------------------------

fn allocation(a: &DMatrix<f64>) -> AllocationMatrix {
    AllocationMatrix::from_faer(MatRef::from_column_major_slice(a.as_slice(), a.nrows(), a.ncols())).unwrap()
}

fn to_na(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Random entries in [−1, 1]; with `magnitudes`, row `k` is scaled by `10^e_k`,
/// `e_k ∈ [−6, −4]` (the spread of a multirotor's N·m and N rows).
fn generic() -> impl Strategy<Value = DMatrix<f64>> {
    (5usize..=12).prop_flat_map(|n| {
        (prop::collection::vec(-1.0f64..1.0, 4 * n), prop::collection::vec(-6.0f64..-4.0, 4), any::<bool>()).prop_map(
            move |(v, e, magnitudes)| {
                let mut a = DMatrix::from_vec(4, n, v);
                if magnitudes {
                    for (r, ek) in e.iter().enumerate() {
                        a.row_mut(r).scale_mut(10f64.powf(*ek));
                    }
                }
                a
            },
        )
    })
}

/// One rotor: radius, angle, height, tilt (0 = vertical), tilt direction, spin, and
/// the two coefficient factors.
type RotorDraw = (f64, f64, f64, f64, f64, bool, f64, f64, bool);

fn rotor_from(d: &RotorDraw) -> Rotor {
    let &(radius, angle, z, tilt, tilt_dir, ccw, kt_f, kd_f, vertical) = d;
    let tilt = if vertical { 0.0 } else { tilt };
    Rotor::builder()
        .position(Vector3::new(radius * angle.cos(), radius * angle.sin(), z))
        .axis(Vector3::new(tilt.sin() * tilt_dir.cos(), tilt.sin() * tilt_dir.sin(), -tilt.cos()))
        .spin(if ccw { Spin::Ccw } else { Spin::Cw })
        .thrust_coefficient(6.5e-5 * kt_f)
        .torque_coefficient(1.7e-6 * kd_f)
        .max_speed(625.0)
        .build()
        .expect("the draws are valid rotors")
}

fn rotor_draw() -> impl Strategy<Value = RotorDraw> {
    (
        0.2f64..1.0,
        0.0f64..std::f64::consts::TAU,
        -0.1f64..0.1,
        0.0f64..0.5,
        0.0f64..std::f64::consts::TAU,
        any::<bool>(),
        0.8f64..1.2,
        0.8f64..1.2,
        any::<bool>(),
    )
}

fn columns_matrix(rotors: &[Rotor]) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(4, rotors.len());
    for (c, r) in rotors.iter().enumerate() {
        let col = r.allocation_column();
        for k in 0..4 {
            a[(k, c)] = col[k];
        }
    }
    a
}

fn multirotor() -> impl Strategy<Value = DMatrix<f64>> {
    prop::collection::vec(rotor_draw(), 5..=12).prop_map(|draws| {
        let rotors: Vec<Rotor> = draws.iter().map(rotor_from).collect();
        columns_matrix(&rotors)
    })
}

/// How a generic or multirotor matrix is made to fail.
#[derive(Debug, Clone)]
enum Breakage {
    /// Column `j` := column `i`.
    Duplicate,
    /// Column `j` := `c` · column `i`, `c` of either sign.
    Scaled(f64),
    /// Column `j` := 0.
    Zero,
}

/// A matrix with a known failure: the pair `[i, j]` (1-based, `i < j`) that must be
/// flagged, or `None` for a rank-3 matrix.
fn built_to_fail() -> impl Strategy<Value = (DMatrix<f64>, Option<[usize; 2]>)> {
    let breakage = prop_oneof![
        Just(Breakage::Duplicate),
        (0.1f64..10.0, any::<bool>()).prop_map(|(c, neg)| Breakage::Scaled(if neg { -c } else { c })),
        Just(Breakage::Zero),
    ];
    let broken_generic = (generic(), any::<prop::sample::Index>(), any::<prop::sample::Index>(), breakage).prop_map(
        |(mut a, ii, jj, b)| {
            let n = a.ncols();
            let i = ii.index(n);
            let j = (i + 1 + jj.index(n - 1)) % n;
            let col_i = a.column(i).clone_owned();
            match b {
                Breakage::Duplicate => a.set_column(j, &col_i),
                Breakage::Scaled(c) => a.set_column(j, &(col_i * c)),
                Breakage::Zero => a.set_column(j, &nalgebra::Vector4::zeros()),
            }
            (a, Some([i.min(j), i.max(j)]))
        },
    );
    // A coaxial pair: rotor j vertical under rotor i, same spin and coefficients.
    let coaxial = (prop::collection::vec(rotor_draw(), 5..=12), any::<prop::sample::Index>(), 0.02f64..0.3).prop_map(
        |(mut draws, ii, dz)| {
            let n = draws.len();
            let i = ii.index(n - 1);
            let j = n - 1;
            draws[i].8 = true; // vertical
            draws[j] = draws[i];
            draws[j].2 += dz;
            let rotors: Vec<Rotor> = draws.iter().map(rotor_from).collect();
            (columns_matrix(&rotors), Some([i, j]))
        },
    );
    // Rank 3: U diag(s₁, s₂, s₃, 0) Vᵀ with U (4×4) and V (n×4) orthonormal, rows
    // then scaled to multirotor magnitudes.
    let rank3 = (5usize..=12).prop_flat_map(|n| {
        (
            prop::collection::vec(-1.0f64..1.0, 16),
            prop::collection::vec(-1.0f64..1.0, 4 * n),
            prop::collection::vec(0.5f64..2.0, 3),
            prop::collection::vec(-6.0f64..-4.0, 4),
        )
            .prop_map(move |(u, v, s, e)| {
                let u = DMatrix::from_vec(4, 4, u).qr().q();
                let v = DMatrix::from_vec(n, 4, v).qr().q();
                let sigma = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![s[0], s[1], s[2], 0.0]));
                let mut a = u * sigma * v.transpose();
                for (r, ek) in e.iter().enumerate() {
                    a.row_mut(r).scale_mut(10f64.powf(*ek));
                }
                (a, None)
            })
    });
    prop_oneof![broken_generic, coaxial, rank3]
}

/// The checker against the reference, on one matrix; returns the checker's report.
fn agrees_with_reference(a: &DMatrix<f64>) -> Result<assumptions::AssumptionReport, TestCaseError> {
    let report = assumptions::check(&allocation(a)).unwrap();
    let r = reference(a);
    let n = a.ncols();
    prop_assert_eq!(report.rotors, n);
    prop_assert_eq!(report.rank, r.rank);
    prop_assert_eq!(report.surjective, r.rank == 4);
    prop_assert!((report.margins.rank - r.rank_margin).abs() <= 64.0 * f64::EPSILON, "{:?} {:?}", report.margins, r);
    prop_assert_eq!(&report.parallel_pairs, &r.parallel_pairs);
    prop_assert_eq!(report.pairwise_independent, r.parallel_pairs.is_empty());
    prop_assert!(
        (report.margins.pairwise - r.pairwise_margin).abs() <= 64.0 * f64::EPSILON,
        "{:?} {:?}",
        report.margins,
        r
    );
    if r.rank == 4 {
        prop_assert_eq!(&report.rank_deficient_row_deletions, &r.deficient_deletions);
        prop_assert_eq!(report.row_deletion_full_rank, r.deficient_deletions.is_empty());
        // σ_min of a null basis is determined to ~ε/ρ (Wedin), ρ the rank margin.
        let tol = 64.0 * n as f64 * f64::EPSILON / r.rank_margin;
        prop_assert!(
            (report.margins.row_deletion - r.row_deletion_margin).abs() <= tol,
            "row deletion {} vs reference {} (tol {tol})",
            report.margins.row_deletion,
            r.row_deletion_margin
        );
        // (14) ⇔ (18), pair by pair: deleting rows i, j of N loses rank exactly when
        // columns i, j of A are dependent.
        prop_assert_eq!(&r.deficient_deletions, &r.parallel_pairs);
        prop_assert_eq!(report.pairwise_independent, report.row_deletion_full_rank);
        prop_assert_eq!(report.isolable, report.pairwise_independent);
    } else {
        prop_assert!(!report.row_deletion_full_rank && !report.isolable);
    }
    Ok(report)
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |x, v| x.max(v.abs()))
}

/// `A N ≈ 0` row by row relative to the row's size, `NᵀN = I`, and the four Penrose
/// conditions of `A⁺` with a tolerance `64 n ε κ`, `κ = σ₁(A)/σ_r(A)`.
fn factorization_invariants(a: &DMatrix<f64>) -> Result<(), TestCaseError> {
    let n = a.ncols();
    let f = allocation(a).factorize().unwrap();
    let r = f.rank();
    let nb = to_na(f.null_basis());
    prop_assert_eq!(nb.shape(), (n, n - r));
    let eps = 64.0 * n as f64 * f64::EPSILON;
    let an = a * &nb;
    for k in 0..4 {
        let scale = a.row(k).norm();
        prop_assert!(an.row(k).norm() <= eps * scale, "row {k} of A N: {} vs {scale}", an.row(k).norm());
    }
    prop_assert!(max_abs(&(nb.transpose() * &nb - DMatrix::identity(n - r, n - r))) <= eps);
    let q = to_na(f.row_space_basis());
    prop_assert!(max_abs(&(q.transpose() * &q - DMatrix::identity(r, r))) <= eps);
    prop_assert!(max_abs(&(q.transpose() * &nb)) <= eps);

    let p = to_na(f.pseudo_inverse());
    prop_assert_eq!(p.shape(), (n, 4));
    let s = singular_values(a);
    let kappa = s[0] / s[r - 1];
    let tol = eps * kappa;
    let (ap, pa) = (a * &p, &p * a);
    prop_assert!(max_abs(&(&ap * a - a)) <= tol * max_abs(a), "A A⁺ A = A");
    prop_assert!(max_abs(&(&pa * &p - &p)) <= tol * max_abs(&p), "A⁺ A A⁺ = A⁺");
    prop_assert!(max_abs(&(ap.transpose() - &ap)) <= tol, "(A A⁺)ᵀ = A A⁺");
    prop_assert!(max_abs(&(pa.transpose() - &pa)) <= tol, "(A⁺ A)ᵀ = A⁺ A");
    Ok(())
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(64))]

    #[test]
    fn generic_matrices_agree_with_the_reference(a in generic()) {
        agrees_with_reference(&a)?;
    }

    #[test]
    fn multirotor_matrices_agree_with_the_reference(a in multirotor()) {
        agrees_with_reference(&a)?;
    }

    #[test]
    fn broken_matrices_are_flagged_like_the_reference((a, pair) in built_to_fail()) {
        let report = agrees_with_reference(&a)?;
        prop_assert!(!report.isolable);
        match pair {
            Some(p) => {
                prop_assert!(report.parallel_pairs.contains(&p), "{:?} not in {:?}", p, report.parallel_pairs);
                prop_assert!(report.margins.pairwise <= TOL);
                if report.surjective {
                    prop_assert!(report.rank_deficient_row_deletions.contains(&p));
                    prop_assert!(report.margins.row_deletion <= TOL);
                }
            }
            None => {
                prop_assert_eq!(report.rank, 3);
                prop_assert!(report.margins.rank <= TOL);
            }
        }
    }

    #[test]
    fn null_basis_and_pseudo_inverse_invariants(
        a in prop_oneof![generic(), multirotor(), built_to_fail().prop_map(|(a, _)| a)]
    ) {
        factorization_invariants(&a)?;
    }

    /// `proofs/row_equilibration.md`: scaling row k of A by any c ≠ 0 (a change of
    /// units or of sign convention) changes no verdict and no margin.
    #[test]
    fn row_scaling_changes_no_verdict(
        a in prop_oneof![generic(), multirotor(), built_to_fail().prop_map(|(a, _)| a)],
        exps in prop::collection::vec(-6.0f64..6.0, 4),
        signs in prop::collection::vec(any::<bool>(), 4),
    ) {
        let mut b = a.clone();
        for k in 0..4 {
            let c = 10f64.powf(exps[k]) * if signs[k] { -1.0 } else { 1.0 };
            b.row_mut(k).scale_mut(c);
        }
        let (ra, rb) = (assumptions::check(&allocation(&a)).unwrap(), assumptions::check(&allocation(&b)).unwrap());
        prop_assert_eq!(ra.rank, rb.rank);
        prop_assert_eq!(ra.isolable, rb.isolable);
        prop_assert_eq!(ra.pairwise_independent, rb.pairwise_independent);
        prop_assert_eq!(ra.row_deletion_full_rank, rb.row_deletion_full_rank);
        prop_assert_eq!(&ra.parallel_pairs, &rb.parallel_pairs);
        prop_assert_eq!(&ra.rank_deficient_row_deletions, &rb.rank_deficient_row_deletions);
        let (ma, mb) = (&ra.margins, &rb.margins);
        prop_assert!((ma.rank - mb.rank).abs() <= 64.0 * f64::EPSILON);
        prop_assert!((ma.pairwise - mb.pairwise).abs() <= 64.0 * f64::EPSILON);
        let tol = 64.0 * a.ncols() as f64 * f64::EPSILON / ma.rank.max(f64::MIN_POSITIVE);
        prop_assert!((ma.row_deletion - mb.row_deletion).abs() <= tol, "{:?} {:?}", ma, mb);
    }
}

// ---------------------------------------------------------------------------------
// The same properties on the crate's public strategies (feature `proptest`): flat,
// tilted and coaxial airframes, near-parallel pairs, unit-scaled rows.
// ---------------------------------------------------------------------------------

fn dense(a: &AllocationMatrix) -> DMatrix<f64> {
    let m = a.to_nalgebra();
    DMatrix::from_fn(4, a.rotor_count(), |r, c| m[(r, c)])
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(48))]

    /// n ≥ 5: the reference above leaves eq. (18)'s margin at 0 for n = 4 (nothing to
    /// delete), where the checker reports the vacuous 1.
    #[test]
    fn public_strategy_airframes_agree_with_the_reference(a in rotor_ftc::proptest::allocation_matrix(5..=12)) {
        agrees_with_reference(&dense(&a))?;
    }

    /// A near-parallel pair `(0, n − 1)`: the checker's pairwise margin is at most the
    /// sine between the pair's equilibrated columns, and it agrees with the reference.
    #[test]
    fn near_parallel_pairs_bound_the_pairwise_margin(
        (airframe, [i, j]) in rotor_ftc::proptest::near_parallel_airframe(5..=10, 1e-5..1e-2)
    ) {
        let a = airframe.allocation_matrix();
        let report = agrees_with_reference(&dense(&a))?;
        let d = a.row_scales();
        let (ci, cj) = (a.column(i), a.column(j));
        let sine = assumptions::sine_between(&[0, 1, 2, 3].map(|k| d[k] * ci[k]), &[0, 1, 2, 3].map(|k| d[k] * cj[k]));
        // The two are the same sine computed two ways; for a small angle the rounding of
        // either is absolute, a few ε (not relative: 5e-17 apart at a sine of 2e-5 was seen,
        // 2.5e-12 relative), so the bound allows 4ε beside the relative 1e-12.
        let bound = sine * (1.0 + 1e-12) + 4.0 * f64::EPSILON;
        prop_assert!(report.margins.pairwise <= bound, "margin {} > sine {}", report.margins.pairwise, sine);
    }

    #[test]
    fn public_row_scaled_matrices_change_no_verdict((a, b, _s) in rotor_ftc::proptest::row_scaled(4..=12)) {
        let (ra, rb) = (assumptions::check(&a).unwrap(), assumptions::check(&b).unwrap());
        prop_assert_eq!(ra.rank, rb.rank);
        prop_assert_eq!(ra.isolable, rb.isolable);
        prop_assert_eq!(&ra.parallel_pairs, &rb.parallel_pairs);
        prop_assert!((ra.margins.rank - rb.margins.rank).abs() <= 64.0 * f64::EPSILON);
        prop_assert!((ra.margins.pairwise - rb.margins.pairwise).abs() <= 64.0 * f64::EPSILON);
    }
}
