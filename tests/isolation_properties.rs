//! Property tests of Theorem 1 and of the closed-form isolator against the literal
//! Algorithm 1 (`isolate_reference`). Proofs: `proofs/isolation_fast_equals_reference.md`,
//! `proofs/isolation_error_bound.md`, `proofs/isolation_sequential_faults.md`.
#![allow(clippy::needless_range_loop)] // rotor indices as in the paper

use proptest::prelude::*;
use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::assumptions;
use rotor_ftc::allocation::AllocationMatrix;
use rotor_ftc::isolation::reconstruction::FaultModel;
use rotor_ftc::isolation::{isolate_reference, Isolator, Outcome};

/// A random allocation matrix: `generic` has independent entries in [-1, 1]; otherwise
/// rotors at random places in a horizontal plane with vertical thrust, random spin and
/// S900-like coefficients (columns `(−k_t y, k_t x, s k_d, k_t)`).
fn allocation(generic: bool, entries: &[f64], spins: &[bool]) -> AllocationMatrix {
    let n = spins.len();
    if generic {
        AllocationMatrix::from_columns(
            (0..n).map(|c| [entries[4 * c], entries[4 * c + 1], entries[4 * c + 2], entries[4 * c + 3]]),
        )
    } else {
        let (kt, kd) = (6.5e-5, 1.7e-6);
        AllocationMatrix::from_columns((0..n).map(|c| {
            let radius = 0.2 + 0.2 * (entries[4 * c] + 1.0);
            let angle = std::f64::consts::PI * entries[4 * c + 1];
            let (x, y) = (radius * angle.cos(), radius * angle.sin());
            let s = if spins[c] { 1.0 } else { -1.0 };
            [-kt * y, kt * x, s * kd, kt]
        }))
    }
}

/// Isolable with some margin: surjective, columns at least 1e-3 apart (equilibrated).
fn well_isolable(a: &AllocationMatrix) -> bool {
    let r = assumptions::check(a).unwrap();
    r.isolable && r.margins.pairwise > 1e-3 && r.margins.rank > 1e-4
}

