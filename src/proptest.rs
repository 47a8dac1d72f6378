//! Property-testing support (feature `proptest`): public [proptest](mod@::proptest) strategies for
//! random airframes, their allocation matrices, faults and wrench noise, so that a
//! flight stack or a design tool can state its own invariants over the same families
//! of airframes the crate is tested on.
//!
//! | strategy | what |
//! |---|---|
//! | [`flat_airframe`] | rotors in the body's x–y plane, thrust straight up, random radius, angle and spin |
//! | [`tilted_airframe`] | rotors anywhere within ±0.1 m of that plane, axes tilted up to a given angle |
//! | [`coaxial_airframe`] | coaxial pairs: two rotors on one axis, 0.05–0.2 m apart, opposite spins |
//! | [`near_parallel_airframe`] | a flat airframe plus a rotor beside rotor 0 (same axis and spin), so columns `0` and `n − 1` are nearly parallel |
//! | [`airframe`] | any of the first three |
//! | [`isolable_airframe`] | [`airframe`] kept when Theorem 1 holds with margins (`rank`, `pairwise` ≥ 1e-3) |
//! | [`allocation_matrix`] | `A` (eq. 3) of an [`airframe`] |
//! | [`row_scaled`] | `A` with every row scaled by `±10^k`, `k ∈ [−6, 6]` (a change of units) |
//! | [`single_fault`], [`double_fault`] | rotors (0-based, distinct) and fault factors |
//! | [`commanded_effect`] | `W̄ ∈ Rⁿ` in a range (rad²/s²) |
//! | [`wrench_noise`] | additive noise on `χ̂ = [τx, τy, τz, T]`, per component |
//!
//! [`config`] is the crate's own test configuration: a case count, and the same cases on
//! every run in CI (the environment variable `CI` set: a fixed seed, [`CI_SEED`]), new
//! random ones on every local run.
//!
//! Every airframe is built through [`Airframe::builder`], so it satisfies the same
//! validation as a file; every one has a mass and an inertia. Rotor counts are any
//! range with `n ≥ 4` (fewer cannot span the four wrench rows, Theorem 1 needs
//! `rank A = 4`); the coefficients are multirotor-sized (`k_t ∈ [3e-6, 1e-4]`,
//! `k_d/k_t ∈ [0.005, 0.05]`) so rows differ in size by orders of magnitude, as on a
//! real vehicle.
//!
//! ```
//! use proptest::prelude::*;
//! use rotor_ftc::isolation::Isolator;
//! use rotor_ftc::proptest::{commanded_effect, isolable_airframe, single_fault};
//!
//! proptest! {
//!     #![proptest_config(ProptestConfig::with_cases(16))]
//!     // In a test file: `#[test]` here.
//!     fn exact_wrench_names_the_rotor(
//!         (airframe, fault, w) in isolable_airframe(4..=8).prop_flat_map(|a| {
//!             let n = a.rotor_count();
//!             (Just(a), single_fault(n, 0.0..0.9), commanded_effect(n, 1e4..=2e5))
//!         })
//!     ) {
//!         let a = airframe.allocation_matrix();
//!         let mut actual = w.clone();
//!         actual[fault.rotor] *= fault.alpha;
//!         let iso = Isolator::new(&a).unwrap();
//!         let mut out = iso.new_result();
//!         iso.isolate(&w, &a.wrench(&actual), &mut out).unwrap();
//!         prop_assert_eq!(out.best, fault.rotor);
//!     }
//! }
//! # fn main() { exact_wrench_names_the_rotor(); }
//! ```

use std::ops::{Range, RangeInclusive};

use ::proptest::collection::vec;
use ::proptest::prelude::*;
use nalgebra::{Matrix3, Vector3};

use crate::airframe::{Airframe, Rotor, Spin};
use crate::allocation::{assumptions, AllocationMatrix};

