//! The assumption checker: the conditions of §3.2.1 on an allocation matrix `A`,
//! each with a margin that says how close it is to failing.
//!
//! | condition | paper | here | margin |
//! |---|---|---|---|
//! | rotor count | Assumption 3 (`n ≥ 6`) | reported; `n ≥ 4` is what the proof needs (`proofs/least_rotor_count.md`) | — |
//! | surjective | Assumption 4, eq. (13) | `rank(A) = 4` | `σ₄(DA)/σ₁(DA)` |
//! | pairwise independent | eq. (14) | every two columns span a plane | `min sin θ_ij` |
//! | row deletion | eq. (18) | every `(n−2)`-row submatrix of `N` has rank `n − 4` | `min σ_min(N_sub)` |
//!
//! **Isolable** (a fault on any one rotor is uniquely isolable from an exact wrench,
//! Theorem 1) holds exactly when `rank(A) = 4` and every two columns are linearly
//! independent, eq. (14) (`proofs/theorem1_isolability.md`); with `rank(A) = 4`,
//! (14) ⇔ (18) (`proofs/pairwise_rank_iff_row_deletion.md`).
//!
//! ## Numerics: one tolerance, three scale-free margins
//! All three margins are pure numbers in `[0, 1]`, computed on the row-equilibrated
//! `D A` (see [`crate::allocation`]), invariant under scaling any row of `A` by a
//! non-zero factor (`proofs/row_equilibration.md`), and a condition fails exactly when
//! its margin is `≤` [`RANK_TOLERANCE`]:
//!
//! * **rank**: `σ₄(DA)/σ₁(DA)`, the relative 2-norm distance of `D A` to the matrices
//!   of rank ≤ 3.
//! * **pairwise**: for unit columns `u, v` of `D A`, `sin θ = ½‖u − v‖‖u + v‖` (exact
//!   identity: `‖u ∓ v‖ = 2 sin(θ/2), 2 cos(θ/2)`), accurate to a few `ε` absolute with
//!   no cancellation; `sin θ` is the relative distance of one column to the line of the
//!   other. A column of `D A` of norm `≤ RANK_TOLERANCE · σ₁(DA)` is a zero column
//!   (sin θ = 0 with every other column).
//! * **row deletion**: with `N` an orthonormal null basis and `Q` an orthonormal basis
//!   of the row space (`[Q N]` orthogonal), deleting rows `i, j` of `N` leaves
//!   `σ_min(N_sub)² = 1 − σ_max(N_{ij})² = σ_min(Q_{ij})²`, `Q_{ij}` the two rows
//!   `i, j` of `Q` (a 2×4 matrix). So the margin is the smallest singular value of a
//!   4×2 matrix, computed by Gram–Schmidt with reorthogonalisation and the
//!   cancellation-free 2×2 formula: accurate to a few `ε/ρ` absolute (`ρ` the rank
//!   margin, which bounds how well the row space itself is determined), instead of
//!   `√ε` for `√(1 − λ_max)` of a Gram matrix. Since `Q_{ij}ᵀ = S⁻¹Uᵀ [da_i da_j]`,
//!   this margin vanishes exactly when columns `i, j` are dependent, and it is the same
//!   for every invertible change of wrench coordinates, not only row scalings.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// Rotor indices serialised 1-based, as people read them (the crate's numbering rule:
/// JSON is for people); the fields themselves stay 0-based.
#[cfg(feature = "serde")]
pub(crate) mod one_based {
    use serde::{Deserialize, Deserializer, Serializer};

    /// An optional list of rotors (`DesignReview`'s `nearest_rotor`), each 1-based.
    pub fn opt_list<S: Serializer>(p: &Option<Vec<usize>>, s: S) -> Result<S::Ok, S::Error> {
        match p {
            Some(v) => s.collect_seq(v.iter().map(|i| i + 1)),
            None => s.serialize_none(),
        }
    }

