//! The reference linear algebra shared by the allocation tests (included with
//! `#[path = "allocation_reference.rs"] mod reference;`), written independently of the
//! library (which uses faer) and checked here on matrices with known singular values.
//!
//! Singular values come from a one-sided Jacobi SVD written out here, not from
//! nalgebra's SVD: nalgebra 0.34's bidiagonal SVD returned a singular value of
//! 1.0038 for a 9×9 orthogonal projector (exact values 1 and 0) in this project's
//! tests; compare dimforge/nalgebra issues #983, #1072, #1368. Jacobi is slow and
//! accurate (each small singular value to a few ε of the matrix norm), which is what a
//! reference needs. Orthonormal bases come from nalgebra's Householder QR.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};

/// Singular values, largest first, by one-sided Jacobi (Hestenes) on the columns of
/// `M` or of `Mᵀ`, whichever has fewer columns: rotate pairs of columns until every pair
/// is orthogonal to `ε`; the singular values are then the column norms.
pub fn singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    let mut a = if m.nrows() >= m.ncols() { m.clone() } else { m.transpose() };
    let k = a.ncols();
    for _sweep in 0..100 {
        let mut rotated = false;
        for p in 0..k {
            for q in p + 1..k {
                let alpha = a.column(p).norm_squared();
                let beta = a.column(q).norm_squared();
                let gamma = a.column(p).dot(&a.column(q));
                if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for r in 0..a.nrows() {
                    let (x, y) = (a[(r, p)], a[(r, q)]);
                    a[(r, p)] = c * x - s * y;
                    a[(r, q)] = s * x + c * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut s: Vec<f64> = (0..k).map(|c| a.column(c).norm()).collect();
    s.sort_by(|x, y| y.partial_cmp(x).expect("finite"));
    s
}

/// `D A`: each non-zero row divided by its Euclidean norm.
pub fn equilibrate(a: &DMatrix<f64>) -> DMatrix<f64> {
    let mut da = a.clone();
    for r in 0..a.nrows() {
        let norm = a.row(r).norm();
        if norm > 0.0 {
            da.row_mut(r).scale_mut(1.0 / norm);
        }
    }
    da
}

/// For `A` (4×n) of rank 4: `Aᵀ = Q R` (thin Householder QR). Returns `Q` (an
/// orthonormal basis of the row space) and `R`.
fn row_space_qr(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let qr = a.transpose().qr();
    (qr.q(), qr.r())
}

/// An orthonormal basis of `Null(A)` for `A` of full row rank: complete the thin `Q` of
/// `Aᵀ` to an orthogonal matrix by the QR of `[Q | I]` and keep the last `n − 4` columns.
pub fn null_basis(a: &DMatrix<f64>) -> DMatrix<f64> {
    let (rows, n) = a.shape();
    let (q, _) = row_space_qr(a);
    let mut m = DMatrix::zeros(n, rows + n);
    m.view_mut((0, 0), (n, rows)).copy_from(&q);
    m.view_mut((0, rows), (n, n)).copy_from(&DMatrix::identity(n, n));
    m.qr().q().columns(rows, n - rows).clone_owned()
}

/// The minimum-norm solution `A⁺ b` for `A` of full row rank: with `Aᵀ = QR`,
/// `A = RᵀQᵀ` and `A⁺ b = Q R⁻ᵀ b` (a triangular solve; backward stable).
pub fn min_norm_solution(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let (q, r) = row_space_qr(a);
    let y = r.transpose().solve_lower_triangular(b).expect("A has full row rank");
    q * y
}

#[test]
fn jacobi_singular_values_of_known_matrices() {
    // diag(3, 2, 1) padded with a zero row.
    let d = DMatrix::from_row_slice(4, 3, &[3.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    assert_eq!(singular_values(&d), vec![3.0, 2.0, 1.0]);
    // [[1, 1], [0, 1]]: (√5 ± 1)/2.
    let s = singular_values(&DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]));
    assert!((s[0] - (5f64.sqrt() + 1.0) / 2.0).abs() < 1e-15 && (s[1] - (5f64.sqrt() - 1.0) / 2.0).abs() < 1e-15);
    // A wide rank-1 matrix: one non-zero value ‖u‖‖v‖.
    let u = DVector::from_vec(vec![1.0, 2.0, 2.0, 0.0]);
    let v = DVector::from_vec(vec![3.0, 0.0, 4.0, 0.0, 0.0, 0.0]);
    let s = singular_values(&(&u * v.transpose()));
    assert!((s[0] - 15.0).abs() < 1e-13 && s[1..].iter().all(|x| *x < 1e-14), "{s:?}");
}

/// The matrix on which nalgebra's SVD gave 1.0038: the projector `I − A⁺A` onto the
/// null space of this 4×9 A (a case proptest generated) has singular values exactly
/// five 1s and four 0s.
#[test]
fn jacobi_singular_values_of_a_projector() {
    #[rustfmt::skip]
    let data = [
        -0.7582478541781174, 0.0, 0.7092149932820581, -0.6655413345319438,
        0.6462297021918901, 0.16154171060965145, 0.9230662048663917, 0.2781141256662036,
        -0.7001545833222915, 0.6928284360862184, 0.0, 0.30558945635045925,
        0.685418988883079, -0.901912315008996, 0.22624052591951088, 0.5796761899368719,
        -0.4134414394002077, -0.17848455659012458, 0.0, 0.6704717092684098,
        0.9608427502063868, 0.0, -0.10559135439971075, -0.9625099778315185,
        -0.2589186103323155, -0.556482020773186, 0.0, 0.39377385577453083,
        -0.6215558638503398, 0.3999192039606027, -0.20291979354217646, 0.1960925020158755,
        0.9442478908262851, 0.7117758651054016, 0.0, 0.30893001507901624,
    ];
    let a = DMatrix::from_column_slice(4, 9, &data);
    let nb = null_basis(&a);
    assert!((&a * &nb).abs().max() < 1e-14 * a.abs().max());
    assert!((nb.transpose() * &nb - DMatrix::identity(5, 5)).abs().max() < 1e-14);
    let p = &nb * nb.transpose();
    let s = singular_values(&p);
    for (k, x) in s.iter().enumerate() {
        let exact = if k < 5 { 1.0 } else { 0.0 };
        assert!((x - exact).abs() < 1e-14, "σ_{k} = {x}");
    }
    let b = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0]);
    let x = min_norm_solution(&a, &b);
    assert!((&a * &x - &b).norm() < 1e-13);
    assert!((nb.transpose() * &x).norm() < 1e-13, "minimum norm: no null-space component");
}
