//! The airframe's aerodynamic coefficients (the `[aero]` table of an airframe file), used
//! by the simulator's rotor and body aerodynamics (`crate::simulation::world::aero`, the model of
//! RotorPy 3.0's `Multirotor.compute_body_wrench`) and by anything that predicts a flight
//! (a hover spin rate in wind, a drag-limited speed).
//!
//! ## Defaults: the law and its source
//! RotorPy's AscTec Hummingbird (`rotorpy/vehicles/hummingbird_params.py`: arm 0.17 m,
//! `k_η = 5.57·10⁻⁶` N/(rad/s)², `c_D = (0.5, 0.5, 1)·10⁻²` N/(m/s)², `k_d = 1.19·10⁻⁴`,
//! `k_z = 2.32·10⁻⁴` N/(rad/s · m/s), `k_h = 3.39·10⁻³` N/(m/s)², `k_flap = 0`) scaled to the
//! paper's hexarotor (arm 0.45 m) in `peer/rotorpy_flight.py`: body drag by the frontal area,
//! `(0.45/0.17)² = 7.0`, rotor terms by about 10 (the ratio of the thrust coefficients),
//! rounded, `k_flap` set to 10⁻⁵ N·m/(rad/s · m/s) (the Hummingbird has none), hubs 0.05 m
//! above the centre of mass: [`AeroCoefficients::PAPER_HEXAROTOR`]. For any airframe
//! ([`AeroCoefficients::defaults_for`]):
//!
//! ```math
//! c_D = c_{D,\text{hex}} \left(\frac{R}{0.45\ \text{m}}\right)^2, \qquad
//! (k_d, k_z, k_h, k_\text{flap}) = (k_d, k_z, k_h, k_\text{flap})_\text{hex}\,
//! \frac{\bar k_t}{6.5\cdot 10^{-5}}, \qquad h = 0.05\ \text{m},
//! ```
//!
//! `R` the largest hub distance from the body z axis (the size: the frontal area of the
//! frame grows as its square), `k̄_t` the rotors' mean thrust coefficient (every rotor term
//! is a force per unit `Ω v`, which blade-element theory makes proportional to the thrust
//! per unit `Ω²` at the same advance ratio, so the ratios to thrust are kept). The mass does
//! not enter directly: a heavier vehicle of the same size hovers at a higher `Ω`, which
//! the rotor terms already carry through `Ω`. Any key of the file's `[aero]` table replaces
//! its default; a scenario's `[aero]` keys in turn replace the airframe's.

use super::AirframeError;
use super::Rotor;

/// Largest aerodynamic coefficient (any unit of `[aero]`).
pub const MAX_AERO: f64 = 1e3;
/// Largest hub height above (or below) the centre of mass, m.
pub const MAX_HUB_HEIGHT_M: f64 = 1.0;

/// The aerodynamic coefficients of an airframe (module docs; the wrench they give is in
/// `crate::simulation::world::aero`: `D = −|v_b| C v_b`, `H_i = −Ω_i K v_i` with
/// `K = diag(k_d, k_d, k_z)`, `L_i = k_h |v_{i,⊥}|² u`, `M_i = −k_flap Ω_i (v_i × u)`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct AeroCoefficients {
    /// Body (parasitic) drag `(c_Dx, c_Dy, c_Dz)`, N/(m/s)²: `D = −|v_b| diag(c_D) v_b`.
    pub body_drag: [f64; 3],
    /// In-plane rotor drag (the H-force coefficient) `k_d`, N/(rad/s · m/s).
    pub rotor_drag: f64,
    /// Axial rotor drag (induced inflow) `k_z`, N/(rad/s · m/s).
    pub rotor_drag_axial: f64,
    /// Translational lift `k_h`, N/(m/s)²: `L_i = k_h (v_{i,x}² + v_{i,y}²)` along the axis.
    pub translational_lift: f64,
    /// Blade flapping `k_flap`, N·m/(rad/s · m/s): `M_i = −k_flap Ω_i (v_i × u)`.
    pub flapping: f64,
    /// Hub height above the centre of mass, m (hub `i` at `r_i − h e₃`).
    pub hub_height: f64,
}

impl AeroCoefficients {
    /// The paper hexarotor's coefficients (module docs): `c_D = (0.035, 0.035, 0.07)`,
    /// `k_d = 1.2·10⁻³`, `k_z = 2.3·10⁻³`, `k_h = 0.03`, `k_flap = 10⁻⁵`, `h = 0.05` m.
    pub const PAPER_HEXAROTOR: AeroCoefficients = AeroCoefficients {
        body_drag: [0.035, 0.035, 0.07],
        rotor_drag: 1.2e-3,
        rotor_drag_axial: 2.3e-3,
        translational_lift: 0.03,
        flapping: 1e-5,
        hub_height: 0.05,
    };
    /// The hub radius of [`AeroCoefficients::PAPER_HEXAROTOR`], m.
    pub const REFERENCE_RADIUS_M: f64 = 0.45;
    /// The thrust coefficient of [`AeroCoefficients::PAPER_HEXAROTOR`], N/(rad/s)².
    pub const REFERENCE_THRUST_COEFFICIENT: f64 = 6.5e-5;

