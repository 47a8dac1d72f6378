//! The reduced-attitude law of the controller (`proofs/reduced_attitude.md`): after a
//! loss that leaves no yaw authority ([`crate::allocation::reduced`]), track the thrust
//! direction on S² and the collective thrust, and leave yaw to spin.
//!
//! With the outer loop's desired force `F` (world frame, the same bounded law as the full
//! controller, step 1 of [`super::controller`]), its direction `b₃d = F/|F|`, the measured
//! attitude `R̃` and rates `ω̃`, and `e₃` the body z axis:
//!
//! 1. the desired thrust axis in the body: `n_d = R̃ᵀ b₃d`; the attitude error
//!    `e = e₃ × n_d` (the rotation vector, `|e| = sin θ`, that takes `e₃` to `n_d`; its
//!    z entry is 0, so no yaw is asked for);
//! 2. the desired roll and pitch rates from the reference's thrust direction
//!    `b₃r = R_r e₃` ([`super::reference_attitude::feedforward_rates`]): `ḃ₃r = R_r (Ω_r × e₃)`,
//!    `ω_d = e₃ × (R̃ᵀ ḃ₃r)` (the rate normal to `e₃` that moves `e₃` at that speed);
//! 3. `τ̄_{x,y} = [M̂ (k_R e − k_Ω (ω̃ − ω_d)_{x,y}) + ω̃ × M̂ω̃]_{x,y}` with `(ω̃ − ω_d)_{x,y}`
//!    the error with its z entry set to 0 (the spin is not damped by the rotors), and
//!    `τ̄_z` not asked for;
//! 4. `W̄ = clip(Â₃⁺ (τ̄x, τ̄y, T̄))` through the 3-row right inverse of the current
//!    allocation ([`crate::allocation::reduced::reduced_pseudo_inverse`]), the yaw torque
//!    `Â_z W̄` left over.
//!
//! Position control needs no change: `F` is built in the world frame from world-frame
//! errors, so the body's spin does not enter it.

use nalgebra::{Matrix3, Vector3};

use super::reference_attitude::{attitude_from_thrust_direction, feedforward_rates};
use super::trajectory::ReferencePoint;
use crate::geometry::GRAVITY;
use crate::simulation::signals::Measurement;

