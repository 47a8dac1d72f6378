//! Giving up yaw: the allocation side of the reduced-attitude mode
//! (`proofs/reduced_attitude.md`).
//!
//! After a complete loss on an airframe like the PNPNPN hexarotor, the hover wrench lies
//! on the boundary of the attainable set `Ω` of [`super::acai`] (`ρ = 0`): no margin is
//! left on some direction of roll, pitch and yaw together. Dropping the yaw row leaves the
//! 3-row allocation `A₃ = P A`, `P` the rows `[τx, τy, T]`, whose attainable set
//!
//! ```math
//! \Omega_3 = \{ A_3 W : lo_k \le W_k \le hi_k \} \subset \mathbb{R}^3
//! ```
//!
//! is a zonotope of `R³` with facets orthogonal to the rank-2 column pairs `a_i × a_j`
//! (here `a_k = P A e_k`). Its index ("ACAI without yaw", same raw units as the ACAI) is
//!
//! ```math
//! \rho_3(G_3) = \min_{n = \pm (a_i \times a_j)/|a_i \times a_j|}
//! \Big( \sum_k \max(\langle n, a_k\rangle lo_k, \langle n, a_k\rangle hi_k) - \langle n, G_3 \rangle \Big),
//! ```
//!
//! the distance from `G₃ = P G` to the boundary of `Ω₃` when inside (the same argument as
//! `proofs/acai_facets.md`, one dimension down).
//!
//! **The rule** ([`attitude_mode`]): reduced attitude exactly when the reconstructed
//! allocation's full ACAI is below [`REDUCED_ATTITUDE_THRESHOLD`] times the hover thrust
//! (`ρ(G) < c · G_T`, `c` = 0.005) and its ACAI without yaw is positive (`ρ₃(P G) > 0`);
//! otherwise the full attitude (the loop as before). Relative to `G_T` the threshold does
//! not depend on the model's scale (the loop's model is 0.8× the vehicle: `A` and `m g`
//! both scale, so does `ρ`).
//!
//! **The allocation** of the mode: `W = clip(A₃⁺ (τx, τy, T))` with the minimum-norm right
//! inverse `A₃⁺ = A₃ᵀ (A₃ A₃ᵀ)⁻¹` (a lost rotor's zero column gets a zero row); the yaw
//! torque `τz = A_z W` is what is left over. At hover `W_h = A₃⁺ (0, 0, m g)` and the body
//! spins at the rate where the rotors' in-plane drag (`k_d`, N/(rad/s · m/s), the world's
//! `[aero] rotor_drag`) balances it ([`spin_rate_at_hover`]):
//!
//! ```math
//! r^* = \frac{A_z W_h}{k_d \sum_k \sqrt{W_{h,k}}\, d_k^2}, \qquad d_k = |(x_k, y_k)|.
//! ```

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use super::acai::{acai, AcaiError};
use super::{AllocationMatrix, RANK_TOLERANCE};

/// `c`: the full ACAI below which a reconstructed allocation gives up yaw, as a fraction
/// of the hover thrust `G_T = m g` (the ACAI itself is in raw wrench units, [`super::acai`]).
/// On the paper hexarotor a loss of any rotor to `α` leaves `ρ = 1.979 α` N with
/// `m g = 59.35` N, i.e. `ρ / G_T = 0.0333 α`: 0.0033 at `α = 0.1`, 0.0067 at 0.2. The
/// threshold 0.005 (`α ≈ 0.15`) sits between them, so that near-complete losses
/// (`α ≤ 0.1`) give up yaw and every `α ≥ 0.2` keeps the loop as it was (the unit tests
/// hold these figures).
pub const REDUCED_ATTITUDE_THRESHOLD: f64 = 0.005;

/// Why the reduced allocation could not be built. Rotors 0-based here, 1-based in messages.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ReducedError {
    /// The index could not be computed.
    #[error(transparent)]
    Acai(#[from] AcaiError),
    /// `rank A₃ < 3`: no roll, pitch and thrust from the remaining rotors.
    #[error("reduced allocation: the rows [roll, pitch, thrust] have rank < 3")]
    RankDeficient,
    /// A coefficient or speed is not usable for the spin-rate prediction.
    #[error("spin rate: {what} is {value}, expected {expected}")]
    Input {
        /// What.
        what: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
}

/// Which attitude the loop tracks ([`attitude_mode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AttitudeMode {
    /// The full attitude (thrust direction and yaw): the loop as it always was.
    #[default]
    Full,
    /// The thrust direction and collective thrust only; yaw is left over.
    Reduced,
}

