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
//! ## Coefficients
//! They belong to the airframe ([`crate::airframe::AeroCoefficients`], the `[aero]` table of
//! an airframe file, defaults from its size and thrust coefficient; the law and its source
//! are in [`crate::airframe::aero`]); a scenario's `[aero] enabled` switches them on, and
//! its other `[aero]` keys replace the airframe's.

use nalgebra::Vector3;

pub use crate::airframe::AeroCoefficients;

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