fn faulty_wrench(a: &AllocationMatrix, w: &[f64], rotor: usize, alpha: f64) -> [f64; 4] {
    let mut actual = w.to_vec();
    actual[rotor] *= alpha;
    a.wrench(&actual)
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `|x − y| ≤ tol · scale`.
fn close(x: f64, y: f64, tol: f64, scale: f64) -> bool {
    (x - y).abs() <= tol * scale
}

fn case() -> impl Strategy<Value = (bool, Vec<f64>, Vec<bool>, Vec<f64>, f64, usize, f64)> {
    (5usize..=12, any::<bool>(), prop_oneof![Just(1.0), Just(1.5e5)]).prop_flat_map(|(n, generic, scale)| {
        (
            Just(generic),
            prop::collection::vec(-1.0f64..1.0, 4 * n),
            prop::collection::vec(any::<bool>(), n),
            prop::collection::vec(0.2f64..1.0, n).prop_map(move |w| w.iter().map(|x| x * scale).collect()),
            Just(scale),
            0..n,
            0.0f64..0.99,
        )
    })
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(160))]

    /// Theorem 1: with the exact wrench `χ = A Λ_i W̄` both isolators name rotor `i` and
    /// return `α` to 1e-9, and `Ŵ* = Λ_i W̄`.
    #[test]
    fn exact_wrench_recovers_rotor_and_alpha((generic, e, spins, w, scale, rotor, alpha) in case()) {
        let a = allocation(generic, &e, &spins);
        prop_assume!(well_isolable(&a));
        let chi = faulty_wrench(&a, &w, rotor, alpha);
        let iso = Isolator::new(&a).unwrap();
        let mut out = iso.new_result();
        iso.isolate(&w, &chi, &mut out).unwrap();
        prop_assert_eq!(out.best, rotor);
        match out.outcome {
            Outcome::Isolated { rotor: r, alpha: a_hat } => {
                prop_assert_eq!(r, rotor);
                prop_assert!((a_hat - alpha).abs() <= 1e-9, "fast alpha {} vs {}", a_hat, alpha);
            }
            other => prop_assert!(false, "outcome {:?}", other),
        }
        let reference = isolate_reference(&a, &w, &chi).unwrap();
        prop_assert_eq!(reference.rotor, rotor);
        prop_assert!((reference.alpha - alpha).abs() <= 1e-9, "reference alpha {} vs {}", reference.alpha, alpha);
        for k in 0..w.len() {
            let truth = if k == rotor { alpha * w[k] } else { w[k] };
            prop_assert!(close(out.effect[k], truth, 1e-9, scale), "fast W*[{}]", k);
            prop_assert!(close(reference.effect[k], truth, 1e-9, scale), "reference W*[{}]", k);
        }
    }

    /// The closed form equals the literal Algorithm 1 on noisy wrenches, for every
    /// hypothesis: α (absolute 1e-9, α is dimensionless), residuals and Ŵ* (1e-9 relative
    /// to the right-hand side ‖W̄ − Ŵ‖ of eq. 29, resp. ‖W̄‖), the rotor whenever the
    /// best two residuals differ by more than rounding.
    #[test]
    fn fast_equals_reference(
        (generic, e, spins, w, _scale, rotor, alpha) in case(),
        noise in prop::collection::vec(-1.0f64..1.0, 4),
        noise_size in prop_oneof![Just(0.0), Just(1e-3), Just(0.1), Just(1.0)],
    ) {
        let a = allocation(generic, &e, &spins);
        prop_assume!(well_isolable(&a));
        let exact = faulty_wrench(&a, &w, rotor, alpha);
        let size = norm(&exact);
        let chi = [0, 1, 2, 3].map(|k| exact[k] + noise_size * size * noise[k]);
        let iso = Isolator::new(&a).unwrap();
        let mut out = iso.new_result();
        iso.isolate(&w, &chi, &mut out).unwrap();
        let reference = isolate_reference(&a, &w, &chi).unwrap();
        let rhs: Vec<f64> = w.iter().zip(&reference.identified_effect).map(|(x, y)| x - y).collect();
        let rhs_norm = norm(&rhs);
        let w_norm = norm(&w);
        for i in 0..w.len() {
            prop_assert!(close(out.alphas[i], reference.alphas[i], 1e-9, 1.0f64.max(reference.alphas[i].abs())),
                "alpha[{}]: fast {} reference {}", i, out.alphas[i], reference.alphas[i]);
            prop_assert!(close(out.residuals[i], reference.residuals[i], 1e-9, rhs_norm),
                "residual[{}]: fast {} reference {} (rhs {})", i, out.residuals[i], reference.residuals[i], rhs_norm);
        }
        let mut sorted = reference.residuals.clone();
        sorted.sort_by(f64::total_cmp);
        if sorted[1] - sorted[0] > 1e-9 * rhs_norm {
            prop_assert_eq!(out.best, reference.rotor);
            for k in 0..w.len() {
                prop_assert!(close(out.effect[k], reference.effect[k], 1e-9, w_norm), "W*[{}]", k);
                prop_assert!(close(out.factors[k] * w[k], reference.factors[k] * w[k], 1e-9, w_norm), "factor[{}]", k);
            }
            // Ŵ*_best = α̂ W̄_best: the literal Λ̂ of eq. (34) carries α̂ at the best rotor.
            let i = reference.rotor;
            prop_assert!(close(reference.factors[i] * w[i], reference.alpha * w[i], 1e-9, w_norm + rhs_norm),
                "factor {} alpha {}", reference.factors[i], reference.alpha);
        }
    }

    /// A parallel pair `(i, j)` (column j = k · column i): a fault on either is reported as
    /// ambiguous between exactly those two, with or without noise.
    #[test]
    fn parallel_pair_is_ambiguous(
        (generic, e, spins, w, _scale, rotor, alpha) in case(),
        factor in prop_oneof![0.3f64..3.0, -3.0f64..-0.3],
        partner_offset in 1usize..12,
        noise in prop::collection::vec(-1.0f64..1.0, 4),
        noise_size in prop_oneof![Just(0.0), Just(1e-3)],
    ) {
        let n = w.len();
        let base = allocation(generic, &e, &spins);
        let partner = (rotor + partner_offset) % n;
        prop_assume!(partner != rotor);
        let cols: Vec<[f64; 4]> = (0..n)
            .map(|c| if c == partner { base.column(rotor).map(|x| factor * x) } else { base.column(c) })
            .collect();
        let a = AllocationMatrix::from_columns(cols);
        let report = assumptions::check(&a).unwrap();
        prop_assume!(report.surjective && report.margins.rank > 1e-4);
        prop_assert!(!report.isolable);
        let exact = faulty_wrench(&a, &w, rotor, alpha);
        let size = norm(&exact);
        let chi = [0, 1, 2, 3].map(|k| exact[k] + noise_size * size * noise[k]);
        let iso = Isolator::new(&a).unwrap();
        prop_assert!(iso.separation(rotor) < 1e-12);
        let mut out = iso.new_result();
        iso.isolate(&w, &chi, &mut out).unwrap();
        let pair = if rotor < partner { [rotor, partner] } else { [partner, rotor] };
        // With noise the deficit may point at a third rotor when the fault is small;
        // whenever it points into the pair, the answer must be the ambiguity.
        prop_assume!(noise_size == 0.0 || pair.contains(&out.best));
        match out.outcome {
            Outcome::Ambiguous { rotors, .. } => prop_assert_eq!(rotors, pair),
            other => prop_assert!(false, "expected ambiguity between {:?}, got {:?} (confidence {})", pair, other, out.confidence),
        }
        prop_assert!(out.confidence <= 1e-9);
    }

    /// Wrench error δ (χ̂ = A Λ_i W̄ + δ): hypothesis i's factor moves by exactly
    /// (A⁺δ)_i / (p_i W̄_i), so |α̂_i − α| ≤ ‖(A⁺)_{i,:}‖ ‖δ‖ / (p_i W̄_i); and the right
    /// rotor is chosen whenever (1 − α) W̄_i √p_i (1 − max_j |cos θ_ij|) > 2 ‖A⁺δ‖.
    /// p_i and A⁺ are taken from the allocation module's SVD, not from the isolator.
    #[test]
    fn wrench_error_bound(
        (generic, e, spins, w, _scale, rotor, alpha) in case(),
        direction in prop::collection::vec(-1.0f64..1.0, 4),
        eta in 0.01f64..2.0,
    ) {
        let a = allocation(generic, &e, &spins);
        prop_assume!(well_isolable(&a));
        let f = a.factorize().unwrap();
        let n = w.len();
        let pinv = f.pseudo_inverse_rows();
        let null = f.null_basis();
        let p_i = 1.0 - (0..null.ncols()).map(|c| null[(rotor, c)].powi(2)).sum::<f64>();
        let row_norm = norm(&pinv[rotor]);
        // max_j |cos θ_ij| from P = I − N Nᵀ.
        let p = |r: usize, c: usize| (if r == c { 1.0 } else { 0.0 }) - (0..null.ncols()).map(|k| null[(r, k)] * null[(c, k)]).sum::<f64>();
        let max_cos = (0..n).filter(|&j| j != rotor).map(|j| p(rotor, j).abs() / (p_i * p(j, j)).sqrt()).fold(0.0, f64::max);
        let dir_norm = norm(&direction);
        prop_assume!(dir_norm > 1e-3);
        // δ scaled so that the sufficient condition holds for eta < 1 (pinv norm bound).
        let pinv_dir: Vec<f64> = pinv.iter().map(|r| (0..4).map(|k| r[k] * direction[k] / dir_norm).sum()).collect();
        let gain = norm(&pinv_dir);
        let margin = (1.0 - alpha) * w[rotor] * p_i.sqrt() * (1.0 - max_cos);
        let eps = eta * margin / (2.0 * gain);
        let delta: Vec<f64> = direction.iter().map(|d| eps * d / dir_norm).collect();
        let exact = faulty_wrench(&a, &w, rotor, alpha);
        let chi = [0, 1, 2, 3].map(|k| exact[k] + delta[k]);

        let iso = Isolator::new(&a).unwrap();
        let mut out = iso.new_result();
        iso.isolate(&w, &chi, &mut out).unwrap();
        let shift = (0..4).map(|k| pinv[rotor][k] * delta[k]).sum::<f64>() / (p_i * w[rotor]);
        let bound = row_norm * eps / (p_i * w[rotor]);
        let err = out.alphas[rotor] - alpha;
        prop_assert!((err - shift).abs() <= 1e-9 * (1.0 + shift.abs()), "α̂ − α = {} but (A⁺δ)_i/(p_i W̄_i) = {}", err, shift);
        prop_assert!(err.abs() <= bound * (1.0 + 1e-9) + 1e-12, "|α̂ − α| = {} > bound {}", err.abs(), bound);
        if eta < 1.0 {
            prop_assert_eq!(out.best, rotor, "condition holds (eta {}) but rotor {} chosen", eta, out.best);
        }
    }
}

