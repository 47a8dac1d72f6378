//! Theorem 1 checked literally, exhaustively over single-rotor faults: with an exact
//! wrench `χ = A Λ_i W̄`, for which hypotheses `j` is eq. (19),
//! `Ŵ + N ν = Λ_j W̄` with unknowns `ν` and the factor `α_j`, solvable? Everything
//! here is Householder QR (`allocation_reference.rs`: `A⁺χ`, null basis, least
//! squares), independent of the library's faer factorisation; the library's checker verdict is compared with the result.
//!
//! `proofs/theorem1_isolability.md` (unique isolation ⇔ eq. 14 under rank 4, and
//! `Ŵ* = Λ_i W̄`), `proofs/least_rotor_count.md` (n = 4 and n = 5).

use nalgebra::{DMatrix, DVector};
use rotor_ftc::airframe::{presets, Airframe};
use rotor_ftc::allocation::assumptions;

#[path = "allocation_reference.rs"]
mod linalg;

fn matrix(airframe: &Airframe) -> DMatrix<f64> {
    let a = airframe.allocation_matrix();
    DMatrix::from_fn(4, a.rotor_count(), |r, c| a.get(r, c))
}

fn load(rel: &str) -> Airframe {
    Airframe::load(&format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

use linalg::{min_norm_solution, null_basis};

/// The hypotheses `j` (0-based) for which eq. (19), `Ŵ + N ν = Λ_j(β) W̄`, has a
/// solution `(ν, β)`, with the recovered `β` and `Ŵ* = Ŵ + N ν`.
fn consistent_hypotheses(
    a: &DMatrix<f64>,
    w_bar: &DVector<f64>,
    chi: &DVector<f64>,
) -> Vec<(usize, f64, DVector<f64>)> {
    let n = a.ncols();
    let w_hat = min_norm_solution(a, chi); // eq. (16), Ŵ = A⁺χ
    let nb = null_basis(a);
    let k = nb.ncols();
    let mut out = Vec::new();
    let scale = w_bar.norm();
    for j in 0..n {
        // Λ_j(β) W̄ = W̄ + (β − 1) W̄_j e_j, so [N, e_j] [ν; γ] = W̄ − Ŵ with
        // γ = −(β − 1) W̄_j (scaled by ‖W̄‖ so that every column has unit size). If
        // W̄_j = 0 the hypothesis does not depend on β: the system is N ν = W̄ − Ŵ.
        let cols = if w_bar[j] == 0.0 { k } else { k + 1 };
        let mut m = DMatrix::zeros(n, cols);
        m.view_mut((0, 0), (n, k)).copy_from(&nb);
        if cols > k {
            m[(j, k)] = 1.0;
        }
        let rhs = (w_bar - &w_hat) / scale;
        // Least squares by Householder QR ([N, e_j] has full column rank unless e_j ∈
        // range N, i.e. unless rotor j is absent from every null vector).
        let x = least_squares(&m, &rhs);
        let residual = (&m * &x - &rhs).norm();
        if residual <= 1e-9 {
            let nu = x.rows(0, k).clone_owned() * scale;
            let beta = if cols > k { 1.0 - x[k] * scale / w_bar[j] } else { f64::NAN };
            out.push((j, beta, &w_hat + &nb * nu));
        }
    }
    out
}

/// `argmin ‖M x − b‖` for `M` of full column rank (QR), or the minimum-norm solution
/// restricted to the first `k` columns when the last is dependent on them.
fn least_squares(m: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let qr = m.clone().qr();
    let r = qr.r();
    let k = m.ncols();
    let scale = r.diagonal().abs().max();
    if r[(k - 1, k - 1)].abs() <= 1e-12 * scale {
        // e_j lies in range(N): drop it (γ = 0); N has orthonormal columns.
        let n = m.columns(0, k - 1).clone_owned();
        let nu = n.transpose() * b;
        return nu.insert_row(k - 1, 0.0);
    }
    let y = qr.q().transpose() * b;
    r.solve_upper_triangular(&y).expect("full column rank")
}

/// A hover-like command: `W̄ = A⁺ (0, 0, 0, T)` plus a pattern that keeps every entry
/// non-zero and distinct.
fn command(a: &DMatrix<f64>) -> DVector<f64> {
    let n = a.ncols();
    let hover = min_norm_solution(a, &DVector::from_vec(vec![0.0, 0.0, 0.0, 60.0]));
    DVector::from_fn(n, |i, _| hover[i] * (1.0 + 0.05 * (i as f64 + 1.0)))
}

fn faulty(w_bar: &DVector<f64>, i: usize, alpha: f64) -> DVector<f64> {
    let mut w = w_bar.clone();
    w[i] *= alpha;
    w
}

/// Every single-rotor fault of every isolable airframe here is consistent with its
/// own hypothesis only, recovers `α_i` and `Ŵ* = Λ_i W̄`; and the checker says
/// isolable. The 5-rotor example and the 4-rotor quad are included.
#[test]
fn single_faults_are_uniquely_isolated_on_isolable_airframes() {
    let airframes = [
        presets::paper_hexarotor(),
        presets::x8_octorotor(),
        load("airframes/pentarotor-example.toml"),
        load("tests/data/px4/4001_quad_x"),
        load("tests/data/px4/6001_hexa_x"),
        load("tests/data/px4/12001_octo_cox"),
        load("tests/data/px4/10019_omnicopter"),
    ];
    for airframe in &airframes {
        let a = matrix(airframe);
        assert!(assumptions::check(&airframe.allocation_matrix()).unwrap().isolable, "{}", airframe.name());
        let w_bar = command(&a);
        assert!(w_bar.iter().all(|w| w.abs() > 1.0), "{}: W̄ = {w_bar}", airframe.name());
        for i in 0..a.ncols() {
            for alpha in [0.0, 0.4, 0.8, 0.99, 1.5] {
                let truth = faulty(&w_bar, i, alpha);
                let chi = &a * &truth;
                let found = consistent_hypotheses(&a, &w_bar, &chi);
                let js: Vec<usize> = found.iter().map(|h| h.0).collect();
                assert_eq!(js, vec![i], "{}: fault ({}, {alpha})", airframe.name(), i + 1);
                let (_, beta, w_star) = &found[0];
                assert!((beta - alpha).abs() <= 1e-9, "{}: β = {beta}, α = {alpha}", airframe.name());
                assert!((w_star - &truth).norm() <= 1e-9 * truth.norm(), "{}: Ŵ* ≠ Λ_i W̄", airframe.name());
            }
        }
    }
}

/// Eq. (36) as printed: a fault on rotor 6 is equally consistent with rotor 8 (and the
/// converse), every other fault is unique. The checker's verdict (pair [6, 8]) is
/// exactly the set of confusable faults.
#[test]
fn the_printed_octorotor_confuses_exactly_rotors_6_and_8() {
    let airframe = presets::paper_octorotor_as_printed();
    let a = matrix(&airframe);
    let report = assumptions::check(&airframe.allocation_matrix()).unwrap();
    assert_eq!(report.parallel_pairs, vec![[5, 7]]);
    let w_bar = command(&a);
    for i in 0..8 {
        let chi = &a * faulty(&w_bar, i, 0.5);
        let js: Vec<usize> = consistent_hypotheses(&a, &w_bar, &chi).iter().map(|h| h.0 + 1).collect();
        let expected = match i + 1 {
            6 | 8 => vec![6, 8],
            k => vec![k],
        };
        assert_eq!(js, expected, "fault on rotor {}", i + 1);
    }
}

/// `W̄_i = 0`: the fault changes nothing, every hypothesis is consistent (with
/// `β = 1`, or any β for rotor i): a rotor commanded to zero cannot be diagnosed.
#[test]
fn a_rotor_commanded_to_zero_cannot_be_diagnosed() {
    let a = matrix(&presets::paper_hexarotor());
    let mut w_bar = command(&a);
    w_bar[2] = 0.0;
    let chi = &a * faulty(&w_bar, 2, 0.3);
    assert_eq!(consistent_hypotheses(&a, &w_bar, &chi).len(), 6);
}

/// A zero column (a rotor whose thrust and torque vanish, e.g. a horizontal axis
/// through the centre with `k_d = 0`): its fault is invisible, the checker refuses it.
#[test]
fn a_zero_column_makes_isolation_impossible() {
    let mut a = matrix(&presets::paper_hexarotor());
    a = a.insert_column(6, 0.0);
    let w_bar = DVector::from_fn(7, |i, _| 1000.0 + 10.0 * i as f64);
    let chi = &a * faulty(&w_bar, 6, 0.2);
    assert_eq!(consistent_hypotheses(&a, &w_bar, &chi).len(), 7);
    let cols: Vec<[f64; 4]> = (0..7).map(|c| [a[(0, c)], a[(1, c)], a[(2, c)], a[(3, c)]]).collect();
    let r = assumptions::check(&rotor_ftc::allocation::AllocationMatrix::from_columns(cols)).unwrap();
    assert!(r.surjective && !r.isolable);
    assert_eq!(r.zero_columns, vec![6]);
    assert_eq!(r.parallel_pairs, (0..6).map(|i| [i, 6]).collect::<Vec<_>>());
}

/// n = 5: N is one vector; eq. (18) says it has at least 3 non-zero entries. The
/// pentagon example is mirror-symmetric about rotor 2's arm (rotors 1, 3 both ccw,
/// 4, 5 both cw), so `N₂ = 0` and N has exactly 4 non-zero entries: still isolable,
/// but rotor 2 carries no redundancy: without it the other four columns have rank 3.
#[test]
fn five_rotors_one_null_vector() {
    let airframe = load("airframes/pentarotor-example.toml");
    let a = matrix(&airframe);
    let report = assumptions::check(&airframe.allocation_matrix()).unwrap();
    assert!(report.isolable && report.redundant && !report.paper_rotor_count && report.proof_rotor_count);
    let nb = null_basis(&a);
    assert_eq!(nb.ncols(), 1);
    let nonzero: Vec<usize> = (0..5).filter(|&k| nb[k].abs() > 1e-12).map(|k| k + 1).collect();
    assert_eq!(nonzero, vec![1, 3, 4, 5], "N = {nb}");
    for lost in 0..5 {
        let kept: Vec<usize> = (0..5).filter(|&k| k != lost).collect();
        let s = linalg::singular_values(&a.select_columns(&kept));
        let rank = s.iter().filter(|&&x| x > 1e-9 * s[0]).count();
        assert_eq!(rank, if lost == 1 { 3 } else { 4 }, "without rotor {}", lost + 1);
    }
}

/// n = 4: A is invertible, `W = A⁻¹ χ` directly (Ŵ = Λ_i W̄ without any search), and a
/// lost rotor leaves `A Λ_i` of rank 3: nothing is redundant.
#[test]
fn four_rotors_isolation_is_direct_and_nothing_is_redundant() {
    let airframe = load("tests/data/px4/4001_quad_x");
    let a = matrix(&airframe);
    let inv = a.clone().try_inverse().expect("rank 4");
    let w_bar = command(&a);
    for i in 0..4 {
        let truth = faulty(&w_bar, i, 0.6);
        let w = &inv * (&a * &truth);
        assert!((w - &truth).norm() <= 1e-9 * truth.norm());
        let lost = faulty(&DVector::from_element(4, 1.0), i, 0.0);
        let reduced = &a * DMatrix::from_diagonal(&lost);
        let s = linalg::singular_values(&reduced);
        assert!(s[3] <= 1e-12 * s[0], "rotor {} lost: rank 4?", i + 1);
    }
    let report = assumptions::check(&airframe.allocation_matrix()).unwrap();
    assert!(report.isolable && !report.redundant);
}

/// For every n ≥ 4 there is an isolable A: columns on the moment curve
/// `(1, t, t², t³)` at distinct `t` (every 4 of them form a Vandermonde matrix, so
/// rank 4 and no two are parallel). `proofs/least_rotor_count.md`.
#[test]
fn moment_curve_columns_are_isolable_for_every_n() {
    for n in 4..=12 {
        let cols: Vec<[f64; 4]> = (0..n)
            .map(|k| {
                let t = -1.0 + 2.0 * k as f64 / (n - 1) as f64;
                [1.0, t, t * t, t * t * t]
            })
            .collect();
        let r = assumptions::check(&rotor_ftc::allocation::AllocationMatrix::from_columns(cols)).unwrap();
        assert!(r.surjective && r.pairwise_independent && r.row_deletion_full_rank && r.isolable, "n = {n}: {r:?}");
        assert_eq!(r.redundant, n > 4);
    }
}

mod random {
    use super::*;
    use proptest::prelude::*;

    /// Random 4×n with entries in [−1, 1], unscaled: the literal solve of eq. (19) in
    /// `consistent_hypotheses` works on the raw matrix with a 1e-9 residual test, which
    /// needs a moderate condition number (row scaling is covered by the checker's own
    /// tests, `proofs/row_equilibration.md`).
    fn generic() -> impl Strategy<Value = DMatrix<f64>> {
        (5usize..=12)
            .prop_flat_map(|n| prop::collection::vec(-1.0f64..1.0, 4 * n).prop_map(move |v| DMatrix::from_vec(4, n, v)))
    }

    fn checker(a: &DMatrix<f64>) -> assumptions::AssumptionReport {
        let cols: Vec<[f64; 4]> = (0..a.ncols()).map(|c| [a[(0, c)], a[(1, c)], a[(2, c)], a[(3, c)]]).collect();
        assumptions::check(&rotor_ftc::allocation::AllocationMatrix::from_columns(cols)).unwrap()
    }

    proptest! {
        #![proptest_config(rotor_ftc::proptest::config(32))]

        /// Theorem, (b) ⇒ (a): on random matrices the checker calls isolable, a random
        /// single fault is consistent with its own hypothesis only.
        #[test]
        fn random_isolable_matrices_isolate_every_fault(
            a in generic(),
            w in prop::collection::vec(0.5f64..2.0, 12),
            i in any::<prop::sample::Index>(),
            alpha in 0.0f64..0.95,
        ) {
            let n = a.ncols();
            let report = checker(&a);
            prop_assume!(report.isolable && report.margins.rank > 1e-4 && report.margins.pairwise > 1e-4);
            let w_bar = DVector::from_fn(n, |k, _| 1e5 * w[k]);
            let i = i.index(n);
            let truth = faulty(&w_bar, i, alpha);
            let found = consistent_hypotheses(&a, &w_bar, &(&a * &truth));
            prop_assert_eq!(found.iter().map(|h| h.0).collect::<Vec<_>>(), vec![i]);
            prop_assert!((found[0].1 - alpha).abs() <= 1e-8);
            prop_assert!((&found[0].2 - &truth).norm() <= 1e-8 * truth.norm());
        }

        /// Theorem, (a) ⇒ (b): make column j parallel to column i (factor c of either
        /// sign); a fault on i is then also consistent with j, with the factor
        /// β = 1 + (α − 1) W̄_i / (c W̄_j) of the proof, and the checker names [i, j].
        #[test]
        fn a_parallel_pair_makes_faults_ambiguous(
            a in generic(),
            w in prop::collection::vec(0.5f64..2.0, 12),
            ij in (any::<prop::sample::Index>(), any::<prop::sample::Index>()),
            c in prop_oneof![0.2f64..5.0, -5.0f64..-0.2],
            alpha in 0.0f64..0.95,
        ) {
            let mut a = a;
            let n = a.ncols();
            let i = ij.0.index(n);
            let j = (i + 1 + ij.1.index(n - 1)) % n;
            let col = a.column(i) * c;
            a.set_column(j, &col);
            let report = checker(&a);
            prop_assert!(report.parallel_pairs.contains(&[i.min(j), i.max(j)]));
            prop_assume!(report.margins.rank > 1e-4);
            prop_assert!(!report.isolable);
            let w_bar = DVector::from_fn(n, |k, _| 1e5 * w[k]);
            let found = consistent_hypotheses(&a, &w_bar, &(&a * faulty(&w_bar, i, alpha)));
            let js: Vec<usize> = found.iter().map(|h| h.0).collect();
            prop_assert!(js.contains(&i) && js.contains(&j), "{:?}", js);
            let beta_j = found.iter().find(|h| h.0 == j).unwrap().1;
            // a_j = c a_i, so a_i = a_j / c: β − 1 = (α − 1) W̄_i / (c W̄_j).
            let expected = 1.0 + (alpha - 1.0) * w_bar[i] / (c * w_bar[j]);
            prop_assert!((beta_j - expected).abs() <= 1e-8 * expected.abs().max(1.0), "{} vs {}", beta_j, expected);
        }

        /// Theorem 1 widened (the design review's thresholds): n = 4 included; rows scaled by random
        /// units (the library sees S B, the literal reference the unscaled B: the verdict
        /// is invariant, `proofs/row_equilibration.md`); every rotor's fault on each matrix;
        /// exactly parallel, near-parallel (1e-13, 1e-6, 1e-3) and rank-deficient
        /// matrices kept and judged both ways; and the isolator itself against the literal
        /// solve, not only the checker's verdict.
        #[test]
        fn widened_theorem1_every_fault_scaled_rows_degenerate_kept(
            n in 4usize..=8,
            entries in prop::collection::vec(-1.0f64..1.0, 32),
            noise in prop::collection::vec(-1.0f64..1.0, 4),
            units in prop::collection::vec(-6.0f64..2.0, 4),
            w in prop::collection::vec(0.5f64..2.0, 8),
            mode in 0usize..6,
            ij in (any::<prop::sample::Index>(), any::<prop::sample::Index>()),
            c in prop_oneof![0.2f64..5.0, -5.0f64..-0.2],
            alpha in 0.0f64..0.95,
        ) {
            let mut b = DMatrix::from_fn(4, n, |r, k| entries[4 * k + r]);
            let i0 = ij.0.index(n);
            let j0 = (i0 + 1 + ij.1.index(n - 1)) % n;
            // mode 0: generic; 1: exactly parallel; 2–4: near-parallel at 1e-13, 1e-6, 1e-3;
            // 5: rank 3 (row 4 a multiple of row 1).
            let eps = [0.0, 0.0, 1e-13, 1e-6, 1e-3, 0.0][mode];
            if (1..=4).contains(&mode) {
                let col = b.column(i0) * c + DVector::from_fn(4, |r, _| eps * noise[r]);
                b.set_column(j0, &col);
            }
            if mode == 5 {
                let row = b.row(0) * c;
                b.set_row(3, &row);
            }
            let scale: Vec<f64> = units.iter().map(|u| 10f64.powf(*u)).collect();
            let a = DMatrix::from_fn(4, n, |r, k| b[(r, k)] * scale[r]);
            let report = checker(&a);
            let lib = {
                let cols: Vec<[f64; 4]> = (0..n).map(|k| [a[(0, k)], a[(1, k)], a[(2, k)], a[(3, k)]]).collect();
                rotor_ftc::allocation::AllocationMatrix::from_columns(cols)
            };
            // The verdict on the scaled matrix equals the verdict on the unscaled one.
            let unscaled = checker(&b);
            prop_assert_eq!(report.isolable, unscaled.isolable);
            prop_assert_eq!(&report.parallel_pairs, &unscaled.parallel_pairs);
            prop_assert!(!report.surjective || report.pairwise_independent == report.row_deletion_full_rank);
            match mode {
                1 | 2 => prop_assert!(report.parallel_pairs.contains(&[i0.min(j0), i0.max(j0)])),
                5 => {
                    prop_assert!(!report.surjective && !report.isolable);
                    prop_assert!(rotor_ftc::isolation::Isolator::new(&lib).is_err());
                    return Ok(());
                }
                _ => {}
            }
            prop_assume!(report.surjective && report.margins.rank > 1e-4);
            // With eps = 1e-6 the literal solve's 1e-9 residual test is below the
            // near-parallel pair's separation only by 3 orders; both sides must agree.
            let iso = rotor_ftc::isolation::Isolator::new(&lib).unwrap();
            let mut out = iso.new_result();
            let w_bar = DVector::from_fn(n, |k, _| 1e5 * w[k]);
            let wb: Vec<f64> = w_bar.iter().cloned().collect();
            for i in 0..n {
                let truth = faulty(&w_bar, i, alpha);
                let found: Vec<usize> = consistent_hypotheses(&b, &w_bar, &(&b * &truth)).iter().map(|h| h.0).collect();
                let chi_v = &a * &truth;
                iso.isolate(&wb, &[chi_v[0], chi_v[1], chi_v[2], chi_v[3]], &mut out).unwrap();
                let partners: Vec<usize> = report
                    .parallel_pairs
                    .iter()
                    .filter_map(|&[p, q]| if p == i { Some(q) } else if q == i { Some(p) } else { None })
                    .collect();
                if partners.is_empty() {
                    // Isolable for this rotor: the literal solve admits rotor i alone, and
                    // the isolator picks it with the true factor.
                    prop_assert_eq!(&found, &vec![i], "mode {} rotor {}", mode, i);
                    prop_assert_eq!(out.best, i);
                    prop_assert!((out.alphas[i] - alpha).abs() <= 1e-6, "{} vs {}", out.alphas[i], alpha);
                } else {
                    // Not isolable: the literal solve admits i and its partners, and the
                    // isolator refuses to decide between two of them.
                    for p in &partners {
                        prop_assert!(found.contains(&i) && found.contains(p), "mode {}: {:?} vs {:?}", mode, found, partners);
                    }
                    let is_ambiguous = matches!(out.outcome, rotor_ftc::isolation::Outcome::Ambiguous { .. });
                    prop_assert!(is_ambiguous, "{:?}", out.outcome);
                    if let rotor_ftc::isolation::Outcome::Ambiguous { rotors, .. } = out.outcome {
                        prop_assert!(rotors.iter().all(|r| found.contains(r)), "{:?} vs {:?}", rotors, found);
                    }
                }
            }
        }
    }
}