/// The torque `(τ̄x, τ̄y)` of steps 1–3 of the module docs (`τ̄z = 0`, not asked for), for
/// the measurement `m`, the outer loop's desired force `force` (world), the reference
/// `target`, the model's inertia `inertia` and the gains `k_R = c_R M̂`, `k_Ω = c_Ω M̂`.
pub fn reduced_attitude_torque(
    m: &Measurement,
    force: &Vector3<f64>,
    target: &ReferencePoint,
    inertia: &Matrix3<f64>,
    attitude_gain: f64,
    rate_gain: f64,
) -> Vector3<f64> {
    let e3 = Vector3::z();
    let r = &m.attitude;
    let norm = force.norm();
    let b3d = if norm > 1e-9 { force / norm } else { e3 };
    let n_d = r.transpose() * b3d;
    let e = e3.cross(&n_d);
    // The reference's thrust axis rate, from the flatness feedforward.
    let (omega_r, _) = feedforward_rates(target);
    let r_ref = attitude_from_thrust_direction(&(Vector3::new(0.0, 0.0, GRAVITY) - target.acceleration), target.yaw);
    let b3r_dot = r_ref * omega_r.cross(&e3);
    let omega_d = e3.cross(&(r.transpose() * b3r_dot));
    let w = &m.angular_velocity;
    let mut e_w = w - omega_d;
    e_w.z = 0.0;
    let mut torque = inertia * (e * attitude_gain - e_w * rate_gain) + w.cross(&(inertia * w));
    torque.z = 0.0;
    torque
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::exp_so3;

    fn measurement(attitude: Matrix3<f64>, rates: Vector3<f64>) -> Measurement {
        Measurement {
            time: 0.0,
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            attitude,
            angular_velocity: rates,
            specific_force: Vector3::new(0.0, 0.0, -GRAVITY),
        }
    }

    /// At the relaxed hover (thrust axis along the desired force, spinning about it at any
    /// rate, J diagonal) the law asks for no torque at all; whatever the yaw angle.
    #[test]
    fn no_torque_at_the_relaxed_hover_whatever_the_yaw() {
        let j = Matrix3::from_diagonal(&Vector3::new(0.226, 0.224, 0.355));
        let target = ReferencePoint::at_rest(Vector3::zeros(), 0.0);
        let f = Vector3::new(0.0, 0.0, 6.0 * GRAVITY);
        for (yaw, spin) in [(0.0, 0.0), (1.3, -1.0), (-2.5, 3.0)] {
            let m = measurement(exp_so3(&Vector3::new(0.0, 0.0, yaw)), Vector3::new(0.0, 0.0, spin));
            let t = reduced_attitude_torque(&m, &f, &target, &j, 36.0, 9.6);
            assert!(t.norm() < 1e-12, "yaw {yaw} spin {spin}: {t}");
        }
    }

    /// A tilt about body x is corrected about body x with `k_R J sin θ` (sign: back towards
    /// the desired axis), a roll rate is damped, and the yaw torque is never asked for.
    #[test]
    fn a_tilt_is_corrected_and_a_roll_rate_damped_about_the_right_axes() {
        let j = Matrix3::from_diagonal(&Vector3::new(0.226, 0.224, 0.355));
        let target = ReferencePoint::at_rest(Vector3::zeros(), 0.0);
        let f = Vector3::new(0.0, 0.0, 6.0 * GRAVITY);
        let theta = 0.2;
        // Rolled by +θ about x: the desired axis (world z) is at −θ about body x.
        let m = measurement(exp_so3(&Vector3::new(theta, 0.0, 0.7)), Vector3::zeros());
        let t = reduced_attitude_torque(&m, &f, &target, &j, 36.0, 9.6);
        // Under a yaw of 0.7 applied after the roll the body axes are turned, so check in
        // the frame where it is a pure roll: rebuild with yaw first.
        let m0 = measurement(
            exp_so3(&Vector3::new(0.0, 0.0, 0.7)) * exp_so3(&Vector3::new(theta, 0.0, 0.0)),
            Vector3::zeros(),
        );
        let t0 = reduced_attitude_torque(&m0, &f, &target, &j, 36.0, 9.6);
        assert!((t0.x + 36.0 * 0.226 * theta.sin()).abs() < 1e-12, "{t0}");
        assert!(t0.y.abs() < 1e-12 && t0.z == 0.0 && t.z == 0.0);
        let m1 = measurement(Matrix3::identity(), Vector3::new(0.5, 0.0, 2.0));
        let t1 = reduced_attitude_torque(&m1, &f, &target, &j, 36.0, 9.6);
        // −k_Ω J p plus the gyroscopic ω × Jω = (0, p r (Jx − Jz), 0).
        assert!((t1.x + 9.6 * 0.226 * 0.5).abs() < 1e-12, "{t1}");
        assert!((t1.y - 0.5 * 2.0 * (0.226 - 0.355)).abs() < 1e-12, "{t1}");
    }

    /// The eigenvalues of the linearised tilt loop (`proofs/reduced_attitude.md`, 3a):
    /// `λ = μ − i r`, `μ² + (c_Ω − i r) μ + c_R = 0`, have negative real parts at every spin
    /// rate; and the nonlinear law, flown on the rigid body (Euler's equation, exact inertia)
    /// from a 0.3 rad tilt while spinning, brings the thrust axis back to the vertical at the
    /// rate the slowest eigenvalue predicts (slower the faster the spin: `Re λ` = −4.8 at
    /// rest, −0.60 at 20 rad/s).
    #[test]
    fn the_tilt_loop_is_stable_at_every_spin_rate() {
        let (c_r, c_w) = (36.0, 9.6);
        let slowest = |r: f64| {
            // Roots of μ² + β μ + c_R with β = c_Ω − i r, in complex arithmetic by hand.
            let (br, bi) = (c_w, -r);
            let (dr, di) = ((br * br - bi * bi) / 4.0 - c_r, br * bi / 2.0);
            let m = (dr * dr + di * di).sqrt();
            let sr = ((m + dr) / 2.0).sqrt();
            -br / 2.0 + sr
        };
        for r in [0.0, 0.5, 1.0, 5.0, 20.0, 100.0, 1000.0] {
            assert!(slowest(r) < 0.0, "r = {r}: {}", slowest(r));
        }
        let j = Matrix3::from_diagonal(&Vector3::new(0.226, 0.224, 0.355));
        let target = ReferencePoint::at_rest(Vector3::zeros(), 0.0);
        let f = Vector3::new(0.0, 0.0, 6.0 * GRAVITY);
        for spin in [0.0, 1.0, 5.0, 20.0] {
            let mut rot = exp_so3(&Vector3::new(0.3, 0.0, 0.0));
            let mut w = Vector3::new(0.0, 0.0, spin);
            let dt = 1e-4;
            let tilt = |rot: &Matrix3<f64>| rot[(2, 2)].clamp(-1.0, 1.0).acos();
            let steps = 30_000;
            for _ in 0..steps {
                let tau = reduced_attitude_torque(&measurement(rot, w), &f, &target, &j, c_r, c_w);
                let w_dot = j.try_inverse().unwrap() * (tau - w.cross(&(j * w)));
                w += w_dot * dt;
                rot *= exp_so3(&(w * dt));
            }
            let t = steps as f64 * dt;
            let bound = 0.3 * 4.0 * (slowest(spin) * t).exp();
            assert!(tilt(&rot) < bound, "spin {spin}: tilt {} after {t} s, bound {bound}", tilt(&rot));
            if spin <= 5.0 {
                assert!(tilt(&rot) < 1e-3, "spin {spin}: tilt {}", tilt(&rot));
            } else {
                // The slowest mode dominates (Re λ = −0.60 at 20 rad/s): not faster either.
                assert!(tilt(&rot) > 0.3 / 4.0 * (slowest(spin) * t).exp(), "spin {spin}: tilt {}", tilt(&rot));
            }
            assert!((w.z - spin).abs() < 0.05 * spin.max(1.0), "the spin is left alone: {}", w.z);
        }
    }
}
