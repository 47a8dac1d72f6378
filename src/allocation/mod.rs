//! The allocation matrix `A ∈ R^{4×n}` of eq. (3), `[τ; T] = A W`, and what the
//! method needs of it: numerical rank, an orthonormal null-space basis `N` (eq. 17)
//! and the Moore–Penrose pseudo-inverse `A⁺` (eq. 16, Remark 1), all from faer's SVD.
//!
//! ## Unit-free rank decisions
//! The rows of `A` carry different units (N·m and N) and very different sizes: the
//! yaw row is `k_d ≈ 1.7e-6` against `k_t d_r / 2 ≈ 3e-5` for roll. A fixed tolerance
//! on the singular values of `A` would then depend on the units chosen. Every rank
//! decision here is made on the **row-equilibrated** matrix `D A` with
//! `D = diag(1/‖A_{k,:}‖)`: the rows of `D A` have unit norm whatever the units, and
//! since `D` is invertible, `D A` has the same rank, the same null space and the same
//! parallel column pairs as `A` (proof: `proofs/row_equilibration.md`). A singular
//! value `σ_k(DA)` counts as zero when `σ_k(DA) ≤ RANK_TOLERANCE · σ_1(DA)`.
//!
//! Scaling row `k` of `A` by any `c ≠ 0` (a change of units, or of the sign
//! convention of that axis) changes `D A` at most by the sign of row `k`, an
//! orthogonal transformation from the left: singular values, angles between columns
//! and the row space are unchanged, so no verdict and no margin of the checker
//! ([`assumptions`]) changes.

pub mod acai;
pub mod assumptions;
pub mod double_fault;
mod interop;
pub mod reduced;
pub mod yaw_last;

use faer::{Mat, MatRef};
use thiserror::Error;

/// The one tolerance of every rank decision, a pure number: `σ_k(DA)` counts as zero
/// when `σ_k(DA) ≤ RANK_TOLERANCE · σ_1(DA)`, and the checker ([`assumptions`]) declares
/// a condition failed when its (dimensionless, `[0, 1]`-valued) margin is at most
/// `RANK_TOLERANCE`.
///
/// `1e-9 ≈ 4.5e6 · ε_machine`: far above the rounding error of the computed margins
/// (a few `ε` for a well-conditioned `D A`), so an exactly degenerate design (a
/// duplicated column, a misprinted sign) is always caught; and far below any margin
/// that matters physically (geometry known to 4 digits moves margins by ~1e-4), so
/// no real design is declared degenerate by rounding. The margins themselves are
/// reported, so a user may apply a stricter engineering threshold.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Why an allocation matrix could not be built or factorised.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum AllocationError {
    /// The matrix does not have the 4 rows (τx, τy, τz, T) of eq. (3), or no columns.
    #[error("allocation matrix: expected 4 rows and at least 1 column, got {rows}x{cols}")]
    Shape {
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
    },
    /// An entry is NaN or infinite (0-based in the library, 1-based in the message).
    #[error("allocation matrix: entry (row {}, rotor {}) is {value}, expected a finite number", row + 1, col + 1)]
    NotFinite {
        /// 0-based row.
        row: usize,
        /// 0-based column (rotor).
        col: usize,
        /// The value found.
        value: f64,
    },
    /// faer's SVD did not converge.
    #[error("allocation matrix: the singular value decomposition did not converge")]
    SvdFailed,
    /// A fault factor is NaN or infinite.
    #[error("allocation matrix: the fault factor of rotor {} is {value}, expected a finite number", rotor + 1)]
    NotFiniteFactor {
        /// 0-based rotor.
        rotor: usize,
        /// The value found.
        value: f64,
    },
    /// An index beyond the matrix (0-based in the library, 1-based in the message).
    #[error("allocation matrix: {what} {} does not exist (the matrix has {limit})", index + 1)]
    OutOfRange {
        /// `"row"` or `"rotor"`.
        what: &'static str,
        /// The 0-based index given.
        index: usize,
        /// How many there are.
        limit: usize,
    },
    /// An input vector has the wrong length.
    #[error("allocation matrix: {what} has {got} entries, expected {expected} (one per rotor)")]
    Length {
        /// Which input.
        what: &'static str,
        /// Rotor count.
        expected: usize,
        /// Entries given.
        got: usize,
    },
}

