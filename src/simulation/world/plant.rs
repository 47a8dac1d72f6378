//! The plant: the rigid-body equations of motion (1) of the paper,
//!
//! ```math
//! \dot p = v,\quad \dot v = g e_3 - \tfrac{T}{m} R e_3 - \tfrac{F_\Delta}{m},\quad
//! \dot R = R\hat\omega,\quad \dot\omega = M^{-1}(\tau - \tau_\Delta - \hat\omega M \omega),
//! ```
//!
//! world frame z down, body frame front-right-down, integrated with a fixed step by
//! the fourth-order Runge–Kutta–Munthe-Kaas method (RKMK4) on SO(3) × R⁹.
//!
//! ## Integration scheme
//! The attitude is written over one step as `R(t_k + s) = R_k exp(θ(s)^)` with
//! `θ(0) = 0`; then `θ̇ = dexp⁻¹_{−θ}(ω) = ω + ½ θ×ω + (1/12) θ×(θ×ω) + O(|θ|³|ω|)`
//! (the inverse right Jacobian of SO(3)), an ODE on the vector space R³. Classical RK4
//! is applied to `(p, v, ω, θ)` together, with every stage's attitude formed as
//! `R_k exp(θ_stage^)`, and the step ends with `R_{k+1} = R_k exp(θ_{k+1}^)`. This is
//! RKMK4: order 4 in every state, including `R` (the truncation of `dexp⁻¹` after the
//! `θ×(θ×ω)` term leaves an `O(h⁵)` local error, see `proofs/simulation_rkmk4.md`).
//! Since `exp` maps into SO(3) and SO(3) is closed under products, `R` stays
//! orthonormal by construction: only floating-point rounding moves it off the group,
//! and it is never re-orthonormalised.
//!
//! The wrench `(τ, T)` over a step is the linear interpolation between its values at
//! the step's two ends (the motors are advanced first, see
//! [`super::motors::Motors`]); the disturbance is held constant over the step. The
//! plant is thus fourth order for a given wrench history that is linear over each
//! step; the motors' wrench `k_t ω(t)²` is not, so the motor-to-plant coupling is
//! second order in `h` (the controller itself is a sampled-data law at the step rate).

use nalgebra::{Matrix3, Vector3};

use crate::geometry::exp_so3;

pub use crate::geometry::GRAVITY;

// The rigid body's true parameters (mass `m`, inertia `M` and `M⁻¹`) are the same
// validated type as the identifier's model of eqs. (6)–(7): one name, `RigidBodyModel`.
use crate::identification::RigidBodyModel;

/// The state of eq. (1): position `p` and velocity `v` (world, m and m/s), attitude `R`
/// (body to world) and angular velocity `ω` (body, rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// `p`, m (world, z down).
    pub position: Vector3<f64>,
    /// `v`, m/s (world).
    pub velocity: Vector3<f64>,
    /// `R ∈ SO(3)`, body (FRD) to world.
    pub attitude: Matrix3<f64>,
    /// `ω`, rad/s (body).
    pub angular_velocity: Vector3<f64>,
}

impl State {
    /// At rest at `position`, level (`R = I`).
    pub fn at_rest(position: Vector3<f64>) -> Self {
        State {
            position,
            velocity: Vector3::zeros(),
            attitude: Matrix3::identity(),
            angular_velocity: Vector3::zeros(),
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().chain(self.velocity.iter()).chain(self.angular_velocity.iter()).all(|x| x.is_finite())
            && self.attitude.iter().all(|x| x.is_finite())
    }
}

/// The control wrench of eq. (3): body torque `τ` (N·m) and thrust `T` along body `−z` (N).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// `τ`, N·m (body).
    pub torque: Vector3<f64>,
    /// `T`, N.
    pub thrust: f64,
}

impl Wrench {
    /// From `[τx, τy, τz, T]`, the row order of the allocation matrix.
    pub fn from_array(w: [f64; 4]) -> Self {
        Wrench { torque: Vector3::new(w[0], w[1], w[2]), thrust: w[3] }
    }

    /// `(1 − s) a + s b`.
    pub fn lerp(a: &Wrench, b: &Wrench, s: f64) -> Wrench {
        Wrench { torque: a.torque * (1.0 - s) + b.torque * s, thrust: a.thrust * (1.0 - s) + b.thrust * s }
    }
}

/// The disturbances `F_Δ` (world force, N) and `τ_Δ` (body torque, N·m) of eq. (1),
/// entering with a minus sign.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// `F_Δ`, N (world).
    pub force: Vector3<f64>,
    /// `τ_Δ`, N·m (body).
    pub torque: Vector3<f64>,
}

