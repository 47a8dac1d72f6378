//! Minimum-snap paths: interpolation, continuity to order 6, rest at both ends,
//! optimality, and agreement with independent constructions.

use nalgebra::{DMatrix, Vector3};
use proptest::prelude::*;
use rotor_ftc::simulation::flight::trajectory::{
    paper_case1, paper_case1_waypoints, MinimumSnap, TimeAllocation, Trajectory, PAPER_CASE1_DURATION_S,
};

const NOTES_SPLIT: [f64; 4] = [7.0, 10.4, 13.3, 9.3];

fn case1_notes_split() -> MinimumSnap {
    MinimumSnap::new(&paper_case1_waypoints(), &NOTES_SPLIT).unwrap()
}

fn assert_close(a: Vector3<f64>, b: Vector3<f64>, tol: f64, what: &str) {
    assert!((a - b).norm() <= tol, "{what}: {a:?} vs {b:?} (diff {:e}, tol {tol:e})", (a - b).norm());
}

/// The tolerance of the interpolation, continuity and rest checks, for the derivative
/// of order `r` (`r = 0`: the position):
///
/// `tol_r = (1 + S_r) · max(10⁻⁹, C ε ρ^r)`, `C = 10⁴`,
///
/// with `S_r` the path's own scale of that derivative ([`derivative_scale`]), `ε` the
/// machine epsilon and `ρ ≥ 1` the largest ratio of two adjacent segment times. Why: the
/// coefficients are solved in normalised time, so their rounding is relative to the
/// coefficients; in physical units a derivative of order `r` carries `T^{-r}` (a 20 m
/// step in 0.3 s has a jerk ~10⁵ m/s³, where the exact zero of the rest condition comes
/// out as 1.5·10⁻⁹ m/s³: the fixed absolute 10⁻⁹ of before failed such well-solved
/// paths, 4 runs in 200), and the continuity rows of two segments whose times differ by
/// `ρ` carry `ρ^{r/2}` each way. Measured over 40 000 paths of the property's strategy
/// (2–7 waypoints in ±20 m, segment times 0.3–8 s, so `ρ ≤ 27`), the worst residual of
/// order `r` divided by `(1 + S_r) ε ρ^r` was 109, 260, 479, 542, 42, 5.0, 2.7 for
/// `r` = 0…6: `C` is 18 times the largest, and the limit is held by
/// `rounding_is_far_below_the_tolerance_over_the_strategys_range` (at most a tenth of
/// the tolerance). A dropped or wrong condition is off by order 1 of `S_r`.
fn tolerance(p: &Pieces, order: usize) -> f64 {
    let t = p.times;
    let rho = t.windows(2).map(|w| (w[0] / w[1]).max(w[1] / w[0])).fold(1.0, f64::max);
    (1.0 + derivative_scale(p, order)) * f64::max(1e-9, 1e4 * f64::EPSILON * rho.powi(order as i32))
}

/// A piecewise path as the checks see it: its waypoints, and the derivative of order
/// `r` of segment `j` at normalised time `τ` in physical units (`d(j, τ, r)`).
struct Pieces<'a> {
    waypoints: &'a [Vector3<f64>],
    times: &'a [f64],
    derivative: &'a dyn Fn(usize, f64, usize) -> Vector3<f64>,
}

impl Pieces<'_> {
    fn segments(&self) -> usize {
        self.waypoints.len() - 1
    }
}

fn pieces_of<R>(path: &MinimumSnap, check: impl FnOnce(&Pieces) -> R) -> R {
    let d = |j, tau, r| path.segment_derivative(j, tau, r).unwrap();
    check(&Pieces { waypoints: path.waypoints(), times: path.segment_times(), derivative: &d })
}

/// The path's scale for the derivative of order `order`: its largest norm over every
/// segment, sampled at 21 points of each (m/s^order).
fn derivative_scale(p: &Pieces, order: usize) -> f64 {
    (0..p.segments())
        .flat_map(|j| (0..=20).map(move |i| (j, i as f64 / 20.0)))
        .map(|(j, tau)| (p.derivative)(j, tau, order).norm())
        .fold(0.0, f64::max)
}

