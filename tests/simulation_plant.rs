//! The plant integrator (RKMK4 on SO(3) × R⁹) against the literal equations (1):
//! orthonormality by construction, conservation laws, and the order of convergence.

use nalgebra::{Matrix3, Vector3};
use rotor_ftc::geometry::{exp_so3, hat};
use rotor_ftc::identification::RigidBodyModel;
use rotor_ftc::simulation::world::plant::{derivative, rkmk4_step, Disturbance, State, Wrench, GRAVITY};

fn s900() -> RigidBodyModel {
    RigidBodyModel::new(6.05, Matrix3::from_diagonal(&Vector3::new(0.226249, 0.224466, 0.354769))).unwrap()
}

/// A strongly asymmetric body with a full (non-diagonal) inertia.
fn lopsided() -> RigidBodyModel {
    let j = Matrix3::new(0.30, 0.02, -0.01, 0.02, 0.12, 0.015, -0.01, 0.015, 0.45);
    RigidBodyModel::new(2.0, j).unwrap()
}

fn tumbling(omega: Vector3<f64>) -> State {
    State {
        position: Vector3::zeros(),
        velocity: Vector3::new(1.0, -2.0, 0.5),
        attitude: exp_so3(&Vector3::new(0.3, -0.4, 1.1)),
        angular_velocity: omega,
    }
}

fn orthonormality_error(r: &Matrix3<f64>) -> f64 {
    (r.transpose() * r - Matrix3::identity()).abs().max()
}

fn run(body: &RigidBodyModel, x0: &State, w: &Wrench, d: &Disturbance, h: f64, t: f64) -> State {
    let steps = (t / h).round() as usize;
    let mut x = *x0;
    for _ in 0..steps {
        x = rkmk4_step(body, &x, w, w, d, h);
    }
    x
}

/// World angular momentum `L = R M ω` of a torque-free body.
fn momentum(body: &RigidBodyModel, x: &State) -> Vector3<f64> {
    x.attitude * (body.inertia() * x.angular_velocity)
}

/// R stays on SO(3) to 1e-12 over 10 simulated minutes at 1 kHz (600 000 steps) of a
/// fast tumble about no principal axis, without any re-orthonormalisation.
#[test]
fn attitude_stays_orthonormal_for_ten_minutes() {
    let body = lopsided();
    let x0 = tumbling(Vector3::new(1.5, -3.0, 2.0));
    let mut x = x0;
    let mut worst = 0.0f64;
    for k in 0..600_000 {
        x = rkmk4_step(&body, &x, &Wrench::default(), &Wrench::default(), &Disturbance::default(), 1e-3);
        if k % 1000 == 0 {
            worst = worst.max(orthonormality_error(&x.attitude));
        }
    }
    worst = worst.max(orthonormality_error(&x.attitude));
    eprintln!("max |RᵀR − I| over 600 000 steps: {worst:e}");
    assert!(worst < 1e-12, "|RᵀR − I| reached {worst:e}");
    assert!((x.attitude.determinant() - 1.0).abs() < 1e-12);
}

/// Torque-free rotation: world angular momentum and kinetic energy are conserved; the
/// drift over 10 s at 1 kHz is at the level of the method's O(h⁴) error.
#[test]
fn torque_free_rotation_conserves_angular_momentum_and_energy() {
    let body = lopsided();
    let x0 = tumbling(Vector3::new(1.5, -3.0, 2.0));
    let l0 = momentum(&body, &x0);
    let e0 = 0.5 * x0.angular_velocity.dot(&(body.inertia() * x0.angular_velocity));
    let x = run(&body, &x0, &Wrench { torque: Vector3::zeros(), thrust: 0.0 }, &Disturbance::default(), 1e-3, 10.0);
    let l = momentum(&body, &x);
    let e = 0.5 * x.angular_velocity.dot(&(body.inertia() * x.angular_velocity));
    let rel_l = (l - l0).norm() / l0.norm();
    let rel_e = (e - e0).abs() / e0;
    eprintln!("10 s at 1 kHz: |ΔL|/|L| = {rel_l:e}, |ΔE|/E = {rel_e:e}");
    assert!(rel_l < 1e-9, "|ΔL|/|L| = {rel_l:e}");
    assert!(rel_e < 1e-9, "|ΔE|/E = {rel_e:e}");
}

/// The momentum drift falls by 2⁴ = 16 when the step halves (fourth order): the
/// ratio of drifts at h = 8 ms and 4 ms lies in [12, 20].
#[test]
fn angular_momentum_drift_is_fourth_order() {
    let body = lopsided();
    let x0 = tumbling(Vector3::new(1.5, -3.0, 2.0));
    let l0 = momentum(&body, &x0);
    let drift = |h: f64| {
        let x = run(&body, &x0, &Wrench::default(), &Disturbance::default(), h, 4.0);
        (momentum(&body, &x) - l0).norm() / l0.norm()
    };
    let (coarse, fine) = (drift(8e-3), drift(4e-3));
    let ratio = coarse / fine;
    eprintln!("momentum drift: {coarse:e} (8 ms), {fine:e} (4 ms), ratio {ratio}");
    assert!((12.0..=20.0).contains(&ratio), "drift {coarse:e} → {fine:e}, ratio {ratio}");
}

