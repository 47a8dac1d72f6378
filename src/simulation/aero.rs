//! Rotor and body aerodynamics (`[aero]`), the model of RotorPy 3.0's
//! `Multirotor.compute_body_wrench` written in this project's FRD body frame.
//!
//! With the body air velocity `v_b = Rᵀ(v − w)` (w the wind), the body rates `ω`, rotor
//! `i` at `r_i` (its hub: the airframe's position raised by `hub_height`,
//! `r_i − h e₃`), spinning at `Ω_i`, its axis up `u = −e₃`, and the air velocity at
//! the hub `v_i = v_b + ω × r_i`:
//!
//! - parasitic (body) drag at the centre of mass: `D = −|v_b| C v_b`, `C = diag(c_Dx, c_Dy, c_Dz)`;
//! - rotor drag (H-force) at each hub: `H_i = −Ω_i K v_i`, `K = diag(k_d, k_d, k_z)`
//!   (under body rates `ω × r_i` makes it a yaw and roll/pitch damping);
//! - translational lift at each hub: `L_i = k_h (v_{i,x}² + v_{i,y}²) u`;
//! - blade flapping: `M_i = −k_flap Ω_i (v_i × u)`;
//!
//! `F = D + Σ (H_i + L_i)`, `M = Σ r_i × (H_i + L_i) + Σ M_i`. These add to the rotor
//! thrusts and drag torques of the allocation (eq. 3). RotorPy's frame is FLU, this
//! project's FRD: the two differ by the rotation `diag(1, −1, −1)`, which maps every
//! vector (force, moment, velocity, rate, position) and leaves the diagonal `C` and `K`
//! as they are; RotorPy's `e₃` (up) is `u` here. `tests/world_aero.rs` checks the
//! wrench against RotorPy's own numbers on 20 random states.
//!
//! ## Defaults
//! RotorPy's Hummingbird coefficients scaled to the paper's 6 kg, 0.9 m hexarotor in
//! `peer/rotorpy_flight.py` (same drag-to-thrust ratios; `k_flap` chosen there, the
//! Hummingbird has 0): `c_D = (0.035, 0.035, 0.07)` N/(m/s)², `k_d = 1.2·10⁻³`,
//! `k_z = 2.3·10⁻³` N/(rad/s · m/s), `k_h = 0.03` N/(m/s)², `k_flap = 10⁻⁵`
//! N·m/(rad/s · m/s), hub height 0.05 m. For another airframe the law is: body drag
//! scales with the frontal area, `(R / 0.45 m)²` with `R` the largest hub radius, and
//! the rotor terms with the thrust coefficient, `k_t / 6.5·10⁻⁵` (the ratios to thrust
//! kept).

use nalgebra::Vector3;

use crate::airframe::Airframe;

/// The aerodynamic coefficients (`[aero]`; module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroCoefficients {
    /// Body drag `(c_Dx, c_Dy, c_Dz)`, N/(m/s)².
    pub body_drag: [f64; 3],
    /// In-plane rotor drag `k_d`, N/(rad/s · m/s).
    pub rotor_drag: f64,
    /// Axial rotor drag `k_z`, N/(rad/s · m/s).
    pub rotor_drag_axial: f64,
    /// Translational lift `k_h`, N/(m/s)².
    pub translational_lift: f64,
    /// Blade flapping `k_flap`, N·m/(rad/s · m/s).
    pub flapping: f64,
    /// Hub height above the centre of mass, m.
    pub hub_height: f64,
}

impl AeroCoefficients {
    /// The paper hexarotor's coefficients (module docs).
    pub const PAPER_HEXAROTOR: AeroCoefficients = AeroCoefficients {
        body_drag: [0.035, 0.035, 0.07],
        rotor_drag: 1.2e-3,
        rotor_drag_axial: 2.3e-3,
        translational_lift: 0.03,
        flapping: 1e-5,
        hub_height: 0.05,
    };

    /// The defaults for `airframe` by the scaling law of the module docs.
    pub fn defaults_for(airframe: &Airframe) -> AeroCoefficients {
        let p = Self::PAPER_HEXAROTOR;
        let rotors = airframe.rotors();
        let radius = rotors.iter().map(|r| r.position.xy().norm()).fold(0.0, f64::max);
        let kt = rotors.iter().map(|r| r.thrust_coefficient).sum::<f64>() / rotors.len().max(1) as f64;
        let (area, thrust) = ((radius / 0.45).powi(2), kt / 6.5e-5);
        AeroCoefficients {
            body_drag: p.body_drag.map(|c| c * area),
            rotor_drag: p.rotor_drag * thrust,
            rotor_drag_axial: p.rotor_drag_axial * thrust,
            translational_lift: p.translational_lift * thrust,
            flapping: p.flapping * thrust,
            hub_height: p.hub_height,
        }
    }
}

/// The aerodynamic force (body, N) and moment (body, N·m) of the module docs, for body air
/// velocity `airspeed` (FRD, m/s), body rates `rates` (rad/s), rotor positions
/// `positions` (FRD about the centre of mass, before the hub height) and speeds
/// `speeds` (rad/s). Allocation-free.
pub fn aero_wrench(
    c: &AeroCoefficients,
    airspeed: &Vector3<f64>,
    rates: &Vector3<f64>,
    positions: &[Vector3<f64>],
    speeds: &[f64],
) -> (Vector3<f64>, Vector3<f64>) {
    let up = Vector3::new(0.0, 0.0, -1.0);
    let mut force = -airspeed.norm() * airspeed.component_mul(&Vector3::from(c.body_drag));
    let mut moment = Vector3::zeros();
    let k = Vector3::new(c.rotor_drag, c.rotor_drag, c.rotor_drag_axial);
    for (p, &omega) in positions.iter().zip(speeds) {
        let hub = p + up * c.hub_height;
        let local = airspeed + rates.cross(&hub);
        let h = -omega * local.component_mul(&k);
        let lift = up * (c.translational_lift * (local.x * local.x + local.y * local.y));
        let f = h + lift;
        force += f;
        moment += hub.cross(&f) - local.cross(&up) * (c.flapping * omega);
    }
    (force, moment)
}
