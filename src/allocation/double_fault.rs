//! Double faults: can the deficit of two rotors failing together be mistaken for the
//! deficit of another set of one or two rotors? (`proofs/double_fault_ambiguity.md`)
//!
//! Rotors `i, j` losing `c_i, c_j > 0` of their effect leave the wrench deficit
//! `c_i a_i + c_j a_j`. The pair is **double-fault ambiguous** when some set `S ≠ {i, j}`
//! of one or two rotors (possibly sharing one rotor with `{i, j}`) has positive losses
//! giving the same deficit: `c_i a_i + c_j a_j = Σ_{k∈S} c_k a_k`, every `c > 0`. With
//! `M_S = [a_i  a_j  −A_S]` that is: `Null(M_S)` meets the open positive orthant. It is
//! **algebraically ambiguous** when the equation holds with every `c ≠ 0` of either sign:
//! `Null(M_S)` leaves no coordinate identically zero.
//!
//! ## How it is decided
//! On the row-equilibrated columns of `D A` (`D` acts on rows, so the coefficients and
//! their signs are those of `A`), the columns of `M_S` are scaled to unit length (a
//! positive scaling of each coordinate, which keeps the orthant), and `Null(M_S)` is the
//! span of the right singular vectors whose singular value is at most
//! [`RANK_TOLERANCE`] `· σ₁` (a full SVD of a 4 × m matrix, m ≤ 4). Then, with `N` an
//! orthonormal basis (m × q):
//! * algebraic: `q ≥ 1` and every row of `N` has norm above `RANK_TOLERANCE` (a subspace
//!   not contained in any coordinate hyperplane has a point off all of them);
//! * physical (the small LP `N t ≥ 1`, solved in closed form by vertex enumeration): the
//!   polyhedron `{t : N t ≥ 1}` is pointed (N has full column rank), so it is non-empty
//!   iff one of its vertices exists: `q` rows of `N t = 1` solved exactly, the rest
//!   satisfied. The point counts as positive when its smallest entry exceeds
//!   `RANK_TOLERANCE` times its largest (a null vector on the boundary of the orthant
//!   to rounding is not positive).

use faer::Mat;

use super::{AllocationError, AllocationMatrix, RANK_TOLERANCE};

/// The verdict of [`double_faults`], with 0-based rotor pairs `[i, j]`, `i < j`, sorted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DoubleFaults {
    /// Pairs whose positive double loss equals the positive loss of another set of one
    /// or two rotors.
    pub physical: Vec<[usize; 2]>,
    /// Pairs for which some other set matches with coefficients of either sign, all
    /// non-zero (a superset of `physical`).
    pub algebraic: Vec<[usize; 2]>,
    /// For each physical pair, one witness: the other set `S` (0-based, one or two rotors)
    /// and the coefficients `(c_i, c_j, c_S…)` with `c_i a_i + c_j a_j = Σ c_k a_k`.
    pub witnesses: Vec<([usize; 2], Vec<usize>, Vec<f64>)>,
}

