//! The Riccati equation (11): structured integrator against the literal faer
//! reference, the closed form of `S`, long flights, the algebraic Riccati equation,
//! and the detection of `γ` below the attainable level.

mod identification_support;

use identification_support::hexarotor_model;
use nalgebra::{DMatrix, Matrix3, Matrix4, Matrix6, Vector3};
use rotor_ftc::geometry::exp_so3;
use rotor_ftc::identification::reference::ReferenceRiccati;
use rotor_ftc::identification::riccati::{Layout, Matrix10};
use rotor_ftc::identification::{ChiWeight, Regressor, RiccatiError, RiccatiParams, StructuredRiccati};

/// A tumbling attitude: `a(y)` changes every step.
fn attitude(t: f64) -> Matrix3<f64> {
    exp_so3(&Vector3::new(0.4 * (0.7 * t).sin(), 0.3 * (0.5 * t).cos(), 0.2 * t))
}

fn regressor(t: f64) -> Regressor {
    hexarotor_model().regressor(&attitude(t))
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.abs().max()
}

fn reference_as_nalgebra(r: &ReferenceRiccati) -> DMatrix<f64> {
    let s = r.sigma();
    DMatrix::from_fn(10, 10, |i, j| s[(i, j)])
}

fn structured_sigma(r: &StructuredRiccati) -> DMatrix<f64> {
    let s: Matrix10 = r.sigma();
    DMatrix::from_fn(10, 10, |i, j| s[(i, j)])
}

/// Run both integrators over `seconds`; the reference takes 10 sub-steps per step.
fn compare(params: RiccatiParams, seconds: f64) -> (f64, f64) {
    let dt = 1e-3;
    let mut fast = StructuredRiccati::new(params).unwrap();
    let mut slow = ReferenceRiccati::new(params).unwrap();
    let steps = (seconds / dt).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        fast.step(dt, &regressor(t), &regressor(t + dt)).unwrap();
        for j in 0..10 {
            let (t0, t1) = (t + j as f64 * dt / 10.0, t + (j + 1) as f64 * dt / 10.0);
            slow.step(dt / 10.0, &regressor(t0), &regressor(t1)).unwrap();
        }
    }
    let (a, b) = (structured_sigma(&fast), reference_as_nalgebra(&slow));
    (max_abs(&(&a - &b)), max_abs(&b))
}

#[test]
fn structured_integrator_matches_the_literal_faer_reference() {
    // Well-conditioned Q₀ so that the literal 10×10 integration keeps its digits.
    // A coupled P₀ exercises the 6×4 form too.
    let mut p0 = Matrix6::identity();
    p0[(1, 4)] = 0.2;
    p0[(4, 1)] = 0.2;
    let (diff, scale) = compare(RiccatiParams { p0, q0: Matrix4::identity() * 0.5, ..RiccatiParams::default() }, 0.5);
    assert!(diff <= 1e-9 * scale, "coupled P0: max |Σ_fast − Σ_ref| = {diff:e}, |Σ| = {scale}");
    for (weight, gamma) in [
        (ChiWeight::Paper, 1.0),
        (ChiWeight::Paper, 1.5),
        (ChiWeight::Constant(Matrix4::identity() * 1e-3), 1.0),
        (ChiWeight::Constant(Matrix4::from_diagonal(&[0.02, 0.01, 0.03, 1e-3].into())), 2.0),
    ] {
        let params = RiccatiParams { q0: Matrix4::identity() * 0.5, weight, gamma, ..RiccatiParams::default() };
        let (diff, scale) = compare(params, 0.5);
        assert!(diff <= 1e-9 * scale, "{weight:?}, gamma {gamma}: max |Σ_fast − Σ_ref| = {diff:e}, |Σ| = {scale}");
    }
}

