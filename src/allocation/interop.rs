//! Conversions between [`AllocationMatrix`] and the matrices of nalgebra and faer.
//!
//! Into nalgebra or faer always works (an allocation matrix is 4×n with finite entries);
//! from them is fallible: the shape must be 4×n with `n ≥ 1` (eq. 3 has the rows τx, τy,
//! τz, T) and every entry finite, else [`AllocationError::Shape`] or
//! [`AllocationError::NotFinite`].

use faer::{Mat, MatRef};
use nalgebra::{DMatrix, Dim, Matrix, Matrix4xX, MatrixXx4, RawStorage};

use super::{AllocationError, AllocationMatrix, Factorization};

impl AllocationMatrix {
    /// `A` (eq. 3) as a nalgebra `4×n` matrix (rows τx, τy, τz, T; column `i` for the
    /// 0-based rotor `i`).
    pub fn to_nalgebra(&self) -> Matrix4xX<f64> {
        let a = self.as_faer();
        Matrix4xX::from_fn(a.ncols(), |r, c| a[(r, c)])
    }

    /// `A` (eq. 3) as an owned faer matrix (a copy of [`AllocationMatrix::as_faer`]).
    pub fn to_faer(&self) -> Mat<f64> {
        self.as_faer().to_owned()
    }

    /// Build from any nalgebra matrix (static or dynamic shape, any storage), checking
    /// that it is 4×n, `n ≥ 1`, with finite entries.
    pub fn try_from_nalgebra<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        m: &Matrix<f64, R, C, S>,
    ) -> Result<Self, AllocationError> {
        let (rows, cols) = m.shape();
        let copy = Mat::from_fn(rows, cols, |r, c| m[(r, c)]);
        AllocationMatrix::from_faer(copy.as_ref())
    }
}

fn to_dmatrix(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)])
}

impl Factorization {
    /// The null-space basis `N ∈ R^{n×(n−rank)}` (eq. 17) as a nalgebra matrix (a copy
    /// of [`Factorization::null_basis`]).
    pub fn null_basis_nalgebra(&self) -> DMatrix<f64> {
        to_dmatrix(self.null_basis())
    }

    /// The row-space basis `Q ∈ R^{n×rank}` as a nalgebra matrix (a copy of
    /// [`Factorization::row_space_basis`]).
    pub fn row_space_basis_nalgebra(&self) -> DMatrix<f64> {
        to_dmatrix(self.row_space_basis())
    }

    /// The pseudo-inverse `A⁺ ∈ R^{n×4}` (eq. 16) as a nalgebra matrix (a copy of
    /// [`Factorization::pseudo_inverse`]).
    pub fn pseudo_inverse_nalgebra(&self) -> MatrixXx4<f64> {
        let p = self.pseudo_inverse();
        MatrixXx4::from_fn(p.nrows(), |r, c| p[(r, c)])
    }
}

impl From<&AllocationMatrix> for Matrix4xX<f64> {
    fn from(a: &AllocationMatrix) -> Self {
        a.to_nalgebra()
    }
}

impl From<&AllocationMatrix> for Mat<f64> {
    fn from(a: &AllocationMatrix) -> Self {
        a.to_faer()
    }
}

impl<R: Dim, C: Dim, S: RawStorage<f64, R, C>> TryFrom<&Matrix<f64, R, C, S>> for AllocationMatrix {
    type Error = AllocationError;

    fn try_from(m: &Matrix<f64, R, C, S>) -> Result<Self, AllocationError> {
        AllocationMatrix::try_from_nalgebra(m)
    }
}

impl TryFrom<MatRef<'_, f64>> for AllocationMatrix {
    type Error = AllocationError;

    fn try_from(m: MatRef<'_, f64>) -> Result<Self, AllocationError> {
        AllocationMatrix::from_faer(m)
    }
}

impl TryFrom<&Mat<f64>> for AllocationMatrix {
    type Error = AllocationError;

    fn try_from(m: &Mat<f64>) -> Result<Self, AllocationError> {
        AllocationMatrix::from_faer(m.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, Matrix3x4, Matrix4x6};

    use super::*;
    use crate::airframe::presets;

    #[test]
    fn the_factorisation_in_nalgebra_equals_faer_and_keeps_its_identities() {
        for a in
            [presets::paper_hexarotor().allocation_matrix(), presets::paper_octorotor_as_printed().allocation_matrix()]
        {
            let f = a.factorize().unwrap();
            let (n, q, p) = (f.null_basis_nalgebra(), f.row_space_basis_nalgebra(), f.pseudo_inverse_nalgebra());
            let (nf, qf, pf) = (f.null_basis(), f.row_space_basis(), f.pseudo_inverse());
            assert_eq!(
                (n.shape(), q.shape(), p.shape()),
                ((nf.nrows(), nf.ncols()), (qf.nrows(), qf.ncols()), (pf.nrows(), 4))
            );
            for (x, y) in [(&n, nf), (&q, qf)] {
                for r in 0..x.nrows() {
                    for c in 0..x.ncols() {
                        assert_eq!(x[(r, c)], y[(r, c)]);
                    }
                }
            }
            for r in 0..p.nrows() {
                for c in 0..4 {
                    assert_eq!(p[(r, c)], pf[(r, c)]);
                }
            }
            let an = a.to_nalgebra() * &n;
            let scale = a.to_nalgebra().amax();
            assert!(an.amax() < 1e-12 * scale, "A N = {an}");
            // A A⁺ A = A.
            let aa = a.to_nalgebra() * &p * a.to_nalgebra();
            assert!((aa - a.to_nalgebra()).amax() < 1e-12 * scale);
        }
    }

    #[test]
    fn round_trips_are_exact_and_entries_stay_in_place() {
        let a = presets::paper_hexarotor().allocation_matrix();
        let na = a.to_nalgebra();
        assert_eq!(na.shape(), (4, 6));
        for c in 0..6 {
            for r in 0..4 {
                assert_eq!(na[(r, c)], a.as_faer()[(r, c)], "entry ({r}, {c})");
            }
        }
        assert_eq!(AllocationMatrix::try_from(&na).unwrap(), a);
        let fa: Mat<f64> = (&a).into();
        assert_eq!(AllocationMatrix::try_from(&fa).unwrap(), a);
        assert_eq!(AllocationMatrix::try_from(fa.as_ref()).unwrap(), a);
        // A static shape and a dynamic one give the same matrix.
        let fixed = Matrix4x6::from_fn(|r, c| na[(r, c)]);
        assert_eq!(AllocationMatrix::try_from(&fixed).unwrap(), a);
    }

    #[test]
    fn wrong_shapes_and_non_finite_entries_are_refused() {
        let three = Matrix3x4::<f64>::zeros();
        assert_eq!(AllocationMatrix::try_from(&three), Err(AllocationError::Shape { rows: 3, cols: 4 }));
        let empty = DMatrix::<f64>::zeros(4, 0);
        assert_eq!(AllocationMatrix::try_from(&empty), Err(AllocationError::Shape { rows: 4, cols: 0 }));
        let mut nan = DMatrix::<f64>::zeros(4, 6);
        nan[(1, 3)] = f64::INFINITY;
        assert!(matches!(AllocationMatrix::try_from(&nan), Err(AllocationError::NotFinite { row: 1, col: 3, .. })));
    }
}
