//! Yaw last: the allocation that gives up yaw torque before roll, pitch or thrust when a
//! rotor command would leave its limits.
//!
//! The controller's allocation is `W = clip(A⁺ ν)` with `ν = (τx, τy, τz, T)` (eq. 16,
//! NOTES §4). When a command leaves `[lo_i, hi_i]`, clipping changes every component of
//! the wrench actually produced, roll and pitch included. After a loss the yaw torque is
//! the scarce one (on the PNPNPN hexarotor the lost rotor's opposite turns the other way,
//! so holding yaw drives it to its lower limit), and a clipped yaw demand then costs the
//! attitude the vehicle needs to stay up. Multirotor mixers (PX4's among them) shed
//! yaw first; this is that rule on the pseudo-inverse, in closed form.
//!
//! With `W₀ = A⁺ (τx, τy, 0, T)` and `W_z = A⁺ (0, 0, τz, 0)` (so `A⁺ ν = W₀ + W_z`):
//!
//! - if `A⁺ ν` is inside the box, it is returned unchanged (bit for bit the plain
//!   allocation: the paper's, whenever nothing clips);
//! - else if `W₀` is inside the box, `W = W₀ + λ* W_z` with the largest `λ* ∈ [0, 1]`
//!   that keeps every command inside:
//!   `λ* = min(1, min_{W_{z,i} > 0} (hi_i − W₀,i)/W_{z,i}, min_{W_{z,i} < 0} (lo_i − W₀,i)/W_{z,i})`;
//! - else (roll, pitch and thrust alone are not attainable by `A⁺`) `W = clip(W₀)`,
//!   `λ* = 0`: the yaw demand is dropped and the rest clipped.
//!
//! Since `A A⁺ = I` (rank 4), `A W = (τx, τy, λ* τz, T)` in the first two cases: roll,
//! pitch and thrust exactly as asked, the yaw torque scaled by `λ*`, the largest scaling
//! of the yaw demand attainable along `W₀ + λ W_z` (`proofs/yaw_last_allocation.md`).