/// Smallest margin (rank and pairwise, of the equilibrated `D A`) an
/// [`isolable_airframe`] keeps: far above the checker's tolerance, so that the
/// isolator's decisions are not dominated by rounding.
pub const ISOLABLE_MARGIN: f64 = 1e-3;

/// The seed of every property test's generator in CI ([`config`]).
pub const CI_SEED: u64 = 0x726f_746f_725f_6674;

/// `ProptestConfig::with_cases(cases)`, reproducible in CI: when the environment
/// variable `CI` is set (to anything but empty, `0` or `false`, as CI services set it)
/// the generator is seeded with [`CI_SEED`], so every CI run draws the same cases and a
/// red run is the change's, not the draw's; locally (no `CI`) the seed is random, as
/// proptest's default, so local runs keep exploring. `PROPTEST_RNG_SEED`, when set, is
/// proptest's own choice of seed and wins over both. Saved failures
/// (`*.proptest-regressions`) are replayed first either way.
pub fn config(cases: u32) -> ProptestConfig {
    config_in(cases, std::env::var_os("CI").as_deref(), std::env::var_os("PROPTEST_RNG_SEED").is_some())
}

/// [`config`] for the value of `CI` (`None`: unset) and whether `PROPTEST_RNG_SEED` is set.
fn config_in(cases: u32, ci: Option<&std::ffi::OsStr>, seed_given: bool) -> ProptestConfig {
    let mut c = ProptestConfig::with_cases(cases);
    if !seed_given && ci.is_some_and(|v| !v.is_empty() && v != "0" && v != "false") {
        c.rng_seed = ::proptest::test_runner::RngSeed::Fixed(CI_SEED);
    }
    c
}

/// One rotor's fault: the 0-based `rotor` keeps the fraction `alpha` of its effect
/// (`Λ_i` of eq. 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorFault {
    /// 0-based rotor.
    pub rotor: usize,
    /// Fault factor `α ∈ [0, 1]`.
    pub alpha: f64,
}

/// What every rotor shares apart from its place: coefficients and speed limits.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    kt: f64,
    kd: f64,
}

fn coefficients() -> impl Strategy<Value = Coefficients> {
    (3e-6f64..1e-4, 0.005f64..0.05).prop_map(|(kt, ratio)| Coefficients { kt, kd: kt * ratio })
}

fn rotor(position: Vector3<f64>, axis: Vector3<f64>, ccw: bool, c: Coefficients) -> Rotor {
    Rotor {
        position,
        axis,
        spin: if ccw { Spin::Ccw } else { Spin::Cw },
        thrust_coefficient: c.kt,
        torque_coefficient: c.kd,
        min_speed: 0.0,
        max_speed: Some(1000.0),
    }
}

/// Mass (kg) and a diagonal inertia (kg·m²) of a multirotor.
fn body() -> impl Strategy<Value = (f64, Matrix3<f64>)> {
    (0.5f64..10.0, vec(0.01f64..0.5, 3)).prop_map(|(m, j)| (m, Matrix3::from_diagonal(&Vector3::new(j[0], j[1], j[2]))))
}

/// Validate through [`Airframe::builder`]; random draws almost never collide (two rotors
/// within 1e-6 m), and those that do are rejected.
fn validated(name: &'static str, body: (f64, Matrix3<f64>), rotors: Vec<Rotor>) -> Option<Airframe> {
    Airframe::builder(name).origin("proptest").mass(body.0).inertia(body.1).rotors(rotors).build().ok()
}

fn check_count(n: &RangeInclusive<usize>) {
    assert!(*n.start() >= 4 && n.start() <= n.end(), "rotor counts must be a non-empty range with n >= 4, got {n:?}");
}

/// `n` points in the x–y plane: radius in `[0.1, 1]` m, any angle.
fn planar_points(n: usize) -> impl Strategy<Value = Vec<Vector3<f64>>> {
    vec((0.1f64..1.0, -std::f64::consts::PI..std::f64::consts::PI), n)
        .prop_map(|p| p.into_iter().map(|(r, t)| Vector3::new(r * t.cos(), r * t.sin(), 0.0)).collect())
}

