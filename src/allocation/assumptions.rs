//! The assumption checker: the conditions of §3.2.1 on an allocation matrix `A`,
//! each with a margin that says how close it is to failing.
//!
//! | condition | paper | here |
//! |---|---|---|
//! | rotor count | Assumption 3 (`n ≥ 6`) | reported; `n ≥ 4` is what the proof needs (`proofs/least_rotor_count.md`) |
//! | surjective | Assumption 4, eq. (13) | `rank(A) = 4` |
//! | pairwise independent | eq. (14) | every two columns span a plane |
//! | row deletion | eq. (18) | every `(n−2)`-row submatrix of `N` has rank `n − 4` |
//!
//! **Isolable** (a fault on any one rotor is uniquely isolable from an exact wrench,
//! Theorem 1) holds exactly when `rank(A) = 4` and no two columns are parallel
//! (`proofs/theorem1_isolability.md`); with `rank(A) = 4`, (14) ⇔ (18)
//! (`proofs/pairwise_rank_iff_row_deletion.md`).
//!
//! All decisions are made on the row-equilibrated `D A` (see [`crate::allocation`]).

use serde::Serialize;

use super::{AllocationError, AllocationMatrix, RANK_TOLERANCE};

/// How close each condition is to failing; each margin is scale-free and is `0`
/// exactly when the condition fails.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margins {
    /// `σ₄(DA)/σ₁(DA)`: distance to rank loss (0 when `n < 4`).
    pub rank: f64,
    /// The smallest `sin θ_ij` over column pairs of `D A`, `θ_ij` the angle between
    /// columns `i` and `j` (1 for `n < 2`). A zero column gives 0.
    pub pairwise: f64,
    /// The 1-based pair `[i, j]` attaining [`Margins::pairwise`].
    pub pairwise_worst: Option<[usize; 2]>,
    /// The smallest singular value over the `(n−2)`-row submatrices of the orthonormal
    /// null-space basis `N` (1 when there is nothing to delete, `n ≤ 4`; 0 when `A` is
    /// not surjective, since then `N` does not have `n − 4` columns).
    pub row_deletion: f64,
    /// The 1-based pair of deleted rows attaining [`Margins::row_deletion`].
    pub row_deletion_worst: Option<[usize; 2]>,
}

/// The checker's verdict on an allocation matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AssumptionReport {
    /// Number of rotors `n`.
    pub rotors: usize,
    /// Numerical rank of `A` (unit-free, see [`RANK_TOLERANCE`]).
    pub rank: usize,
    /// Assumption 4 / eq. (13): `rank(A) = 4`.
    pub surjective: bool,
    /// Eq. (14): every pair of columns has rank 2 (no zero column, no parallel pair).
    pub pairwise_independent: bool,
    /// Eq. (18): every `(n−2)`-row submatrix of `N` has full column rank `n − 4`
    /// (needs `rank(A) = 4`; vacuous for `n ≤ 4`).
    pub row_deletion_full_rank: bool,
    /// `n > 4`: some actuator effect is redundant.
    pub redundant: bool,
    /// Assumption 3 as printed: `n ≥ 6`.
    pub paper_rotor_count: bool,
    /// Theorem 1's conclusion: surjective and pairwise independent.
    pub isolable: bool,
    /// 1-based pairs `[i, j]`, `i < j`, whose columns are parallel (or one is zero).
    pub parallel_pairs: Vec<[usize; 2]>,
    /// 1-based rotors whose column is zero (they produce no wrench at all).
    pub zero_columns: Vec<usize>,
    /// 1-based row pairs whose deletion leaves `N` rank deficient (eq. 18 fails).
    pub rank_deficient_row_deletions: Vec<[usize; 2]>,
    /// How close each condition is to failing.
    pub margins: Margins,
}