/// `v̇` of eq. (1), from the thrust axis `R e₃` (the only part of `R` it needs).
#[inline]
fn linear_acceleration(body: &RigidBodyModel, re3: &Vector3<f64>, w: &Wrench, d: &Disturbance) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, GRAVITY) - re3 * (w.thrust / body.mass()) - d.force / body.mass()
}

/// `(sin θ / θ, (1 − cos θ) / θ²)` from `θ²`, by their Taylor series below `θ² = 10⁻²`
/// (truncation below `10⁻¹⁸` relative there) and in closed form above.
#[inline]
fn rodrigues_coefficients(theta2: f64) -> (f64, f64) {
    if theta2 < 1e-2 {
        let t2 = theta2;
        let a = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0)));
        let b = 0.5 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0))));
        (a, b)
    } else {
        let t = theta2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / theta2)
    }
}

/// `R exp(θ^) e₃` without forming `exp(θ^)`: Rodrigues' formula applied to `e₃`.
#[inline]
fn thrust_axis(r: &Matrix3<f64>, theta: &Vector3<f64>) -> Vector3<f64> {
    let (a, b) = rodrigues_coefficients(theta.norm_squared());
    let e3 = Vector3::z();
    let t_e3 = theta.cross(&e3);
    r * (e3 + t_e3 * a + theta.cross(&t_e3) * b)
}

/// `ω̇` of eq. (1).
#[inline]
fn angular_acceleration(body: &RigidBodyModel, omega: &Vector3<f64>, w: &Wrench, d: &Disturbance) -> Vector3<f64> {
    body.inertia_inverse() * (w.torque - d.torque - omega.cross(&(body.inertia() * omega)))
}

/// `dexp⁻¹_{−θ}(ω)` truncated after the second-order term: `θ̇` for `R = R_k exp(θ^)`.
#[inline]
fn dexp_inv(theta: &Vector3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
    let t_w = theta.cross(omega);
    omega + t_w * 0.5 + theta.cross(&t_w) * (1.0 / 12.0)
}

/// The full right-hand side of eq. (1) at one state, with `Ṙ` returned as the body
/// rate `ω` (so that `Ṙ = R ω^`): `(ṗ, v̇, ω, ω̇)`. The literal form of the equation,
/// for tests of the integrator.
pub fn derivative(
    body: &RigidBodyModel,
    x: &State,
    w: &Wrench,
    d: &Disturbance,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    (
        x.velocity,
        linear_acceleration(body, &x.attitude.column(2).into_owned(), w, d),
        x.angular_velocity,
        angular_acceleration(body, &x.angular_velocity, w, d),
    )
}