/// The allocation matrix `A` (rows τx, τy, τz, T; column `i` for rotor `i`, input
/// `W_i` = squared rotor speed). Always 4×n with finite entries.
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationMatrix {
    a: Mat<f64>,
}

/// The panic of an index accessor given an index beyond its bound: the crate's own
/// message, naming the method, the 0-based index and the count (the `try_` variants
/// return the error instead).
#[track_caller]
#[cold]
pub(crate) fn index_out_of_range(method: &str, what: &str, index: usize, count: usize, unit: &str) -> ! {
    match count {
        0 => panic!("{method}: {what} {index} is out of range: there are no {unit}"),
        _ => panic!("{method}: {what} {index} is out of range for {count} {unit} (0-based, 0 to {})", count - 1),
    }
}

impl AllocationMatrix {
    /// Build from columns `[τx, τy, τz, T]`, one per rotor, checked as
    /// [`AllocationMatrix::try_from_columns`] checks them.
    ///
    /// # Panics
    /// If there is no column or an entry is not finite (for airframes, whose columns
    /// are finite by validation); [`AllocationMatrix::try_from_columns`] returns an
    /// error instead.
    pub fn from_columns(columns: impl IntoIterator<Item = [f64; 4]>) -> Self {
        match Self::try_from_columns(columns) {
            Ok(a) => a,
            Err(e) => panic!("AllocationMatrix::from_columns: {e}"),
        }
    }

    /// Build from columns `[τx, τy, τz, T]`, one per rotor: [`AllocationError::Shape`]
    /// without a column, [`AllocationError::NotFinite`] for a NaN or infinite entry (the
    /// same checks as [`AllocationMatrix::from_faer`]).
    pub fn try_from_columns(columns: impl IntoIterator<Item = [f64; 4]>) -> Result<Self, AllocationError> {
        let cols: Vec<[f64; 4]> = columns.into_iter().collect();
        Self::from_faer(Mat::from_fn(4, cols.len(), |r, c| cols[c][r]).as_ref())
    }

    /// Build from any 4×n faer matrix, checking shape and finiteness.
    pub fn from_faer(a: MatRef<'_, f64>) -> Result<Self, AllocationError> {
        if a.nrows() != 4 || a.ncols() == 0 {
            return Err(AllocationError::Shape { rows: a.nrows(), cols: a.ncols() });
        }
        for c in 0..a.ncols() {
            for r in 0..4 {
                let v = a[(r, c)];
                if !v.is_finite() {
                    return Err(AllocationError::NotFinite { row: r, col: c, value: v });
                }
            }
        }
        Ok(AllocationMatrix { a: a.to_owned() })
    }

    /// Number of actuators `n`.
    pub fn rotor_count(&self) -> usize {
        self.a.ncols()
    }

    /// Entry `(row, col)`, 0-based.
    ///
    /// # Panics
    /// If `row ≥ 4` or `col ≥ n`, with a message naming the index and the bound
    /// (`AllocationMatrix::get: rotor index 6 is out of range for 6 rotors (0-based, 0 to 5)`);
    /// [`AllocationMatrix::try_get`] returns an error instead.
    #[track_caller]
    pub fn get(&self, row: usize, col: usize) -> f64 {
        if row >= 4 {
            index_out_of_range("AllocationMatrix::get", "row index", row, 4, "rows");
        }
        if col >= self.rotor_count() {
            index_out_of_range("AllocationMatrix::get", "rotor index", col, self.rotor_count(), "rotors");
        }
        self.a[(row, col)]
    }