/// The literal equations (1) integrated by a reference method: classical RK4 on the
/// 18 numbers (p, v, R, ω) with `Ṙ = R ω^` as a matrix ODE, at a tiny step (R drifts
/// off SO(3) only by O(h⁴), negligible at 1e-5 s over 2 s).
fn reference_solution(body: &RigidBodyModel, x0: &State, w: &Wrench, d: &Disturbance, h: f64, t: f64) -> State {
    let f = |x: &State| {
        let (dp, dv, om, dw) = derivative(body, x, w, d);
        (dp, dv, x.attitude * hat(&om), dw)
    };
    let add = |x: &State, k: &(Vector3<f64>, Vector3<f64>, Matrix3<f64>, Vector3<f64>), s: f64| State {
        position: x.position + k.0 * s,
        velocity: x.velocity + k.1 * s,
        attitude: x.attitude + k.2 * s,
        angular_velocity: x.angular_velocity + k.3 * s,
    };
    let mut x = *x0;
    for _ in 0..(t / h).round() as usize {
        let k1 = f(&x);
        let k2 = f(&add(&x, &k1, h / 2.0));
        let k3 = f(&add(&x, &k2, h / 2.0));
        let k4 = f(&add(&x, &k3, h));
        x = State {
            position: x.position + (k1.0 + (k2.0 + k3.0) * 2.0 + k4.0) * (h / 6.0),
            velocity: x.velocity + (k1.1 + (k2.1 + k3.1) * 2.0 + k4.1) * (h / 6.0),
            attitude: x.attitude + (k1.2 + (k2.2 + k3.2) * 2.0 + k4.2) * (h / 6.0),
            angular_velocity: x.angular_velocity + (k1.3 + (k2.3 + k3.3) * 2.0 + k4.3) * (h / 6.0),
        };
    }
    x
}

fn distance(a: &State, b: &State) -> f64 {
    [
        (a.position - b.position).amax(),
        (a.velocity - b.velocity).amax(),
        (a.attitude - b.attitude).amax(),
        (a.angular_velocity - b.angular_velocity).amax(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// With thrust, torque and disturbances all acting, RKMK4 at 1 kHz agrees with the
/// literal equations (1) solved at 1e-5 s, and its error falls by about 16 per halving
/// of the step (order 4 in every state, including R).
#[test]
fn rkmk4_matches_the_literal_equations_with_fourth_order_convergence() {
    let body = s900();
    let x0 = tumbling(Vector3::new(0.8, -1.2, 0.6));
    let w = Wrench { torque: Vector3::new(0.3, -0.2, 0.05), thrust: 0.9 * body.mass() * GRAVITY };
    let d = Disturbance { force: Vector3::new(1.0, 0.5, -2.0), torque: Vector3::new(0.01, 0.0, -0.02) };
    let t = 2.0;
    let truth = reference_solution(&body, &x0, &w, &d, 1e-5, t);
    let err = |h: f64| distance(&run(&body, &x0, &w, &d, h, t), &truth);
    let (e1, e2, e3) = (err(1e-3), err(2e-2), err(1e-2));
    assert!(e1 < 1e-9, "error at 1 ms: {e1:e}");
    let ratio = e2 / e3;
    eprintln!("max state error vs literal (1): {e1:e} (1 ms), {e2:e} (20 ms), {e3:e} (10 ms), ratio {ratio}");
    assert!((12.0..=20.0).contains(&ratio), "errors {e2:e} (20 ms), {e3:e} (10 ms): ratio {ratio}");
}

/// A wrench that changes linearly over the step is integrated as such: a torque ramp
/// from 0 to τ about a principal axis gives ω(h) = τ h / (2 J) exactly.
#[test]
fn wrench_is_interpolated_linearly_over_the_step() {
    let body = s900();
    let x0 = State::at_rest(Vector3::zeros());
    let w0 = Wrench { torque: Vector3::zeros(), thrust: 0.0 };
    let w1 = Wrench { torque: Vector3::new(0.0, 0.0, 2.0), thrust: 0.0 };
    let h = 1e-3;
    let x = rkmk4_step(&body, &x0, &w0, &w1, &Disturbance::default(), h);
    let expected = 2.0 * h / (2.0 * body.inertia()[(2, 2)]);
    assert!(
        (x.angular_velocity.z - expected).abs() < 1e-15 * expected.max(1.0),
        "{} vs {expected}",
        x.angular_velocity.z
    );
}