#[test]
fn decoupled_channels_equal_the_coupled_integration() {
    for params in [
        RiccatiParams::default(),
        RiccatiParams {
            q0: Matrix4::identity(),
            weight: ChiWeight::Constant(Matrix4::identity() * 1e-3),
            gamma: 1.3,
            ..RiccatiParams::default()
        },
    ] {
        let mut split = StructuredRiccati::new(params).unwrap();
        let mut axes = StructuredRiccati::for_inertia(params, hexarotor_model().inertia_inverse()).unwrap();
        let mut whole = StructuredRiccati::new_coupled(params).unwrap();
        assert!(matches!(split.layout(), Layout::Split(..)));
        assert!(matches!(axes.layout(), Layout::Axes(..)), "the S900 inertia is diagonal");
        assert!(matches!(whole.layout(), Layout::Whole(..)));
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            split.step(1e-3, &regressor(t), &regressor(t + 1e-3)).unwrap();
            axes.step(1e-3, &regressor(t), &regressor(t + 1e-3)).unwrap();
            whole.step(1e-3, &regressor(t), &regressor(t + 1e-3)).unwrap();
        }
        let b = whole.whole();
        // Off the channel blocks the coupled integration keeps exact zeros.
        assert_eq!(b.pi.fixed_view::<3, 3>(0, 3).abs().max(), 0.0);
        assert_eq!(b.p.fixed_view::<3, 1>(0, 3).abs().max(), 0.0);
        assert_eq!(b.s.fixed_view::<3, 1>(0, 3).abs().max(), 0.0);
        let rel = |x: f64, y: f64| x / y;
        for a in [split.whole(), axes.whole()] {
            assert!(rel((a.pi - b.pi).abs().max(), b.pi.abs().max()) < 1e-13);
            assert!(rel((a.p - b.p).abs().max(), b.p.abs().max()) < 1e-13);
            assert!(rel((a.s - b.s).abs().max(), b.s.abs().max()) < 1e-13);
        }
    }
    // A coupling in P₀ keeps the 6×4 form.
    let mut p0 = Matrix6::identity();
    p0[(0, 3)] = 0.1;
    p0[(3, 0)] = 0.1;
    assert!(!StructuredRiccati::new(RiccatiParams { p0, ..RiccatiParams::default() }).unwrap().is_decoupled());
    // A regressor whose M⁻¹ is not the diagonal one given is refused on the axis layout.
    let mut axes =
        StructuredRiccati::for_inertia(RiccatiParams::default(), hexarotor_model().inertia_inverse()).unwrap();
    let mut bad = regressor(0.0);
    bad.inertia_inverse[(0, 1)] = 0.1;
    assert!(axes.step(1e-3, &regressor(0.0), &bad).is_err());
}

#[test]
fn paper_weight_gives_the_closed_form_schur_complement_over_a_ten_minute_flight() {
    // Paper's values; 600 s at 1 kHz with a(y) changing every step, in the layout the
    // identifier uses for the S900 body (three rotation axes + translation).
    let params = RiccatiParams::default();
    let mut r = StructuredRiccati::for_inertia(params, hexarotor_model().inertia_inverse()).unwrap();
    assert!(matches!(r.layout(), Layout::Axes(..)));
    let dt = 1e-3;
    let mut worst_s = 0.0f64;
    let mut worst_sym = 0.0f64;
    for k in 0..600_000 {
        let t = k as f64 * dt;
        r.step(dt, &regressor(t), &regressor(t + dt)).unwrap();
        if (k + 1) % 1000 == 0 {
            let t1 = t + dt;
            // S(t) = (Q₀⁻¹ + KKᵀ t)⁻¹, computed here from the parameters alone.
            let exact = (params.q0.try_inverse().unwrap() + params.kkt * t1).try_inverse().unwrap();
            worst_s = worst_s.max((r.schur() - exact).abs().max() / exact.abs().max());
            let sigma = r.sigma();
            worst_sym = worst_sym.max((sigma - sigma.transpose()).abs().max());
            assert!(sigma.cholesky().is_some(), "Σ not positive definite at t = {t1}");
            assert!(r.sigma1_inverse().cholesky().is_some());
            // λ_min(Σ₁⁻¹) ≥ min(1, λ_min(P₀⁻¹)) = 1 (proofs/identification_structured_riccati.md).
            let lmin = r.sigma1_inverse().symmetric_eigenvalues().min();
            assert!(lmin >= 1.0 - 1e-12, "λ_min(Π) = {lmin} at t = {t1}");
        }
    }
    // Each exact step S₊ = (I + hSW)⁻¹S is backward stable (relative error O(ε)); over
    // N steps the errors add at most linearly: the bound is N ε ≈ 1.3e-10.
    let bound = 600_000.0 * f64::EPSILON;
    eprintln!("relative error of S after 600 s: {worst_s:e} (bound {bound:e})");
    assert!(worst_s < bound, "relative error of S against the closed form: {worst_s:e}");
    assert_eq!(worst_sym, 0.0, "Σ rebuilt from (Π, P, S) is symmetric by construction");
}