/// `P a`: the rows `[τx, τy, T]` of a column `[τx, τy, τz, T]`.
fn rows3(c: [f64; 4]) -> Vector3<f64> {
    Vector3::new(c[0], c[1], c[3])
}

/// The ACAI without yaw `ρ₃(P g)` of the module docs, for effect limits `limits` (one
/// `[lo, hi]` per rotor) and the wrench `g = [τx, τy, τz, T]` (its `τz` is ignored).
/// [`AcaiError::NoFacets`] when no column pair has rank 2, [`AcaiError::Length`] for
/// limits not one per rotor.
pub fn acai_without_yaw(a: &AllocationMatrix, limits: &[[f64; 2]], g: &[f64; 4]) -> Result<f64, AcaiError> {
    let n = a.rotor_count();
    if limits.len() != n {
        return Err(AcaiError::Length { expected: n, got: limits.len() });
    }
    let cols: Vec<Vector3<f64>> = (0..n).map(|k| rows3(a.column(k))).collect();
    let unit: Vec<Vector3<f64>> =
        cols.iter().map(|c| if c.norm() > 0.0 { c / c.norm() } else { Vector3::zeros() }).collect();
    let g3 = rows3(*g);
    let mut best = f64::INFINITY;
    for i in 0..n {
        for j in i + 1..n {
            let c = unit[i].cross(&unit[j]);
            if c.norm() <= RANK_TOLERANCE {
                continue;
            }
            let nv = c / c.norm();
            let (mut hi_sum, mut lo_sum) = (0.0, 0.0);
            for (col, [lo, hi]) in cols.iter().zip(limits) {
                let p = nv.dot(col);
                hi_sum += (p * lo).max(p * hi);
                lo_sum += (p * lo).min(p * hi);
            }
            let ng = nv.dot(&g3);
            best = best.min(hi_sum - ng).min(ng - lo_sum);
        }
    }
    if best.is_infinite() {
        return Err(AcaiError::NoFacets);
    }
    Ok(best)
}

/// The two indices the rule reads: `(full ACAI, ACAI without yaw)` of `a` with `limits` at `g`.
pub fn indices(a: &AllocationMatrix, limits: &[[f64; 2]], g: &[f64; 4]) -> Result<(f64, f64), AcaiError> {
    Ok((acai(a, limits, g)?, acai_without_yaw(a, limits, g)?))
}

/// The rule of the module docs on the two indices and the hover thrust `thrust` (`G_T`):
/// reduced exactly when `full < REDUCED_ATTITUDE_THRESHOLD · thrust` and `without_yaw > 0`.
pub fn mode_from_indices(full: f64, without_yaw: f64, thrust: f64) -> AttitudeMode {
    if full < REDUCED_ATTITUDE_THRESHOLD * thrust && without_yaw > 0.0 {
        AttitudeMode::Reduced
    } else {
        AttitudeMode::Full
    }
}

/// The rule of the module docs for the allocation `a` (e.g. the reconstructed `A Λ̂`)
/// with `limits` at the wrench `g` (the hover wrench).
pub fn attitude_mode(a: &AllocationMatrix, limits: &[[f64; 2]], g: &[f64; 4]) -> Result<AttitudeMode, AcaiError> {
    let (full, without_yaw) = indices(a, limits, g)?;
    Ok(mode_from_indices(full, without_yaw, g[3]))
}

