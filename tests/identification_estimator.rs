//! The identifier on synthetic, noise-free data from model (6) with a known wrench.

mod identification_support;

use identification_support::{hexarotor_model, Plant};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector4, Vector6};
use rotor_ftc::geometry::exp_so3;
use rotor_ftc::identification::estimator::implicit_step;
use rotor_ftc::identification::{IdentificationError, Identifier, RiccatiParams, StructuredRiccati, GRAVITY};

const DT: f64 = 1e-3;

type Trace = Vec<(f64, Vector4<f64>, Vector4<f64>)>;

/// Run the identifier on the plant driven by `chi(t)` for `seconds`; return (t, χ̂, χ).
fn run(chi: impl Fn(f64) -> Vector4<f64>, seconds: f64) -> (Trace, Identifier) {
    let mut plant = Plant::hexarotor();
    let mut id = Identifier::new(hexarotor_model(), RiccatiParams::default()).unwrap();
    id.step(DT, &plant.omega, &plant.velocity, &plant.rotation).unwrap();
    let steps = (seconds / DT).round() as usize;
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t0 = k as f64 * DT;
        let c = chi(t0 + 0.5 * DT);
        plant.advance(DT, &c, 10);
        let est = *id.step(DT, &plant.omega, &plant.velocity, &plant.rotation).unwrap();
        out.push((t0 + DT, Vector4::from(est), c));
    }
    (out, id)
}

/// Last time at which component `i`'s error is above `fraction` of `reference`.
fn settling_time(out: &[(f64, Vector4<f64>, Vector4<f64>)], i: usize, fraction: f64, reference: f64) -> f64 {
    out.iter().filter(|(_, e, c)| (e[i] - c[i]).abs() > fraction * reference).map(|s| s.0).fold(0.0, f64::max)
}

fn wrench() -> Vector4<f64> {
    Vector4::new(0.05, -0.03, 0.02, 0.9 * hexarotor_model().mass() * GRAVITY)
}

#[test]
fn constant_wrench_is_recovered_from_noise_free_data() {
    let chi = wrench();
    let (out, _) = run(|_| chi, 5.0);
    let trim = hexarotor_model().hover_wrench();
    for i in 0..4 {
        let e0 = (trim[i] - chi[i]).abs();
        let t_e = settling_time(&out, i, (-1.0f64).exp(), e0);
        let t_100 = settling_time(&out, i, 1e-2, e0);
        eprintln!("component {i}: error below e^-1 after {t_e:.3} s, below 1 % after {t_100:.3} s");
        assert!(t_e <= 0.05, "component {i}: 1/e time {t_e} s");
        assert!(t_100 <= 0.2, "component {i}: 1 % time {t_100} s");
    }
    let (_, last, c) = out.last().unwrap();
    let err = last - c;
    assert!(err.fixed_rows::<3>(0).abs().max() < 1e-6, "torque error after 5 s: {err:?} N m");
    assert!(err[3].abs() < 1e-3, "thrust error after 5 s: {} N", err[3]);
}

