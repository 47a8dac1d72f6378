//! The identification model, eqs. (6)–(7): the rotational and translational dynamics
//! of model (1) written as a system linear in the unknown wrench `χ = (τ, T)`,
//!
//! ```math
//! \dot x = a(y)\,\chi + b(y), \qquad x = (\omega, v) \in \mathbb R^6,\ \chi = (\tau, T) \in \mathbb R^4,
//! ```
//!
//! ```math
//! a(y) = \begin{bmatrix} M^{-1} & 0 \\ 0 & -\tfrac1m R e_3 \end{bmatrix},\qquad
//! b(y) = \begin{bmatrix} -M^{-1} \hat\omega M \omega \\ g e_3 \end{bmatrix},
//! ```
//!
//! with `ω` the body rates (FRD), `v` the world velocity (z down), `R` body → world,
//! all taken from the measurement `y` (the paper's remark after eq. 11).
//!
//! This file is the only place where eqs. (6)–(7) are written down: the fast
//! identifier, the literal reference and the tests' synthetic plants all call it.

use nalgebra::{Matrix3, SMatrix, Vector3, Vector4, Vector6};
use thiserror::Error;

use crate::airframe::Airframe;
use crate::geometry::hat;

pub use crate::geometry::GRAVITY;

/// Why the identification model could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// The airframe has no mass; eq. (7) divides by it.
    #[error("airframe `{airframe}`: `mass` is missing; identification needs the mass in kg (eq. 7)")]
    MissingMass {
        /// Airframe name.
        airframe: String,
    },
    /// The airframe has no inertia; eq. (7) needs `M⁻¹`.
    #[error("airframe `{airframe}`: `inertia` is missing; identification needs the inertia in kg m^2 (eq. 7)")]
    MissingInertia {
        /// Airframe name.
        airframe: String,
    },
    /// Mass not finite and positive, or inertia not symmetric positive definite.
    #[error("identification model: {field}: expected {expected}")]
    BadParameter {
        /// `mass` or `inertia`.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
}

/// The rigid body of eqs. (6)–(7): mass `m` and inertia `M` (and `M⁻¹`, kept).
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyModel {
    mass: f64,
    inertia: Matrix3<f64>,
    inertia_inverse: Matrix3<f64>,
}

/// `a(y)` of eq. (7): `blockdiag(M⁻¹, −R e₃/m)`, a 6×4 matrix with only 12 entries
/// that can be non-zero, stored as its two blocks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regressor {
    /// `M⁻¹`: how the torque `τ` drives `ω̇`.
    pub inertia_inverse: Matrix3<f64>,
    /// `−R e₃ / m`: how the thrust `T` drives `v̇` (world frame, z down).
    pub thrust_column: Vector3<f64>,
}

impl Regressor {
    /// The dense 6×4 matrix `a(y)`.
    pub fn dense(&self) -> SMatrix<f64, 6, 4> {
        let mut a = SMatrix::<f64, 6, 4>::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.inertia_inverse);
        a.fixed_view_mut::<3, 1>(3, 3).copy_from(&self.thrust_column);
        a
    }

    /// `a(y) χ`.
    pub fn apply(&self, chi: &Vector4<f64>) -> Vector6<f64> {
        let w = self.inertia_inverse * chi.fixed_rows::<3>(0);
        let f = self.thrust_column * chi[3];
        Vector6::new(w.x, w.y, w.z, f.x, f.y, f.z)
    }

    /// `(1 − s) a + s b`, entrywise (the regressor between two samples).
    pub fn lerp(&self, other: &Regressor, s: f64) -> Regressor {
        Regressor {
            inertia_inverse: self.inertia_inverse * (1.0 - s) + other.inertia_inverse * s,
            thrust_column: self.thrust_column * (1.0 - s) + other.thrust_column * s,
        }
    }
}

