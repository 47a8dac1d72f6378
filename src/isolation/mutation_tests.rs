//! Tests that a plausible bug in the isolator's precomputation fails: `nearest` is never
//! the rotor itself, also when every rival ties (a dead rotor, whose cosines are all 0),
//! and an exact tie goes to the highest-numbered rival.

use super::*;

/// The paper hexarotor's allocation matrix and its isolator.
fn hexarotor() -> (AllocationMatrix, Isolator) {
    let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    (a, iso)
}

/// A dead rotor 1 (zero column) beside the four unit axes: its cosines with every rival
/// are exactly 0, so all four tie; the live rotors' cosines are exactly 0 too. Each
/// `nearest` is another rotor, the highest-numbered of the tie; the dead rotor's
/// separation and noise margin are 0, its margin's rival another rotor.
#[test]
fn nearest_is_another_rotor_when_every_rival_ties() {
    let a = AllocationMatrix::from_columns([
        [0.0; 4],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    let iso = Isolator::new(&a).unwrap();
    let nearest: Vec<usize> = (0..5).map(|i| iso.nearest(i)).collect();
    assert_eq!(nearest, vec![4, 4, 4, 4, 3]);
    assert_eq!(iso.leverage(0), 0.0);
    assert_eq!(iso.separation(0), 0.0);
    let margin = iso.noise_margin(0).unwrap();
    assert_eq!((margin.relative, margin.rival), (0.0, 4));
    for i in 1..5 {
        assert!((iso.separation(i) - 1.0).abs() < 1e-12, "rotor {} separation {}", i + 1, iso.separation(i));
    }
}

/// PX4's omnicopter: rotor 8's fault direction is exactly as close to rotor 6's as to
/// rotor 7's (`cos² θ` 0.306015661382729620 both, to the last bit); the tie goes to
/// rotor 7 (0-based 6). Every `nearest` maximises `cos² θ`.
#[cfg(feature = "formats")]
#[test]
fn an_exact_tie_goes_to_the_highest_numbered_rival() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/px4/10019_omnicopter");
    let a = crate::airframe::Airframe::load(path).unwrap().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    let n = iso.rotor_count();
    let cos2 = |i: usize, j: usize| iso.projector[i * n + j].powi(2) / (iso.leverage[i] * iso.leverage[j]);
    assert_eq!(cos2(7, 5), cos2(7, 6), "the tie is exact");
    assert!((cos2(7, 6) - 0.306015661382729620).abs() < 1e-12);
    assert_eq!(iso.nearest(7), 6);
    for i in 0..n {
        let j = iso.nearest(i);
        assert_ne!(i, j);
        assert!((0..n).filter(|&k| k != i).all(|k| cos2(i, k) <= cos2(i, j)), "rotor {}", i + 1);
        assert!((iso.separation(i) - (1.0 - cos2(i, j))).abs() < 1e-15);
    }
}

/// The noise margin where the library's own unit tests see it (the Monte Carlo over
/// random errors is `tests/design_review.rs`): on the paper hexarotor every rotor's
/// margin is one half (`proofs/isolation_noise_margin.md`), and the minimising error
/// `δ*` flips an exact 50 % loss at 1.001 δ* (to the named rival, or to a tie with it),
/// not at 0.999 δ*.
#[test]
fn the_minimising_error_flips_the_decision_exactly_at_the_noise_margin() {
    let (a, iso) = hexarotor();
    let w = [1.5e5; 6];
    let mut out = iso.new_result();
    for i in 0..6 {
        let m = iso.noise_margin(i).unwrap();
        assert!((m.relative - 0.5).abs() < 1e-9, "rotor {}: {}", i + 1, m.relative);
        assert_ne!(m.rival, i);
        let c = 0.5 * w[i];
        let mut actual = w;
        actual[i] *= 0.5;
        let chi = a.wrench(&actual);
        let mut decide = |scale: f64| {
            let noisy: [f64; 4] = std::array::from_fn(|k| chi[k] + scale * c * m.wrench_per_lost_effect[k]);
            iso.isolate(&w, &noisy, &mut out).unwrap();
            out.best
        };
        assert_eq!(decide(0.999), i, "rotor {} flipped below its margin", i + 1);
        let flipped = decide(1.001);
        assert_ne!(flipped, i, "rotor {} not flipped above its margin", i + 1);
        assert!(flipped == m.rival || out.confidence < 1e-2, "rotor {}: {flipped} for the rival {}", i + 1, m.rival);
    }
}

/// A fault of a rotor commanded below `min_command_ratio` (10⁻³) of the largest command
/// cannot be told (eq. 25 needs `W̄_i ≠ 0`): at 10⁻⁴ of the largest it is
/// `NotIdentifiable`, at 10⁻² it is isolated with its factor.
#[test]
fn a_rotor_commanded_below_the_minimum_ratio_is_not_identifiable() {
    let (a, iso) = hexarotor();
    let mut out = iso.new_result();
    for (ratio, identifiable) in [(1e-4, false), (1e-2, true)] {
        let mut w = [1.5e5; 6];
        w[2] = ratio * 1.5e5;
        let mut actual = w;
        actual[2] *= 0.5;
        iso.isolate(&w, &a.wrench(&actual), &mut out).unwrap();
        assert_eq!(out.best, 2, "ratio {ratio}");
        match out.outcome {
            Outcome::NotIdentifiable { rotor, commanded } => {
                assert!(!identifiable, "ratio {ratio}");
                assert_eq!((rotor, commanded), (2, w[2]));
            }
            Outcome::Isolated { rotor, alpha } => {
                assert!(identifiable, "ratio {ratio}");
                assert_eq!(rotor, 2);
                assert!((alpha - 0.5).abs() < 1e-6, "ratio {ratio}: alpha {alpha}");
            }
            other => panic!("ratio {ratio}: {other:?}"),
        }
    }
}

/// `P = A⁺A` is symmetric, and the isolator stores it exactly symmetric (every pair
/// `P_ij`, `P_ji` averaged once, the first row's included), so `cos² θ_ij = cos² θ_ji`
/// to the last bit and two rotors nearest to each other have the same separation. An
/// asymmetric 7-rotor matrix (rounding differs between `A⁺_i · a_j` and `A⁺_j · a_i`)
/// and the PX4 omnicopter.
#[test]
fn the_projector_is_stored_exactly_symmetric() {
    #[cfg_attr(not(feature = "formats"), allow(unused_mut))]
    let mut frames = vec![AllocationMatrix::from_columns([
        [0.31, -0.72, 0.05, 1.1],
        [-0.57, 0.13, -0.041, 0.93],
        [0.44, 0.61, 0.077, 1.27],
        [-0.29, -0.38, -0.063, 0.81],
        [0.67, -0.11, 0.029, 1.05],
        [-0.13, 0.83, -0.052, 0.99],
        [0.21, 0.27, 0.11, 0.7],
    ])];
    #[cfg(feature = "formats")]
    frames.push(
        crate::airframe::Airframe::load(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/px4/10019_omnicopter"))
            .unwrap()
            .allocation_matrix(),
    );
    for a in &frames {
        let iso = Isolator::new(a).unwrap();
        let n = iso.rotor_count();
        for i in 0..n {
            for j in 0..n {
                assert_eq!(iso.projector[i * n + j], iso.projector[j * n + i], "P[{i}][{j}]");
            }
            let j = iso.nearest(i);
            if iso.nearest(j) == i {
                assert_eq!(iso.separation(i), iso.separation(j), "rotors {} and {}", i + 1, j + 1);
            }
        }
    }
}

/// The accessors return what the isolator was built from and what it computed: the
/// settings given, the matrix, `A⁺` (a right inverse of `A`: `A A⁺ = I₄`), the
/// leverages (on the paper hexarotor all equal by its symmetry, so each is
/// `trace P / n = rank / n = 4/6`), and each `try_` form equals the panicking one within
/// range and names the rotor count beyond it.
#[test]
fn the_accessors_return_the_built_quantities() {
    let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
    let settings = IsolatorSettings { ambiguity_tolerance: 0.25, min_command_ratio: 0.125, healthy_tolerance: 0.5 };
    let iso = Isolator::with_settings(&a, settings).unwrap();
    assert_eq!(iso.settings(), &settings);
    assert_eq!(iso.matrix(), &a);
    assert_eq!(iso.rotor_count(), 6);
    let pinv = iso.pseudo_inverse_rows();
    assert_eq!(pinv.len(), 6);
    for k in 0..4 {
        for l in 0..4 {
            let entry: f64 = (0..6).map(|i| a.get(k, i) * pinv[i][l]).sum();
            assert!((entry - f64::from(k == l)).abs() < 1e-9, "(A A⁺)[{k}][{l}] = {entry}");
        }
    }
    for i in 0..6 {
        assert!((iso.leverage(i) - 4.0 / 6.0).abs() < 1e-12, "rotor {}: {}", i + 1, iso.leverage(i));
        assert_eq!(iso.try_leverage(i), Ok(iso.leverage(i)));
        assert_eq!(iso.try_separation(i), Ok(iso.separation(i)));
        assert_eq!(iso.try_nearest(i), Ok(iso.nearest(i)));
    }
    let beyond = IsolationError::RotorOutOfRange { rotor: 6, rotors: 6 };
    assert_eq!(iso.try_leverage(6), Err(beyond.clone()));
    assert_eq!(iso.try_separation(6), Err(beyond.clone()));
    assert_eq!(iso.try_nearest(6), Err(beyond));
    assert!(iso.noise_margin(6).is_err());
}

/// The four unit axes and a fifth rotor: the noise margin of a live axis is `1/√2` by
/// hand (a loss `c` along `e_i` flips to `e_j` once the error reaches `c (e_j − e_i)/2`,
/// of length `c/√2`), the same for every rival, so the first live rival is named, and
/// `δ*` has entries `±½` on the two axes only. A dead fifth rotor (zero column, or one
/// so short that its leverage `4 · 10⁻¹⁴` is below `DEAD_LEVERAGE`) is never a rival and
/// has margin 0 itself.
#[test]
fn a_dead_rotor_has_no_margin_and_is_no_rival() {
    let e = |k: usize| std::array::from_fn::<f64, 4, _>(|r| f64::from(r == k));
    for dead in [[0.0; 4], [1e-7; 4]] {
        let a = AllocationMatrix::from_columns([dead, e(0), e(1), e(2), e(3)]);
        let iso = Isolator::new(&a).unwrap();
        assert!(iso.leverage(0) <= DEAD_LEVERAGE, "{dead:?}: {}", iso.leverage(0));
        let m = iso.noise_margin(0).unwrap();
        assert_eq!((m.relative, m.wrench_per_lost_effect), (0.0, [0.0; 4]), "{dead:?}");
        for i in 1..5 {
            let m = iso.noise_margin(i).unwrap();
            assert!((m.relative - 0.5f64.sqrt()).abs() < 1e-12, "{dead:?}: rotor {}: {m:?}", i + 1);
            let first_rival = if i == 1 { 2 } else { 1 };
            assert_eq!(m.rival, first_rival, "{dead:?}: rotor {}", i + 1);
            for (k, x) in m.wrench_per_lost_effect.iter().enumerate() {
                let on_axis = k + 1 == i || k + 1 == first_rival;
                assert!((x.abs() - if on_axis { 0.5 } else { 0.0 }).abs() < 1e-12, "{dead:?}: rotor {}: {m:?}", i + 1);
            }
        }
    }
}

/// A random 12-rotor matrix (found by a search over random frames) on which faer's SVD of
/// `[N Γ_6]` (0-based rotor 5, `W̄_5 ≈ 9 · 10⁴` beside an orthonormal `N`) does not
/// converge: the reference isolator then solves the same least squares with the column
/// `e_5` and divides the unknown `(1 − α) W̄_5` by `W̄_5`. With an exact fault of that
/// rotor (α = 0.4) it still finds it and its factor, as the closed form does.
#[test]
fn the_reference_isolator_survives_an_svd_that_does_not_converge() {
    const COLS: [[f64; 4]; 12] = [
        [4.51956993318585e-6, 3.3674325691404207e-6, 2.819148661344706e-7, 4.302465944254789e-5],
        [-1.944464900711667e-6, 2.432711714661473e-6, 8.364388950354453e-7, 3.4341217299867155e-5],
        [3.550862771687729e-6, -2.7906339237919787e-6, 3.8621096676831243e-7, 6.563563797923679e-5],
        [4.421978030012506e-6, 5.92477296157499e-6, -3.5199460824432815e-8, 8.413398522911735e-5],
        [-7.476876443062763e-7, 7.020120845905072e-6, 6.968058185329058e-7, 8.945798838020149e-5],
        [-5.10946638248534e-6, 5.333101387793673e-6, 9.102492994210998e-7, 4.5254826221674035e-5],
        [8.21786859790018e-6, 4.121731961931024e-6, 5.28433044271362e-7, 8.36908947992804e-5],
        [-7.868422750804376e-6, 5.028824945714677e-6, 8.485095866156755e-7, 7.041445709510133e-5],
        [3.402335886601351e-6, 2.4384921547887297e-6, -1.8916609401846385e-7, 7.902993130318348e-5],
        [-2.6712634185843822e-6, 9.197481388004688e-6, 1.5405973035555242e-7, 6.930150306427042e-5],
        [8.055885872872034e-6, 6.1257461345586635e-6, 3.991290944996817e-8, 7.952223734885382e-5],
        [-2.987864427805056e-6, 8.12301491845712e-6, -9.090452638270867e-7, 3.755639213006535e-5],
    ];
    const W: [f64; 12] = [
        55639.72362878976,
        50467.66121350607,
        96925.71004063531,
        110720.126350681,
        122289.32054195432,
        90197.47718054337,
        80032.90444014699,
        53473.48136193323,
        110392.89191831012,
        128397.13962872693,
        109846.7062127342,
        120058.81552240145,
    ];
    let a = AllocationMatrix::from_columns(COLS);
    let f = a.factorize().unwrap();
    let (null, m) = (f.null_basis(), f.null_basis().ncols());
    let system = Mat::from_fn(12, m + 1, |r, c| {
        if c < m {
            null[(r, c)]
        } else if r == 5 {
            W[5]
        } else {
            0.0
        }
    });
    assert!(system.svd().is_err(), "the case no longer makes faer's SVD fail: find another");
    let mut actual = W;
    actual[5] *= 0.4;
    let chi = a.wrench(&actual);
    let r = isolate_reference(&a, &W, &chi).unwrap();
    assert_eq!(r.rotor, 5);
    assert!((r.alphas[5] - 0.4).abs() < 1e-6, "{}", r.alphas[5]);
    for (k, f) in r.factors.iter().enumerate() {
        assert!((f - if k == 5 { 0.4 } else { 1.0 }).abs() < 1e-6, "factor {k}: {:?}", r.factors);
    }
    assert!(r.residuals[5] < 1e-6 * r.residuals.iter().fold(0.0f64, |m, x| m.max(*x)), "{:?}", r.residuals);
    let iso = Isolator::new(&a).unwrap();
    let mut out = iso.new_result();
    iso.isolate(&W, &chi, &mut out).unwrap();
    assert_eq!(out.best, 5);
    assert!((out.alphas[5] - r.alphas[5]).abs() < 1e-6, "{} {}", out.alphas[5], r.alphas[5]);
}

/// `isolate_vector` is `isolate` with the wrench as a nalgebra vector `(τx, τy, τz, T)`:
/// the same outcome, to the bit, for a 40 % loss of rotor 3 on the paper hexarotor.
#[test]
fn isolate_vector_is_isolate_with_a_vector() {
    let (a, iso) = hexarotor();
    let w = [1.5e5, 1.4e5, 1.6e5, 1.45e5, 1.55e5, 1.5e5];
    let mut actual = w;
    actual[2] *= 0.4;
    let chi = a.wrench(&actual);
    let (mut by_array, mut by_vector) = (iso.new_result(), iso.new_result());
    iso.isolate(&w, &chi, &mut by_array).unwrap();
    iso.isolate_vector(&w, &nalgebra::Vector4::new(chi[0], chi[1], chi[2], chi[3]), &mut by_vector).unwrap();
    assert_eq!(by_vector, by_array);
    assert_eq!(by_vector.best, 2);
}

/// The healthy test `‖d⊥‖ ≤ healthy_tolerance · ‖W̄‖`: on the paper hexarotor at
/// `W̄ = 1.5 · 10⁵` on every rotor (`‖W̄‖ = 1.5 · 10⁵ √6`), a lost effect `δ` of rotor 1
/// leaves `‖d⊥‖ = δ √p = δ √(2/3)`; with a tolerance of `10⁻⁶` the boundary is at
/// `δ = 10⁻⁶ · 1.5 · 10⁵ √6 / √(2/3) = 0.45`. At 0.9 of it the outcome is healthy, at
/// 1.1 of it the loss is isolated.
#[test]
fn the_healthy_boundary_is_the_deficit_relative_to_the_commanded_norm() {
    let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
    let settings = IsolatorSettings { healthy_tolerance: 1e-6, ..Default::default() };
    let iso = Isolator::with_settings(&a, settings).unwrap();
    let w = [1.5e5; 6];
    let mut out = iso.new_result();
    for (fraction, healthy) in [(0.9, true), (1.1, false)] {
        let mut actual = w;
        actual[0] -= fraction * 0.45;
        iso.isolate(&w, &a.wrench(&actual), &mut out).unwrap();
        let expected = fraction * 0.45 * (2.0f64 / 3.0).sqrt();
        assert!((out.deficit_norm - expected).abs() < 1e-6 * expected, "{} vs {expected}", out.deficit_norm);
        assert_eq!(out.outcome == Outcome::Healthy, healthy, "{fraction}: {:?}", out.outcome);
        if !healthy {
            assert_eq!(out.isolated().map(|(r, _)| r), Some(0), "{:?}", out.outcome);
        }
    }
}

/// Buffers of another size (here those of a 4-rotor isolator) are resized by `isolate`
/// (its documentation): the result is the one into buffers from `new_result`.
#[test]
fn buffers_of_another_size_are_resized() {
    let (a, iso) = hexarotor();
    let w = [1.5e5; 6];
    let mut actual = w;
    actual[4] *= 0.7;
    let chi = a.wrench(&actual);
    let mut sized = iso.new_result();
    iso.isolate(&w, &chi, &mut sized).unwrap();
    let mut other = Isolation::empty(4);
    iso.isolate(&w, &chi, &mut other).unwrap();
    assert_eq!(other, sized);
    assert_eq!(other.isolated().map(|(r, _)| r), Some(4));
    // Theorem 1: the isolated effect is Λ_4 W̄ (rotor 5 at 70 %), the factors Λ_4.
    for k in 0..6 {
        assert!((other.effect[k] - actual[k]).abs() < 1e-9 * 1.5e5, "effect {k}: {:?}", other.effect);
        let factor = if k == 4 { 0.7 } else { 1.0 };
        assert!((other.factors[k] - factor).abs() < 1e-9, "factor {k}: {:?}", other.factors);
    }
}

/// A hypothesis that explains nearly all of the deficit (here the right one, with a small
/// wrench error: its squared residual is about `10⁻⁶` of `‖d⊥‖²`, below the `10⁻⁴` where
/// the residual vector is summed) still has its true residual, not zero and not the
/// cancelled short form: every residual equals the literal algorithm's
/// ([`isolate_reference`], faer pseudo-inverses) to `10⁻⁶` relative.
#[test]
fn a_nearly_exact_hypothesis_keeps_its_true_residual() {
    let (a, iso) = hexarotor();
    let w = [1.5e5; 6];
    let mut actual = w;
    actual[0] *= 0.5;
    let exact = a.wrench(&actual);
    let error = [1e-3, -2e-3, 5e-4, 3e-3];
    let chi: [f64; 4] = std::array::from_fn(|k| exact[k] + error[k]);
    let mut out = iso.new_result();
    iso.isolate(&w, &chi, &mut out).unwrap();
    assert_eq!(out.best, 0);
    let fraction = (out.residuals[0] / out.deficit_norm).powi(2);
    assert!(fraction > 1e-9 && fraction < 1e-4, "{fraction}");
    let reference = isolate_reference(&a, &w, &chi).unwrap();
    for (k, (fast, slow)) in out.residuals.iter().zip(&reference.residuals).enumerate() {
        assert!((fast - slow).abs() <= 1e-6 * slow, "rotor {}: {fast} vs {slow}", k + 1);
    }
}

/// Ties go to the lowest index, for the best hypothesis and for the runner-up. With no
/// rotor commanded every hypothesis explains nothing (each squared residual is `‖d⊥‖²`
/// exactly): best rotor 1, runner-up rotor 2, an ambiguous outcome of the two, and the
/// confidence 0. With rotor 1 alone commanded and at half its effect, it is isolated and
/// the other five tie: the runner-up is rotor 2. With no deficit at all the outcome is
/// healthy and the confidence 0 (not `0 / 0`).
#[test]
fn ties_go_to_the_lowest_index_and_no_deficit_has_confidence_zero() {
    let (a, iso) = hexarotor();
    let mut out = iso.new_result();
    let hover = a.wrench(&[1.5e5; 6]);
    iso.isolate(&[0.0; 6], &hover, &mut out).unwrap();
    assert_eq!((out.best, out.runner_up, out.confidence), (0, 1, 0.0));
    assert_eq!(out.outcome, Outcome::Ambiguous { rotors: [0, 1], alphas: [1.0, 1.0] });
    let mut w = [0.0; 6];
    w[0] = 1.5e5;
    let mut actual = w;
    actual[0] *= 0.5;
    iso.isolate(&w, &a.wrench(&actual), &mut out).unwrap();
    assert_eq!((out.best, out.runner_up), (0, 1));
    assert!(matches!(out.outcome, Outcome::Isolated { rotor: 0, .. }), "{:?}", out.outcome);
    iso.isolate(&[0.0; 6], &[0.0; 4], &mut out).unwrap();
    assert_eq!((out.outcome, out.confidence, out.deficit_norm), (Outcome::Healthy, 0.0, 0.0));
}

/// The confidence is the gap of the two best squared residuals over `‖d⊥‖²`: with a
/// wrench error of a few per cent of the fault's (the best residual far from zero), it
/// equals `(r₂² − r₁²) / ‖d⊥‖²` from the literal algorithm's residuals and
/// `d⊥ = A⁺(A W̄ − χ̂)` by faer's pseudo-inverse.
#[test]
fn the_confidence_is_the_residual_gap_over_the_deficit() {
    let (a, iso) = hexarotor();
    let w = [1.5e5; 6];
    let mut actual = w;
    actual[3] *= 0.5;
    let exact = a.wrench(&actual);
    let chi: [f64; 4] = std::array::from_fn(|k| exact[k] + [0.05, -0.08, 0.01, 0.2][k]);
    let mut out = iso.new_result();
    iso.isolate(&w, &chi, &mut out).unwrap();
    let reference = isolate_reference(&a, &w, &chi).unwrap();
    let mut r: Vec<f64> = reference.residuals.clone();
    r.sort_by(f64::total_cmp);
    let commanded_wrench = a.wrench(&w);
    let f = a.factorize().unwrap();
    let pinv = f.pseudo_inverse();
    let d2: f64 =
        (0..6).map(|i| (0..4).map(|k| pinv[(i, k)] * (commanded_wrench[k] - chi[k])).sum::<f64>().powi(2)).sum();
    assert!(r[0] * r[0] > 1e-3 * d2, "the best residual is not negligible: {} of {d2}", r[0] * r[0]);
    let expected = (r[1] * r[1] - r[0] * r[0]) / d2;
    assert!((out.confidence - expected).abs() < 1e-9, "{} vs {expected}", out.confidence);
    // The isolated effect and the factors `Ŵ*_k / W̄_k` are the literal algorithm's.
    assert_eq!(out.best, reference.rotor);
    for k in 0..6 {
        assert!((out.effect[k] - reference.effect[k]).abs() < 1e-6 * w[k], "effect {k}");
        assert!(
            (out.factors[k] - reference.factors[k]).abs() < 1e-9,
            "factor {k}: {:?} {:?}",
            out.factors,
            reference.factors
        );
    }
}

/// The literal algorithm's argmin (eq. 31) keeps the lowest index on an exact tie, as the
/// fast path does: with nothing commanded and nothing identified every hypothesis fits
/// exactly (`W̄ − Ŵ = 0`, every residual exactly 0), and rotor 0 is chosen.
#[test]
fn the_reference_isolator_keeps_the_lowest_index_on_an_exact_tie() {
    let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
    let r = isolate_reference(&a, &[0.0; 6], &[0.0; 4]).unwrap();
    assert_eq!(r.residuals, vec![0.0; 6]);
    assert_eq!(r.rotor, 0);
    let iso = Isolator::new(&a).unwrap();
    let mut out = iso.new_result();
    iso.isolate(&[0.0; 6], &a.wrench(&[0.0; 6]), &mut out).unwrap();
    assert_eq!(out.best, r.rotor);
}

thread_local! {
    /// The hypothesis whose SVD [`isolate_reference`] is to take as not converged (a
    /// fault injected by the tests below, on this thread only; never in a build).
    static FAILING_SVD: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
}

/// Whether the tests asked hypothesis `i`'s SVD to fail.
pub(super) fn svd_fails_for(i: usize) -> bool {
    FAILING_SVD.get() == Some(i)
}

/// The literal algorithm with hypothesis `i`'s SVD taken as not converged.
fn reference_with_failing_svd(
    a: &AllocationMatrix,
    i: usize,
    commanded: &[f64],
    wrench: &[f64; 4],
) -> Result<ReferenceIsolation, IsolationError> {
    FAILING_SVD.set(Some(i));
    let r = isolate_reference(a, commanded, wrench);
    FAILING_SVD.set(None);
    r
}

/// When a hypothesis' SVD does not converge, the same least squares is solved with the
/// unit column `e_i` and the unknown divided by `W̄_i` afterwards: on an ordinary case
/// it gives what the SVD of `[N Γ_i]` gives. With `W̄_i = 0` there is nothing to divide
/// by, and the failure is reported for that rotor (not a NaN factor).
#[test]
fn the_reference_isolators_fallback_matches_its_svd_and_refuses_a_zero_command() {
    let a = crate::airframe::presets::paper_hexarotor().allocation_matrix();
    let commanded = [1.4e5, 1.5e5, 1.6e5, 1.5e5, 1.45e5, 1.55e5];
    let mut actual = commanded;
    actual[2] *= 0.4;
    let wrench = a.wrench(&actual);
    let plain = isolate_reference(&a, &commanded, &wrench).unwrap();
    // Residuals are in the effect's units: equal to rounding, relative to ‖W̄‖.
    let scale = commanded.iter().map(|w| w * w).sum::<f64>().sqrt();
    for i in 0..6 {
        let fallback = reference_with_failing_svd(&a, i, &commanded, &wrench).unwrap();
        assert_eq!(fallback.rotor, 2);
        assert!((fallback.alphas[i] - plain.alphas[i]).abs() < 1e-9, "rotor {i}: {fallback:?} vs {plain:?}");
        let gap = (fallback.residuals[i] - plain.residuals[i]).abs();
        assert!(gap < 1e-12 * scale, "rotor {i}: residuals {} and {}", fallback.residuals[i], plain.residuals[i]);
    }
    assert!((plain.alpha - 0.4).abs() < 1e-9);
    let mut idle = commanded;
    idle[4] = 0.0;
    match reference_with_failing_svd(&a, 4, &idle, &a.wrench(&idle)) {
        Err(IsolationError::SvdFailed { rotor: 4 }) => {}
        other => panic!("expected the SVD failure of rotor 5 reported, got {other:?}"),
    }
    assert!(isolate_reference(&a, &idle, &a.wrench(&idle)).is_ok());
}