#[test]
fn tail_decay_matches_the_slow_poles_of_the_error_dynamics() {
    // Past the first transient each torque error decays like exp(−t/τ); τ is the slow
    // mode of that channel in ė = (F − Σ⁻¹HᵀH) e (M is diagonal, so the channels are
    // decoupled), computed here from the rebuilt Σ at the middle of the window.
    let chi = wrench();
    let (out, _) = run(|_| chi, 2.6);
    let err = |t: f64, i: usize| {
        let k = (t / DT).round() as usize - 1;
        (out[k].1[i] - out[k].2[i]).abs()
    };
    let mut observed: Vec<f64> = (0..3).map(|i| 0.2 / (err(2.4, i) / err(2.6, i)).ln()).collect();
    let (_, id) = run(|_| chi, 2.5);
    let sigma = id.riccati().sigma();
    let mut f = SMatrix::<f64, 10, 10>::zeros();
    f.fixed_view_mut::<3, 3>(0, 6).copy_from(&hexarotor_model().inertia().try_inverse().unwrap());
    let gain = sigma.try_inverse().unwrap().fixed_columns::<6>(0).into_owned();
    let mut closed = f;
    closed.fixed_view_mut::<10, 6>(0, 0).copy_from(&(f.fixed_columns::<6>(0) - gain));
    // Rotational block only (ω and τ), where a = M⁻¹ does not rotate.
    let idx = [0, 1, 2, 6, 7, 8];
    let rot = SMatrix::<f64, 6, 6>::from_fn(|i, j| closed[(idx[i], idx[j])]);
    let mut rates: Vec<f64> = rot.complex_eigenvalues().iter().map(|l| -l.re).collect();
    rates.sort_by(|a, b| a.total_cmp(b));
    eprintln!("error-dynamics poles of the rotational block (1/s): {rates:?}");
    let mut poles: Vec<f64> = rates[..3].iter().map(|r| 1.0 / r).collect();
    observed.sort_by(|a, b| a.total_cmp(b));
    poles.sort_by(|a, b| a.total_cmp(b));
    eprintln!("torque tail time constants: observed {observed:?} s, slow poles {poles:?} s");
    assert!(rates[3] > 1e6, "the fast poles are the stiff ones: {rates:?}");
    for (o, p) in observed.iter().zip(&poles) {
        assert!((o - p).abs() < 0.03 * p, "observed {o} s, pole {p} s");
    }
}

#[test]
fn a_step_in_the_wrench_is_tracked() {
    // Near hover, then a fault: thrust drops by 20 % and torques appear.
    let mg = hexarotor_model().mass() * GRAVITY;
    let before = Vector4::new(0.0, 0.0, 0.0, mg);
    let after = Vector4::new(0.02, -0.015, -0.01, 0.8 * mg);
    let t_fault = 2.5;
    let (out, _) = run(|t| if t < t_fault { before } else { after }, 6.0);
    // Bounds from the slow poles: ≈ 0.33 s (yaw), 0.26 s (roll, pitch), ≈ 0.85 s (thrust).
    // Within 1/e by t_e, within `frac` by t_1, and at the end (3.5 s after the step,
    // 4 thrust time constants: e⁻⁴ ≈ 2 %) within `end` of the jump.
    let (t_e, frac, t_1, end) =
        ([0.4, 0.4, 0.4, 1.0], [1e-2, 1e-2, 1e-2, 1e-1], [2.0, 2.0, 2.0, 2.5], [1e-3, 1e-3, 1e-3, 3e-2]);
    for i in 0..4 {
        let jump = (after[i] - before[i]).abs().max(1e-2);
        let pre: Vec<_> = out.iter().filter(|s| s.0 > 1.5 && s.0 < t_fault).cloned().collect();
        assert!(settling_time(&pre, i, 1e-2, jump) == 0.0, "component {i} off before the step");
        let post: Vec<_> = out.iter().filter(|s| s.0 >= t_fault).cloned().collect();
        let te = (settling_time(&post, i, (-1.0f64).exp(), jump) - t_fault).max(0.0);
        let t1 = (settling_time(&post, i, frac[i], jump) - t_fault).max(0.0);
        eprintln!("component {i}: within 1/e of the step after {te:.3} s, within {} after {t1:.3} s", frac[i]);
        assert!(te <= t_e[i] && t1 <= t_1[i], "component {i}: {te} s, {t1} s");
        let (_, e, c) = out.last().unwrap();
        assert!((e[i] - c[i]).abs() < end[i] * jump, "component {i} at 6 s: {} vs {}", e[i], c[i]);
    }
}