/// Flat multirotors with `n` rotors (`n` in `rotors`, `n ≥ 4`): hubs in the body's x–y
/// plane (radius 0.1–1 m), thrust along `−z`, random spins, one `k_t`, `k_d` for all.
///
/// # Panics
/// If `rotors` is empty or starts below 4 (a mistake in the calling test).
pub fn flat_airframe(rotors: RangeInclusive<usize>) -> BoxedStrategy<Airframe> {
    check_count(&rotors);
    rotors
        .prop_flat_map(|n| (planar_points(n), vec(any::<bool>(), n), coefficients(), body()))
        .prop_filter_map("rotors at distinct positions", |(points, spins, c, b)| {
            let up = Vector3::new(0.0, 0.0, -1.0);
            let rotors = points.iter().zip(&spins).map(|(p, &s)| rotor(*p, up, s, c)).collect();
            validated("flat", b, rotors)
        })
        .boxed()
}

/// Airframes with tilted rotors: hubs within ±0.1 m of the x–y plane, each thrust axis
/// tilted from `−z` by up to `max_tilt_deg` (in `[0, 90]`) in a random direction.
///
/// # Panics
/// If `rotors` starts below 4 or `max_tilt_deg` is outside `[0, 90]`.
pub fn tilted_airframe(rotors: RangeInclusive<usize>, max_tilt_deg: f64) -> BoxedStrategy<Airframe> {
    check_count(&rotors);
    assert!((0.0..=90.0).contains(&max_tilt_deg), "max_tilt_deg must lie in [0, 90], got {max_tilt_deg}");
    let max_tilt = max_tilt_deg.to_radians();
    rotors
        .prop_flat_map(move |n| {
            (
                planar_points(n),
                vec(-0.1f64..0.1, n),
                vec((0.0..=max_tilt, -std::f64::consts::PI..std::f64::consts::PI), n),
                vec(any::<bool>(), n),
                coefficients(),
                body(),
            )
        })
        .prop_filter_map("rotors at distinct positions", |(points, heights, tilts, spins, c, b)| {
            let rotors = (0..points.len())
                .map(|i| {
                    let (tilt, dir) = tilts[i];
                    let axis = Vector3::new(tilt.sin() * dir.cos(), tilt.sin() * dir.sin(), -tilt.cos());
                    rotor(points[i] + Vector3::new(0.0, 0.0, heights[i]), axis, spins[i], c)
                })
                .collect();
            validated("tilted", b, rotors)
        })
        .boxed()
}

/// Coaxial airframes: `pairs` pairs (`2·pairs` rotors, `pairs ≥ 2`); the two rotors of a
/// pair share the vertical axis through one planar point, 0.05–0.2 m apart in z, with
/// opposite spins (rotors `2k` and `2k + 1`, 0-based).
///
/// # Panics
/// If `pairs` starts below 2.
pub fn coaxial_airframe(pairs: RangeInclusive<usize>) -> BoxedStrategy<Airframe> {
    assert!(
        *pairs.start() >= 2 && pairs.start() <= pairs.end(),
        "pairs must be a range with at least 2, got {pairs:?}"
    );
    pairs
        .prop_flat_map(|p| (planar_points(p), vec(0.05f64..0.2, p), vec(any::<bool>(), p), coefficients(), body()))
        .prop_filter_map("rotors at distinct positions", |(points, gaps, spins, c, b)| {
            let up = Vector3::new(0.0, 0.0, -1.0);
            let mut rotors = Vec::with_capacity(2 * points.len());
            for k in 0..points.len() {
                let half = Vector3::new(0.0, 0.0, gaps[k] / 2.0);
                rotors.push(rotor(points[k] - half, up, spins[k], c));
                rotors.push(rotor(points[k] + half, up, !spins[k], c));
            }
            validated("coaxial", b, rotors)
        })
        .boxed()
}