/// Exhaustive on the X8: every ordered pair of faults (r1, α1) then (r2, α2) with exact
/// wrenches is recovered: the first on A, the second on Â = A Λ̂₁ relative to it, and the
/// cumulative factors equal the truth. Includes r2 = r1 (further degradation).
#[test]
fn two_sequential_faults_on_x8_are_recovered() {
    let a = presets::x8_octorotor().allocation_matrix();
    let n = a.rotor_count();
    let w: Vec<f64> = (0..n).map(|k| 1.5e5 * (1.0 + 0.05 * k as f64)).collect();
    let (alpha1, alpha2) = (0.4, 0.6);
    for r1 in 0..n {
        for r2 in 0..n {
            let mut model = FaultModel::new(&a).unwrap();
            let iso = model.isolator(Default::default()).unwrap();
            let mut out = iso.new_result();
            iso.isolate(&w, &faulty_wrench(&a, &w, r1, alpha1), &mut out).unwrap();
            let (rotor, alpha) = out.isolated().unwrap();
            assert_eq!(rotor, r1);
            assert!((alpha - alpha1).abs() < 1e-9);
            model.apply(rotor, alpha).unwrap();
            assert!(model.further_fault_isolable());

            // Truth: both faults act on the healthy airframe.
            let mut truth = vec![1.0; n];
            truth[r1] *= alpha1;
            truth[r2] *= alpha2;
            let actual: Vec<f64> = (0..n).map(|k| truth[k] * w[k]).collect();
            let chi = a.wrench(&actual);
            let iso2 = model.isolator(Default::default()).unwrap();
            let mut out2 = iso2.new_result();
            iso2.isolate(&w, &chi, &mut out2).unwrap();
            let (rotor2, alpha_rel) = out2.isolated().unwrap();
            assert_eq!(rotor2, r2, "faults {r1} then {r2}");
            assert!((alpha_rel - alpha2).abs() < 1e-9, "relative alpha {alpha_rel}");
            model.apply(rotor2, alpha_rel).unwrap();
            for k in 0..n {
                assert!((model.factors()[k] - truth[k]).abs() < 1e-9, "factor {k}: {:?}", model.factors());
            }
        }
    }
}