/// Decide double-fault ambiguity for every pair of rotors of `A` (module docs).
/// `O(n⁴)` small SVDs; `n ≤ 64` ([`crate::airframe::MAX_ROTORS`]).
pub fn double_faults(a: &AllocationMatrix) -> Result<DoubleFaults, AllocationError> {
    let n = a.rotor_count();
    let da = a.equilibrated();
    let col = |c: usize| [da[(0, c)], da[(1, c)], da[(2, c)], da[(3, c)]];
    let mut out = DoubleFaults::default();
    for i in 0..n {
        for j in i + 1..n {
            let (mut physical, mut algebraic) = (None, false);
            for s in other_sets(n, i, j) {
                // Skip sets whose distinct columns are clearly independent: then Null(M_S)
                // is zero, or (shared rotor) spanned by the two copies of that rotor, which
                // leaves the other coordinates zero: neither ambiguity (module docs).
                let mut distinct = vec![i, j];
                distinct.extend(s.iter().filter(|k| !distinct.contains(k)).copied().collect::<Vec<_>>());
                if volume(&distinct.iter().map(|&k| col(k)).collect::<Vec<_>>()) > INDEPENDENT_VOLUME {
                    continue;
                }
                let mut cols = vec![col(i), col(j)];
                cols.extend(s.iter().map(|&k| col(k).map(|x| -x)));
                let null = null_space(&cols)?;
                if null.is_empty() {
                    continue;
                }
                algebraic |= null_avoids_coordinate_planes(&null, cols.len());
                if physical.is_none() {
                    if let Some(y) = positive_point(&null, cols.len()) {
                        // Undo the unit scaling of the columns and D: c on the columns of A.
                        let norms: Vec<f64> = cols.iter().map(norm).collect();
                        let c: Vec<f64> =
                            y.iter().zip(&norms).map(|(y, m)| if *m > 0.0 { y / m } else { *y }).collect();
                        physical = Some((s.clone(), c));
                    }
                }
                if algebraic && physical.is_some() {
                    break;
                }
            }
            if algebraic {
                out.algebraic.push([i, j]);
            }
            if let Some((s, c)) = physical {
                out.physical.push([i, j]);
                out.witnesses.push(([i, j], s, c));
            }
        }
    }
    Ok(out)
}

/// Distinct columns (scaled to unit length) with `√det(Gram) = Π σ_r` above this are
/// independent at the tolerance: `σ_min ≥ Π σ / σ_max^{k−1} ≥ Π σ / 8 > 2 · RANK_TOLERANCE ≥
/// RANK_TOLERANCE σ_max` for `k ≤ 4` unit columns (`σ_max ≤ 2`).
const INDEPENDENT_VOLUME: f64 = 1e-7;

/// `√det(G)` of the Gram matrix `G` of the columns scaled to unit length (0 for a zero column).
#[allow(clippy::needless_range_loop)] // elimination reads by row and column index
fn volume(cols: &[[f64; 4]]) -> f64 {
    let unit = unit_columns(cols);
    let k = unit.len();
    let mut g: Vec<Vec<f64>> =
        (0..k).map(|a| (0..k).map(|b| (0..4).map(|r| unit[a][r] * unit[b][r]).sum()).collect()).collect();
    // Cholesky-free determinant by elimination (G is positive semidefinite, k ≤ 4).
    let mut det = 1.0;
    for c in 0..k {
        let p = (c..k).max_by(|&x, &y| g[x][c].abs().total_cmp(&g[y][c].abs())).unwrap_or(c);
        if g[p][c] == 0.0 {
            return 0.0;
        }
        g.swap(c, p);
        if p != c {
            det = -det;
        }
        det *= g[c][c];
        for r in c + 1..k {
            let f = g[r][c] / g[c][c];
            for x in c..k {
                g[r][x] -= f * g[c][x];
            }
        }
    }
    det.max(0.0).sqrt()
}

/// Every set `S ≠ {i, j}` of one or two rotors (sharing at most one with `{i, j}`).
fn other_sets(n: usize, i: usize, j: usize) -> Vec<Vec<usize>> {
    let mut sets: Vec<Vec<usize>> = (0..n).map(|k| vec![k]).collect();
    for k in 0..n {
        for l in k + 1..n {
            if [k, l] != [i, j] {
                sets.push(vec![k, l]);
            }
        }
    }
    sets
}

/// Each column scaled to unit length (a zero column stays zero).
fn unit_columns(cols: &[[f64; 4]]) -> Vec<[f64; 4]> {
    cols.iter()
        .map(|c| {
            let l = norm(c);
            if l > 0.0 {
                c.map(|x| x / l)
            } else {
                *c
            }
        })
        .collect()
}