/// The largest residual of the interpolation, rest and continuity conditions, each as a
/// fraction of its [`tolerance`].
fn worst_fraction_of_tolerance(path: &MinimumSnap) -> f64 {
    pieces_of(path, |p| {
        let (w, m, d) = (p.waypoints, p.segments(), p.derivative);
        let mut worst: f64 = 0.0;
        for order in 0..=6 {
            let tol = tolerance(p, order);
            for j in 0..m.saturating_sub(1) {
                worst = worst.max((d(j, 1.0, order) - d(j + 1, 0.0, order)).norm() / tol);
            }
            let ends = match order {
                0 => (d(0, 0.0, 0) - w[0]).norm().max((d(m - 1, 1.0, 0) - w[m]).norm()),
                1..=3 => d(0, 0.0, order).norm().max(d(m - 1, 1.0, order).norm()),
                _ => 0.0,
            };
            worst = worst.max(ends / tol);
        }
        worst
    })
}

/// Checks interpolation, interior continuity of orders 1..6 and rest at both ends
/// by comparing left and right limits, to the [`tolerance`] of each order.
fn check_structure(path: &MinimumSnap) -> Result<(), String> {
    pieces_of(path, check_pieces)
}

/// [`check_structure`] of any piecewise path.
fn check_pieces(p: &Pieces) -> Result<(), String> {
    let (w, m, d) = (p.waypoints, p.segments(), p.derivative);
    for j in 0..m {
        let start = d(j, 0.0, 0);
        let end = d(j, 1.0, 0);
        let tol = tolerance(p, 0);
        if (start - w[j]).norm() > tol || (end - w[j + 1]).norm() > tol {
            return Err(format!("segment {j} misses its waypoints: {start:?} {end:?}"));
        }
    }
    for order in 1..=6 {
        let tol = tolerance(p, order);
        for j in 0..m.saturating_sub(1) {
            let left = d(j, 1.0, order);
            let right = d(j + 1, 0.0, order);
            if (left - right).norm() > tol {
                return Err(format!("derivative {order} jumps at waypoint {}: {left:?} vs {right:?}", j + 1));
            }
        }
        if order <= 3 {
            let first = d(0, 0.0, order);
            let last = d(m - 1, 1.0, order);
            if first.norm() > tol || last.norm() > tol {
                return Err(format!(
                    "not at rest: derivative {order} is {first:?} at start, {last:?} at end (tolerance {tol:e})"
                ));
            }
        }
    }
    Ok(())
}

/// The case that made the property flaky (its seed is in
/// `trajectory_minimum_snap.proptest-regressions`): two waypoints 20.3 m apart in 0.3 s.
/// The jerk at the end, an exact zero, comes out as ~10⁻⁹ m/s³, which the old absolute
/// 10⁻⁹ refused; the same path scaled by 10⁶ in space has a residual 10⁶ times larger
/// and the same fraction of its [`tolerance`]: the residual follows the path's scale, and
/// so does the tolerance. A path whose end jerks by a millionth of its jerk scale (built
/// by hand) is still refused.
#[test]
fn the_rest_check_scales_with_the_path_and_still_refuses_a_path_not_at_rest() {
    let a = Vector3::new(0.0, -2.7235922896593383, 0.0);
    let b = Vector3::new(0.0, 17.550563538459457, 0.0);
    let jerk_end = |p: &MinimumSnap| p.segment_derivative(0, 1.0, 3).unwrap().norm();
    let path = MinimumSnap::new(&[a, b], &[0.3]).unwrap();
    check_structure(&path).unwrap();
    let big = MinimumSnap::new(&[a * 1e6, b * 1e6], &[0.3]).unwrap();
    check_structure(&big).unwrap();
    for p in [&path, &big] {
        assert!(worst_fraction_of_tolerance(p) < 0.1, "{}", worst_fraction_of_tolerance(p));
    }
    assert!(jerk_end(&big) > 1e-6, "at 10⁶ times the size the residual is {:e}", jerk_end(&big));
    // By hand: a + (b − a)(h(s) + ε q(s)), h the rest-to-rest septic, q = s⁴(1 − s)³,
    // whose value and first two derivatives vanish at both ends and whose third is 0 at
    // the start and −6 at the end: ε = 0 is at rest, ε ≠ 0 jerks at the end only.
    let h = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
    let q = [0.0, 0.0, 0.0, 0.0, 1.0, -3.0, 3.0, -1.0];
    let t: f64 = 0.3;
    for (eps, at_rest) in [(0.0, true), (1e-6, false), (-1e-5, false)] {
        let c: Vec<f64> = h.iter().zip(&q).map(|(h, q)| h + eps * q).collect();
        let d = |_: usize, tau: f64, r: usize| {
            let v: f64 =
                (r..8).map(|k| c[k] * ((k - r + 1)..=k).product::<usize>() as f64 * tau.powi((k - r) as i32)).sum();
            (if r == 0 { a } else { Vector3::zeros() }) + (b - a) * v / t.powi(r as i32)
        };
        let waypoints = [a, b];
        let result = check_pieces(&Pieces { waypoints: &waypoints, times: &[t], derivative: &d });
        assert_eq!(result.is_ok(), at_rest, "ε = {eps}: {result:?}");
        if !at_rest {
            assert!(result.unwrap_err().contains("not at rest: derivative 3"));
        }
    }
}