/// A rotor reconstructed dead (α̂ = 0) makes Â fail eq. (14) (a zero column), but the
/// other 7 rotors of the X8 still isolate a second fault; on the hexarotor, after two
/// dead rotors, the checker on the living four decides.
#[test]
fn dead_rotor_and_further_isolability() {
    let a = presets::x8_octorotor().allocation_matrix();
    let w = vec![1.5e5; 8];
    let mut model = FaultModel::new(&a).unwrap();
    model.apply(2, 0.0).unwrap();
    assert!(!model.report().isolable, "a zero column is parallel to everything");
    assert_eq!(model.report().zero_columns, vec![2]);
    assert!(model.further_fault_isolable());
    let iso = model.isolator(Default::default()).unwrap();
    assert!(iso.leverage(2) < 1e-12);
    let mut truth = [1.0; 8];
    truth[2] = 0.0;
    truth[5] = 0.5;
    let chi = a.wrench(&(0..8).map(|k| truth[k] * w[k]).collect::<Vec<_>>());
    let mut out = iso.new_result();
    iso.isolate(&w, &chi, &mut out).unwrap();
    assert_eq!(out.isolated().map(|(r, _)| r), Some(5));
    assert!((out.alphas[5] - 0.5).abs() < 1e-9);

    // Killing both rotors of a coaxial pair leaves the X8 a quadrotor-like 6: still
    // isolable? Kill rotors 1 and 2 (0-based 0, 1, the front-right pair).
    let mut two_dead = FaultModel::new(&a).unwrap();
    two_dead.apply(0, 0.0).unwrap();
    two_dead.apply(1, 0.0).unwrap();
    let living_cols: Vec<[f64; 4]> = (2..8).map(|k| a.column(k)).collect();
    let expect = assumptions::check(&AllocationMatrix::from_columns(living_cols)).unwrap().isolable;
    assert_eq!(two_dead.further_fault_isolable(), expect);
}

