//! Thresholds no other test pins (of the design review): each test puts one input just
//! below and one just above a threshold, so moving the threshold (or changing the norm it
//! is measured in) fails here. Also: `check`'s verdicts do not depend on the scale of
//! k_t (the scale limits), and the (14)/(18) verdicts agree inside the window where their raw
//! margins straddle the tolerance.

use nalgebra::Vector3;
use rotor_ftc::airframe::{presets, Airframe, Rotor};
use rotor_ftc::allocation::assumptions::{self, AssumptionReport};
use rotor_ftc::allocation::double_fault::double_faults;
use rotor_ftc::allocation::{AllocationMatrix, RANK_TOLERANCE};
use rotor_ftc::isolation::{Isolator, Outcome};

fn columns(a: &AllocationMatrix) -> Vec<[f64; 4]> {
    (0..a.rotor_count()).map(|k| a.column(k)).collect()
}

fn scaled_column(a: &AllocationMatrix, k: usize, s: f64) -> AllocationMatrix {
    let mut c = columns(a);
    c[k] = c[k].map(|x| x * s);
    AllocationMatrix::from_columns(c)
}

/// The zero-column threshold of the checker: a column of D A at most
/// `RANK_TOLERANCE · σ₁` is zero. Rotor 1 of the hexarotor scaled by 1e-10 (its D A
/// norm ≈ 8e-11, below 1e-9 σ₁) is a zero column; scaled by 1e-8 (≈ 8e-9) it is not.
#[test]
fn zero_column_threshold_is_pinned() {
    let hex = presets::paper_hexarotor().allocation_matrix();
    let below = assumptions::check(&scaled_column(&hex, 0, 1e-10)).unwrap();
    assert_eq!(below.zero_columns, vec![0]);
    assert!(!below.isolable);
    let above = assumptions::check(&scaled_column(&hex, 0, 1e-8)).unwrap();
    assert!(above.zero_columns.is_empty());
    assert!(above.isolable, "{:?}", above.parallel_pairs);
}

/// `Healthy` when `‖d⊥‖ ≤ healthy_tolerance · ‖W̄‖₂` (1e-12, Euclidean norm). With
/// `W̄ = 1.5e5 · 1` on six rotors, ‖W̄‖₂ = 3.67e5, ‖W̄‖∞ = 1.5e5, ‖W̄‖₁ = 9e5: deficits at
/// 0.8 and 1.2 times the threshold separate the 2-norm from both other norms.
#[test]
fn healthy_tolerance_and_its_norm_are_pinned() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    let w = vec![1.5e5; 6];
    let w2 = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    let threshold = iso.settings().healthy_tolerance * w2;
    let mut out = iso.new_result();
    for (factor, healthy) in [(0.8, true), (1.2, false)] {
        // A loss c on rotor 1 gives ‖d⊥‖ = c √p₁.
        let c = factor * threshold / iso.leverage(0).sqrt();
        let mut actual = w.clone();
        actual[0] -= c;
        iso.isolate(&w, &a.wrench(&actual), &mut out).unwrap();
        assert!((out.deficit_norm / threshold - factor).abs() < 0.05, "{} vs {}", out.deficit_norm, threshold);
        assert_eq!(out.outcome == Outcome::Healthy, healthy, "factor {factor}: {:?}", out.outcome);
    }
}

/// `NotIdentifiable` when `|W̄_i| ≤ min_command_ratio · max_k |W̄_k|` (1e-3, max norm):
/// rotor 3 commanded at 0.99e-3 and 1.01e-3 of the others, losing half its command.
#[test]
fn min_command_ratio_and_its_norm_are_pinned() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    let mut out = iso.new_result();
    for (ratio, identifiable) in [(0.99e-3, false), (1.01e-3, true)] {
        let mut w = vec![1.5e5; 6];
        w[2] = ratio * 1.5e5;
        let mut actual = w.clone();
        actual[2] *= 0.5;
        iso.isolate(&w, &a.wrench(&actual), &mut out).unwrap();
        match out.outcome {
            Outcome::NotIdentifiable { rotor, .. } => assert!(!identifiable && rotor == 2, "{ratio}"),
            Outcome::Isolated { rotor, alpha } => {
                assert!(identifiable && rotor == 2, "{ratio}");
                assert!((alpha - 0.5).abs() < 1e-6, "{alpha}");
            }
            other => panic!("{ratio}: {other:?}"),
        }
    }
}