/// A flat airframe of `n − 1` rotors (`n` in `rotors`) plus rotor `n − 1` (0-based)
/// placed at a horizontal distance in `offset_m` from rotor 0, with its axis and spin:
/// columns `0` and `n − 1` of `A` are nearly parallel (exactly parallel as the offset
/// goes to 0). Returns the airframe and the pair `[0, n − 1]`.
///
/// # Panics
/// If `rotors` starts below 5 (the remaining `n − 1` must span the wrench) or `offset_m`
/// is not a range of positive distances above the position tolerance of 1e-6 m.
pub fn near_parallel_airframe(
    rotors: RangeInclusive<usize>,
    offset_m: Range<f64>,
) -> BoxedStrategy<(Airframe, [usize; 2])> {
    assert!(*rotors.start() >= 5 && rotors.start() <= rotors.end(), "rotors must start at 5 or more, got {rotors:?}");
    assert!(offset_m.start > 1e-6 && offset_m.start < offset_m.end, "offset_m must lie above 1e-6 m, got {offset_m:?}");
    (flat_airframe(rotors.start() - 1..=rotors.end() - 1), offset_m, -std::f64::consts::PI..std::f64::consts::PI)
        .prop_filter_map("rotors at distinct positions", |(base, d, t)| {
            let mut rotors = base.rotors().to_vec();
            let mut twin = rotors[0].clone();
            twin.position += Vector3::new(d * t.cos(), d * t.sin(), 0.0);
            rotors.push(twin);
            let n = rotors.len();
            let body = (base.mass()?, base.inertia()?);
            validated("near-parallel", body, rotors).map(|a| (a, [0, n - 1]))
        })
        .boxed()
}

/// Any of [`flat_airframe`], [`tilted_airframe`] (up to 30°) and [`coaxial_airframe`]
/// (`n/2` pairs; for an odd `n` a flat or tilted one).
///
/// # Panics
/// If `rotors` starts below 4.
pub fn airframe(rotors: RangeInclusive<usize>) -> BoxedStrategy<Airframe> {
    check_count(&rotors);
    let mut options = vec![flat_airframe(rotors.clone()), tilted_airframe(rotors.clone(), 30.0)];
    // 2·pairs rotors lie in the range exactly when pairs ∈ [⌈start/2⌉, ⌊end/2⌋].
    let (low, high) = (rotors.start().div_ceil(2).max(2), rotors.end() / 2);
    if low <= high {
        options.push(coaxial_airframe(low..=high));
    }
    ::proptest::strategy::Union::new(options).boxed()
}

/// [`airframe`]s on which Theorem 1 holds with room to spare: `rank A = 4`, every two
/// columns independent (eq. 14), both margins at least [`ISOLABLE_MARGIN`].
pub fn isolable_airframe(rotors: RangeInclusive<usize>) -> BoxedStrategy<Airframe> {
    airframe(rotors)
        .prop_filter("isolable with margin", |a| {
            assumptions::check(&a.allocation_matrix())
                .is_ok_and(|r| r.isolable && r.margins.rank >= ISOLABLE_MARGIN && r.margins.pairwise >= ISOLABLE_MARGIN)
        })
        .boxed()
}

/// The allocation matrix `A` (eq. 3) of an [`airframe`].
pub fn allocation_matrix(rotors: RangeInclusive<usize>) -> BoxedStrategy<AllocationMatrix> {
    airframe(rotors).prop_map(|a| a.allocation_matrix()).boxed()
}

/// Row scale factors `±10^k`, `k ∈ [−6, 6]`: a change of the units of τx, τy, τz or T.
pub fn row_scales() -> impl Strategy<Value = [f64; 4]> {
    [
        (-6.0f64..6.0, any::<bool>()),
        (-6.0f64..6.0, any::<bool>()),
        (-6.0f64..6.0, any::<bool>()),
        (-6.0f64..6.0, any::<bool>()),
    ]
    .prop_map(|s| s.map(|(k, neg)| if neg { -(10f64.powf(k)) } else { 10f64.powf(k) }))
}

