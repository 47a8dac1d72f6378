//! The design review against independent references: the controllability
//! index (Du et al. 2015's value, and a brute-force support-function search), the
//! double-fault pairs (a separate null-space enumeration, exhaustively on the presets and
//! the PX4 frames), and the noise margin (Monte Carlo on the isolator itself).

use nalgebra::{DMatrix, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rotor_ftc::airframe::{presets, Airframe, Rotor, Spin};
use rotor_ftc::allocation::acai::{self, FacetNormals};
use rotor_ftc::allocation::double_fault::double_faults;
use rotor_ftc::allocation::AllocationMatrix;
use rotor_ftc::isolation::Isolator;

fn path(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// Du, Quan, Yang and Cai's PNPNPN hexarotor: arm 0.275 m, k_d/k_t = 0.1, lift per rotor
/// in [0, 6.125] N (k_t = 1, so W is the lift in N), m = 1.535 kg.
fn du_hexarotor() -> Airframe {
    let mut b = Airframe::builder("du-pnpnpn").mass(1.535);
    for k in 0..6 {
        let (s, c) = (k as f64 * std::f64::consts::FRAC_PI_3).sin_cos();
        let spin = if k % 2 == 0 { Spin::Ccw } else { Spin::Cw };
        let r = Rotor::new(
            Vector3::new(0.275 * c, 0.275 * s, 0.0),
            Vector3::new(0.0, 0.0, -1.0),
            spin,
            1.0,
            0.1,
            Some(6.125f64.sqrt()),
        )
        .unwrap();
        b = b.rotor(r);
    }
    b.build().unwrap()
}

#[test]
fn acai_of_du_et_al_hexarotor_is_1_4861_healthy_and_0_after_any_loss() {
    let a = du_hexarotor();
    let limits = a.effect_limits().unwrap();
    let g = acai::hover_wrench(1.535);
    let normals = FacetNormals::new(&a.allocation_matrix());
    let healthy = normals.index(&limits, &g).unwrap();
    // Du et al.: 1.4861; an independent numpy implementation: 1.48605.
    assert!((healthy - 1.48605).abs() < 5e-5, "{healthy}");
    for i in 0..6 {
        let lost = normals.index(&acai::with_loss(&limits, i, 0.0).unwrap(), &g).unwrap();
        assert!(lost.abs() < 1e-9, "rotor {}: {lost}", i + 1);
        // A partial loss lies in between, and more loss is never better.
        let half = normals.index(&acai::with_loss(&limits, i, 0.5).unwrap(), &g).unwrap();
        assert!(half > 1e-3 && half < healthy, "{half}");
    }
    // Insensitive to g between 9.80 and 9.81 (the nearest facet is a torque direction).
    let g2 = [0.0, 0.0, 0.0, 1.535 * 9.80];
    assert!((normals.index(&limits, &g2).unwrap() - healthy).abs() < 1e-9);
}

/// `min_u h(u) − ⟨u, G⟩` over unit `u`, with `h` the support function of the box's image
/// evaluated over all 2ⁿ corners: the signed distance for G inside, −dist(G, Ω) outside.
fn brute_force_distance(a: &AllocationMatrix, limits: &[[f64; 2]], g: &[f64; 4], rng: &mut StdRng) -> f64 {
    let n = a.rotor_count();
    let corners: Vec<[f64; 4]> = (0..1usize << n)
        .map(|mask| {
            let w: Vec<f64> = (0..n).map(|k| limits[k][(mask >> k) & 1]).collect();
            a.wrench(&w)
        })
        .collect();
    let f = |u: &[f64; 4]| {
        let l = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        let u = u.map(|x| x / l);
        let h = corners.iter().map(|c| (0..4).map(|k| u[k] * c[k]).sum::<f64>()).fold(f64::NEG_INFINITY, f64::max);
        h - (0..4).map(|k| u[k] * g[k]).sum::<f64>()
    };
    let gauss = |rng: &mut StdRng| -> f64 {
        let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let mut samples: Vec<(f64, [f64; 4])> = (0..4000)
        .map(|_| {
            let u = [gauss(rng), gauss(rng), gauss(rng), gauss(rng)];
            (f(&u), u)
        })
        .collect();
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Multi-start local random search with a shrinking step from the 16 best samples
    // (outside Ω the function has local minima on the sphere).
    let mut overall = f64::INFINITY;
    for &start in samples.iter().take(16) {
        let mut best = start;
        let mut step = 0.3;
        while step > 1e-10 {
            let mut improved = false;
            for _ in 0..40 {
                let l = best.1.iter().map(|x| x * x).sum::<f64>().sqrt();
                let u = [0, 1, 2, 3].map(|k| best.1[k] / l + step * gauss(rng));
                let v = f(&u);
                if v < best.0 {
                    best = (v, u);
                    improved = true;
                }
            }
            if !improved {
                step *= 0.5;
            }
        }
        overall = overall.min(best.0);
    }
    overall
}

#[test]
fn acai_agrees_with_a_brute_force_support_function_search() {
    let mut rng = StdRng::seed_from_u64(10);
    let mut inside = 0;
    for case in 0..12 {
        let n = 4 + case % 3;
        let cols: Vec<[f64; 4]> = (0..n)
            .map(|_| {
                [
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(0.5..1.5),
                ]
            })
            .collect();
        let a = AllocationMatrix::from_columns(cols);
        let limits: Vec<[f64; 2]> = (0..n)
            .map(|_| {
                let lo = rng.random_range(0.0..0.5);
                [lo, lo + rng.random_range(0.5..2.0)]
            })
            .collect();
        // Near the centre of Ω (mostly inside), or far off (outside) every third case.
        let mid: Vec<f64> = limits.iter().map(|[lo, hi]| 0.5 * (lo + hi)).collect();
        let centre = a.wrench(&mid);
        let spread = if case % 3 == 2 { 3.0 } else { 0.3 };
        let g = centre.map(|x| x + spread * rng.random_range(-1.0..1.0));
        let exact = acai::acai(&a, &limits, &g).unwrap();
        let brute = brute_force_distance(&a, &limits, &g, &mut rng);
        // Every direction's value is at least the facet minimum when G is inside; the
        // search finds the minimum.
        if exact > 0.0 {
            inside += 1;
            assert!(brute >= exact - 1e-9, "case {case}: brute {brute} < exact {exact}");
            assert!((brute - exact).abs() < 1e-6, "case {case}: brute {brute} vs exact {exact}");
        } else {
            // Outside: both say so (each is a lower bound of the distance in size, so
            // they need not agree in value).
            assert!(brute < 0.0 && exact < 0.0, "case {case}: brute {brute} for exact {exact}");
        }
    }
    assert!((4..12).contains(&inside), "cases with G inside: {inside} of 12");
}

/// Double-fault ambiguity by a different route: nalgebra's SVD for the null space of
/// `[a_i a_j −A_S]` (raw columns), then a fine sweep of the null space's unit circle
/// (dimension 2) or the sign of the null vector (dimension 1).
fn reference_double_faults(a: &AllocationMatrix) -> (Vec<[usize; 2]>, Vec<[usize; 2]>) {
    let n = a.rotor_count();
    let d = a.row_scales();
    let col = |k: usize| {
        let c = a.column(k);
        let v = [0, 1, 2, 3].map(|r| c[r] * d[r]);
        let l = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.map(|x| x / l)
    };
    let (mut physical, mut algebraic) = (Vec::new(), Vec::new());
    for i in 0..n {
        for j in i + 1..n {
            let (mut phys, mut alg) = (false, false);
            let mut sets: Vec<Vec<usize>> = (0..n).map(|k| vec![k]).collect();
            for k in 0..n {
                for l in k + 1..n {
                    if [k, l] != [i, j] {
                        sets.push(vec![k, l]);
                    }
                }
            }
            for s in sets {
                let mut cols = vec![col(i), col(j)];
                cols.extend(s.iter().map(|&k| col(k).map(|x| -x)));
                let m = cols.len();
                let mat = DMatrix::from_fn(4.max(m), m, |r, c| if r < 4 { cols[c][r] } else { 0.0 });
                let svd = mat.svd(false, true);
                let vt = svd.v_t.unwrap();
                let mut sv: Vec<(f64, usize)> = svd.singular_values.iter().cloned().zip(0..).collect();
                sv.sort_by(|x, y| y.0.total_cmp(&x.0));
                let null: Vec<Vec<f64>> = sv
                    .iter()
                    .filter(|(s, _)| *s <= 1e-9 * sv[0].0)
                    .map(|&(_, k)| (0..m).map(|c| vt[(k, c)]).collect())
                    .collect();
                let positive = |y: &[f64]| {
                    let hi = y.iter().fold(0.0f64, |h, x| h.max(x.abs()));
                    let lo = y.iter().cloned().fold(f64::INFINITY, f64::min);
                    let lo2 = y.iter().map(|x| -x).fold(f64::INFINITY, f64::min);
                    lo.max(lo2) > 1e-6 * hi
                };
                let nonzero = |y: &[f64]| {
                    let hi = y.iter().fold(0.0f64, |h, x| h.max(x.abs()));
                    y.iter().all(|x| x.abs() > 1e-6 * hi)
                };
                match null.len() {
                    0 => {}
                    1 => {
                        phys |= positive(&null[0]);
                        alg |= nonzero(&null[0]);
                    }
                    2 => {
                        for step in 0..20000 {
                            let t = step as f64 * std::f64::consts::TAU / 20000.0;
                            let y: Vec<f64> = (0..m).map(|r| t.cos() * null[0][r] + t.sin() * null[1][r]).collect();
                            phys |= positive(&y);
                            alg |= nonzero(&y);
                        }
                    }
                    q => panic!("null space of dimension {q}: the reference covers 1 and 2"),
                }
            }
            if phys {
                physical.push([i, j]);
            }
            if alg {
                algebraic.push([i, j]);
            }
        }
    }
    (physical, algebraic)
}

#[test]
fn double_faults_on_the_paper_hexarotor_are_the_opposite_pairs() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let df = double_faults(&a).unwrap();
    assert_eq!(df.physical, vec![[0, 3], [1, 4], [2, 5]]);
    let all: Vec<[usize; 2]> = (0..6).flat_map(|i| (i + 1..6).map(move |j| [i, j])).collect();
    assert_eq!(df.algebraic, all);
    // Each witness is a true identity with positive losses.
    for ([i, j], s, c) in &df.witnesses {
        assert!(c.iter().all(|&x| x > 0.0), "{c:?}");
        let mut sum = [0.0; 4];
        let terms: Vec<(usize, f64)> =
            [(*i, c[0]), (*j, c[1])].into_iter().chain(s.iter().zip(&c[2..]).map(|(&k, &x)| (k, -x))).collect();
        for (k, x) in terms {
            let col = a.column(k);
            for r in 0..4 {
                sum[r] += x * col[r];
            }
        }
        let scale = a.column(*i).iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(sum.iter().all(|x| x.abs() < 1e-9 * scale), "{sum:?}");
    }
}

#[test]
fn double_faults_agree_with_the_reference_on_every_preset_and_px4_frame() {
    let mut frames: Vec<Airframe> = presets::NAMES.iter().map(|n| presets::by_name(n).unwrap()).collect();
    for f in ["4001_quad_x", "6001_hexa_x", "12001_octo_cox", "10019_omnicopter"] {
        frames.push(Airframe::load(&path(&format!("tests/data/px4/{f}"))).unwrap());
    }
    for f in frames {
        let a = f.allocation_matrix();
        let df = double_faults(&a).unwrap();
        let (physical, algebraic) = reference_double_faults(&a);
        assert_eq!(df.physical, physical, "{}: physical", f.name());
        assert_eq!(df.algebraic, algebraic, "{}: algebraic", f.name());
        assert!(df.physical.iter().all(|p| df.algebraic.contains(p)), "{}", f.name());
    }
}

/// Monte Carlo on the isolator: every wrench error below the noise margin (random
/// directions, 99.9 % of the margin) leaves the decision on the faulty rotor; the
/// minimising error at 100.1 % flips it.
fn check_noise_margin(a: &AllocationMatrix, w: &[f64], rng: &mut StdRng, label: &str) {
    let iso = Isolator::new(a).unwrap();
    let n = a.rotor_count();
    let d = a.row_scales();
    let mut out = iso.new_result();
    for i in 0..n {
        let m = iso.noise_margin(i).unwrap();
        assert!(m.relative > 0.0, "{label}: rotor {i}");
        let alpha = 0.5;
        let c = (1.0 - alpha) * w[i];
        let mut actual = w.to_vec();
        actual[i] *= alpha;
        let chi = a.wrench(&actual);
        let col = a.column(i);
        let deficit_eq = c * (0..4).map(|k| (d[k] * col[k]).powi(2)).sum::<f64>().sqrt();
        let radius = m.relative * deficit_eq;
        let run = |delta: [f64; 4], out: &mut rotor_ftc::isolation::Isolation| {
            let noisy = [0, 1, 2, 3].map(|k| chi[k] + delta[k]);
            iso.isolate(w, &noisy, out).unwrap();
            out.best
        };
        for _ in 0..400 {
            let u: [f64; 4] = [0; 4].map(|_| rng.random_range(-1.0..1.0));
            let l = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            // δ̃ on the sphere of radius 0.999 m; δ = D⁻¹ δ̃.
            let delta = [0, 1, 2, 3].map(|k| 0.999 * radius * u[k] / l / d[k]);
            assert_eq!(run(delta, &mut out), i, "{label}: rotor {i} flipped below its margin");
        }
        let star = m.wrench_per_lost_effect.map(|x| x * c);
        let star_eq = (0..4).map(|k| (d[k] * star[k]).powi(2)).sum::<f64>().sqrt();
        assert!((star_eq - radius).abs() <= 1e-9 * radius, "{label}: |δ*| {star_eq} vs {radius}");
        assert_eq!(run(star.map(|x| 0.999 * x), &mut out), i, "{label}: rotor {i} at 0.999 δ*");
        assert_ne!(run(star.map(|x| 1.001 * x), &mut out), i, "{label}: rotor {i} not flipped at 1.001 δ*");
        assert!(out.best == m.rival || out.confidence < 1e-2, "{label}: rotor {i}: rival {}", m.rival);
    }
}

#[test]
fn noise_margin_is_the_smallest_error_that_flips_the_isolator() {
    let mut rng = StdRng::seed_from_u64(11);
    for name in ["paper-hexarotor", "x8-octorotor"] {
        let a = presets::by_name(name).unwrap().allocation_matrix();
        let w = vec![1.5e5; a.rotor_count()];
        check_noise_margin(&a, &w, &mut rng, name);
    }
    for case in 0..6 {
        let n = 4 + case % 4;
        let cols: Vec<[f64; 4]> = (0..n)
            .map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-0.1..0.1), 1.0])
            .collect();
        // Rows in very different units: the margin is stated in equilibrated units.
        let units = [3e-5, 2e-4, 1e-6, 6.5e-5];
        let a = AllocationMatrix::from_columns(cols.iter().map(|c| [0, 1, 2, 3].map(|k| c[k] * units[k])));
        if Isolator::new(&a).is_err() {
            continue;
        }
        let w: Vec<f64> = (0..n).map(|_| rng.random_range(0.5e5..2e5)).collect();
        check_noise_margin(&a, &w, &mut rng, &format!("random {case}"));
    }
}