/// The conditioning limit of [`tolerance`], held: over 4000 random paths of the
/// property's strategy (a fixed seed), every residual stays below a tenth of its
/// tolerance.
#[test]
fn rounding_is_far_below_the_tolerance_over_the_strategys_range() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let strategy =
        (prop::collection::vec(prop::array::uniform3(-20.0f64..20.0), 2..7), prop::collection::vec(0.3f64..8.0, 6));
    let mut runner = TestRunner::new(Config { rng_seed: RngSeed::Fixed(20_261_224), ..Config::default() });
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        let (points, times) = strategy.new_tree(&mut runner).unwrap().current();
        let w: Vec<Vector3<f64>> = points.iter().map(|p| Vector3::from(*p)).collect();
        let path = MinimumSnap::new(&w, &times[..w.len() - 1]).unwrap();
        worst = worst.max(worst_fraction_of_tolerance(&path));
    }
    assert!(worst < 0.1, "worst residual {worst} of its tolerance");
}

#[test]
fn passes_waypoints_is_c6_and_rests_at_both_ends() {
    check_structure(&case1_notes_split()).unwrap();
    check_structure(&paper_case1_path()).unwrap();
}

#[test]
fn seventh_derivative_does_jump_so_the_continuity_check_can_fail() {
    // The 7th derivative is the Lagrange multiplier of the interior position
    // constraint: free to jump. The check above would catch a jump of this size.
    let path = case1_notes_split();
    let left = path.segment_derivative(0, 1.0, 7).unwrap();
    let right = path.segment_derivative(1, 0.0, 7).unwrap();
    assert!((left - right).norm() > 1e-6 * (1.0 + left.norm()), "{left:?} {right:?}");
}

#[test]
fn sample_matches_segments_and_waypoints_and_rests_outside() {
    let path = case1_notes_split();
    let w = paper_case1_waypoints();
    let mut t = 0.0;
    for (j, dt) in NOTES_SPLIT.iter().enumerate() {
        assert_close(path.sample(t).position, w[j], 1e-9, "waypoint via sample");
        assert_eq!(path.segment_start(j), Some(t));
        // Just inside the segment, sample agrees with the segment's own polynomial.
        let r = path.sample(t + 0.25 * dt);
        assert_close(r.velocity, path.segment_derivative(j, 0.25, 1).unwrap(), 1e-12, "velocity");
        assert_close(r.snap, path.segment_derivative(j, 0.25, 4).unwrap(), 1e-12, "snap");
        t += dt;
    }
    assert!((path.duration() - 40.0).abs() < 1e-12);
    for t in [-1.0, f64::NAN] {
        let r = path.sample(t);
        assert_eq!(r.position, w[0]);
        assert_eq!(r.velocity, Vector3::zeros());
    }
    let end = path.sample(40.0);
    assert_close(end.position, w[4], 1e-9, "end");
    assert!(end.velocity.norm() < 1e-9 && end.jerk.norm() < 1e-9);
    for t in [40.0 + 1e-9, 41.0, f64::INFINITY] {
        let r = path.sample(t);
        assert_eq!(r.position, w[4]);
        assert_eq!(r.acceleration, Vector3::zeros());
    }
    let r0 = path.sample(1e-9);
    assert!(r0.velocity.norm() < 1e-9 && r0.acceleration.norm() < 1e-6);
}