fn norm(u: &[f64; 4]) -> f64 {
    u.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// An orthonormal basis (vectors of length `cols.len()`) of the null space of the 4 × m
/// matrix of unit-scaled columns, rank decided at [`RANK_TOLERANCE`] relative.
fn null_space(cols: &[[f64; 4]]) -> Result<Vec<Vec<f64>>, AllocationError> {
    let m = cols.len();
    let unit = unit_columns(cols);
    let mat = Mat::from_fn(4, m, |r, c| unit[c][r]);
    let svd = mat.svd().map_err(|_| AllocationError::SvdFailed)?;
    let s = svd.S().column_vector();
    let s1 = if s.nrows() > 0 { s[0] } else { 0.0 };
    let rank = (0..s.nrows()).filter(|&k| s[k] > RANK_TOLERANCE * s1).count();
    let v = svd.V();
    Ok((rank..m).map(|k| (0..m).map(|r| v[(r, k)]).collect()).collect())
}

/// Some null vector has every coordinate non-zero ⇔ no coordinate vanishes on the space.
fn null_avoids_coordinate_planes(null: &[Vec<f64>], m: usize) -> bool {
    (0..m).all(|r| null.iter().map(|v| v[r] * v[r]).sum::<f64>().sqrt() > RANK_TOLERANCE)
}

/// A point `y = N t` with every entry positive, by vertex enumeration of `{t : N t ≥ 1}`
/// (module docs), normalised to `max y = 1`; `None` if there is none.
fn positive_point(null: &[Vec<f64>], m: usize) -> Option<Vec<f64>> {
    let q = null.len();
    let nrow = |r: usize| -> Vec<f64> { null.iter().map(|v| v[r]).collect() };
    for rows in subsets(m, q) {
        let sys: Vec<Vec<f64>> = rows.iter().map(|&r| nrow(r)).collect();
        let Some(t) = solve(sys, vec![1.0; q]) else { continue };
        let y: Vec<f64> = (0..m).map(|r| nrow(r).iter().zip(&t).map(|(a, b)| a * b).sum()).collect();
        let (lo, hi) = y.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x.abs())));
        if lo >= 1.0 - 1e-9 && lo > RANK_TOLERANCE * hi {
            return Some(y.iter().map(|x| x / hi).collect());
        }
    }
    None
}

/// All `k`-subsets of `0..m`, in lexicographic order.
fn subsets(m: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    fn rec(start: usize, m: usize, k: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for x in start..m {
            cur.push(x);
            rec(x + 1, m, k, cur, out);
            cur.pop();
        }
    }
    rec(0, m, k, &mut cur, &mut out);
    out
}

/// Gaussian elimination with partial pivoting on a small square system; `None` if a
/// pivot is at most `1e-12` (relative to the largest entry): no unique vertex there.
#[allow(clippy::needless_range_loop)] // elimination reads by row and column index
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let q = b.len();
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return None;
    }
    for c in 0..q {
        let p = (c..q).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[p][c].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..q {
            let f = a[r][c] / a[c][c];
            for k in c..q {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; q];
    for c in (0..q).rev() {
        let s: f64 = (c + 1..q).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_enumeration_on_known_subspaces() {
        // span{(1, 1, 0)}: no positive point; span{(1, 1, 1)/√3}: positive.
        let s = 1.0 / 2f64.sqrt();
        assert!(positive_point(&[vec![s, s, 0.0]], 3).is_none());
        let t = 1.0 / 3f64.sqrt();
        assert!(positive_point(&[vec![t, t, t]], 3).is_some());
        assert!(positive_point(&[vec![-t, -t, -t]], 3).is_some());
        // span{(1, −1, 0), (0, 0, 1)}: the x = −y plane misses the positive orthant.
        assert!(positive_point(&[vec![s, -s, 0.0], vec![0.0, 0.0, 1.0]], 3).is_none());
        // span{(1, 0, 0), (0, 1, 1)/√2}: contains (1, 1, 1).
        assert!(positive_point(&[vec![1.0, 0.0, 0.0], vec![0.0, s, s]], 3).is_some());
        assert!(null_avoids_coordinate_planes(&[vec![s, -s, 0.0], vec![0.0, 0.0, 1.0]], 3));
        assert!(!null_avoids_coordinate_planes(&[vec![s, s, 0.0]], 3));
        assert_eq!(subsets(4, 2).len(), 6);
    }
}

#[cfg(test)]
mod mutation_tests;