/// One RKMK4 step of length `h` from `x`, with the wrench going linearly from `w0`
/// (at the start) to `w1` (at the end) and the disturbance `d` held (module docs).
pub fn rkmk4_step(body: &RigidBodyModel, x: &State, w0: &Wrench, w1: &Wrench, d: &Disturbance, h: f64) -> State {
    let wm = Wrench::lerp(w0, w1, 0.5);
    let (p, v, r, om) = (x.position, x.velocity, x.attitude, x.angular_velocity);

    // Stage 1 (θ = 0, R = R_k).
    let k1p = v;
    let k1v = linear_acceleration(body, &r.column(2).into_owned(), w0, d);
    let k1w = angular_acceleration(body, &om, w0, d);
    let k1t = om;

    // Stage 2.
    let t2 = k1t * (0.5 * h);
    let r2 = thrust_axis(&r, &t2);
    let v2 = v + k1v * (0.5 * h);
    let om2 = om + k1w * (0.5 * h);
    let k2p = v2;
    let k2v = linear_acceleration(body, &r2, &wm, d);
    let k2w = angular_acceleration(body, &om2, &wm, d);
    let k2t = dexp_inv(&t2, &om2);

    // Stage 3.
    let t3 = k2t * (0.5 * h);
    let r3 = thrust_axis(&r, &t3);
    let v3 = v + k2v * (0.5 * h);
    let om3 = om + k2w * (0.5 * h);
    let k3p = v3;
    let k3v = linear_acceleration(body, &r3, &wm, d);
    let k3w = angular_acceleration(body, &om3, &wm, d);
    let k3t = dexp_inv(&t3, &om3);

    // Stage 4.
    let t4 = k3t * h;
    let r4 = thrust_axis(&r, &t4);
    let v4 = v + k3v * h;
    let om4 = om + k3w * h;
    let k4p = v4;
    let k4v = linear_acceleration(body, &r4, w1, d);
    let k4w = angular_acceleration(body, &om4, w1, d);
    let k4t = dexp_inv(&t4, &om4);

    let c = h / 6.0;
    let theta = (k1t + (k2t + k3t) * 2.0 + k4t) * c;
    State {
        position: p + (k1p + (k2p + k3p) * 2.0 + k4p) * c,
        velocity: v + (k1v + (k2v + k3v) * 2.0 + k4v) * c,
        attitude: r * exp_so3(&theta),
        angular_velocity: om + (k1w + (k2w + k3w) * 2.0 + k4w) * c,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn body() -> RigidBodyModel {
        RigidBodyModel::new(6.05, Matrix3::from_diagonal(&Vector3::new(0.226249, 0.224466, 0.354769))).unwrap()
    }

    /// The series branch agrees with the closed form on both sides of the switch, and
    /// `thrust_axis` is `R exp(θ^) e₃`.
    #[test]
    fn rodrigues_coefficients_and_thrust_axis() {
        for theta2 in [1e-12, 1e-6, 0.5e-2, 0.999e-2, 1.001e-2, 0.3, 4.0] {
            let t: f64 = f64::sqrt(theta2);
            let (a, b) = rodrigues_coefficients(theta2);
            assert_relative_eq!(a, t.sin() / t, max_relative = 1e-13);
            if theta2 > 1e-6 {
                assert_relative_eq!(b, (1.0 - t.cos()) / theta2, max_relative = 1e-9);
            }
        }
        // Below the switch, against the closed form evaluated where it is accurate.
        let (_, b) = rodrigues_coefficients(0.999e-2);
        let t = 0.999e-2f64.sqrt();
        assert_relative_eq!(b, 2.0 * (t / 2.0).sin().powi(2) / (t * t), max_relative = 1e-15);
        let r = exp_so3(&Vector3::new(0.3, -0.7, 1.9));
        for theta in [Vector3::new(1e-4, -2e-4, 3e-5), Vector3::new(0.05, 0.02, -0.04), Vector3::new(1.0, 2.0, -0.5)] {
            let expected = (r * exp_so3(&theta)).column(2).into_owned();
            assert_relative_eq!(thrust_axis(&r, &theta), expected, epsilon = 1e-15);
        }
    }

    #[test]
    fn bad_bodies_are_refused() {
        assert!(RigidBodyModel::new(0.0, Matrix3::identity()).is_err());
        assert!(RigidBodyModel::new(f64::NAN, Matrix3::identity()).is_err());
        assert!(RigidBodyModel::new(1.0, -Matrix3::identity()).is_err());
    }

    /// Free fall from rest: p(t) = ½ g t² e3 exactly (RK4 is exact on polynomials of degree ≤ 4).
    #[test]
    fn free_fall_is_exact() {
        let b = body();
        let mut x = State::at_rest(Vector3::zeros());
        let w = Wrench::default();
        for _ in 0..1000 {
            x = rkmk4_step(&b, &x, &w, &w, &Disturbance::default(), 1e-3);
        }
        assert_relative_eq!(x.position, Vector3::new(0.0, 0.0, 0.5 * GRAVITY), max_relative = 1e-12);
        assert_relative_eq!(x.velocity, Vector3::new(0.0, 0.0, GRAVITY), max_relative = 1e-12);
    }

    /// Hover thrust `T = m g` with `R = I` balances gravity: nothing moves.
    #[test]
    fn hover_thrust_balances_gravity() {
        let b = body();
        let x0 = State::at_rest(Vector3::new(1.0, 2.0, -3.0));
        let w = Wrench { torque: Vector3::zeros(), thrust: b.mass() * GRAVITY };
        let mut x = x0;
        for _ in 0..10_000 {
            x = rkmk4_step(&b, &x, &w, &w, &Disturbance::default(), 1e-3);
        }
        assert_relative_eq!(x.position, x0.position, epsilon = 1e-12);
        assert_relative_eq!(x.attitude, Matrix3::identity(), epsilon = 1e-15);
    }

    /// A constant body rate about a fixed axis (no torque, principal axis) is integrated
    /// exactly: R(t) = exp(t ω^).
    #[test]
    fn rotation_about_a_principal_axis_is_exact() {
        let b = body();
        let om = Vector3::new(0.0, 0.0, 2.0);
        let mut x = State { angular_velocity: om, ..State::at_rest(Vector3::zeros()) };
        for _ in 0..1000 {
            x = rkmk4_step(&b, &x, &Wrench::default(), &Wrench::default(), &Disturbance::default(), 1e-3);
        }
        assert_relative_eq!(x.attitude, exp_so3(&(om * 1.0)), epsilon = 1e-12);
    }
}