#[test]
fn block_elimination_equals_backward_euler_on_the_literal_ten_by_ten_system() {
    // (Σ(I − hF) + h HᵀH) ξ₊ = Σ(ξ + h [b; 0]) + h Hᵀ y, solved densely.
    let model = hexarotor_model();
    for (q0, layout) in [(3e-7, 0), (3e-7, 1), (3e-7, 2), (0.5, 0), (0.5, 1), (0.5, 2)] {
        let params = RiccatiParams { q0: nalgebra::Matrix4::identity() * q0, ..RiccatiParams::default() };
        let mut r = match layout {
            0 => StructuredRiccati::new_coupled(params),
            1 => StructuredRiccati::new(params),
            _ => StructuredRiccati::for_inertia(params, model.inertia_inverse()),
        }
        .unwrap();
        let rot = |t: f64| exp_so3(&Vector3::new(0.3 * t, -0.2, 0.1 * t));
        for k in 0..700 {
            let t = k as f64 * DT;
            r.step(DT, &model.regressor(&rot(t)), &model.regressor(&rot(t + DT))).unwrap();
        }
        let h = DT;
        let a = model.regressor(&rot(0.7));
        let b = model.drift(&Vector3::new(0.3, -0.5, 0.2));
        let y = Vector6::new(0.31, -0.52, 0.18, 1.0, -2.0, 0.5);
        let x = Vector6::new(0.3, -0.5, 0.2, 1.1, -2.1, 0.4);
        let chi = Vector4::new(0.1, -0.2, 0.05, 55.0);
        let (x1, chi1) = implicit_step(&r, h, &a, &b, &y, &x, &chi).unwrap();

        let sigma = r.sigma();
        let mut f = SMatrix::<f64, 10, 10>::zeros();
        f.fixed_view_mut::<6, 4>(0, 6).copy_from(&a.dense());
        let mut hth = SMatrix::<f64, 10, 10>::zeros();
        hth.fixed_view_mut::<6, 6>(0, 0).fill_with_identity();
        let lhs = sigma * (SMatrix::<f64, 10, 10>::identity() - f * h) + hth * h;
        let mut xi = SVector::<f64, 10>::zeros();
        xi.fixed_rows_mut::<6>(0).copy_from(&x);
        xi.fixed_rows_mut::<4>(6).copy_from(&chi);
        let mut bb = SVector::<f64, 10>::zeros();
        bb.fixed_rows_mut::<6>(0).copy_from(&b);
        let mut hy = SVector::<f64, 10>::zeros();
        hy.fixed_rows_mut::<6>(0).copy_from(&y);
        let rhs = sigma * (xi + bb * h) + hy * h;
        let dense = lhs.lu().solve(&rhs).unwrap();
        // The dense solve carries cond(Σ) ≈ 1e7 for the paper's Q₀: compare to that.
        let tol = if q0 < 1e-3 { 1e-7 } else { 1e-12 };
        let dx = (dense.fixed_rows::<6>(0) - x1).abs().max();
        let dchi = (dense.fixed_rows::<4>(6) - chi1).abs().max();
        assert!(dx < tol && dchi < tol * chi.abs().max(), "q0 = {q0}, layout {layout}: |Δx| = {dx:e}, |Δχ| = {dchi:e}");
    }
}

#[test]
fn bad_measurements_are_errors_and_reset_starts_over() {
    let mut id = Identifier::new(hexarotor_model(), RiccatiParams::default()).unwrap();
    let (w, v, r) = (Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0), Matrix3::identity());
    id.step(DT, &w, &v, &r).unwrap();
    let first: Vec<[f64; 4]> = (0..50).map(|_| *id.step(DT, &w, &v, &r).unwrap()).collect();
    let before = *id.wrench();
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(id.step(DT, &nan, &v, &r), Err(IdentificationError::NonFiniteMeasurement { .. })));
    assert!(id.step(-1.0, &w, &v, &r).is_err());
    assert_eq!(*id.wrench(), before, "a rejected sample leaves the estimate alone");
    id.reset();
    id.step(DT, &w, &v, &r).unwrap();
    let second: Vec<[f64; 4]> = (0..50).map(|_| *id.step(DT, &w, &v, &r).unwrap()).collect();
    assert_eq!(first, second);
}