    /// Entry `(row, col)`, 0-based, or [`AllocationError::OutOfRange`].
    pub fn try_get(&self, row: usize, col: usize) -> Result<f64, AllocationError> {
        if row >= 4 {
            return Err(AllocationError::OutOfRange { what: "row", index: row, limit: 4 });
        }
        self.check_rotor(col)?;
        Ok(self.a[(row, col)])
    }

    /// Column `i` (0-based): the wrench `[τx, τy, τz, T]` of a unit effect `W_i = 1`.
    ///
    /// # Panics
    /// If `i ≥ n`, with a message naming the index and the rotor count
    /// (`AllocationMatrix::column: rotor index 6 is out of range for 6 rotors (0-based, 0 to 5)`);
    /// [`AllocationMatrix::try_column`] returns an error instead.
    #[track_caller]
    pub fn column(&self, i: usize) -> [f64; 4] {
        if i >= self.rotor_count() {
            index_out_of_range("AllocationMatrix::column", "rotor index", i, self.rotor_count(), "rotors");
        }
        [self.a[(0, i)], self.a[(1, i)], self.a[(2, i)], self.a[(3, i)]]
    }

    /// Column `i` (0-based), or [`AllocationError::OutOfRange`].
    pub fn try_column(&self, i: usize) -> Result<[f64; 4], AllocationError> {
        self.check_rotor(i)?;
        Ok(self.column(i))
    }

    fn check_rotor(&self, i: usize) -> Result<(), AllocationError> {
        if i >= self.rotor_count() {
            return Err(AllocationError::OutOfRange { what: "rotor", index: i, limit: self.rotor_count() });
        }
        Ok(())
    }

    fn check_length(&self, what: &'static str, got: usize) -> Result<(), AllocationError> {
        if got != self.rotor_count() {
            return Err(AllocationError::Length { what, expected: self.rotor_count(), got });
        }
        Ok(())
    }