#[test]
fn sigma_stays_positive_definite_with_a_constant_weight_over_a_ten_minute_flight() {
    let q = Matrix4::from_diagonal(&[0.02, 0.02, 0.05, 1e-3].into());
    let params = RiccatiParams { q0: Matrix4::identity(), weight: ChiWeight::Constant(q), ..RiccatiParams::default() };
    let mut r = StructuredRiccati::new(params).unwrap();
    let dt = 1e-3;
    for k in 0..600_000 {
        let t = k as f64 * dt;
        r.step(dt, &regressor(t), &regressor(t + dt)).unwrap();
        if (k + 1) % 1000 == 0 {
            let sigma = r.sigma();
            assert!(sigma.cholesky().is_some(), "Σ not positive definite at t = {}", t + dt);
            assert!(r.schur().cholesky().is_some());
            assert_eq!(r.schur(), r.schur().transpose());
            assert_eq!(r.sigma1_inverse(), r.sigma1_inverse().transpose());
        }
    }
}

/// The stabilising solution of `AᵀX + XA − XGX + C = 0` by the matrix sign function of
/// the Hamiltonian `[[A, −G], [−C, −Aᵀ]]` (Roberts 1971): `[W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁]`.
fn stabilising_are(a: &DMatrix<f64>, g: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&-g);
    h.view_mut((n, 0), (n, n)).copy_from(&-c);
    h.view_mut((n, n), (n, n)).copy_from(&-a.transpose());
    let mut z = h;
    for _ in 0..100 {
        let det = z.clone().lu().determinant().abs();
        let scale = det.powf(-1.0 / (2 * n) as f64);
        let zs = &z * scale;
        let next = (&zs + zs.clone().try_inverse().unwrap()) * 0.5;
        let change = (&next - &z).abs().max() / next.abs().max();
        z = next;
        if change < 1e-14 {
            break;
        }
    }
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(z.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&-(z.view((0, 0), (n, n)) + DMatrix::identity(n, n)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&-z.view((n, 0), (n, n)));
    let x = lhs.svd(true, true).solve(&rhs, 1e-14).unwrap();
    (&x + x.transpose()) * 0.5
}