/// Hexarotor with two opposite rotors dead: the four living rotors (1, 2, 4, 5 or the
/// like) keep rank 4 or not; the model refuses to build an isolator and says why when
/// the living columns are not isolable.
#[test]
fn refusal_names_the_reason() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let mut found_refusal = false;
    for r1 in 0..6 {
        for r2 in r1 + 1..6 {
            let mut model = FaultModel::new(&a).unwrap();
            model.apply(r1, 0.0).unwrap();
            model.apply(r2, 0.0).unwrap();
            let living: Vec<[f64; 4]> = (0..6).filter(|&k| k != r1 && k != r2).map(|k| a.column(k)).collect();
            let expect = assumptions::check(&AllocationMatrix::from_columns(living)).unwrap();
            assert_eq!(model.further_fault_isolable(), expect.isolable, "dead {r1}, {r2}");
            if !expect.isolable {
                found_refusal = true;
                let err = model.isolator(Default::default()).unwrap_err().to_string();
                assert!(err.contains("not isolable") || err.contains("rank"), "{err}");
            }
        }
    }
    assert!(found_refusal, "two dead hexarotor rotors should leave some pair non-isolable");
}

/// α̂ outside [0, 1] is not acted on (§4.1).
#[test]
fn out_of_range_alpha_is_not_applied() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let mut model = FaultModel::new(&a).unwrap();
    assert!(model.apply(0, -0.05).is_err());
    assert!(model.apply(0, 1.2).is_err());
    assert!(model.apply(6, 0.5).is_err());
    assert_eq!(model.factors(), &[1.0; 6]);
}