/// `diag(scales) A`: row `k` of `A` multiplied by `scales[k]`.
pub fn scale_rows(a: &AllocationMatrix, scales: &[f64; 4]) -> AllocationMatrix {
    let m = a.to_nalgebra();
    AllocationMatrix::from_columns((0..a.rotor_count()).map(|c| [0, 1, 2, 3].map(|r| m[(r, c)] * scales[r])))
}

/// `(A, diag(s) A, s)` for an [`allocation_matrix`] `A` and [`row_scales`] `s`: the
/// checker's verdicts and margins must not change (`proofs/row_equilibration.md`).
pub fn row_scaled(rotors: RangeInclusive<usize>) -> BoxedStrategy<(AllocationMatrix, AllocationMatrix, [f64; 4])> {
    (allocation_matrix(rotors), row_scales())
        .prop_map(|(a, s)| {
            let scaled = scale_rows(&a, &s);
            (a, scaled, s)
        })
        .boxed()
}

/// A fault of one of `n` rotors (0-based) with factor `α` drawn from `alpha` (a
/// sub-range of `[0, 1]`).
///
/// The factor range is half-open (`0.0..0.95`) while [`commanded_effect`]'s is closed
/// (`2e4..=2e5`), on purpose: `α = 1` is no fault at all, so a fault range excludes its
/// upper end, while every commanded effect in a closed range is a valid command.
///
/// # Panics
/// If `n == 0` or `alpha` is not inside `[0, 1]`.
pub fn single_fault(n: usize, alpha: Range<f64>) -> impl Strategy<Value = RotorFault> {
    assert!(n > 0, "single_fault needs at least one rotor");
    assert!(
        alpha.start >= 0.0 && alpha.end <= 1.0 && alpha.start < alpha.end,
        "alpha must lie in [0, 1], got {alpha:?}"
    );
    (0..n, alpha).prop_map(|(rotor, alpha)| RotorFault { rotor, alpha })
}

/// Faults of two distinct rotors of `n` (0-based), each with a factor drawn from `alpha`.
///
/// # Panics
/// If `n < 2` or `alpha` is not inside `[0, 1]`.
pub fn double_fault(n: usize, alpha: Range<f64>) -> impl Strategy<Value = [RotorFault; 2]> {
    assert!(n >= 2, "double_fault needs at least two rotors, got {n}");
    assert!(
        alpha.start >= 0.0 && alpha.end <= 1.0 && alpha.start < alpha.end,
        "alpha must lie in [0, 1], got {alpha:?}"
    );
    (0..n, 1..n, alpha.clone(), alpha).prop_map(move |(i, offset, a, b)| {
        [RotorFault { rotor: i, alpha: a }, RotorFault { rotor: (i + offset) % n, alpha: b }]
    })
}

/// A commanded effect `W̄ ∈ Rⁿ` (squared rotor speeds, rad²/s²), each entry in `range`.
pub fn commanded_effect(n: usize, range: RangeInclusive<f64>) -> impl Strategy<Value = Vec<f64>> {
    vec(range, n)
}

/// Additive wrench noise `δ`, each component uniform in `[−size[k], size[k]]` (units of
/// the rows: N·m for τ, N for T), to add to `χ = A Λ W̄`.
pub fn wrench_noise(size: [f64; 4]) -> impl Strategy<Value = [f64; 4]> {
    [-1.0f64..=1.0, -1.0f64..=1.0, -1.0f64..=1.0, -1.0f64..=1.0].prop_map(move |u| [0, 1, 2, 3].map(|k| u[k] * size[k]))
}

#[cfg(test)]
mod tests {
    use ::proptest::strategy::ValueTree;
    use ::proptest::test_runner::TestRunner;

    use super::*;

