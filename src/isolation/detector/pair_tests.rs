//! Parallel pairs (module docs, "Parallel pairs"; `proofs/detector_parallel_pair.md`):
//! every split of a pair's loss needs the same redistribution, and the detector declares
//! the pair on a loss of either rotor.

use super::*;
use crate::airframe::presets;

/// `W = Â⁺ ν` for the believed factors `f`.
fn allocate(a: &AllocationMatrix, f: &[f64], nu: &[f64; 4]) -> Vec<f64> {
    let rows = a.with_fault_factors(f).factorize().unwrap().pseudo_inverse_rows();
    rows.iter().map(|r| r.iter().zip(nu).map(|(x, y)| x * y).sum()).collect()
}

/// `A diag(f) W`.
fn wrench(a: &AllocationMatrix, f: &[f64], w: &[f64]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (k, (fk, wk)) in f.iter().zip(w).enumerate() {
        let c = a.column(k);
        for r in 0..4 {
            out[r] += c[r] * fk * wk;
        }
    }
    out
}

#[test]
fn every_split_of_a_pair_loss_gives_the_same_wrench_under_the_pair_belief() {
    let a = presets::paper_octorotor_as_printed().allocation_matrix();
    let (i, j) = (5, 7);
    let alpha = 0.3;
    let mean = (1.0 + alpha) / 2.0;
    let mut believed = vec![1.0; 8];
    believed[i] = mean;
    believed[j] = mean;
    for nu in [[0.3, -0.2, 0.05, 40.0], [-1.0, 0.7, -0.1, 25.0], [0.0, 0.0, 0.0, 30.0]] {
        let w = allocate(&a, &believed, &nu);
        // Statement 1: the pair's commands are equal (t = 1).
        assert!((w[i] - w[j]).abs() <= 1e-9 * w[i].abs().max(1.0), "{w:?}");
        // Statement 3: the believed wrench is ν, and every split with the same sum gives it.
        let target = wrench(&a, &believed, &w);
        for k in 0..4 {
            assert!((target[k] - nu[k]).abs() <= 1e-6 * nu[3], "{target:?} vs {nu:?}");
        }
        for (fi, fj) in [(alpha, 1.0), (1.0, alpha), (mean, mean), (0.5, 0.8)] {
            let mut truth = vec![1.0; 8];
            truth[i] = fi;
            truth[j] = fj;
            let got = wrench(&a, &truth, &w);
            for k in 0..4 {
                assert!((got[k] - nu[k]).abs() <= 1e-6 * nu[3], "split ({fi}, {fj}): {got:?} vs {nu:?}");
            }
        }
    }
    // The contrast: believing one rotor of the pair lost it (f_i = α) compensates that
    // split only; the other split then misses the commanded roll and pitch torque.
    let mut single = vec![1.0; 8];
    single[i] = alpha;
    let nu = [0.3, -0.2, 0.05, 40.0];
    let w = allocate(&a, &single, &nu);
    let mut other = vec![1.0; 8];
    other[j] = alpha;
    let got = wrench(&a, &other, &w);
    let miss = ((got[0] - nu[0]).powi(2) + (got[1] - nu[1]).powi(2)).sqrt();
    assert!(miss > 0.1, "the single-rotor belief happened to fit the other split: {got:?}");
}

#[test]
fn no_pair_on_the_isolable_presets() {
    for airframe in [presets::paper_hexarotor(), presets::x8_octorotor()] {
        let d = SequentialDetector::new(
            &airframe.allocation_matrix(),
            &airframe.inertia().unwrap(),
            DetectorConfig::default(),
        )
        .unwrap();
        for k in 0..airframe.rotor_count() {
            assert_eq!(d.parallel_partner(k), None, "{} rotor {}", airframe.name(), k + 1);
        }
    }
    let octo = presets::paper_octorotor_as_printed();
    let d = SequentialDetector::new(&octo.allocation_matrix(), &octo.inertia().unwrap(), DetectorConfig::default())
        .unwrap();
    let partners: Vec<Option<usize>> = (0..8).map(|k| d.parallel_partner(k)).collect();
    assert_eq!(partners, vec![None, None, None, None, None, Some(7), None, Some(5)]);
}

/// A hovering printed octorotor, gyro noise σ = 0.001: the rate follows Euler's
/// equation with the true factors (one rotor of the pair at `alpha` from 2 s), commands
/// fixed at the healthy hover (equal on the pair, as the pseudo-inverse gives).
fn fly_pair_fault(faulty: usize, alpha: f64, seed: u64) -> SequentialDetector {
    let airframe = presets::paper_octorotor_as_printed();
    let a = airframe.allocation_matrix();
    let inertia = airframe.inertia().unwrap();
    let inverse = inertia.try_inverse().unwrap();
    let weight = airframe.mass().unwrap() * 9.81;
    let hover = allocate(&a, &[1.0; 8], &[0.0, 0.0, 0.0, weight]);
    let mut d = SequentialDetector::new(&a, &inertia, DetectorConfig::default()).unwrap();
    let mut state = seed.max(1);
    let mut normal = move || {
        // Box–Muller on a 64-bit LCG.
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (u, v) = (uniform(), uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    };
    let h = 1e-3;
    let mut omega = Vector3::zeros();
    for k in 0..3000 {
        let t = k as f64 * h;
        let mut truth = [1.0; 8];
        if t >= 2.0 {
            truth[faulty] = alpha;
        }
        let w = wrench(&a, &truth, &hover);
        let torque = Vector3::new(w[0], w[1], w[2]);
        omega += inverse * (torque - omega.cross(&(inertia * omega))) * h;
        let measured = omega + Vector3::new(normal(), normal(), normal()) * 0.001;
        d.update(t, &measured, &hover).unwrap();
        if !d.declarations().is_empty() && !d.refining() {
            break;
        }
    }
    d
}

#[test]
fn a_loss_on_either_rotor_of_the_printed_octorotor_pair_is_declared_as_the_pair() {
    for (faulty, alpha, seed) in [(5, 0.3, 11), (7, 0.3, 12), (5, 0.0, 13), (7, 0.6, 14)] {
        let d = fly_pair_fault(faulty, alpha, seed);
        let first = d.declarations().first().copied();
        let Some(first) = first else { panic!("rotor {} at {alpha}: nothing declared", faulty + 1) };
        assert_eq!(d.declarations().len(), 1, "{:?}", d.declarations());
        assert_eq!((first.rotor, first.partner), (5, Some(7)), "rotor {} at {alpha}", faulty + 1);
        assert_eq!(first.rotors_label(), "6|8");
        assert!(first.time >= 2.0 && first.time < 2.1, "declared at {}", first.time);
        // Both believed factors equal, at the mean of the true pair: (1 + α)/2.
        let f = d.factors();
        assert_eq!(f[5], f[7]);
        assert!((f[5] - (1.0 + alpha) / 2.0).abs() <= 0.025, "rotor {} at {alpha}: factors {f:?}", faulty + 1);
        assert!(f.iter().enumerate().all(|(k, x)| k == 5 || k == 7 || *x == 1.0), "{f:?}");
    }
}

#[test]
fn a_pair_loss_below_the_minimum_of_interest_is_not_declared() {
    // β = 0.08 of one rotor's effect is below β_min = 0.1 (the pair's δ = 0.04 < 0.05).
    let d = fly_pair_fault(5, 0.92, 21);
    assert!(d.declarations().is_empty(), "{:?}", d.declarations());
    // β = 0.3 is well above it.
    assert_eq!(fly_pair_fault(5, 0.7, 22).declarations().len(), 1);
}
