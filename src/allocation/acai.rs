//! The available control authority index (ACAI) of Du, Quan, Yang and Cai (J. Guidance,
//! Control, and Dynamics 38(5), 2015): how far the hover wrench lies inside the set of
//! wrenches the rotors can produce.
//!
//! With effect limits `W_k ∈ [lo_k, hi_k]` (squared speeds; a lost rotor has
//! `lo = hi = 0`, a partial loss `α [lo, hi]`), the attainable set
//!
//! ```math
//! \Omega = \{ A W : lo_k \le W_k \le hi_k \} \subset \mathbb{R}^4
//! ```
//!
//! is a zonotope in the raw wrench space `[τx, τy, τz, T]` (N·m and N, as in their paper:
//! no equilibration), whose facets are orthogonal to the 3-column subsets of `A` that
//! have rank 3. The support function of `Ω` in a unit direction `n` is
//! `h(n) = Σ_k max(⟨n, a_k⟩ lo_k, ⟨n, a_k⟩ hi_k)`, and the index is
//!
//! ```math
//! \rho(G) = \min_{n \in \mathcal N} \big( h(n) - \langle n, G \rangle \big), \qquad
//! \mathcal N = \{\pm n_{ijk}\},
//! ```
//!
//! `n_{ijk}` the unit normal of columns `i, j, k` (the generalised cross product). For `G`
//! inside `Ω` this is exactly the Euclidean distance from `G` to the boundary (every
//! facet normal is in `𝒩`, and every other unit direction gives a value at least the
//! distance); `ρ = 0` on the boundary; outside, `ρ < 0` is the most violated facet's
//! offset, whose magnitude is at most the distance from `G` to `Ω`
//! (`proofs/acai_facets.md`). Normals of a lost rotor's triples are kept: they only add
//! directions whose values are at least the distance, so one normal set serves every case.

use thiserror::Error;

use super::{AllocationMatrix, RANK_TOLERANCE};
use crate::geometry::GRAVITY;

/// Why the ACAI could not be computed. Rotors 0-based here, 1-based in the messages.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum AcaiError {
    /// `rank A ≤ 2`: the attainable set has no facets, so there is no distance to them.
    #[error("ACAI: rank A <= 2, the attainable set has no facets")]
    NoFacets,
    /// The limits do not have one `[lo, hi]` per rotor.
    #[error("ACAI: {got} effect limits, expected {expected} (one [lo, hi] per rotor)")]
    Length {
        /// Rotor count.
        expected: usize,
        /// Limits given.
        got: usize,
    },
    /// A rotor number beyond the airframe.
    #[error("ACAI: rotor {} does not exist (the airframe has {rotors})", rotor + 1)]
    RotorOutOfRange {
        /// The 0-based rotor given.
        rotor: usize,
        /// Rotor count.
        rotors: usize,
    },
    /// A fraction of effect outside `[0, 1]`.
    #[error("ACAI: rotor {} keeps the fraction {alpha} of its effect, expected a number in [0, 1]", rotor + 1)]
    AlphaOutOfRange {
        /// The 0-based rotor.
        rotor: usize,
        /// The fraction given.
        alpha: f64,
    },
}

/// The unit facet normals of the zonotopes of `A` and their projections `⟨n, a_k⟩`,
/// computed once for every set of limits.
#[derive(Debug, Clone)]
pub struct FacetNormals {
    /// One row per normal: `⟨n, a_k⟩` for every rotor `k`.
    projections: Vec<Vec<f64>>,
    normals: Vec<[f64; 4]>,
}

impl FacetNormals {
    /// The normals of every rank-3 triple of columns of `A` (`C(n, 3)` of them at most).
    /// A triple counts as rank 3 when its generalised cross product, computed on columns
    /// scaled to unit length, exceeds [`RANK_TOLERANCE`].
    pub fn new(a: &AllocationMatrix) -> FacetNormals {
        let n = a.rotor_count();
        let cols: Vec<[f64; 4]> = (0..n).map(|k| raw_column(a, k)).collect();
        let unit: Vec<[f64; 4]> = cols.iter().map(|c| normalised(c).unwrap_or([0.0; 4])).collect();
        let mut normals = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let c = cross3(&unit[i], &unit[j], &unit[k]);
                    if norm(&c) > RANK_TOLERANCE {
                        // Invariant: the norm is positive, so normalisation succeeds.
                        normals.push(normalised(&c).unwrap_or(c));
                    }
                }
            }
        }
        let projections = normals.iter().map(|nv| cols.iter().map(|c| dot(nv, c)).collect()).collect();
        FacetNormals { projections, normals }
    }

    /// Number of normals (each used with both signs).
    pub fn len(&self) -> usize {
        self.normals.len()
    }

    /// No normal at all (`rank A ≤ 2`).
    pub fn is_empty(&self) -> bool {
        self.normals.is_empty()
    }

    /// `ρ(G)` for effect limits `limits[k] = [lo_k, hi_k]` (one per rotor, `lo ≤ hi`) and
    /// the wrench `g`; [`AcaiError::NoFacets`] when there is no normal (`rank A ≤ 2`),
    /// [`AcaiError::Length`] when the limits are not one per rotor.
    pub fn index(&self, limits: &[[f64; 2]], g: &[f64; 4]) -> Result<f64, AcaiError> {
        if let Some(p) = self.projections.first().filter(|p| p.len() != limits.len()) {
            return Err(AcaiError::Length { expected: p.len(), got: limits.len() });
        }
        if self.normals.is_empty() {
            return Err(AcaiError::NoFacets);
        }
        let mut best = f64::INFINITY;
        for (nv, proj) in self.normals.iter().zip(&self.projections) {
            let (mut hi_sum, mut lo_sum) = (0.0, 0.0);
            for (p, [lo, hi]) in proj.iter().zip(limits) {
                let (x, y) = (p * lo, p * hi);
                hi_sum += x.max(y);
                lo_sum += x.min(y);
            }
            let ng = dot(nv, g);
            best = best.min(hi_sum - ng).min(ng - lo_sum);
        }
        Ok(best)
    }
}