/// Rest-to-rest between two points: the classical `a + (b − a) h(s)` with
/// `h(s) = 35 s⁴ − 84 s⁵ + 70 s⁶ − 20 s⁷`, `s = t/T`.
#[test]
fn two_waypoints_reduce_to_the_rest_to_rest_septic() {
    let a = Vector3::new(1.0, -2.0, 0.5);
    let b = Vector3::new(4.0, 3.0, -1.5);
    let t_total = 2.5;
    let path = MinimumSnap::new(&[a, b], &[t_total]).unwrap();
    let h = |s: f64| 35.0 * s.powi(4) - 84.0 * s.powi(5) + 70.0 * s.powi(6) - 20.0 * s.powi(7);
    let h1 = |s: f64| 140.0 * s.powi(3) - 420.0 * s.powi(4) + 420.0 * s.powi(5) - 140.0 * s.powi(6);
    let h4 = |s: f64| 840.0 - 10080.0 * s + 25200.0 * s.powi(2) - 16800.0 * s.powi(3);
    for i in 0..=50 {
        let t = t_total * i as f64 / 50.0;
        let s = t / t_total;
        let r = path.sample(t);
        assert_close(r.position, a + (b - a) * h(s), 1e-12, "position");
        assert_close(r.velocity, (b - a) * h1(s) / t_total, 1e-11, "velocity");
        assert_close(r.snap, (b - a) * h4(s) / t_total.powi(4), 1e-9, "snap");
    }
    // ∫_0^1 h''''(s)² ds, by Simpson's rule.
    let integral = simpson_unit_interval(|s| h4(s).powi(2));
    let expected = (b - a).norm_squared() * integral / t_total.powi(7);
    assert!((path.snap_cost() - expected).abs() < 1e-9 * expected, "{} vs {expected}", path.snap_cost());
}

/// Independent construction: global monomials in raw time `t` for every segment,
/// conditions written directly in `t`, solved by nalgebra's LU. Small times keep
/// the raw monomials well conditioned enough for this check.
#[test]
#[allow(clippy::needless_range_loop)] // `axis` indexes waypoints and samples alike
fn matches_a_dense_solve_in_raw_time() {
    let w = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 2.0, -1.0),
        Vector3::new(3.0, 1.0, -2.0),
        Vector3::new(2.0, -1.0, 0.5),
    ];
    let times = [1.0, 1.5, 0.8];
    let path = MinimumSnap::new(&w, &times).unwrap();
    let knots = [0.0, 1.0, 2.5, 3.3];
    let m = 3;
    // d^r/dt^r t^k at t.
    let dmono = |k: usize, r: usize, t: f64| -> f64 {
        if r > k {
            return 0.0;
        }
        let f: f64 = ((k - r + 1)..=k).map(|i| i as f64).product();
        f * t.powi((k - r) as i32)
    };
    for axis in 0..3 {
        let mut a = DMatrix::<f64>::zeros(8 * m, 8 * m);
        let mut rhs = nalgebra::DVector::<f64>::zeros(8 * m);
        let mut row = 0;
        for j in 0..m {
            for (t, value) in [(knots[j], w[j][axis]), (knots[j + 1], w[j + 1][axis])] {
                for k in 0..8 {
                    a[(row, 8 * j + k)] = dmono(k, 0, t);
                }
                rhs[row] = value;
                row += 1;
            }
        }
        for r in 1..=3 {
            for (j, t) in [(0, knots[0]), (m - 1, knots[m])] {
                for k in 0..8 {
                    a[(row, 8 * j + k)] = dmono(k, r, t);
                }
                row += 1;
            }
        }
        for j in 0..m - 1 {
            for r in 1..=6 {
                for k in 0..8 {
                    a[(row, 8 * j + k)] = dmono(k, r, knots[j + 1]);
                    a[(row, 8 * (j + 1) + k)] = -dmono(k, r, knots[j + 1]);
                }
                row += 1;
            }
        }
        assert_eq!(row, 8 * m);
        let c = a.lu().solve(&rhs).expect("nonsingular");
        for i in 0..=99 {
            let t = 3.3 * i as f64 / 99.0 * (1.0 - 1e-12);
            let j = knots[1..m].partition_point(|&s| s <= t);
            let p: f64 = (0..8).map(|k| c[8 * j + k] * dmono(k, 0, t)).sum();
            let v: f64 = (0..8).map(|k| c[8 * j + k] * dmono(k, 1, t)).sum();
            let r = path.sample(t);
            assert!((r.position[axis] - p).abs() < 1e-8, "axis {axis} t {t}: {} vs {p}", r.position[axis]);
            assert!((r.velocity[axis] - v).abs() < 1e-7, "axis {axis} t {t}: {} vs {v}", r.velocity[axis]);
        }
    }
}