/// The yaw-last allocation of the module docs for the rows of `A⁺` (`rows[i]` the row of
/// rotor `i`: `W_i = rows[i] · ν`), the wrench `ν = (τx, τy, τz, T)` and the limits
/// `lo`, `hi` of each rotor's effect; the commands go to `out`. Returns `λ*`, the share
/// of the yaw demand kept (1 when nothing clips).
///
/// `rows`, `lo`, `hi` and `out` are read together, rotor by rotor; a longer slice's extra
/// entries are left alone. Allocates nothing.
pub fn allocate_yaw_last(rows: &[[f64; 4]], wrench: &[f64; 4], lo: &[f64], hi: &[f64], out: &mut [f64]) -> f64 {
    let [tx, ty, tz, thrust] = *wrench;
    let rotors = || rows.iter().zip(lo).zip(hi).map(|((r, l), h)| (r, *l, *h));
    // The plain allocation, in the controller's own order of operations.
    let plain = |r: &[f64; 4]| r[0] * tx + r[1] * ty + r[2] * tz + r[3] * thrust;
    let base = |r: &[f64; 4]| r[0] * tx + r[1] * ty + r[3] * thrust;
    if rotors().all(|(r, l, h)| (l..=h).contains(&plain(r))) {
        for (o, r) in out.iter_mut().zip(rows) {
            *o = plain(r);
        }
        return 1.0;
    }
    let mut lambda = 1.0_f64;
    let mut attainable = true;
    for (r, l, h) in rotors() {
        let (w0, wz) = (base(r), r[2] * tz);
        if !(l..=h).contains(&w0) {
            attainable = false;
            break;
        }
        if wz > 0.0 {
            lambda = lambda.min((h - w0) / wz);
        } else if wz < 0.0 {
            lambda = lambda.min((l - w0) / wz);
        }
    }
    // `W₀` inside the box makes every bound above ≥ 0; the clamp only guards rounding.
    let lambda = if attainable { lambda.clamp(0.0, 1.0) } else { 0.0 };
    for (o, (r, l, h)) in out.iter_mut().zip(rotors()) {
        *o = (base(r) + lambda * (r[2] * tz)).clamp(l, h);
    }
    lambda
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    fn hexarotor_rows() -> (Vec<[f64; 4]>, nalgebra::DMatrix<f64>) {
        let a = presets::paper_hexarotor().allocation_matrix();
        let rows = a.factorize().unwrap().pseudo_inverse_rows();
        let n = a.rotor_count();
        let m = nalgebra::DMatrix::from_fn(4, n, |k, j| a.column(j)[k]);
        (rows, m)
    }

    fn wrench_of(a: &nalgebra::DMatrix<f64>, w: &[f64]) -> [f64; 4] {
        let v = a * nalgebra::DVector::from_column_slice(w);
        [v[0], v[1], v[2], v[3]]
    }

    #[test]
    fn inside_the_box_it_is_the_plain_pseudo_inverse_bit_for_bit() {
        let (rows, _) = hexarotor_rows();
        let nu = [0.3, -0.2, 0.05, 59.0];
        let (lo, hi) = (vec![0.0; 6], vec![625.0_f64.powi(2); 6]);
        let mut out = vec![0.0; 6];
        assert_eq!(allocate_yaw_last(&rows, &nu, &lo, &hi, &mut out), 1.0);
        for (o, r) in out.iter().zip(&rows) {
            // The controller's expression, written out again.
            assert_eq!(*o, r[0] * nu[0] + r[1] * nu[1] + r[2] * nu[2] + r[3] * nu[3]);
        }
    }

    #[test]
    fn when_yaw_clips_roll_pitch_and_thrust_are_kept_and_yaw_is_scaled_to_the_limit() {
        let (rows, a) = hexarotor_rows();
        // A yaw demand far beyond what the box allows at this thrust.
        let nu = [0.4, -0.3, 1.5, 59.0];
        let (lo, hi) = (vec![0.0; 6], vec![625.0_f64.powi(2); 6]);
        let mut out = vec![0.0; 6];
        let lambda = allocate_yaw_last(&rows, &nu, &lo, &hi, &mut out);
        assert!(lambda > 0.0 && lambda < 1.0, "λ* = {lambda}");
        let got = wrench_of(&a, &out);
        for k in [0, 1, 3] {
            assert!((got[k] - nu[k]).abs() <= 1e-9 * nu[3], "component {k}: {} for {}", got[k], nu[k]);
        }
        assert!((got[2] - lambda * nu[2]).abs() <= 1e-12, "yaw {} for λ* τz = {}", got[2], lambda * nu[2]);
        // Inside the box, and on its boundary (λ* is the largest): some rotor at a limit.
        assert!(out.iter().zip(&lo).zip(&hi).all(|((w, l), h)| *l <= *w && *w <= *h));
        let touching = out.iter().zip(&lo).zip(&hi).any(|((w, l), h)| (w - l).abs() < 1e-6 || (h - w).abs() < 1e-6);
        assert!(touching, "{out:?}");
    }

    /// λ* against a literal bisection on the feasibility of `W₀ + λ W_z`.
    #[test]
    fn the_scaling_is_the_largest_feasible_one_by_bisection() {
        let (rows, _) = hexarotor_rows();
        let (lo, hi) = (vec![900.0; 6], vec![520.0_f64.powi(2); 6]);
        let mut out = vec![0.0; 6];
        let mut seen_partial = 0;
        for k in 0..200 {
            let s = k as f64 / 200.0;
            let nu = [0.8 * (7.0 * s).sin(), 0.8 * (5.0 * s).cos(), 2.0 * (3.0 * s).sin(), 40.0 + 30.0 * s];
            let lambda = allocate_yaw_last(&rows, &nu, &lo, &hi, &mut out);
            let feasible = |l: f64| {
                rows.iter().zip(&lo).zip(&hi).all(|((r, lo), hi)| {
                    let w = r[0] * nu[0] + r[1] * nu[1] + r[3] * nu[3] + l * r[2] * nu[2];
                    *lo <= w && w <= *hi
                })
            };
            if !feasible(0.0) {
                assert_eq!(lambda, 0.0);
                continue;
            }
            let (mut a, mut b) = (0.0, 1.0);
            if feasible(1.0) {
                a = 1.0;
            } else {
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if feasible(m) {
                        a = m
                    } else {
                        b = m
                    }
                }
                seen_partial += 1;
            }
            assert!((lambda - a).abs() < 1e-9, "s = {s}: λ* = {lambda}, bisection {a}");
        }
        assert!(seen_partial > 10, "the sweep must exercise partial scalings ({seen_partial})");
    }

    #[test]
    fn when_roll_pitch_and_thrust_alone_clip_yaw_is_dropped_and_the_rest_clipped() {
        let (rows, _) = hexarotor_rows();
        let nu = [40.0, 0.0, 0.2, 59.0];
        let (lo, hi) = (vec![0.0; 6], vec![450.0_f64.powi(2); 6]);
        let base = |r: &[f64; 4]| r[0] * nu[0] + r[1] * nu[1] + r[3] * nu[3];
        assert!(rows.iter().any(|r| base(r) < 0.0), "the case needs W₀ outside the box");
        let mut out = vec![0.0; 6];
        assert_eq!(allocate_yaw_last(&rows, &nu, &lo, &hi, &mut out), 0.0);
        for ((o, r), h) in out.iter().zip(&rows).zip(&hi) {
            let w0 = r[0] * nu[0] + r[1] * nu[1] + r[3] * nu[3];
            assert_eq!(*o, w0.clamp(0.0, *h));
        }
    }
}