/// The minimum-norm right inverse `A₃⁺ = A₃ᵀ (A₃ A₃ᵀ)⁻¹` of the rows `[τx, τy, T]` of `a`,
/// as `n` rows of 3 (`W = Σ_j row_j x_j` for `x = (τx, τy, T)`). Computed on the
/// row-equilibrated `D A₃` (same solution set, so the same minimum-norm element):
/// `A₃⁺ = (D A₃)ᵀ ((D A₃)(D A₃)ᵀ)⁻¹ D`. [`ReducedError::RankDeficient`] when the smallest
/// eigenvalue of `(D A₃)(D A₃)ᵀ` is at most `RANK_TOLERANCE²` of its largest, or a row is zero.
pub fn reduced_pseudo_inverse(a: &AllocationMatrix) -> Result<Vec<[f64; 3]>, ReducedError> {
    let n = a.rotor_count();
    let cols: Vec<Vector3<f64>> = (0..n).map(|k| rows3(a.column(k))).collect();
    let mut d = Vector3::zeros();
    for r in 0..3 {
        let norm = cols.iter().map(|c| c[r] * c[r]).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(ReducedError::RankDeficient);
        }
        d[r] = 1.0 / norm;
    }
    let scaled: Vec<Vector3<f64>> = cols.iter().map(|c| c.component_mul(&d)).collect();
    let gram: Matrix3<f64> = scaled.iter().map(|c| c * c.transpose()).sum();
    let eig = gram.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(lo > RANK_TOLERANCE * RANK_TOLERANCE * hi) {
        return Err(ReducedError::RankDeficient);
    }
    let inv = gram.try_inverse().ok_or(ReducedError::RankDeficient)?;
    Ok(scaled
        .iter()
        .map(|c| {
            let row = (inv * c).component_mul(&d);
            [row.x, row.y, row.z]
        })
        .collect())
}

/// `W = A₃⁺ (τx, τy, T)` from the rows of [`reduced_pseudo_inverse`], before clipping.
pub fn reduced_effect(rows: &[[f64; 3]], roll: f64, pitch: f64, thrust: f64, out: &mut [f64]) {
    for (o, r) in out.iter_mut().zip(rows) {
        *o = r[0] * roll + r[1] * pitch + r[2] * thrust;
    }
}

/// The hover of the mode: `W_h = clip(A₃⁺ (0, 0, m g))` to `limits`, and the yaw torque
/// left over, `A_z W_h` (N·m).
pub fn hover_without_yaw(
    a: &AllocationMatrix,
    limits: &[[f64; 2]],
    g: &[f64; 4],
) -> Result<(Vec<f64>, f64), ReducedError> {
    let rows = reduced_pseudo_inverse(a)?;
    let mut w = vec![0.0; a.rotor_count()];
    reduced_effect(&rows, g[0], g[1], g[3], &mut w);
    for (x, [lo, hi]) in w.iter_mut().zip(limits) {
        *x = x.clamp(*lo, *hi);
    }
    let yaw = (0..a.rotor_count()).map(|k| a.get(2, k) * w[k]).sum();
    Ok((w, yaw))
}

/// The yaw damping of the rotors' in-plane drag at body rate `r` about body z and rotor
/// speeds `Ω_k = √W_k`: `c = k_d Σ_k Ω_k d_k²` (N·m per rad/s), `d_k` the rotors' distances
/// from the body z axis (`hub_radii`).
pub fn yaw_damping(rotor_drag: f64, hub_radii: &[f64], effect: &[f64]) -> f64 {
    rotor_drag * hub_radii.iter().zip(effect).map(|(d, w)| w.max(0.0).sqrt() * d * d).sum::<f64>()
}