/// Check Assumptions 3–5 (eqs. 13, 14, 18) on `A`.
pub fn check(a: &AllocationMatrix) -> Result<AssumptionReport, AllocationError> {
    let n = a.rotor_count();
    let f = a.factorize()?;
    let rank = f.rank();
    let sv = f.equilibrated_singular_values();
    let surjective = rank == 4;
    let rank_margin = if sv.len() == 4 && sv[0] > 0.0 { sv[3] / sv[0] } else { 0.0 };

    // Pairwise: columns of D A, normalised; sin θ = sqrt(1 − cos²θ).
    let da = a.equilibrated();
    let norms: Vec<f64> = (0..n).map(|c| (0..4).map(|r| da[(r, c)].powi(2)).sum::<f64>().sqrt()).collect();
    let largest = norms.iter().cloned().fold(0.0, f64::max);
    let zero_columns: Vec<usize> = (0..n).filter(|&c| norms[c] <= RANK_TOLERANCE * largest).map(|c| c + 1).collect();
    let mut parallel_pairs = Vec::new();
    let (mut pairwise, mut pairwise_worst) = (1.0f64, None);
    for i in 0..n {
        for j in i + 1..n {
            let sin = if norms[i] <= RANK_TOLERANCE * largest || norms[j] <= RANK_TOLERANCE * largest {
                0.0
            } else {
                // For unit u, v: |u − v| = 2 sin(θ/2), |u + v| = 2 cos(θ/2), so
                // sin θ = |u − v| |u + v| / 2, free of the cancellation in 1 − cos²θ.
                let (mut dm, mut dp) = (0.0, 0.0);
                for r in 0..4 {
                    let (u, v) = (da[(r, i)] / norms[i], da[(r, j)] / norms[j]);
                    dm += (u - v).powi(2);
                    dp += (u + v).powi(2);
                }
                0.5 * (dm * dp).sqrt()
            };
            if sin <= RANK_TOLERANCE {
                parallel_pairs.push([i + 1, j + 1]);
            }
            if pairwise_worst.is_none() || sin < pairwise {
                pairwise = sin;
                pairwise_worst = Some([i + 1, j + 1]);
            }
        }
    }
    let pairwise_independent = parallel_pairs.is_empty();

    // Row deletion, eq. (18): N orthonormal, so the squared singular values of N with
    // rows i, j deleted are 1 − λ(N_ijᵀ N_ij) with N_ij the 2 deleted rows: the
    // smallest is 1 − λ_max of the 2×2 Gram matrix N_ij N_ijᵀ.
    let mut rank_deficient_row_deletions = Vec::new();
    let (mut row_deletion, mut row_deletion_worst) = (if n <= 4 { 1.0 } else { 0.0 }, None);
    if surjective && n > 4 {
        row_deletion = f64::INFINITY;
        let nb = f.null_basis();
        let dot = |p: usize, q: usize| (0..nb.ncols()).map(|k| nb[(p, k)] * nb[(q, k)]).sum::<f64>();
        for i in 0..n {
            for j in i + 1..n {
                let (gii, gjj, gij) = (dot(i, i), dot(j, j), dot(i, j));
                let mean = 0.5 * (gii + gjj);
                let lmax = mean + (0.25 * (gii - gjj).powi(2) + gij * gij).sqrt();
                let smin = (1.0 - lmax).max(0.0).sqrt();
                if smin <= RANK_TOLERANCE.sqrt() {
                    rank_deficient_row_deletions.push([i + 1, j + 1]);
                }
                if smin < row_deletion {
                    row_deletion = smin;
                    row_deletion_worst = Some([i + 1, j + 1]);
                }
            }
        }
    }
    let row_deletion_full_rank = surjective && rank_deficient_row_deletions.is_empty();
    Ok(AssumptionReport {
        rotors: n,
        rank,
        surjective,
        pairwise_independent,
        row_deletion_full_rank,
        redundant: n > 4,
        paper_rotor_count: n >= 6,
        isolable: surjective && pairwise_independent,
        parallel_pairs,
        zero_columns,
        rank_deficient_row_deletions,
        margins: Margins { rank: rank_margin, pairwise, pairwise_worst, row_deletion, row_deletion_worst },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    #[test]
    fn presets_verdicts() {
        let hex = check(&presets::paper_hexarotor().allocation_matrix()).unwrap();
        assert!(hex.isolable && hex.row_deletion_full_rank && hex.surjective);
        let x8 = check(&presets::x8_octorotor().allocation_matrix()).unwrap();
        assert!(x8.isolable && x8.row_deletion_full_rank);
        let printed = check(&presets::paper_octorotor_as_printed().allocation_matrix()).unwrap();
        assert!(printed.surjective && !printed.isolable);
        assert_eq!(printed.parallel_pairs, vec![[6, 8]]);
        assert_eq!(printed.rank_deficient_row_deletions, vec![[6, 8]]);
    }
}
