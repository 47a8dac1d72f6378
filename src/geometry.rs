//! Small fixed-size geometry on SO(3): the hat map of eq. (2), its inverse, and
//! the exponential map used to keep rotation matrices on SO(3) by construction.

use nalgebra::{Matrix3, Vector3};

/// Standard gravity `g` of eq. (1), m/s², along world `+z` (which points down).
pub const GRAVITY: f64 = 9.80665;

/// The hat map of eq. (2): `hat(w) * u == w.cross(u)` for every `u`.
pub fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// The inverse of [`hat`] on skew-symmetric matrices: `vee(hat(w)) == w`.
/// For a matrix that is not skew-symmetric it returns the vee of its skew part.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(0.5 * (m[(2, 1)] - m[(1, 2)]), 0.5 * (m[(0, 2)] - m[(2, 0)]), 0.5 * (m[(1, 0)] - m[(0, 1)]))
}

/// Rodrigues' formula: `exp(hat(phi))`, a rotation by `|phi|` about `phi`.
///
/// Uses the Taylor series of `sin(θ)/θ` and `(1 − cos θ)/θ²` for small angles so
/// the result is orthonormal to rounding for every input.
pub fn exp_so3(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = phi.norm_squared();
    let (a, b) = if theta2 < 1e-8 {
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        let theta = theta2.sqrt();
        (theta.sin() / theta, (1.0 - theta.cos()) / theta2)
    };
    let k = hat(phi);
    Matrix3::identity() + k * a + k * k * b
}

/// Angle of the rotation `R` (0 to π), from its trace, clamped against rounding.
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn hat_is_cross_product_and_vee_inverts_it() {
        let w = Vector3::new(0.3, -1.2, 2.5);
        let u = Vector3::new(-0.7, 0.1, 0.4);
        assert_relative_eq!(hat(&w) * u, w.cross(&u), epsilon = 1e-15);
        assert_relative_eq!(vee(&hat(&w)), w, epsilon = 1e-15);
    }

    #[test]
    fn exp_so3_is_orthonormal_with_the_right_angle() {
        for phi in [Vector3::new(1e-9, 0.0, 0.0), Vector3::new(0.3, -0.2, 0.1), Vector3::new(2.0, 1.0, -1.5)] {
            let r = exp_so3(&phi);
            assert_relative_eq!(r.transpose() * r, Matrix3::identity(), epsilon = 1e-14);
            assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-14);
            assert_relative_eq!(r * phi, phi, epsilon = 1e-14);
            assert_relative_eq!(rotation_angle(&r), phi.norm(), epsilon = 1e-7);
        }
    }
}