#[test]
fn discrete_identifier_converges_to_the_literal_continuous_equations_at_first_order() {
    // Reference: eqs. (10) and (11) as one ODE in (Σ, ξ̂), RK4 with h = 10 µs, the gain
    // Σ⁻¹[I; 0] by an LU solve of the full Σ, on smooth signals y(t), R(t) (the filter
    // does not need them consistent). Well-conditioned Q₀ so the literal form is not
    // stiff. The identifier at h = 2 ms and 1 ms must approach it at first order.
    use rotor_ftc::identification::reference::ReferenceRiccati;
    let model = hexarotor_model();
    let params = RiccatiParams { q0: nalgebra::Matrix4::identity() * 0.5, ..RiccatiParams::default() };
    let omega = |t: f64| Vector3::new(0.3 * (2.0 * t).sin(), -0.2 + 0.1 * t, 0.1 * (3.0 * t).cos());
    let vel = |t: f64| Vector3::new(t.sin(), 0.5 * t, -0.3 * t * t);
    let rot = |t: f64| exp_so3(&Vector3::new(0.2 * t, -0.1, 0.3 * (t).sin()));
    let horizon: f64 = 0.4;

    let reference = {
        let h: f64 = 1e-5;
        let mut ric = ReferenceRiccati::new(params).unwrap();
        let y0 = Vector6::new(omega(0.0).x, omega(0.0).y, omega(0.0).z, vel(0.0).x, vel(0.0).y, vel(0.0).z);
        let mut xi = SVector::<f64, 10>::zeros();
        xi.fixed_rows_mut::<6>(0).copy_from(&y0);
        xi.fixed_rows_mut::<4>(6).copy_from(&model.hover_wrench());
        let rhs = |t: f64, sigma: &SMatrix<f64, 10, 10>, xi: &SVector<f64, 10>| {
            let a = model.regressor(&rot(t));
            let y = Vector6::new(omega(t).x, omega(t).y, omega(t).z, vel(t).x, vel(t).y, vel(t).z);
            let mut d = SVector::<f64, 10>::zeros();
            let chi = xi.fixed_rows::<4>(6).into_owned();
            d.fixed_rows_mut::<6>(0).copy_from(&(a.dense() * chi + model.drift(&omega(t))));
            let mut rhs = SVector::<f64, 10>::zeros();
            rhs.fixed_rows_mut::<6>(0).copy_from(&(y - xi.fixed_rows::<6>(0)));
            d + sigma.lu().solve(&rhs).unwrap()
        };
        let to_na = |r: &ReferenceRiccati| SMatrix::<f64, 10, 10>::from_fn(|i, j| r.sigma()[(i, j)]);
        let steps = (horizon / h).round() as usize;
        for k in 0..steps {
            let t = k as f64 * h;
            // Σ at the stage times, from the reference integrator's own RK4 stages.
            let s0 = to_na(&ric);
            let a0 = model.regressor(&rot(t));
            let am = model.regressor(&rot(t + h / 2.0));
            let a1 = model.regressor(&rot(t + h));
            let mut half = ric.clone();
            half.step(h / 2.0, &a0, &am).unwrap();
            let sm = to_na(&half);
            ric.step(h, &a0, &a1).unwrap();
            let s1 = to_na(&ric);
            let k1 = rhs(t, &s0, &xi);
            let k2 = rhs(t + h / 2.0, &sm, &(xi + k1 * (h / 2.0)));
            let k3 = rhs(t + h / 2.0, &sm, &(xi + k2 * (h / 2.0)));
            let k4 = rhs(t + h, &s1, &(xi + k3 * h));
            xi += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        }
        xi.fixed_rows::<4>(6).into_owned()
    };

    let discrete = |h: f64| {
        let mut id = Identifier::new(model.clone(), params).unwrap();
        let steps = (horizon / h).round() as usize;
        id.step(h, &omega(0.0), &vel(0.0), &rot(0.0)).unwrap();
        for k in 1..=steps {
            let t = k as f64 * h;
            id.step(h, &omega(t), &vel(t), &rot(t)).unwrap();
        }
        Vector4::from(*id.wrench())
    };
    let e2 = (discrete(2e-3) - reference).norm();
    let e1 = (discrete(1e-3) - reference).norm();
    eprintln!("|χ̂(h) − χ̂_ref| at t = {horizon} s: h = 2 ms {e2:e}, h = 1 ms {e1:e}, ratio {}", e2 / e1);
    assert!(e1 < 1e-2 * reference.norm(), "1 ms: {e1}");
    assert!((e2 / e1 - 2.0).abs() < 0.3, "first order: error ratio {}", e2 / e1);
}