    pub fn pairs<S: Serializer>(p: &[[usize; 2]], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(p.iter().map(|[i, j]| [i + 1, j + 1]))
    }

    pub fn list<S: Serializer>(p: &[usize], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(p.iter().map(|i| i + 1))
    }

    pub fn pair<S: Serializer>(p: &Option<[usize; 2]>, s: S) -> Result<S::Ok, S::Error> {
        match p {
            Some([i, j]) => s.serialize_some(&[i + 1, j + 1]),
            None => s.serialize_none(),
        }
    }

    /// A 1-based rotor number read back 0-based; rotor 0 does not exist.
    fn zero_based<E: serde::de::Error>(k: usize) -> Result<usize, E> {
        k.checked_sub(1).ok_or_else(|| E::custom("rotor numbers are 1-based: rotor 0 does not exist"))
    }

    pub fn pairs_back<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[usize; 2]>, D::Error> {
        Vec::<[usize; 2]>::deserialize(d)?.into_iter().map(|[i, j]| Ok([zero_based(i)?, zero_based(j)?])).collect()
    }

    pub fn list_back<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<usize>, D::Error> {
        Vec::<usize>::deserialize(d)?.into_iter().map(zero_based).collect()
    }

    pub fn pair_back<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[usize; 2]>, D::Error> {
        Option::<[usize; 2]>::deserialize(d)?.map(|[i, j]| Ok([zero_based(i)?, zero_based(j)?])).transpose()
    }
}

use super::{AllocationError, AllocationMatrix, RANK_TOLERANCE};

/// How close each condition is to failing; each margin is a pure number in `[0, 1]`,
/// invariant under row scaling of `A`, and the condition fails when it is `≤`
/// [`RANK_TOLERANCE`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[non_exhaustive]
pub struct Margins {
    /// `σ₄(DA)/σ₁(DA)`: distance to rank loss (0 when `n < 4`).
    pub rank: f64,
    /// The smallest `sin θ_ij` over column pairs of `D A`, `θ_ij` the angle between
    /// columns `i` and `j` (1 for `n < 2`). A zero column gives 0.
    pub pairwise: f64,
    /// The 0-based pair `[i, j]` attaining [`Margins::pairwise`] (serialised 1-based).
    #[cfg_attr(
        feature = "serde",
        serde(serialize_with = "one_based::pair", deserialize_with = "one_based::pair_back")
    )]
    pub pairwise_worst: Option<[usize; 2]>,
    /// The smallest singular value over the `(n−2)`-row submatrices of the orthonormal
    /// null-space basis `N` (1 when there is nothing to delete, `n = 4`; 0 when `A` is
    /// not surjective, since then `N` does not have `n − 4` columns).
    pub row_deletion: f64,
    /// The 0-based pair of deleted rows attaining [`Margins::row_deletion`] (serialised
    /// 1-based).
    #[cfg_attr(
        feature = "serde",
        serde(serialize_with = "one_based::pair", deserialize_with = "one_based::pair_back")
    )]
    pub row_deletion_worst: Option<[usize; 2]>,
}