// ---- optimality -------------------------------------------------------------

/// Polynomial in `s` as coefficients, lowest degree first.
fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn poly_eval_derivative(c: &[f64], s: f64, r: usize) -> f64 {
    let mut acc = 0.0;
    for k in (r..c.len()).rev() {
        let f: f64 = ((k - r + 1)..=k).map(|i| i as f64).product();
        acc = acc * s + c[k] * f;
    }
    acc
}

/// `∫_0^T f(t) dt` by composite Simpson on each segment (f smooth within segments).
fn integrate_by_segments(path: &MinimumSnap, f: impl Fn(f64) -> f64) -> f64 {
    let n = 4000;
    let mut total = 0.0;
    for (j, &dt) in path.segment_times().iter().enumerate() {
        let t0 = path.segment_start(j).unwrap();
        let mut acc = 0.0;
        for i in 0..=n {
            // Nudge the ends inside the segment so `sample` uses this segment.
            let tau = (i as f64 / n as f64).clamp(1e-13, 1.0 - 1e-13);
            let weight = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            acc += weight * f(t0 + tau * dt);
        }
        total += acc * dt / (3.0 * n as f64);
    }
    total
}

/// A feasible direction: `δ(t) = d · s⁴ (1 − s)⁴ Π_interior (s − s_i)`, `s = t/T`:
/// a polynomial (so C^∞), zero at every waypoint, with zero velocity, acceleration and
/// jerk at both ends; nonzero derivatives at the interior waypoints.
fn feasible_direction(path: &MinimumSnap) -> Vec<f64> {
    let t_total = path.duration();
    let mut c = vec![1.0];
    for _ in 0..4 {
        c = poly_mul(&c, &[0.0, 1.0]);
        c = poly_mul(&c, &[1.0, -1.0]);
    }
    for j in 1..path.segment_times().len() {
        let s_j = path.segment_start(j).unwrap() / t_total;
        c = poly_mul(&c, &[-s_j, 1.0]);
    }
    c
}

#[test]
fn perturbing_by_a_feasible_direction_increases_the_snap_cost() {
    for path in [case1_notes_split(), paper_case1_path()] {
        let t_total = path.duration();
        let delta = feasible_direction(&path);
        // Rounding scale of evaluating δ: the sum of its coefficients' magnitudes times 7!.
        let size: f64 = delta.iter().map(|c| c.abs()).sum::<f64>() * 5040.0;
        // The direction is feasible: zero at waypoints, at rest at both ends.
        for j in 0..=path.segment_times().len() {
            let s = path.segment_start(j).unwrap() / t_total;
            assert!(poly_eval_derivative(&delta, s, 0).abs() < 1e-12 * size);
        }
        for r in 1..=3 {
            assert!(poly_eval_derivative(&delta, 0.0, r).abs() < 1e-12 * size);
            assert!(poly_eval_derivative(&delta, 1.0, r).abs() < 1e-12 * size);
        }
        let delta_snap = |t: f64| poly_eval_derivative(&delta, t / t_total, 4) / t_total.powi(4);
        // Per-axis directions (x, y, z separately and together).
        for dir in [Vector3::x(), Vector3::y(), Vector3::z(), Vector3::new(1.0, -2.0, 0.5)] {
            let j0 = integrate_by_segments(&path, |t| path.sample(t).snap.norm_squared());
            assert!((j0 - path.snap_cost()).abs() < 1e-6 * j0, "quadrature {j0} vs exact {}", path.snap_cost());
            let cross = integrate_by_segments(&path, |t| path.sample(t).snap.dot(&dir) * delta_snap(t));
            let jd = integrate_by_segments(&path, |t| dir.norm_squared() * delta_snap(t).powi(2));
            // First-order optimality: ⟨p⁽⁴⁾, δ⁽⁴⁾⟩ = 0.
            assert!(cross.abs() < 1e-6 * (j0 * jd).sqrt(), "first variation {cross} (J {j0}, J(δ) {jd})");
            // Scale so that εδ is about 1 m, 1 cm and 1 mm at most.
            let peak = (0..=1000).map(|i| poly_eval_derivative(&delta, i as f64 / 1000.0, 0).abs()).fold(0.0, f64::max);
            for amplitude in [1.0, 1e-2, 1e-3] {
                for sign in [1.0, -1.0] {
                    let eps = sign * amplitude / peak;
                    let perturbed = integrate_by_segments(&path, |t| {
                        (path.sample(t).snap + dir * (eps * delta_snap(t))).norm_squared()
                    });
                    assert!(perturbed > j0, "ε {eps}: {perturbed} <= {j0}");
                    // And by exactly ε² J(δ) (the cross term vanishes).
                    let expected = j0 + eps * eps * jd;
                    assert!((perturbed - expected).abs() < 1e-6 * expected, "{perturbed} vs {expected}");
                }
            }
        }
    }
}