/// The ACAI of `A` with limits `limits` at wrench `g`, from scratch (see [`FacetNormals`]).
pub fn acai(a: &AllocationMatrix, limits: &[[f64; 2]], g: &[f64; 4]) -> Result<f64, AcaiError> {
    FacetNormals::new(a).index(limits, g)
}

/// The hover wrench `G = (0, 0, 0, m g)` with `g` = [`GRAVITY`].
pub fn hover_wrench(mass: f64) -> [f64; 4] {
    [0.0, 0.0, 0.0, mass * GRAVITY]
}

/// The limits with rotor `rotor` (0-based) keeping the fraction `alpha` of its effect:
/// `α [lo, hi]` (`α = 0` is the complete loss, `W_rotor = 0`); a rotor beyond the limits
/// or `α` outside `[0, 1]` is an error, not ignored.
pub fn with_loss(limits: &[[f64; 2]], rotor: usize, alpha: f64) -> Result<Vec<[f64; 2]>, AcaiError> {
    if rotor >= limits.len() {
        return Err(AcaiError::RotorOutOfRange { rotor, rotors: limits.len() });
    }
    if !(0.0..=1.0).contains(&alpha) {
        return Err(AcaiError::AlphaOutOfRange { rotor, alpha });
    }
    let mut out = limits.to_vec();
    out[rotor] = [alpha * out[rotor][0], alpha * out[rotor][1]];
    Ok(out)
}

fn raw_column(a: &AllocationMatrix, k: usize) -> [f64; 4] {
    let m = a.as_faer();
    [m[(0, k)], m[(1, k)], m[(2, k)], m[(3, k)]]
}

fn dot(u: &[f64; 4], v: &[f64; 4]) -> f64 {
    u.iter().zip(v).map(|(x, y)| x * y).sum()
}

fn norm(u: &[f64; 4]) -> f64 {
    dot(u, u).sqrt()
}

fn normalised(u: &[f64; 4]) -> Option<[f64; 4]> {
    let m = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        return None;
    }
    let s = u.map(|x| x / m);
    let l = norm(&s);
    Some(s.map(|x| x / l))
}

/// The generalised cross product of three vectors of `R⁴`: `n_r = (−1)^r det(M without row r)`,
/// `M = [u v w]`; orthogonal to all three, zero exactly when they are dependent.
pub fn cross3(u: &[f64; 4], v: &[f64; 4], w: &[f64; 4]) -> [f64; 4] {
    let det3 = |r: [usize; 3]| {
        let m = |i: usize, c: &[f64; 4]| c[r[i]];
        m(0, u) * (m(1, v) * m(2, w) - m(2, v) * m(1, w)) - m(0, v) * (m(1, u) * m(2, w) - m(2, u) * m(1, w))
            + m(0, w) * (m(1, u) * m(2, v) - m(2, u) * m(1, v))
    };
    [det3([1, 2, 3]), -det3([0, 2, 3]), det3([0, 1, 3]), -det3([0, 1, 2])]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross3_is_orthogonal_and_vanishes_on_dependent_triples() {
        let (u, v, w) = ([1.0, 2.0, 0.5, -1.0], [0.0, 1.0, 3.0, 2.0], [2.0, -1.0, 1.0, 0.0]);
        let n = cross3(&u, &v, &w);
        for c in [u, v, w] {
            assert!(dot(&n, &c).abs() < 1e-12);
        }
        assert!(norm(&n) > 1.0);
        let sum = [u[0] + v[0], u[1] + v[1], u[2] + v[2], u[3] + v[3]];
        assert_eq!(norm(&cross3(&u, &v, &sum)), 0.0);
        // e1, e2, e3 → ±e4.
        let e = |k: usize| {
            let mut x = [0.0; 4];
            x[k] = 1.0;
            x
        };
        assert_eq!(cross3(&e(0), &e(1), &e(2)).map(f64::abs), [0.0, 0.0, 0.0, 1.0]);
    }

    /// A box: A = I (4 rotors, one per axis), limits [0, 2]: Ω = [0, 2]⁴ and the distance
    /// from (1, 1, 1, 0.5) to the boundary is 0.5; from (3, 1, 1, 1), outside, −1.
    #[test]
    fn unit_box_distances() {
        let a = AllocationMatrix::from_columns([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        let limits = [[0.0, 2.0]; 4];
        assert!((acai(&a, &limits, &[1.0, 1.0, 1.0, 0.5]).unwrap() - 0.5).abs() < 1e-15);
        assert!((acai(&a, &limits, &[3.0, 1.0, 1.0, 1.0]).unwrap() + 1.0).abs() < 1e-15);
        assert!(acai(&a, &with_loss(&limits, 3, 0.0).unwrap(), &[1.0, 1.0, 1.0, 0.5]).unwrap() < 0.0);
    }
}

#[cfg(test)]
mod mutation_tests;