#[test]
fn frozen_regressor_and_constant_weight_converge_to_the_algebraic_riccati_solution() {
    let a_frozen = hexarotor_model().regressor(&attitude(0.7));
    let q = Matrix4::from_diagonal(&[0.05, 0.02, 0.1, 2e-3].into());
    let gamma = 1.2;
    let kkt = Matrix4::identity() * 10.0;
    let params = RiccatiParams {
        q0: Matrix4::identity(),
        weight: ChiWeight::Constant(q),
        gamma,
        kkt,
        ..RiccatiParams::default()
    };
    let mut r = StructuredRiccati::new(params).unwrap();
    for _ in 0..60_000 {
        r.step(1e-3, &a_frozen, &a_frozen).unwrap();
    }
    let limit = structured_sigma(&r);

    // Eq. (11) at rest: −ΣF − FᵀΣ + C − ΣGΣ = 0, i.e. AᵀΣ + ΣA − ΣGΣ + C = 0, A = −F.
    let mut f = DMatrix::zeros(10, 10);
    f.view_mut((0, 6), (6, 4)).copy_from(&a_frozen.dense());
    let mut g = DMatrix::zeros(10, 10);
    g.view_mut((0, 0), (6, 6)).copy_from(&Matrix6::identity());
    g.view_mut((6, 6), (4, 4)).copy_from(&kkt);
    let mut c = DMatrix::zeros(10, 10);
    c.view_mut((0, 0), (6, 6)).copy_from(&Matrix6::identity());
    c.view_mut((6, 6), (4, 4)).copy_from(&(q * -gamma.powi(-2)));
    let x = stabilising_are(&-&f, &g, &c);
    let residual = -(&x * &f) - f.transpose() * &x + &c - &x * &g * &x;
    assert!(max_abs(&residual) < 1e-9 * max_abs(&x), "ARE residual {:e}", max_abs(&residual));
    // Stabilising: A − GX = −F − GX is Hurwitz.
    let closed = -&f - &g * &x;
    assert!(closed.complex_eigenvalues().iter().all(|l| l.re < 0.0));
    assert!(x.clone().cholesky().is_some(), "the stabilising solution is positive definite");
    let diff = max_abs(&(&limit - &x));
    assert!(diff < 1e-8 * max_abs(&x), "|Σ(60 s) − Σ_ARE| = {diff:e}, |Σ_ARE| = {}", max_abs(&x));
}

#[test]
fn gamma_below_the_attainable_level_is_an_error_not_nan() {
    let a = |t| regressor(t);
    // A constant Q far above what γ = 1 allows: S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂ is driven negative.
    let params = RiccatiParams {
        q0: Matrix4::identity(),
        weight: ChiWeight::Constant(Matrix4::identity() * 100.0),
        ..RiccatiParams::default()
    };
    for mut r in [StructuredRiccati::new(params).unwrap()] {
        let mut failed = None;
        for k in 0..10_000 {
            let t = k as f64 * 1e-3;
            let before = r.clone();
            match r.step(1e-3, &a(t), &a(t + 1e-3)) {
                Ok(()) => assert!(r.schur().iter().all(|v| v.is_finite())),
                Err(e) => {
                    assert_eq!(r, before, "a failed step leaves the state unchanged");
                    failed = Some(e);
                    break;
                }
            }
        }
        match failed {
            Some(RiccatiError::NotPositiveDefinite { time, .. }) => assert!(time > 0.0 && time < 0.1),
            other => panic!("expected loss of positive definiteness, got {other:?}"),
        }
    }
    // The paper's Q with γ < 1: Ṡ = (1 − γ⁻²) PᵀP − S W S < 0 drives S through zero.
    let params = RiccatiParams { gamma: 0.9, ..RiccatiParams::default() };
    let mut r = StructuredRiccati::new(params).unwrap();
    let mut result = Ok(());
    for k in 0..10_000 {
        let t = k as f64 * 1e-3;
        result = r.step(1e-3, &a(t), &a(t + 1e-3));
        if result.is_err() {
            break;
        }
    }
    let err = result.unwrap_err();
    assert!(matches!(err, RiccatiError::NotPositiveDefinite { .. }), "{err}");
    assert!(err.to_string().contains("gamma = 0.9"), "{err}");
    // And γ = 1 (the paper's γ*) does not fail on the same data.
    let mut r = StructuredRiccati::new(RiccatiParams::default()).unwrap();
    for k in 0..10_000 {
        let t = k as f64 * 1e-3;
        r.step(1e-3, &a(t), &a(t + 1e-3)).unwrap();
    }
}