impl RigidBodyModel {
    /// Build from mass (kg) and inertia (kg·m², body frame). Errors unless the mass is
    /// finite and positive and the inertia symmetric positive definite.
    pub fn new(mass: f64, inertia: Matrix3<f64>) -> Result<Self, ModelError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(ModelError::BadParameter { field: "mass", expected: "a finite mass > 0 kg" });
        }
        let bad_inertia = ModelError::BadParameter {
            field: "inertia",
            expected: "a finite symmetric positive definite 3x3 matrix (kg m^2)",
        };
        let scale = inertia.abs().max();
        if !inertia.iter().all(|x| x.is_finite()) || (inertia - inertia.transpose()).abs().max() > 1e-9 * scale {
            return Err(bad_inertia);
        }
        let inertia_inverse = match inertia.cholesky() {
            Some(c) => c.inverse(),
            None => return Err(bad_inertia),
        };
        Ok(RigidBodyModel { mass, inertia, inertia_inverse })
    }

    /// Mass and inertia of an airframe; an error names the missing field.
    pub fn from_airframe(airframe: &Airframe) -> Result<Self, ModelError> {
        let mass = airframe.mass().ok_or_else(|| ModelError::MissingMass { airframe: airframe.name().into() })?;
        let inertia =
            airframe.inertia().ok_or_else(|| ModelError::MissingInertia { airframe: airframe.name().into() })?;
        RigidBodyModel::new(mass, inertia)
    }

    /// Mass `m`, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Inertia `M`, kg·m².
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }

    /// `M⁻¹`, 1/(kg·m²).
    pub fn inertia_inverse(&self) -> &Matrix3<f64> {
        &self.inertia_inverse
    }

    /// `a(y)` of eq. (7) at the measured attitude `R` (body → world).
    pub fn regressor(&self, rotation: &Matrix3<f64>) -> Regressor {
        Regressor { inertia_inverse: self.inertia_inverse, thrust_column: rotation.column(2) * (-1.0 / self.mass) }
    }

    /// `b(y)` of eq. (7) at the measured body rate `ω`: `(−M⁻¹ ω̂ M ω, g e₃)`.
    pub fn drift(&self, omega: &Vector3<f64>) -> Vector6<f64> {
        let w = -(self.inertia_inverse * (hat(omega) * (self.inertia * omega)));
        Vector6::new(w.x, w.y, w.z, 0.0, 0.0, GRAVITY)
    }

    /// The hover trim `χ₀ = (0, 0, 0, m g)`: the paper's initial estimate (after eq. 9).
    pub fn hover_wrench(&self) -> Vector4<f64> {
        Vector4::new(0.0, 0.0, 0.0, self.mass * GRAVITY)
    }

    /// The right-hand side of eq. (6) without disturbances, `a χ + b`, at the state
    /// `(ω, v)` with attitude `R` (the velocity does not enter).
    pub fn state_derivative(&self, omega: &Vector3<f64>, rotation: &Matrix3<f64>, chi: &Vector4<f64>) -> Vector6<f64> {
        self.regressor(rotation).apply(chi) + self.drift(omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;
    use crate::geometry::exp_so3;
    use approx::assert_relative_eq;

    #[test]
    fn model_reproduces_newton_euler_of_model_1() {
        let model = RigidBodyModel::from_airframe(&presets::paper_hexarotor()).unwrap();
        let m = model.mass();
        let j = *model.inertia();
        let r = exp_so3(&Vector3::new(0.2, -0.4, 0.9));
        let omega = Vector3::new(0.3, -1.1, 0.5);
        let chi = Vector4::new(0.4, -0.2, 0.05, 61.0);
        let xdot = model.state_derivative(&omega, &r, &chi);
        // Euler: M ω̇ = −ω × M ω + τ; Newton (z down): m v̇ = m g e₃ − T R e₃.
        let omega_dot = j.try_inverse().unwrap() * (chi.fixed_rows::<3>(0) - omega.cross(&(j * omega)));
        let v_dot = Vector3::new(0.0, 0.0, GRAVITY) - r * Vector3::new(0.0, 0.0, chi[3] / m);
        assert_relative_eq!(xdot.fixed_rows::<3>(0).into_owned(), omega_dot, epsilon = 1e-12);
        assert_relative_eq!(xdot.fixed_rows::<3>(3).into_owned(), v_dot, epsilon = 1e-12);
        // The sparse regressor equals its dense form.
        let a = model.regressor(&r);
        assert_relative_eq!(a.dense() * chi, a.apply(&chi), epsilon = 1e-12);
        // Hover trim balances gravity at level attitude.
        let hover = model.state_derivative(&Vector3::zeros(), &Matrix3::identity(), &model.hover_wrench());
        assert_relative_eq!(hover, Vector6::zeros(), epsilon = 1e-12);
    }

    #[test]
    fn missing_mass_or_inertia_is_an_error() {
        let hex = presets::paper_hexarotor();
        let no_mass =
            Airframe::builder("bare").inertia(hex.inertia().unwrap()).rotors(hex.rotors().to_vec()).build().unwrap();
        assert!(matches!(RigidBodyModel::from_airframe(&no_mass), Err(ModelError::MissingMass { .. })));
        let no_j = Airframe::builder("bare").mass(hex.mass().unwrap()).rotors(hex.rotors().to_vec()).build().unwrap();
        assert!(matches!(RigidBodyModel::from_airframe(&no_j), Err(ModelError::MissingInertia { .. })));
        assert!(RigidBodyModel::new(f64::NAN, Matrix3::identity()).is_err());
        assert!(RigidBodyModel::new(1.0, -Matrix3::identity()).is_err());
    }
}