#[test]
fn changing_interior_derivatives_by_hand_increases_the_cost() {
    // A different family of feasible variations: keep each segment degree 7 but change
    // the velocity at waypoint 2, re-solving only the two adjacent segments as
    // Hermite interpolants with the original values elsewhere: a C^3 path (not C^6)
    // through the same waypoints must cost more.
    let path = case1_notes_split();
    let base = path.snap_cost();
    for dv in [0.1, -0.1, 0.01] {
        let mut cost = 0.0;
        for (j, &dt) in path.segment_times().iter().enumerate() {
            for axis in 0..3 {
                // Endpoint data in τ units: derivatives 0..3 at both ends.
                let mut left = [0.0; 4];
                let mut right = [0.0; 4];
                for r in 0..4 {
                    left[r] = path.segment_derivative(j, 0.0, r).unwrap()[axis] * dt.powi(r as i32);
                    right[r] = path.segment_derivative(j, 1.0, r).unwrap()[axis] * dt.powi(r as i32);
                }
                if j == 1 && axis == 0 {
                    right[1] += dv * dt;
                }
                if j == 2 && axis == 0 {
                    left[1] += dv * dt;
                }
                let c = hermite7(left, right);
                let seg = integrate_snap_tau(&c) / dt.powi(7);
                cost += seg;
            }
        }
        assert!(cost > base * (1.0 + 1e-9), "dv {dv}: {cost} <= {base}");
    }
    // With no change the Hermite rebuild reproduces the cost (checks the rebuild).
    let mut cost = 0.0;
    for (j, &dt) in path.segment_times().iter().enumerate() {
        for axis in 0..3 {
            let mut left = [0.0; 4];
            let mut right = [0.0; 4];
            for r in 0..4 {
                left[r] = path.segment_derivative(j, 0.0, r).unwrap()[axis] * dt.powi(r as i32);
                right[r] = path.segment_derivative(j, 1.0, r).unwrap()[axis] * dt.powi(r as i32);
            }
            cost += integrate_snap_tau(&hermite7(left, right)) / dt.powi(7);
        }
    }
    assert!((cost - base).abs() < 1e-8 * base, "{cost} vs {base}");
}

/// The degree-7 polynomial on [0, 1] with derivatives 0..3 given at both ends.
fn hermite7(left: [f64; 4], right: [f64; 4]) -> Vec<f64> {
    let mut a = DMatrix::<f64>::zeros(8, 8);
    let mut b = nalgebra::DVector::<f64>::zeros(8);
    for r in 0..4 {
        for k in r..8 {
            let f: f64 = ((k - r + 1)..=k).map(|i| i as f64).product();
            a[(2 * r + 1, k)] = f;
            if k == r {
                a[(2 * r, k)] = f;
            }
        }
        b[2 * r] = left[r];
        b[2 * r + 1] = right[r];
    }
    let c = a.lu().solve(&b).expect("Hermite system is nonsingular");
    c.iter().copied().collect()
}

fn integrate_snap_tau(c: &[f64]) -> f64 {
    simpson_unit_interval(|s| poly_eval_derivative(c, s, 4).powi(2))
}

/// `∫_0^1 f`, composite Simpson's rule on 2000 intervals.
fn simpson_unit_interval(f: impl Fn(f64) -> f64) -> f64 {
    let n = 2000;
    let mut acc = 0.0;
    for i in 0..=n {
        let s = i as f64 / n as f64;
        let weight = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        acc += weight * f(s);
    }
    acc / (3.0 * n as f64)
}