#[test]
fn the_literal_reference_also_loses_definiteness_where_the_structured_one_does() {
    let params = RiccatiParams {
        q0: Matrix4::identity(),
        weight: ChiWeight::Constant(Matrix4::identity() * 100.0),
        ..RiccatiParams::default()
    };
    let fail_time = |mut step: Box<dyn FnMut(f64) -> Result<(), RiccatiError>>| {
        for k in 0..10_000 {
            if step(k as f64 * 1e-4).is_err() {
                return k as f64 * 1e-4;
            }
        }
        f64::INFINITY
    };
    let mut fast = StructuredRiccati::new(params).unwrap();
    let mut slow = ReferenceRiccati::new(params).unwrap();
    let t_fast = fail_time(Box::new(move |t| fast.step(1e-4, &regressor(t), &regressor(t + 1e-4))));
    let t_slow = fail_time(Box::new(move |t| slow.step(1e-4, &regressor(t), &regressor(t + 1e-4))));
    assert!(t_fast.is_finite() && (t_fast - t_slow).abs() <= 2e-4, "fast {t_fast} s, reference {t_slow} s");
}

#[test]
fn bad_parameters_are_rejected() {
    let bad = [
        RiccatiParams { gamma: 0.0, ..RiccatiParams::default() },
        RiccatiParams { gamma: f64::NAN, ..RiccatiParams::default() },
        RiccatiParams { q0: Matrix4::zeros(), ..RiccatiParams::default() },
        RiccatiParams { p0: -Matrix6::identity(), ..RiccatiParams::default() },
        RiccatiParams { kkt: -Matrix4::identity(), ..RiccatiParams::default() },
        RiccatiParams { weight: ChiWeight::Constant(-Matrix4::identity()), ..RiccatiParams::default() },
    ];
    for p in bad {
        assert!(matches!(StructuredRiccati::new(p), Err(RiccatiError::Parameter { .. })), "{p:?}");
        assert!(ReferenceRiccati::new(p).is_err());
    }
    let mut r = StructuredRiccati::new(RiccatiParams::default()).unwrap();
    let a = regressor(0.0);
    assert!(matches!(r.step(0.0, &a, &a), Err(RiccatiError::Step { .. })));
    assert!(matches!(r.step(f64::NAN, &a, &a), Err(RiccatiError::Step { .. })));
    let nan = Regressor { thrust_column: Vector3::new(f64::NAN, 0.0, 0.0), ..a };
    assert!(matches!(r.step(1e-3, &a, &nan), Err(RiccatiError::NonFinite { .. })));
}

#[test]
fn literal_integration_keeps_the_schur_complement_to_about_four_digits_at_1khz() {
    // The paper's values, 5 s at 1 kHz. Σ₃ grows to O(0.3) while S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂
    // stays near 3e-7: the literal integrator carries S as that small difference and
    // its RK4 truncation error on O(20) terms lands in it. The structured one has S in
    // closed form. Measured here: literal ≈ 1.3e-4 relative, structured ≈ 4e-14.
    let params = RiccatiParams::default();
    let mut slow = ReferenceRiccati::new(params).unwrap();
    let mut fast = StructuredRiccati::new(params).unwrap();
    let dt = 1e-3;
    for k in 0..5000 {
        let t = k as f64 * dt;
        slow.step(dt, &regressor(t), &regressor(t + dt)).unwrap();
        fast.step(dt, &regressor(t), &regressor(t + dt)).unwrap();
    }
    let s = reference_as_nalgebra(&slow);
    let s1 = s.view((0, 0), (6, 6)).into_owned();
    let s2 = s.view((0, 6), (6, 4)).into_owned();
    let s3 = s.view((6, 6), (4, 4)).into_owned();
    let literal = &s3 - s2.transpose() * s1.try_inverse().unwrap() * &s2;
    let exact = 1.0 / (1.0 / 3e-7 + 10.0 * 5.0);
    let err_literal = literal.diagonal().map(|x| ((x - exact) / exact).abs()).max();
    let err_fast = fast.schur().diagonal().map(|x| ((x - exact) / exact).abs()).max();
    eprintln!("S after 5 s at 1 kHz: literal relative error {err_literal:e}, structured {err_fast:e}");
    eprintln!("Sigma3 diagonal (literal): {:?}", s3.diagonal().as_slice());
    assert!(s3.diagonal().max() > 1e5 * exact, "Σ₃ is not small: S is a small difference");
    assert!(err_fast < 1e-12);
    assert!(err_literal > 1e-6, "the literal integrator keeps S to {err_literal:e}");
}