/// The checker's verdict on an allocation matrix.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[non_exhaustive]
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
    /// (needs `rank(A) = 4`; vacuous for `n = 4`).
    pub row_deletion_full_rank: bool,
    /// `n > 4`: some actuator effect is redundant.
    pub redundant: bool,
    /// Assumption 3 as printed: `n ≥ 6`.
    pub paper_rotor_count: bool,
    /// What the proof of Theorem 1 needs: `n ≥ 4` (`proofs/least_rotor_count.md`).
    pub proof_rotor_count: bool,
    /// Theorem 1's conclusion: surjective and pairwise independent.
    pub isolable: bool,
    /// 0-based pairs `[i, j]`, `i < j` (1-based only in output), whose columns are parallel (or one is zero): the
    /// pairs where the sine margin of eq. (14) or, with `rank A = 4`, the row-deletion
    /// margin of eq. (18) is at most the tolerance (one decision per pair, so the two
    /// verdicts agree). Serialised 1-based.
    #[cfg_attr(
        feature = "serde",
        serde(serialize_with = "one_based::pairs", deserialize_with = "one_based::pairs_back")
    )]
    pub parallel_pairs: Vec<[usize; 2]>,
    /// 0-based rotors whose column is zero (they produce no wrench at all); serialised
    /// 1-based.
    #[cfg_attr(
        feature = "serde",
        serde(serialize_with = "one_based::list", deserialize_with = "one_based::list_back")
    )]
    pub zero_columns: Vec<usize>,
    /// 0-based row pairs whose deletion leaves `N` rank deficient (eq. 18 fails): with
    /// `rank A = 4`, the same list as [`AssumptionReport::parallel_pairs`]; empty otherwise.
    /// Serialised 1-based.
    #[cfg_attr(
        feature = "serde",
        serde(serialize_with = "one_based::pairs", deserialize_with = "one_based::pairs_back")
    )]
    pub rank_deficient_row_deletions: Vec<[usize; 2]>,
    /// The tolerance every decision used ([`RANK_TOLERANCE`]).
    pub tolerance: f64,
    /// How close each condition is to failing.
    pub margins: Margins,
}

/// `sin θ` between two non-zero vectors, without cancellation: with `u, v`
/// normalised, `‖u − v‖ = 2 sin(θ/2)` and `‖u + v‖ = 2 cos(θ/2)`, so
/// `sin θ = ½ ‖u − v‖ ‖u + v‖`. Returns 0 if either vector is zero.
pub fn sine_between(u: &[f64; 4], v: &[f64; 4]) -> f64 {
    let (nu, nv) = (norm4(u), norm4(v));
    if nu == 0.0 || nv == 0.0 {
        return 0.0;
    }
    let (mut dm, mut dp) = (0.0, 0.0);
    for r in 0..4 {
        let (x, y) = (u[r] / nu, v[r] / nv);
        dm += (x - y).powi(2);
        dp += (x + y).powi(2);
    }
    (0.5 * (dm * dp).sqrt()).min(1.0)
}

/// The smallest singular value of the 4×2 matrix `[u v]`, accurate to a few `ε·‖[u v]‖`
/// absolute: QR by Gram–Schmidt with one reorthogonalisation (larger column first),
/// then `σ_min = r₁₁ r₂₂ / σ_max` of the triangular factor, with `σ_max` from the
/// cancellation-free formula `½(‖(r₁₁+r₂₂, r₁₂)‖ + ‖(r₁₁−r₂₂, r₁₂)‖)`.
pub fn smallest_singular_value_of_pair(u: &[f64; 4], v: &[f64; 4]) -> f64 {
    let (u, v) = if norm4(u) >= norm4(v) { (u, v) } else { (v, u) };
    let r11 = norm4(u);
    if r11 == 0.0 {
        return 0.0;
    }
    let q = u.map(|x| x / r11);
    let mut w = *v;
    let mut r12 = 0.0;
    for _ in 0..2 {
        let c = dot4(&q, &w);
        r12 += c;
        for k in 0..4 {
            w[k] -= c * q[k];
        }
    }
    let r22 = norm4(&w);
    let smax = 0.5 * ((r11 + r22).hypot(r12) + (r11 - r22).hypot(r12));
    if smax == 0.0 {
        return 0.0;
    }
    r11 * r22 / smax
}

fn dot4(u: &[f64; 4], v: &[f64; 4]) -> f64 {
    u.iter().zip(v).map(|(x, y)| x * y).sum()
}

fn norm4(u: &[f64; 4]) -> f64 {
    let m = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        return 0.0;
    }
    m * u.iter().map(|x| (x / m).powi(2)).sum::<f64>().sqrt()
}