// ---- case 1 and time allocation ---------------------------------------------

fn paper_case1_path() -> MinimumSnap {
    match paper_case1() {
        Trajectory::MinimumSnap(p) => p,
        other => panic!("case 1 should be minimum snap, got {other:?}"),
    }
}

#[test]
fn paper_case1_is_tame() {
    let path = paper_case1_path();
    // z down: the paper's heights are negated.
    assert_eq!(path.waypoints()[0], Vector3::new(20.0, 6.0, -0.2));
    assert_eq!(path.waypoints()[2], Vector3::new(39.0, 5.0, -5.0));
    assert!((path.duration() - PAPER_CASE1_DURATION_S).abs() < 1e-9);
    // NOTES (an independent computation) found [7.0, 10.4, 13.3, 9.3] s and J ≈ 0.16.
    for (got, want) in path.segment_times().iter().zip(NOTES_SPLIT) {
        assert!((got - want).abs() < 0.05, "{:?} vs {NOTES_SPLIT:?}", path.segment_times());
    }
    assert!((path.snap_cost() - 0.16).abs() < 0.005, "J = {}", path.snap_cost());
    // The optimum is no worse than the NOTES split.
    assert!(path.snap_cost() <= case1_notes_split().snap_cost() + 1e-12);
    assert!(path.bounding_box_excursion(2000) < 10.0);
    let traj = paper_case1();
    let peak_speed = (0..=4000).map(|i| traj.sample(i as f64 * 0.01).velocity.norm()).fold(0.0, f64::max);
    assert!(peak_speed < 6.0, "peak speed {peak_speed} m/s");
}

#[test]
fn distance_proportional_times_swing_out_as_notes_say() {
    let path =
        MinimumSnap::with_time_allocation(&paper_case1_waypoints(), 40.0, TimeAllocation::ProportionalToDistance)
            .unwrap();
    assert!(path.bounding_box_excursion(2000) > 100.0);
    let sum: f64 = path.segment_times().iter().sum();
    assert!((sum - 40.0).abs() < 1e-9);
    // Times ∝ distance: ratio of the first two equals the ratio of the distances.
    let w = paper_case1_waypoints();
    let ratio = (w[1] - w[0]).norm() / (w[2] - w[1]).norm();
    let t = path.segment_times();
    assert!((t[0] / t[1] - ratio).abs() < 1e-12);
}

/// Prints the comparison table of `docs/src/simulation.md` (run with `--nocapture`) and checks
/// its ordering: the min-snap-cost split has the smallest cost of all rules.
#[test]
fn time_allocation_comparison_table() {
    let w = paper_case1_waypoints();
    let mut rows: Vec<(String, MinimumSnap)> = vec![
        (
            "distance-proportional".into(),
            MinimumSnap::with_time_allocation(&w, 40.0, TimeAllocation::ProportionalToDistance).unwrap(),
        ),
        ("NOTES split [7.0, 10.4, 13.3, 9.3]".into(), case1_notes_split()),
    ];
    for p in [0.0, 0.25, 0.5] {
        rows.push((
            format!("distance^{p}"),
            MinimumSnap::with_time_allocation(&w, 40.0, TimeAllocation::DistancePower { exponent: p }).unwrap(),
        ));
    }
    rows.push(("min snap cost (rule)".into(), paper_case1_path()));
    println!("| rule | segment times (s) | snap cost (m²/s⁷) | max excursion (m) | lowest height (m) | peak speed (m/s) | peak accel. (m/s²) |");
    println!("|---|---|---|---|---|---|---|");
    for (name, path) in &rows {
        let times: Vec<String> = path.segment_times().iter().map(|t| format!("{t:.2}")).collect();
        let samples: Vec<_> = (0..=40_000).map(|i| path.sample(path.duration() * i as f64 / 40_000.0)).collect();
        let lowest = samples.iter().map(|r| -r.position.z).fold(f64::INFINITY, f64::min);
        let speed = samples.iter().map(|r| r.velocity.norm()).fold(0.0, f64::max);
        let accel = samples.iter().map(|r| r.acceleration.norm()).fold(0.0, f64::max);
        println!(
            "| {name} | {} | {:.4} | {:.2} | {lowest:.2} | {speed:.2} | {accel:.2} |",
            times.join(", "),
            path.snap_cost(),
            path.bounding_box_excursion(4000)
        );
    }
    let best = paper_case1_path().snap_cost();
    for (name, path) in &rows {
        assert!(best <= path.snap_cost() + 1e-12, "{name} beats the optimum");
    }
}