    /// The defaults for an airframe with these rotors, by the law of the module docs:
    /// body drag × `(R/0.45 m)²`, rotor terms × `k̄_t/6.5·10⁻⁵`.
    pub fn defaults_for(rotors: &[Rotor]) -> AeroCoefficients {
        let p = Self::PAPER_HEXAROTOR;
        let radius = rotors.iter().map(|r| r.position.xy().norm()).fold(0.0, f64::max);
        let kt = rotors.iter().map(|r| r.thrust_coefficient).sum::<f64>() / rotors.len().max(1) as f64;
        let area = (radius / Self::REFERENCE_RADIUS_M).powi(2);
        let thrust = kt / Self::REFERENCE_THRUST_COEFFICIENT;
        AeroCoefficients {
            body_drag: p.body_drag.map(|c| c * area),
            rotor_drag: p.rotor_drag * thrust,
            rotor_drag_axial: p.rotor_drag_axial * thrust,
            translational_lift: p.translational_lift * thrust,
            flapping: p.flapping * thrust,
            hub_height: p.hub_height,
        }
    }

    /// The coefficients as (key, value) pairs, in the order and with the names of the
    /// `[aero]` table (`body_drag` as `body_drag[1]` … `body_drag[3]`).
    pub fn entries(&self) -> [(&'static str, f64); 8] {
        [
            ("body_drag[1]", self.body_drag[0]),
            ("body_drag[2]", self.body_drag[1]),
            ("body_drag[3]", self.body_drag[2]),
            ("rotor_drag", self.rotor_drag),
            ("rotor_drag_axial", self.rotor_drag_axial),
            ("translational_lift", self.translational_lift),
            ("flapping", self.flapping),
            ("hub_height", self.hub_height),
        ]
    }

    /// Check the limits: every coefficient finite in `[0, MAX_AERO]`, the hub height finite
    /// within `±MAX_HUB_HEIGHT_M`. On failure, the key (as [`AeroCoefficients::entries`]
    /// names it) and what was expected.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        for (key, v) in self.entries() {
            if key == "hub_height" {
                if !(v.is_finite() && v.abs() <= MAX_HUB_HEIGHT_M) {
                    return Err((key, format!("a finite height within ±{MAX_HUB_HEIGHT_M} m, got {v}")));
                }
            } else if !(v.is_finite() && (0.0..=MAX_AERO).contains(&v)) {
                return Err((key, format!("a finite number >= 0 and at most {MAX_AERO}, got {v}")));
            }
        }
        Ok(())
    }

    /// [`AeroCoefficients::check`] as an [`AirframeError::Field`] of `origin`, the field
    /// spelt `` `aero.<key>` ``.
    pub fn validated(self, origin: &str) -> Result<AeroCoefficients, AirframeError> {
        self.check().map_err(|(key, e)| AirframeError::field(origin, format!("`aero.{key}`"), e))?;
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::airframe::Spin;

    fn rotor(x: f64, y: f64, kt: f64) -> Rotor {
        Rotor {
            position: Vector3::new(x, y, 0.1),
            axis: Vector3::new(0.0, 0.0, -1.0),
            spin: Spin::Ccw,
            thrust_coefficient: kt,
            torque_coefficient: 1e-6,
            min_speed: 0.0,
            max_speed: Some(600.0),
        }
    }

    /// The law by hand: twice the radius gives 4× the body drag; a mean `k_t` of
    /// 1.3·10⁻⁴ (2× the reference) doubles every rotor term; the height stays.
    #[test]
    fn defaults_scale_with_the_square_of_the_radius_and_with_the_thrust_coefficient() {
        let rotors = [rotor(0.9, 0.0, 1.0e-4), rotor(0.0, -0.5, 1.6e-4)];
        let c = AeroCoefficients::defaults_for(&rotors);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(close(c.body_drag[0], 0.14) && close(c.body_drag[1], 0.14) && close(c.body_drag[2], 0.28), "{c:?}");
        assert!(close(c.rotor_drag, 2.4e-3), "{c:?}");
        assert!(close(c.rotor_drag_axial, 4.6e-3), "{c:?}");
        assert!(close(c.translational_lift, 0.06), "{c:?}");
        assert!(close(c.flapping, 2e-5), "{c:?}");
        assert_eq!(c.hub_height, 0.05);
    }

    #[test]
    fn check_refuses_negative_non_finite_and_out_of_range_values() {
        assert!(AeroCoefficients::PAPER_HEXAROTOR.check().is_ok());
        let mut c = AeroCoefficients::PAPER_HEXAROTOR;
        c.body_drag[1] = -1e-3;
        assert_eq!(c.check().unwrap_err().0, "body_drag[2]");
        let mut c = AeroCoefficients::PAPER_HEXAROTOR;
        c.flapping = f64::NAN;
        assert_eq!(c.check().unwrap_err().0, "flapping");
        let mut c = AeroCoefficients::PAPER_HEXAROTOR;
        c.rotor_drag = 2.0 * MAX_AERO;
        assert_eq!(c.check().unwrap_err().0, "rotor_drag");
        let mut c = AeroCoefficients::PAPER_HEXAROTOR;
        c.hub_height = -0.5;
        assert!(c.check().is_ok(), "a hub below the centre of mass is allowed");
        c.hub_height = 1.5;
        assert_eq!(c.check().unwrap_err().0, "hub_height");
    }
}