/// Check Assumptions 3–5 (eqs. 13, 14, 18) on `A`; see the module docs for the margins.
///
/// ```
/// use rotor_ftc::airframe::presets;
/// use rotor_ftc::allocation::assumptions;
///
/// // Eq. (36) as printed: columns 6 and 8 are equal.
/// let report = assumptions::check(&presets::paper_octorotor_as_printed().allocation_matrix())?;
/// assert!(report.surjective && !report.isolable);
/// // 0-based rotor indices in the library: rotors 6 and 8 are [5, 7].
/// assert_eq!(report.parallel_pairs, vec![[5, 7]]);
/// assert_eq!(report.rank_deficient_row_deletions, vec![[5, 7]]); // (14) ⇔ (18), pair by pair
/// # Ok::<(), rotor_ftc::allocation::AllocationError>(())
/// ```
pub fn check(a: &AllocationMatrix) -> Result<AssumptionReport, AllocationError> {
    // Scale-free: work on the power-of-two rescaled copy (exact), so that no entry size
    // over- or underflows on the way.
    let a = &a.power_of_two_normalised();
    let n = a.rotor_count();
    let f = a.factorize()?;
    let rank = f.rank();
    let sv = f.equilibrated_singular_values();
    let surjective = rank == 4;
    let sigma1 = sv.first().copied().unwrap_or(0.0);
    let rank_margin = if sv.len() == 4 && sigma1 > 0.0 { sv[3] / sigma1 } else { 0.0 };

    // Eq. (14) on the columns of D A, and eq. (18) by σ_min(rows i, j of Q) (module
    // docs), pair by pair in one loop. With rank A = 4 the two are equivalent pair by
    // pair (proofs/pairwise_rank_iff_row_deletion.md), but near the tolerance their
    // computed margins can straddle it; one decision per pair — degenerate when either
    // margin is at most the tolerance — keeps the (14) and (18) verdicts from ever
    // contradicting each other.
    let da = a.equilibrated();
    let col = |c: usize| [da[(0, c)], da[(1, c)], da[(2, c)], da[(3, c)]];
    let is_zero: Vec<bool> = (0..n).map(|c| norm4(&col(c)) <= RANK_TOLERANCE * sigma1).collect();
    let zero_columns: Vec<usize> = (0..n).filter(|&c| is_zero[c]).collect();
    let q = f.row_space_basis();
    let qrow = |p: usize| [q[(p, 0)], q[(p, 1)], q[(p, 2)], q[(p, 3)]];
    let deletes = surjective && n > 4;
    let mut degenerate = Vec::new();
    let (mut pairwise, mut pairwise_worst) = (1.0f64, None);
    let (mut row_deletion, mut row_deletion_worst) = (if surjective { 1.0 } else { 0.0 }, None);
    for i in 0..n {
        for j in i + 1..n {
            let sin = if is_zero[i] || is_zero[j] { 0.0 } else { sine_between(&col(i), &col(j)) };
            let smin = if deletes { smallest_singular_value_of_pair(&qrow(i), &qrow(j)).min(1.0) } else { 1.0 };
            if sin <= RANK_TOLERANCE || (deletes && smin <= RANK_TOLERANCE) {
                degenerate.push([i, j]);
            }
            if pairwise_worst.is_none() || sin < pairwise {
                pairwise = sin;
                pairwise_worst = Some([i, j]);
            }
            if deletes && (row_deletion_worst.is_none() || smin < row_deletion) {
                row_deletion = smin;
                row_deletion_worst = Some([i, j]);
            }
        }
    }
    let pairwise_independent = degenerate.is_empty();
    let rank_deficient_row_deletions = if surjective { degenerate.clone() } else { Vec::new() };
    let row_deletion_full_rank = surjective && pairwise_independent;
    Ok(AssumptionReport {
        rotors: n,
        rank,
        surjective,
        pairwise_independent,
        row_deletion_full_rank,
        redundant: n > 4,
        paper_rotor_count: n >= 6,
        proof_rotor_count: n >= 4,
        isolable: surjective && pairwise_independent,
        parallel_pairs: degenerate,
        zero_columns,
        rank_deficient_row_deletions,
        tolerance: RANK_TOLERANCE,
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
        assert_eq!(printed.parallel_pairs, vec![[5, 7]]);
        assert_eq!(printed.rank_deficient_row_deletions, vec![[5, 7]]);
    }

    /// Degenerate matrices give verdicts, not panics: all-zero, one column, n < 4.
    #[test]
    fn degenerate_matrices() {
        let zero = check(&AllocationMatrix::from_columns([[0.0; 4]; 3])).unwrap();
        assert_eq!((zero.rank, zero.isolable, zero.surjective), (0, false, false));
        assert_eq!(zero.zero_columns, vec![0, 1, 2]);
        assert_eq!(zero.parallel_pairs, vec![[0, 1], [0, 2], [1, 2]]);
        assert_eq!((zero.margins.rank, zero.margins.row_deletion), (0.0, 0.0));
        let one = check(&AllocationMatrix::from_columns([[1.0, 0.0, 0.0, 1.0]])).unwrap();
        assert_eq!((one.rank, one.isolable, one.margins.pairwise, one.margins.pairwise_worst), (1, false, 1.0, None));
        let three =
            check(&AllocationMatrix::from_columns([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]))
                .unwrap();
        assert_eq!((three.rank, three.pairwise_independent, three.isolable), (3, true, false));
        assert!(!three.row_deletion_full_rank && !three.proof_rotor_count);
    }

    /// Known values: orthogonal unit vectors (sin 1, σ_min 1), a 45° pair, parallel
    /// and antiparallel pairs, a zero vector.
    #[test]
    fn pair_measures_on_known_cases() {
        let e1 = [1.0, 0.0, 0.0, 0.0];
        let e2 = [0.0, 1.0, 0.0, 0.0];
        let d = [1.0, 1.0, 0.0, 0.0];
        assert!((sine_between(&e1, &e2) - 1.0).abs() < 1e-15);
        assert!((sine_between(&e1, &d) - 0.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(sine_between(&e1, &[-3.0, 0.0, 0.0, 0.0]), 0.0);
        assert_eq!(sine_between(&e1, &[0.0; 4]), 0.0);
        assert!((smallest_singular_value_of_pair(&e1, &e2) - 1.0).abs() < 1e-15);
        // [e1, e1 + e2] = [[1, 1], [0, 1]]: σ_min = (√5 − 1)/2.
        let s = smallest_singular_value_of_pair(&e1, &d);
        assert!((s - (5f64.sqrt() - 1.0) / 2.0).abs() < 1e-15, "{s}");
        assert_eq!(smallest_singular_value_of_pair(&e1, &[2.0, 0.0, 0.0, 0.0]), 0.0);
        assert_eq!(smallest_singular_value_of_pair(&[0.0; 4], &e2), 0.0);
    }

    /// Nearly parallel at angle δ: sin δ to full relative precision where 1 − cos²
    /// would return 0 (δ² < ε).
    #[test]
    fn pair_measures_are_accurate_near_parallel() {
        for delta in [1e-6f64, 1e-9, 1e-12, 1e-14] {
            let u = [1.0, 0.0, 0.0, 0.0];
            let v = [delta.cos(), delta.sin(), 0.0, 0.0];
            let s = sine_between(&u, &v);
            assert!((s - delta.sin()).abs() <= 1e-15 * delta + 4.0 * f64::EPSILON, "{delta}: {s}");
            // The Gram matrix of [u v] has eigenvalues 1 ± cos δ, so σ_min = √2 sin(δ/2).
            let exact = (2.0f64).sqrt() * (delta / 2.0).sin();
            let sm = smallest_singular_value_of_pair(&u, &v);
            assert!((sm - exact).abs() <= 1e-9 * exact + 4.0 * f64::EPSILON, "{delta}: {sm} vs {exact}");
        }
    }
}
