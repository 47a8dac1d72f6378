//! The reference attitude of the geometric controller: the attitude a thrust direction
//! and a heading make (step 2 of [`super::controller`]) and its flatness feed-forward
//! `(Ω_d, Ω̇_d)` from a reference's acceleration, jerk and snap; the full-attitude law
//! and the reduced-attitude law ([`super::reduced_attitude`]) both use them.

use nalgebra::{Matrix3, Vector3};

use super::trajectory::ReferencePoint;
use crate::geometry::GRAVITY;

/// The attitude of step 2 of the module docs: `b₃ ∥ f`, heading from `yaw`.
/// A zero `f` counts as `e₃`; `b₃ ∥ b₁c` (a 90° tilt towards the heading) uses
/// `b₁c = (−sin ψ, cos ψ, 0)` instead.
pub fn attitude_from_thrust_direction(f: &Vector3<f64>, yaw: f64) -> Matrix3<f64> {
    let norm = f.norm();
    let b3 = if norm > 1e-9 { f / norm } else { Vector3::z() };
    let (s, c) = yaw.sin_cos();
    let mut b2 = b3.cross(&Vector3::new(c, s, 0.0));
    if b2.norm() < 1e-9 {
        b2 = b3.cross(&Vector3::new(-s, c, 0.0));
    }
    let b2 = b2.normalize();
    let b1 = b2.cross(&b3);
    Matrix3::from_columns(&[b1, b2, b3])
}

/// A unit vector `x = w/|w|` and its first two time derivatives from those of `w`:
/// `ẋ = P ẇ / |w|`, `ẍ = (P ẅ − x (ẋ·ẇ)) / |w| − 2 ẋ (x·ẇ) / |w|`, `P = I − x xᵀ`.
fn normalized_with_derivatives(
    w: &Vector3<f64>,
    w_dot: &Vector3<f64>,
    w_ddot: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let n = w.norm();
    let x = w / n;
    let project = |v: &Vector3<f64>| v - x * x.dot(v);
    let x_dot = project(w_dot) / n;
    let x_ddot = (project(w_ddot) - x * x_dot.dot(w_dot)) / n - x_dot * (2.0 * x.dot(w_dot) / n);
    (x, x_dot, x_ddot)
}

/// Flatness feedforward `(Ω_d, Ω̇_d)` of a target (module docs): the exact first and
/// second derivatives of the reference attitude `R_r(t) = [b₁ b₂ b₃]` built as in
/// [`attitude_from_thrust_direction`] from `f = g e₃ − a_r` with `ḟ = −j`, `f̈ = −s`
/// and a constant yaw, then `Ω = (b₃·ḃ₂, b₁·ḃ₃, b₂·ḃ₁)` (the entries of `R_rᵀṘ_r`) and
/// `Ω̇ = (ḃ₃·ḃ₂ + b₃·b̈₂, ḃ₁·ḃ₃ + b₁·b̈₃, ḃ₂·ḃ₁ + b₂·b̈₁)`.
pub fn feedforward_rates(target: &ReferencePoint) -> (Vector3<f64>, Vector3<f64>) {
    let f = Vector3::new(0.0, 0.0, GRAVITY) - target.acceleration;
    if (target.jerk == Vector3::zeros() && target.snap == Vector3::zeros()) || f.norm() <= 1e-9 {
        // A constant thrust direction (or none: free fall, where the attitude of step 2
        // is the fixed e₃ one) gives a constant reference attitude.
        return (Vector3::zeros(), Vector3::zeros());
    }
    let (b3, b3_dot, b3_ddot) = normalized_with_derivatives(&f, &-target.jerk, &-target.snap);
    let (s, c) = target.yaw.sin_cos();
    let mut heading = Vector3::new(c, s, 0.0);
    if b3.cross(&heading).norm() < 1e-9 {
        heading = Vector3::new(-s, c, 0.0);
    }
    let (b2, b2_dot, b2_ddot) =
        normalized_with_derivatives(&b3.cross(&heading), &b3_dot.cross(&heading), &b3_ddot.cross(&heading));
    let b1 = b2.cross(&b3);
    let b1_dot = b2_dot.cross(&b3) + b2.cross(&b3_dot);
    let b1_ddot = b2_ddot.cross(&b3) + b2_dot.cross(&b3_dot) * 2.0 + b2.cross(&b3_ddot);
    let omega = Vector3::new(b3.dot(&b2_dot), b1.dot(&b3_dot), b2.dot(&b1_dot));
    let omega_dot = Vector3::new(
        b3_dot.dot(&b2_dot) + b3.dot(&b2_ddot),
        b1_dot.dot(&b3_dot) + b1.dot(&b3_ddot),
        b2_dot.dot(&b1_dot) + b2.dot(&b1_ddot),
    );
    (omega, omega_dot)
}