    /// The matrix as a faer view.
    pub fn as_faer(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// `A W`, the wrench `[τx, τy, τz, T]` of the actuator effect `W` (eq. 3).
    ///
    /// # Panics
    /// If `w.len()` is not [`rotor_count`](Self::rotor_count) (a wrong length is a bug in
    /// the caller, not a wrench); [`AllocationMatrix::try_wrench`] returns an error instead.
    pub fn wrench(&self, w: &[f64]) -> [f64; 4] {
        assert_eq!(w.len(), self.rotor_count(), "AllocationMatrix::wrench: one effect per rotor");
        let mut out = [0.0; 4];
        for (c, wc) in w.iter().enumerate() {
            for (r, o) in out.iter_mut().enumerate() {
                *o += self.a[(r, c)] * wc;
            }
        }
        out
    }

    /// `A W` (eq. 3), or [`AllocationError::Length`] when `w` does not have one entry per rotor.
    pub fn try_wrench(&self, w: &[f64]) -> Result<[f64; 4], AllocationError> {
        self.check_length("effect W", w.len())?;
        Ok(self.wrench(w))
    }

    /// `A Λ` with `Λ = diag(factors)`: the reconstructed allocation of eq. (34).
    ///
    /// # Panics
    /// If `factors.len()` is not the rotor count, a factor is not finite or a product
    /// overflows; [`AllocationMatrix::try_with_fault_factors`] returns an error instead.
    pub fn with_fault_factors(&self, factors: &[f64]) -> AllocationMatrix {
        match self.try_with_fault_factors(factors) {
            Ok(a) => a,
            Err(e) => panic!("AllocationMatrix::with_fault_factors: {e}"),
        }
    }

    /// `A Λ` (eq. 34), or an error when the length is wrong, a factor is not finite, or
    /// an entry of the product is not (an overflow): the result is always finite.
    pub fn try_with_fault_factors(&self, factors: &[f64]) -> Result<AllocationMatrix, AllocationError> {
        self.check_length("fault factors", factors.len())?;
        if let Some(c) = factors.iter().position(|f| !f.is_finite()) {
            return Err(AllocationError::NotFiniteFactor { rotor: c, value: factors[c] });
        }
        let product = Mat::from_fn(4, self.rotor_count(), |r, c| self.a[(r, c)] * factors[c]);
        Self::from_faer(product.as_ref())
    }

    /// A copy scaled by the power of two `2^e` that brings the largest entry into
    /// `[0.5, 1)` (exact: only the exponents change, unless an entry is subnormal). Rank
    /// decisions are scale-free, so the checker works on this copy: entries of any size,
    /// from subnormal to 1e300, then neither underflow nor overflow in the SVD.
    pub fn power_of_two_normalised(&self) -> AllocationMatrix {
        let m = (0..self.rotor_count())
            .flat_map(|c| (0..4).map(move |r| (r, c)))
            .fold(0.0f64, |m, (r, c)| m.max(self.a[(r, c)].abs()));
        if m == 0.0 || !m.is_finite() {
            return self.clone();
        }
        // frexp: m = f · 2^e with f in [0.5, 1); scale by 2^-e in two exact steps (2^-e
        // may itself be out of range for e near ±1074).
        let e = m.log2().floor() as i32 + 1;
        let (h1, h2) = (-e / 2, -e - (-e / 2));
        let (s1, s2) = (2f64.powi(h1), 2f64.powi(h2));
        AllocationMatrix { a: Mat::from_fn(4, self.rotor_count(), |r, c| self.a[(r, c)] * s1 * s2) }
    }

    /// `d_k = 1/‖A_{k,:}‖` for each row (1 for a zero row): the equilibration `D`.
    ///
    /// The norm is taken as `m ‖A_{k,:}/m‖` with `m = max_c |A_{k,c}|`, so that rows
    /// of any finite magnitude (1e-300 or 1e300) neither underflow nor overflow.
    pub fn row_scales(&self) -> [f64; 4] {
        let mut d = [1.0; 4];
        for (r, dr) in d.iter_mut().enumerate() {
            let (norm, _) = self.row_norm(r);
            if norm > 0.0 {
                *dr = 1.0 / norm;
            }
        }
        d
    }

    /// `(‖A_{k,:}‖, max_c |A_{k,c}|)` computed without overflow or underflow.
    fn row_norm(&self, r: usize) -> (f64, f64) {
        let m = (0..self.rotor_count()).map(|c| self.a[(r, c)].abs()).fold(0.0, f64::max);
        if m == 0.0 {
            return (0.0, 0.0);
        }
        let s = (0..self.rotor_count()).map(|c| (self.a[(r, c)] / m).powi(2)).sum::<f64>().sqrt();
        (m * s, m)
    }

    /// The row-equilibrated matrix `D A` (see the module docs): every non-zero row has
    /// unit Euclidean norm.
    pub fn equilibrated(&self) -> Mat<f64> {
        let mut out = Mat::zeros(4, self.rotor_count());
        for r in 0..4 {
            let (norm, m) = self.row_norm(r);
            if norm == 0.0 {
                continue;
            }
            // Divide by the max first, then by the norm of the scaled row: no overflow.
            let scaled_norm = norm / m;
            for c in 0..self.rotor_count() {
                out[(r, c)] = (self.a[(r, c)] / m) / scaled_norm;
            }
        }
        out
    }

    /// Factorise: numerical rank, orthonormal null-space basis and pseudo-inverse.
    pub fn factorize(&self) -> Result<Factorization, AllocationError> {
        Factorization::new(self)
    }
}

/// The exact ratio `s` with `scaled = s · a` (a power of two), from the largest entries.
fn power_ratio(scaled: &AllocationMatrix, a: &AllocationMatrix) -> f64 {
    let max = |m: &AllocationMatrix| {
        (0..m.rotor_count())
            .flat_map(|c| (0..4).map(move |r| (r, c)))
            .fold(0.0f64, |x, (r, c)| x.max(m.a[(r, c)].abs()))
    };
    let (ms, ma) = (max(scaled), max(a));
    if ma > 0.0 {
        ms / ma
    } else {
        1.0
    }
}

/// What the SVD tells about `A`: rank, null space `N` (eq. 17) and `A⁺` (eq. 16).
#[derive(Debug, Clone)]
pub struct Factorization {
    rank: usize,
    equilibrated_singular_values: Vec<f64>,
    row_basis: Mat<f64>,
    null_basis: Mat<f64>,
    pseudo_inverse: Mat<f64>,
}

impl Factorization {
    fn new(a: &AllocationMatrix) -> Result<Self, AllocationError> {
        let n = a.rotor_count();
        let da = a.equilibrated();
        // Full SVD of D A: its last n − r right singular vectors span Null(DA) = Null(A).
        let svd = da.svd().map_err(|_| AllocationError::SvdFailed)?;
        let s = svd.S().column_vector();
        let sv: Vec<f64> = (0..4.min(n)).map(|k| s[k]).collect();
        let rank = sv.iter().filter(|&&x| x > RANK_TOLERANCE * sv[0]).count();
        let row_basis = svd.V().get(.., ..rank).to_owned();
        let null_basis = svd.V().get(.., rank..).to_owned();

        // Moore–Penrose inverse of A itself from A's own SVD, keeping the `rank`
        // largest singular values (rank is the unit-free decision made above).
        // On the power-of-two rescaled copy s A (exact), so that no entry size makes the
        // SVD overflow; (s A)⁺ = A⁺ / s.
        let scaled = a.power_of_two_normalised();
        let scale = power_ratio(&scaled, a);
        let own = scaled.as_faer().thin_svd().map_err(|_| AllocationError::SvdFailed)?;
        let (u, v, so) = (own.U(), own.V(), own.S().column_vector());
        let pseudo_inverse =
            Mat::from_fn(n, 4, |i, j| (0..rank).map(|k| v[(i, k)] * u[(j, k)] / so[k]).sum::<f64>() * scale);
        Ok(Factorization { rank, equilibrated_singular_values: sv, row_basis, null_basis, pseudo_inverse })
    }