/// A rotor commanded to zero (or nearly) cannot be diagnosed (eq. 19 needs W̄_i ≠ 0):
/// a deficit pointing at it gives NotIdentifiable, not an α.
#[test]
fn rotor_commanded_near_zero_is_not_identifiable() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    let mut w = vec![1.5e5; 6];
    w[3] = 10.0; // 1e-4 of the others, below min_command_ratio = 1e-3
                 // A wrench deficit in rotor 4's direction, larger than its whole command.
    let col = a.column(3);
    let chi0 = a.wrench(&w);
    let chi = [0, 1, 2, 3].map(|k| chi0[k] - 1e3 * col[k]);
    let mut out = iso.new_result();
    iso.isolate(&w, &chi, &mut out).unwrap();
    assert_eq!(out.outcome, Outcome::NotIdentifiable { rotor: 3, commanded: 10.0 });
    // Commanded exactly zero: the hypothesis is Γ_i = 0 (eq. 29) and explains nothing,
    // exactly as in the literal algorithm.
    w[3] = 0.0;
    let chi = [0, 1, 2, 3].map(|k| a.wrench(&w)[k] - 1e3 * col[k]);
    iso.isolate(&w, &chi, &mut out).unwrap();
    let reference = isolate_reference(&a, &w, &chi).unwrap();
    assert!((out.residuals[3] - out.deficit_norm).abs() <= 1e-12 * out.deficit_norm);
    assert!((reference.residuals[3] - out.residuals[3]).abs() <= 1e-9 * out.deficit_norm);
    assert_eq!(out.alphas[3], 1.0);
    assert!((reference.alphas[3] - 1.0).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------
// On the crate's public strategies (feature `proptest`), as a dependent would write
// them (`docs/src/library.md` shows the first one).
// ---------------------------------------------------------------------------------

mod public_strategies {
    use proptest::prelude::*;
    use rotor_ftc::isolation::reconstruction::FaultModel;
    use rotor_ftc::isolation::{Isolator, IsolatorSettings, Outcome};
    use rotor_ftc::proptest::{commanded_effect, double_fault, isolable_airframe, single_fault, wrench_noise};

    fn with_fault(w: &[f64], rotor: usize, alpha: f64) -> Vec<f64> {
        let mut v = w.to_vec();
        v[rotor] *= alpha;
        v
    }

    proptest! {
        #![proptest_config(rotor_ftc::proptest::config(48))]

        /// Every isolable airframe (flat, tilted, coaxial; n = 4..10): an exact single
        /// fault is isolated with its rotor and α, and the reconstructed allocation
        /// Â = A Λ̂ stays isolable (a column scaled by α > 0 keeps its direction).
        #[test]
        fn single_fault_is_isolated_and_the_reconstruction_stays_isolable(
            (airframe, fault, w) in isolable_airframe(4..=10).prop_flat_map(|a| {
                let n = a.rotor_count();
                (Just(a), single_fault(n, 0.1..0.95), commanded_effect(n, 2e4..=2e5))
            })
        ) {
            let a = airframe.allocation_matrix();
            let iso = Isolator::new(&a).unwrap();
            let mut out = iso.new_result();
            iso.isolate(&w, &a.wrench(&with_fault(&w, fault.rotor, fault.alpha)), &mut out).unwrap();
            let Outcome::Isolated { rotor, alpha } = out.outcome else {
                return Err(TestCaseError::fail(format!("{:?} for {:?}", out.outcome, fault)));
            };
            prop_assert_eq!(rotor, fault.rotor);
            prop_assert!((alpha - fault.alpha).abs() <= 1e-7, "alpha {} vs {}", alpha, fault.alpha);
            let mut model = FaultModel::new(&a).unwrap();
            model.apply(rotor, alpha.clamp(0.0, 1.0)).unwrap();
            prop_assert!(model.report().isolable && model.further_fault_isolable());
        }

        /// Two sequential faults (Remark 5): after the first is reconstructed, the second
        /// is isolated on Â with the factor relative to the model, and the cumulative
        /// factors are the truth.
        #[test]
        fn sequential_double_faults_are_recovered(
            (airframe, [f, g], w) in isolable_airframe(5..=10).prop_flat_map(|a| {
                let n = a.rotor_count();
                (Just(a), double_fault(n, 0.2..0.9), commanded_effect(n, 2e4..=2e5))
            })
        ) {
            let a = airframe.allocation_matrix();
            let iso = Isolator::new(&a).unwrap();
            let mut out = iso.new_result();
            iso.isolate(&w, &a.wrench(&with_fault(&w, f.rotor, f.alpha)), &mut out).unwrap();
            let (r1, a1) = out.isolated().ok_or_else(|| TestCaseError::fail(format!("{:?}", out.outcome)))?;
            prop_assert_eq!(r1, f.rotor);
            let mut model = FaultModel::new(&a).unwrap();
            model.apply(r1, a1).unwrap();
            let both = with_fault(&with_fault(&w, f.rotor, f.alpha), g.rotor, g.alpha);
            let second = model.isolator(IsolatorSettings::default()).unwrap();
            let mut out2 = second.new_result();
            second.isolate(&w, &a.wrench(&both), &mut out2).unwrap();
            let (r2, a2) = out2.isolated().ok_or_else(|| TestCaseError::fail(format!("{:?}", out2.outcome)))?;
            prop_assert_eq!(r2, g.rotor);
            model.apply(r2, a2).unwrap();
            prop_assert!((model.factors()[f.rotor] - f.alpha).abs() <= 1e-6);
            prop_assert!((model.factors()[g.rotor] - g.alpha).abs() <= 1e-6);
        }

        /// Wrench noise far below the lost wrench leaves the rotor unchanged: δ of at most
        /// 1e-6 of the lost wrench per component, on faults with α ≤ 0.7.
        #[test]
        fn small_wrench_noise_keeps_the_rotor(
            (airframe, fault, w, u) in isolable_airframe(4..=10).prop_flat_map(|a| {
                let n = a.rotor_count();
                (Just(a), single_fault(n, 0.0..0.7), commanded_effect(n, 2e4..=2e5), wrench_noise([1.0; 4]))
            })
        ) {
            let a = airframe.allocation_matrix();
            let exact = a.wrench(&with_fault(&w, fault.rotor, fault.alpha));
            let lost = (1.0 - fault.alpha) * w[fault.rotor];
            let col = a.column(fault.rotor);
            let size = 1e-6 * lost * col.iter().map(|x| x * x).sum::<f64>().sqrt();
            let chi = [0, 1, 2, 3].map(|k| exact[k] + size * u[k]);
            let iso = Isolator::new(&a).unwrap();
            let mut out = iso.new_result();
            iso.isolate(&w, &chi, &mut out).unwrap();
            prop_assert_eq!(out.best, fault.rotor, "{:?}", out.outcome);
        }
    }
}