/// A rotor is dead for the isolator when its leverage is at most `DEAD_LEVERAGE` = 1e-12.
/// Rotor 1 of the X8 scaled by s has leverage ≈ s² p₁: s = 1e-7 (≈ 5e-15) is dead
/// (separation 0), s = 1e-5 (≈ 5e-11) is alive (a positive separation, 0.6).
#[test]
fn dead_leverage_threshold_is_pinned() {
    let x8 = presets::x8_octorotor().allocation_matrix();
    let dead = Isolator::new(&scaled_column(&x8, 0, 1e-7)).unwrap();
    assert!(dead.leverage(0) < rotor_ftc::isolation::DEAD_LEVERAGE);
    assert_eq!(dead.separation(0), 0.0);
    let alive = Isolator::new(&scaled_column(&x8, 0, 1e-5)).unwrap();
    assert!(alive.leverage(0) > rotor_ftc::isolation::DEAD_LEVERAGE);
    assert!(alive.separation(0) > 0.5, "{}", alive.separation(0));
}

fn with_coefficients(airframe: &Airframe, factor: f64) -> Airframe {
    let mut b = Airframe::builder(airframe.name());
    for r in airframe.rotors() {
        let rotor = Rotor::new(
            r.position,
            r.axis,
            r.spin,
            r.thrust_coefficient * factor,
            r.torque_coefficient * factor,
            r.max_speed,
        )
        .unwrap();
        b = b.rotor(rotor);
    }
    b.build().unwrap()
}

fn same_verdict(a: &AssumptionReport, b: &AssumptionReport, what: &str) {
    assert_eq!((a.rank, a.isolable, a.surjective), (b.rank, b.isolable, b.surjective), "{what}");
    assert_eq!(a.parallel_pairs, b.parallel_pairs, "{what}");
    assert_eq!(a.zero_columns, b.zero_columns, "{what}");
    for (x, y) in [
        (a.margins.rank, b.margins.rank),
        (a.margins.pairwise, b.margins.pairwise),
        (a.margins.row_deletion, b.margins.row_deletion),
    ] {
        if y <= RANK_TOLERANCE {
            assert!(x <= RANK_TOLERANCE, "{what}: margin {x} vs {y}");
        } else {
            assert!((x - y).abs() <= 1e-9 * y, "{what}: margin {x} vs {y}");
        }
    }
}

/// The scale limits: k_t (with k_d in proportion) from the smallest normal number to the load
/// limit 1e6 changes no verdict, margin, separation or double-fault list.
#[test]
fn check_verdicts_do_not_depend_on_the_scale_of_the_coefficients() {
    for name in presets::NAMES {
        let preset = presets::by_name(name).unwrap();
        let reference = assumptions::check(&preset.allocation_matrix()).unwrap();
        let df = double_faults(&preset.allocation_matrix()).unwrap();
        let kt = preset.rotors()[0].thrust_coefficient;
        for target in [f64::MIN_POSITIVE, 1e-300, 1e-100, 1e-20, 1.0, 1e3, 1e6] {
            let scaled = with_coefficients(&preset, target / kt);
            let a = scaled.allocation_matrix();
            let what = format!("{name} at k_t = {target:e}");
            same_verdict(&assumptions::check(&a).unwrap(), &reference, &what);
            let d = double_faults(&a).unwrap();
            assert_eq!((&d.physical, &d.algebraic), (&df.physical, &df.algebraic), "{what}");
            if reference.surjective {
                let iso = Isolator::new(&a.power_of_two_normalised()).unwrap();
                let iso0 = Isolator::new(&preset.allocation_matrix()).unwrap();
                for i in 0..a.rotor_count() {
                    assert!((iso.separation(i) - iso0.separation(i)).abs() < 1e-9, "{what}: rotor {}", i + 1);
                }
            }
        }
    }
    // Beyond the limits, a clear error naming the field, not a failed SVD.
    let r = Rotor::new(
        Vector3::new(1e200, 0.0, 0.0),
        Vector3::new(0.0, 0.0, -1.0),
        rotor_ftc::airframe::Spin::Cw,
        1e-5,
        0.0,
        None,
    );
    assert_eq!(
        r.unwrap_err().to_string(),
        "Rotor::new: `position`: expected 3 finite numbers (m) of magnitude at most 1e4, got [1e200, 0.0, 0.0]"
    );
}