    /// Draws `cases` values and applies `check` to each.
    fn each<S: Strategy>(s: S, cases: usize, mut check: impl FnMut(S::Value)) {
        let mut runner = TestRunner::deterministic();
        for _ in 0..cases {
            check(s.new_tree(&mut runner).unwrap().current());
        }
    }

    #[test]
    fn ci_fixes_the_seed_and_a_local_run_or_an_explicit_seed_does_not() {
        use ::proptest::test_runner::RngSeed;
        use std::ffi::OsStr;
        let fixed = RngSeed::Fixed(CI_SEED);
        for ci in ["true", "1", "yes"] {
            let c = config_in(48, Some(OsStr::new(ci)), false);
            assert_eq!((c.cases, c.rng_seed), (48, fixed), "CI={ci}");
            // proptest's own variable, when given, is left to proptest.
            assert_eq!(config_in(48, Some(OsStr::new(ci)), true).rng_seed, ProptestConfig::default().rng_seed);
        }
        for ci in [None, Some(""), Some("0"), Some("false")] {
            let c = config_in(7, ci.map(OsStr::new), false);
            assert_eq!(c.cases, 7);
            assert_ne!(c.rng_seed, fixed, "CI={ci:?}");
        }
    }

    #[test]
    fn shapes_are_what_the_docs_say() {
        each(flat_airframe(4..=6), 20, |a| {
            assert!((4..=6).contains(&a.rotor_count()));
            assert!(a.rotors().iter().all(|r| r.position.z == 0.0 && r.axis == Vector3::new(0.0, 0.0, -1.0)));
        });
        each(tilted_airframe(5..=5, 20.0), 20, |a| {
            assert_eq!(a.rotor_count(), 5);
            for r in a.rotors() {
                let tilt = (-r.axis.z).acos().to_degrees();
                assert!(tilt <= 20.0 + 1e-9, "tilt {tilt}");
            }
        });
        each(coaxial_airframe(2..=4), 20, |a| {
            for k in 0..a.rotor_count() / 2 {
                let (p, q) = (&a.rotors()[2 * k], &a.rotors()[2 * k + 1]);
                assert_eq!((p.position.x, p.position.y), (q.position.x, q.position.y));
                assert_ne!(p.spin, q.spin);
            }
        });
        each(near_parallel_airframe(5..=7, 1e-4..1e-3), 20, |(a, [i, j])| {
            let cols = a.allocation_matrix();
            let s = assumptions::sine_between(&cols.column(i), &cols.column(j));
            assert!(s < 1e-2, "pair {i}, {j}: sin = {s}");
        });
        each(airframe(7..=7), 20, |a| assert_eq!(a.rotor_count(), 7));
        each(airframe(4..=8), 40, |a| assert!((4..=8).contains(&a.rotor_count())));
    }

    #[test]
    fn isolable_airframes_are_isolable_and_faults_in_range() {
        each(isolable_airframe(4..=8), 20, |a| {
            let r = assumptions::check(&a.allocation_matrix()).unwrap();
            assert!(r.isolable && r.margins.pairwise >= ISOLABLE_MARGIN && r.margins.rank >= ISOLABLE_MARGIN);
        });
        each(double_fault(6, 0.2..0.5), 50, |[f, g]| {
            assert_ne!(f.rotor, g.rotor);
            assert!(f.rotor < 6 && g.rotor < 6);
            assert!((0.2..0.5).contains(&f.alpha) && (0.2..0.5).contains(&g.alpha));
        });
        each(wrench_noise([1.0, 2.0, 3.0, 4.0]), 50, |d| {
            for k in 0..4 {
                assert!(d[k].abs() <= (k + 1) as f64);
            }
        });
        each(row_scaled(4..=6), 10, |(a, b, s)| {
            for c in 0..a.rotor_count() {
                for r in 0..4 {
                    assert_eq!(b.column(c)[r], a.column(c)[r] * s[r]);
                }
            }
        });
    }
}