/// The spin rate at hover of the module docs, rad/s (sign: the body's z rate, FRD):
/// `r* = A_z W_h / (k_d Σ √W_{h,k} d_k²)`, with `W_h` of [`hover_without_yaw`],
/// `rotor_drag` the in-plane rotor drag `k_d` and `hub_radii` the rotors' distances from
/// the body z axis.
pub fn spin_rate_at_hover(
    a: &AllocationMatrix,
    limits: &[[f64; 2]],
    g: &[f64; 4],
    rotor_drag: f64,
    hub_radii: &[f64],
) -> Result<f64, ReducedError> {
    if !(rotor_drag > 0.0 && rotor_drag.is_finite()) {
        return Err(ReducedError::Input { what: "rotor drag k_d", value: rotor_drag, expected: "a number > 0" });
    }
    if hub_radii.len() != a.rotor_count() {
        return Err(ReducedError::Input {
            what: "hub radii count",
            value: hub_radii.len() as f64,
            expected: "one per rotor",
        });
    }
    let (w, yaw) = hover_without_yaw(a, limits, g)?;
    let c = yaw_damping(rotor_drag, hub_radii, &w);
    if !(c > 0.0) {
        return Err(ReducedError::Input { what: "yaw damping", value: c, expected: "a number > 0" });
    }
    Ok(yaw / c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;
    use crate::allocation::acai::{hover_wrench, with_loss};
    use rand::{Rng, SeedableRng};

    /// Brute force: `h(n) − ⟨n, G₃⟩` over a dense set of unit directions of `R³` is never
    /// below `ρ₃` (every direction bounds the distance from above) and comes within the
    /// sampling error `L δ` of it, on random airframes and random limits.
    #[test]
    fn acai_without_yaw_matches_a_brute_force_minimum_over_directions() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        // A Fibonacci sphere of `m` points: spacing δ ≈ √(4π/m).
        let m = 40_000;
        let dirs: Vec<Vector3<f64>> = (0..m)
            .map(|k| {
                let z = 1.0 - 2.0 * (k as f64 + 0.5) / m as f64;
                let phi = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                let s = (1.0 - z * z).sqrt();
                Vector3::new(s * phi.cos(), s * phi.sin(), z)
            })
            .collect();
        let delta = (4.0 * std::f64::consts::PI / m as f64).sqrt() * 1.5;
        let mut inside = 0;
        for _ in 0..12 {
            let n = rng.random_range(4..8);
            let cols: Vec<[f64; 4]> = (0..n)
                .map(|_| {
                    [
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-0.1..0.1),
                        rng.random_range(0.2..1.0),
                    ]
                })
                .collect();
            let a = AllocationMatrix::from_columns(cols.clone());
            let limits: Vec<[f64; 2]> = (0..n).map(|_| [0.0, rng.random_range(0.5..2.0)]).collect();
            let g = [rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), 0.3, rng.random_range(0.3..1.5)];
            let rho = acai_without_yaw(&a, &limits, &g).unwrap();
            let g3 = rows3(g);
            let lipschitz: f64 =
                cols.iter().zip(&limits).map(|(c, l)| rows3(*c).norm() * l[1]).sum::<f64>() + g3.norm();
            let brute = dirs
                .iter()
                .map(|nv| {
                    cols.iter()
                        .zip(&limits)
                        .map(|(c, [lo, hi])| (nv.dot(&rows3(*c)) * lo).max(nv.dot(&rows3(*c)) * hi))
                        .sum::<f64>()
                        - nv.dot(&g3)
                })
                .fold(f64::INFINITY, f64::min);
            if rho > 0.0 {
                inside += 1;
                assert!(brute >= rho - 1e-12, "brute {brute} < rho {rho}");
                assert!(brute <= rho + lipschitz * delta, "brute {brute} vs rho {rho} (L δ = {})", lipschitz * delta);
            }
        }
        assert!(inside >= 4, "the draw must put some wrenches inside ({inside})");
    }

    /// A cube: the columns e_x, e_y, e_T (yaw 0) with limits [0, 2]: Ω₃ = [0, 2]³, and the
    /// distance from (1, 1, 0.5) to its boundary is 0.5 whatever τz says.
    #[test]
    fn acai_without_yaw_of_a_cube() {
        let a = AllocationMatrix::from_columns([[1.0, 0.0, 5.0, 0.0], [0.0, 1.0, -3.0, 0.0], [0.0, 0.0, 0.0, 1.0]]);
        let limits = [[0.0, 2.0]; 3];
        assert!((acai_without_yaw(&a, &limits, &[1.0, 1.0, 9.0, 0.5]).unwrap() - 0.5).abs() < 1e-15);
        assert!((acai_without_yaw(&a, &limits, &[3.0, 1.0, 0.0, 1.0]).unwrap() + 1.0).abs() < 1e-15);
    }

    fn hexarotor() -> (AllocationMatrix, Vec<[f64; 2]>, [f64; 4]) {
        let h = presets::paper_hexarotor();
        (h.allocation_matrix(), h.effect_limits().unwrap(), hover_wrench(h.mass().unwrap()))
    }

    /// The paper hexarotor: after the complete loss of any rotor, the full ACAI is 0 and
    /// the ACAI without yaw positive, so the rule gives up yaw; healthy, and with any rotor
    /// at `α ≥ 0.2`, it keeps the full attitude; at `α = 0.1` it gives up yaw.
    #[test]
    fn the_rule_on_the_paper_hexarotor() {
        let (a, limits, g) = hexarotor();
        assert_eq!(attitude_mode(&a, &limits, &g).unwrap(), AttitudeMode::Full);
        for rotor in 0..6 {
            for (alpha, want) in [(0.0, AttitudeMode::Reduced), (0.1, AttitudeMode::Reduced), (0.2, AttitudeMode::Full)]
            {
                let l = with_loss(&limits, rotor, alpha).unwrap();
                let (full, no_yaw) = indices(&a, &l, &g).unwrap();
                assert!(no_yaw > 1.0, "rotor {rotor} α {alpha}: {no_yaw}");
                assert_eq!(mode_from_indices(full, no_yaw, g[3]), want, "rotor {rotor} α {alpha}: full {full}");
                assert!((full - 1.979 * alpha).abs() < 1e-3, "rotor {rotor} α {alpha}: full {full}");
                // The same loss as a column scaling Â = A Λ (what the loop installs).
                let mut f = [1.0; 6];
                f[rotor] = alpha;
                assert_eq!(attitude_mode(&a.with_fault_factors(&f), &limits, &g).unwrap(), want);
            }
        }
    }

    /// `A₃ A₃⁺ = I₃`, the lost rotor's row is zero, and `A₃⁺ x` is the minimum-norm
    /// solution: orthogonal to the null space of `A₃` (checked against a null vector).
    #[test]
    fn reduced_pseudo_inverse_is_the_minimum_norm_right_inverse() {
        let (a, _, _) = hexarotor();
        let lost = a.with_fault_factors(&[1.0, 1.0, 0.0, 1.0, 1.0, 1.0]);
        let rows = reduced_pseudo_inverse(&lost).unwrap();
        assert_eq!(rows[2], [0.0; 3]);
        for (j, x) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].iter().enumerate() {
            let mut w = vec![0.0; 6];
            reduced_effect(&rows, x[0], x[1], x[2], &mut w);
            let got = rows3(lost.wrench(&w));
            for r in 0..3 {
                assert!((got[r] - x[r]).abs() < 1e-9, "column {j} row {r}: {}", got[r]);
            }
            // Rotors 1 and 4 (0, 3) against 2 and 5 (1, 4): (1, -1, 0, 1, -1, 0) is in the
            // null space of the thrust, roll and pitch rows of the hexagon.
            let null = [1.0, -1.0, 0.0, 1.0, -1.0, 0.0];
            let nw = rows3(lost.wrench(&null));
            assert!(nw.norm() < 1e-12);
            let dot: f64 = w.iter().zip(null).map(|(a, b)| a * b).sum();
            let scale: f64 = w.iter().map(|x| x.abs()).sum();
            assert!(dot.abs() < 1e-9 * scale, "{dot}");
        }
    }

    /// The spin rate against the formula written out by hand for the loss of rotor 1.
    #[test]
    fn spin_rate_at_hover_is_the_drag_balance() {
        let (a, limits, g) = hexarotor();
        let lost = a.with_fault_factors(&[0.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
        let radii = [0.45; 6];
        let r = spin_rate_at_hover(&lost, &limits, &g, 1.2e-3, &radii).unwrap();
        let (w, yaw) = hover_without_yaw(&lost, &limits, &g).unwrap();
        let by_hand = (0..6).map(|k| a.get(2, k) * w[k]).sum::<f64>()
            / (1.2e-3 * (0..6).map(|k| w[k].sqrt() * 0.45 * 0.45).sum::<f64>());
        assert!((r - by_hand).abs() < 1e-12 * by_hand.abs());
        assert!(yaw.abs() > 0.05, "a one-signed yaw torque is left: {yaw}");
        // Thrust and roll/pitch balance: A₃ W_h = (0, 0, m g).
        let got = rows3(lost.wrench(&w));
        assert!((got - Vector3::new(0.0, 0.0, g[3])).norm() < 1e-9);
        assert!(spin_rate_at_hover(&lost, &limits, &g, 0.0, &radii).is_err());
        assert!(spin_rate_at_hover(&lost, &limits, &g, 1e-3, &radii[..5]).is_err());
    }
}