/// The sufficient condition of proofs/isolation_error_bound.md is implied by the exact
/// margin: g √((1 − κ)/2) ≥ g (1 − κ)/2 in the deficit space, on the hexarotor.
#[test]
fn noise_margin_of_the_paper_hexarotor_is_one_half() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    for i in 0..6 {
        let m = iso.noise_margin(i).unwrap();
        assert!((m.relative - 0.5).abs() < 1e-9, "rotor {}: {}", i + 1, m.relative);
        assert_eq!(m.rival, (i + 3) % 6, "the opposite rotor takes over");
    }
    assert!(iso.try_separation(6).is_err() && iso.noise_margin(6).is_err() && iso.try_leverage(6).is_err());
    assert_eq!(iso.try_nearest(6).unwrap_err().to_string(), "rotor 7 does not exist: the airframe has 6 rotors");
    assert_eq!(iso.try_nearest(0), Ok(iso.nearest(0)));
    assert_eq!(iso.try_leverage(2), Ok(iso.leverage(2)));
}

/// A generic 5-column matrix has no ambiguous pair at all; duplicating its rotor 5 as rotor 6
/// makes exactly the pairs through rotor 5 or 6 ambiguous (both ways), and no other: the
/// null vector (0, 0, 1, −1) of [a_i a_j −a_5 −a_6] leaves c_i, c_j at zero.
#[test]
fn double_faults_of_a_duplicated_rotor_are_the_pairs_through_it() {
    let mut rng = StdRng::seed_from_u64(12);
    let mut cols: Vec<[f64; 4]> = (0..5).map(|_| [0; 4].map(|_| rng.random_range(-1.0..1.0))).collect();
    let generic = AllocationMatrix::from_columns(cols.clone());
    let df = double_faults(&generic).unwrap();
    assert!(df.physical.is_empty() && df.algebraic.is_empty(), "{df:?}");
    assert_eq!(reference_double_faults(&generic), (vec![], vec![]));
    cols.push(cols[4]);
    let a = AllocationMatrix::from_columns(cols);
    let df = double_faults(&a).unwrap();
    let through: Vec<[usize; 2]> =
        (0..6).flat_map(|i| (i + 1..6).map(move |j| [i, j])).filter(|[i, j]| *j >= 4 || *i >= 4).collect();
    assert_eq!(df.physical, through);
    assert_eq!(df.algebraic, through);
    assert_eq!(reference_double_faults(&a), (through.clone(), through));
}