/// The second case the property once failed on (its seed is in
/// `trajectory_minimum_snap.proptest-regressions`): three waypoints, the given split
/// (6.66, 6.54) s has a lower snap cost (31.532) than the minimum-snap-cost rule's
/// (6.654, 6.548) s, 31.539; the best split of a scan in steps of 1 ms is near
/// (6.73, 6.47) s, 31.50. The rule is a gradient descent from equal times (31.607) whose
/// Armijo steps cross the valley back and forth and stop 0.13 % above the best: a local
/// descent, as its documentation says, not an optimum. Held here: the rule does no worse
/// than equal times and stays within 0.5 % of the scan's best.
#[test]
fn the_cost_rule_descends_from_equal_times_and_may_stop_short() {
    let w = [
        Vector3::new(5.476980239833162, -10.16958079203182, 0.0),
        Vector3::new(-10.560031564941958, 0.0, -19.343456163746573),
        Vector3::new(-0.7635279260428862, 11.8979270975666, -1.0275203465650706),
    ];
    let total = 6.662128213937525 + 6.539513937467649;
    let cost = |t0: f64| MinimumSnap::new(&w, &[t0, total - t0]).unwrap().snap_cost();
    let rule = MinimumSnap::with_time_allocation(&w, total, TimeAllocation::MinimumSnapCost).unwrap().snap_cost();
    let best = (4000..=9000).map(|k| cost(k as f64 * 1e-3)).fold(f64::INFINITY, f64::min);
    assert!(rule <= cost(total / 2.0), "{rule} > {}", cost(total / 2.0));
    assert!(best <= rule && rule <= best * 1.005, "rule {rule}, best {best}");
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(48))]
    #[test]
    fn random_paths_interpolate_and_are_c6(
        points in prop::collection::vec(prop::array::uniform3(-20.0f64..20.0), 2..7),
        times in prop::collection::vec(0.3f64..8.0, 6),
    ) {
        let w: Vec<Vector3<f64>> = points.iter().map(|p| Vector3::from(*p)).collect();
        let t = &times[..w.len() - 1];
        let path = MinimumSnap::new(&w, t).unwrap();
        prop_assert!(check_structure(&path).is_ok(), "{:?}", check_structure(&path));
        prop_assert!(path.snap_cost() >= 0.0);
        let rule = MinimumSnap::with_time_allocation(&w, t.iter().sum(), TimeAllocation::MinimumSnapCost).unwrap();
        prop_assert!(check_structure(&rule).is_ok());
        // The rule is a descent from equal times (a local one: it can stop short of the
        // best split, `the_cost_rule_descends_from_equal_times_and_may_stop_short`), so
        // what holds for every path is that it does no worse than equal times.
        let total: f64 = t.iter().sum();
        let equal = MinimumSnap::new(&w, &vec![total / t.len() as f64; t.len()]).unwrap();
        prop_assert!(rule.snap_cost() <= equal.snap_cost() * (1.0 + 1e-12), "{} > {}", rule.snap_cost(), equal.snap_cost());
    }
}

#[test]
fn sampled_derivatives_match_finite_differences() {
    // Inside segments (away from waypoints, where the 7th derivative jumps), each
    // sampled derivative is the central difference of the one below it.
    let traj = paper_case1();
    let h = 1e-4;
    for t in [1.3, 8.0, 12.5, 21.0, 33.3, 38.9] {
        let (r, m, p) = (traj.sample(t), traj.sample(t - h), traj.sample(t + h));
        let pairs = [
            (m.position, p.position, r.velocity),
            (m.velocity, p.velocity, r.acceleration),
            (m.acceleration, p.acceleration, r.jerk),
            (m.jerk, p.jerk, r.snap),
        ];
        for (k, (lo, hi, d)) in pairs.into_iter().enumerate() {
            let fd = (hi - lo) / (2.0 * h);
            assert!((fd - d).norm() < 1e-6 * (1.0 + d.norm()), "t {t}, order {}: {fd:?} vs {d:?}", k + 1);
        }
    }
}