    /// Numerical rank of `A` (of `D A`, which is the same).
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Singular values of the row-equilibrated `D A`, largest first (`min(4, n)` of them).
    pub fn equilibrated_singular_values(&self) -> &[f64] {
        &self.equilibrated_singular_values
    }

    /// Orthonormal basis `Q ∈ R^{n×rank}` of the row space `Row(A) = Null(A)^⊥` (the
    /// leading right singular vectors of `D A`): `[Q N]` is an orthogonal `n×n` matrix.
    pub fn row_space_basis(&self) -> MatRef<'_, f64> {
        self.row_basis.as_ref()
    }

    /// Orthonormal basis `N ∈ R^{n×(n−rank)}` of `Null(A)` (eq. 17): `A N = 0`, `NᵀN = I`.
    pub fn null_basis(&self) -> MatRef<'_, f64> {
        self.null_basis.as_ref()
    }

    /// Moore–Penrose pseudo-inverse `A⁺ ∈ R^{n×4}` (eq. 16).
    pub fn pseudo_inverse(&self) -> MatRef<'_, f64> {
        self.pseudo_inverse.as_ref()
    }

    /// `A⁺` as `n` rows of 4, for allocation in a fixed-rate loop without faer.
    pub fn pseudo_inverse_rows(&self) -> Vec<[f64; 4]> {
        let p = &self.pseudo_inverse;
        (0..p.nrows()).map(|i| [p[(i, 0)], p[(i, 1)], p[(i, 2)], p[(i, 3)]]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    fn max_abs(m: MatRef<'_, f64>) -> f64 {
        let mut x = 0.0f64;
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                x = x.max(m[(i, j)].abs());
            }
        }
        x
    }

    #[test]
    fn hexarotor_null_space_and_pseudo_inverse() {
        let a = presets::paper_hexarotor().allocation_matrix();
        let f = a.factorize().unwrap();
        assert_eq!(f.rank(), 4);
        let n = f.null_basis();
        assert_eq!((n.nrows(), n.ncols()), (6, 2));
        // A N = 0 relative to the size of A, NᵀN = I.
        let an = a.as_faer() * n;
        assert!(max_abs(an.as_ref()) < 1e-12 * max_abs(a.as_faer()));
        let ntn = n.transpose() * n;
        let eye = Mat::<f64>::identity(2, 2);
        assert!(max_abs((ntn - eye).as_ref()) < 1e-12);
        // Penrose: A A⁺ = I₄ for a surjective A.
        let aap = a.as_faer() * f.pseudo_inverse();
        assert!(max_abs((aap - Mat::<f64>::identity(4, 4)).as_ref()) < 1e-9);
    }

    /// The `try_` variants return errors where the plain ones would panic or truncate.
    #[test]
    fn try_variants_refuse_bad_indices_and_lengths() {
        let a = AllocationMatrix::from_columns([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]]);
        assert_eq!(a.try_get(3, 1), Ok(8.0));
        assert_eq!(
            a.try_get(4, 0).unwrap_err().to_string(),
            "allocation matrix: row 5 does not exist (the matrix has 4)"
        );
        assert_eq!(a.try_column(1), Ok([5.0, 6.0, 7.0, 8.0]));
        assert_eq!(
            a.try_column(2).unwrap_err().to_string(),
            "allocation matrix: rotor 3 does not exist (the matrix has 2)"
        );
        assert_eq!(a.try_wrench(&[1.0, 1.0]), Ok([6.0, 8.0, 10.0, 12.0]));
        assert_eq!(
            a.try_wrench(&[1.0, 1.0, 1.0]).unwrap_err().to_string(),
            "allocation matrix: effect W has 3 entries, expected 2 (one per rotor)"
        );
        assert_eq!(a.try_with_fault_factors(&[0.5, 1.0]).unwrap().column(0), [0.5, 1.0, 1.5, 2.0]);
        assert!(matches!(a.try_with_fault_factors(&[0.5]), Err(AllocationError::Length { got: 1, .. })));
        assert!(matches!(
            a.try_with_fault_factors(&[0.5, f64::NAN]),
            Err(AllocationError::NotFiniteFactor { rotor: 1, .. })
        ));
        let r = std::panic::catch_unwind(|| a.wrench(&[1.0]));
        assert!(r.is_err(), "a wrong length is not silently truncated");
    }

    /// Power-of-two normalisation is exact and brings the largest entry into [0.5, 1).
    #[test]
    fn power_of_two_normalisation_is_exact() {
        for s in [f64::MIN_POSITIVE, 1e-300, 3.0, 1e300] {
            let a = AllocationMatrix::from_columns([[s, -0.3 * s, 0.0, 0.7 * s]]);
            let b = a.power_of_two_normalised();
            let m = (0..4).map(|r| b.get(r, 0).abs()).fold(0.0, f64::max);
            assert!((0.5..1.0).contains(&m), "{s}: {m}");
            let ratio = b.get(0, 0) / a.get(0, 0);
            assert_eq!(ratio.log2().fract(), 0.0, "{s}: a power of two");
            for r in 0..4 {
                assert_eq!(b.get(r, 0), a.get(r, 0) * ratio);
            }
        }
    }

    #[test]
    fn shape_and_finiteness_are_checked() {
        let bad = Mat::<f64>::zeros(3, 6);
        assert_eq!(AllocationMatrix::from_faer(bad.as_ref()), Err(AllocationError::Shape { rows: 3, cols: 6 }));
        let mut nan = Mat::<f64>::zeros(4, 6);
        nan[(2, 4)] = f64::NAN;
        assert!(matches!(
            AllocationMatrix::from_faer(nan.as_ref()),
            Err(AllocationError::NotFinite { row: 2, col: 4, .. })
        ));
    }
}