/// The design review's separations and relative noise margins are scale-free per row as
/// well: shrinking every arm (the roll and pitch rows of A) by up to 1e-16 beside an
/// unchanged thrust row changes neither, nor the verdict "isolable by the loop". (With
/// the isolator on A itself, arms of 1e-16 m gave separation 0 and exit status 1.)
#[test]
fn review_separations_do_not_depend_on_the_length_of_the_arms() {
    use rotor_ftc::isolation::review::DesignReview;
    for name in ["paper-hexarotor", "x8-octorotor", "paper-octorotor"] {
        let preset = presets::by_name(name).unwrap();
        let reference = DesignReview::new(&preset, "preset", None).unwrap();
        for arm in [1e-16, 1e-8, 1e-3, 10.0] {
            let mut b = Airframe::builder(name);
            if let Some(m) = preset.mass() {
                b = b.mass(m);
            }
            if let Some(j) = preset.inertia() {
                b = b.inertia(j);
            }
            for r in preset.rotors() {
                let position = r.position * arm;
                b = b.rotor(
                    Rotor::new(position, r.axis, r.spin, r.thrust_coefficient, r.torque_coefficient, r.max_speed)
                        .unwrap(),
                );
            }
            let review = DesignReview::new(&b.build().unwrap(), "scaled", None).unwrap();
            let what = format!("{name} with arms × {arm:e}");
            assert_eq!(review.figures.isolable_by_loop, reference.figures.isolable_by_loop, "{what}");
            let pairs = [
                (&review.figures.separation, &reference.figures.separation),
                (&review.figures.noise_margin, &reference.figures.noise_margin),
            ];
            for (got, want) in pairs {
                let (got, want) = (got.as_ref().unwrap(), want.as_ref().unwrap());
                for (i, (x, y)) in got.iter().zip(want).enumerate() {
                    assert!((x - y).abs() < 1e-9, "{what}: rotor {}: {x} vs {y}", i + 1);
                }
            }
        }
    }
}

/// A refused value is refused with the same expectation in code (Rotor::new, the
/// builder) as in a file.
#[test]
fn code_and_files_refuse_with_the_same_message() {
    let text = "thrust_coefficient = -1.0\ntorque_coefficient = 0\n[[rotor]]\nposition = [1, 0, 0]\nspin = \"cw\"\n";
    let file = rotor_ftc::airframe::file::from_toml_str(text, "f.toml").unwrap_err().to_string();
    let code = Rotor::new(
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, -1.0),
        rotor_ftc::airframe::Spin::Cw,
        -1.0,
        0.0,
        None,
    )
    .unwrap_err()
    .to_string();
    let tail = |s: &str| s.split("expected").nth(1).unwrap().to_string();
    assert_eq!(tail(&file), tail(&code), "{file} vs {code}");
    assert!(code.starts_with("Rotor::new: `thrust_coefficient`: expected a finite number > 0"), "{code}");
    let empty = Airframe::builder("none").build().unwrap_err().to_string();
    assert_eq!(empty, "none: `rotor`: expected at least one [[rotor]] table, found none");
    let bad_mass = Airframe::builder("m").mass(-1.0).rotor(presets::paper_hexarotor().rotors()[0].clone()).build();
    assert!(bad_mass.unwrap_err().to_string().contains("`mass`: expected a finite mass > 0 kg, got -1"));
}

/// Eq. (14) and eq. (18) are decided together, pair by pair, so they cannot contradict
/// each other; the sweep goes through the window where the raw sine margin is above the
/// tolerance while the row-deletion margin is at or below it (δ ≈ 1e-9 to 1.7e-9).
#[test]
fn eq_14_and_eq_18_cannot_contradict_inside_the_window() {
    let hex = presets::paper_hexarotor().allocation_matrix();
    let mut c = columns(&hex);
    let d = hex.row_scales();
    // Move column 2 to column 1 plus δ along a direction orthogonal to it in D A.
    let u: [f64; 4] = [0, 1, 2, 3].map(|k| c[0][k] * d[k]);
    let lu = u.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut e = [0.0, 0.3, 1.0, 0.2];
    let proj = (0..4).map(|k| e[k] * u[k]).sum::<f64>() / (lu * lu);
    for k in 0..4 {
        e[k] -= proj * u[k];
    }
    let le = e.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (mut straddled, mut both_fail, mut both_pass) = (0, 0, 0);
    for step in 0..=200 {
        let delta = 5e-10 * 10f64.powf(step as f64 / 200.0); // 5e-10 .. 5e-9
        c[1] = [0, 1, 2, 3].map(|k| (u[k] / lu + delta * e[k] / le) * lu / d[k]);
        let r = assumptions::check(&AllocationMatrix::from_columns(c.clone())).unwrap();
        assert!(r.surjective);
        assert_eq!(r.pairwise_independent, r.row_deletion_full_rank, "δ = {delta:e}");
        assert_eq!(r.parallel_pairs, r.rank_deficient_row_deletions, "δ = {delta:e}");
        assert_eq!(r.isolable, r.pairwise_independent);
        if (r.margins.pairwise > RANK_TOLERANCE) != (r.margins.row_deletion > RANK_TOLERANCE) {
            straddled += 1;
            assert!(!r.isolable, "δ = {delta:e}: one margin at the tolerance is a degenerate pair");
        }
        if r.isolable {
            both_pass += 1;
        } else {
            both_fail += 1;
        }
    }
    assert!(straddled > 0, "the sweep did not reach the window");
    assert!(both_pass > 0 && both_fail > 0, "{both_pass} / {both_fail}");
}
