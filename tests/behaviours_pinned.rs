//! Behaviours that a plausible bug once changed with every other test still passing
//! (`docs/src/mutation-testing.md`, "The world, the reduced law, the detector's floor and
//! the log reader"). Each test names the bug it was checked against: with that bug put
//! in by hand the test fails, without it the test passes.
//!
//! The expected values are worked out by hand or from the documented order of the
//! random draws, never read from the code under test.

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::reduced::{self, AttitudeMode, REDUCED_ATTITUDE_THRESHOLD};
use rotor_ftc::allocation::AllocationMatrix;
use rotor_ftc::identification::log::LogReader;
use rotor_ftc::isolation::detector::{DetectorConfig, SequentialDetector};
use rotor_ftc::simulation::flight::controller::{Controller, Gains};
use rotor_ftc::simulation::flight::reduced_attitude::reduced_attitude_torque;
use rotor_ftc::simulation::flight::trajectory::ReferencePoint;
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::plant::{State, GRAVITY};
use rotor_ftc::simulation::world::sensors::{Delays, InertialErrors, Measurement, NoiseLevels, Sensors};
use rotor_ftc::simulation::world::wind::{Wind, WindSettings};
use rotor_ftc::simulation::world::{world_rng, Stream, VehicleDraws};

/// Mean and (population) standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (m, (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt())
}

/// Manufacturing spread: each rotor's torque factor has a draw of its own (bug: the
/// torque spread reusing the thrust draw, `η_i = ε_i`). The draws follow the documented
/// order (per rotor `ε_i` then `η_i`, each a standard normal clipped to ±3, from the
/// vehicle stream of the seed), and over 4000 rotors the two factors are uncorrelated
/// (|r| < 0.07, four standard errors of 1/√4000) with the spread σ · 0.9866 (the standard
/// deviation of a normal clipped at ±3).
#[test]
fn each_rotors_torque_factor_is_drawn_apart_from_its_thrust_factor() {
    let (seed, n, sigma) = (11, 4000, 0.1);
    let d = VehicleDraws::draw(seed, n, sigma, 0.0);
    let mut rng = world_rng(seed, Stream::Vehicle);
    let mut clipped = || rng.sample::<f64, _>(StandardNormal).clamp(-3.0, 3.0);
    for i in 0..n {
        let (e, h) = (clipped(), clipped());
        assert_eq!(d.thrust_factors[i], 1.0 + sigma * e, "rotor {}", i + 1);
        assert_eq!(d.torque_factors[i], 1.0 + sigma * h, "rotor {}", i + 1);
    }
    let (mt, st) = mean_sd(&d.thrust_factors);
    let (mq, sq) = mean_sd(&d.torque_factors);
    let cov = d.thrust_factors.iter().zip(&d.torque_factors).map(|(t, q)| (t - mt) * (q - mq)).sum::<f64>() / n as f64;
    let r = cov / (st * sq);
    assert!(r.abs() < 0.07, "thrust and torque factors correlate: r = {r}");
    for (what, m, s) in [("thrust", mt, st), ("torque", mq, sq)] {
        assert!((m - 1.0).abs() < 4.0 * sigma / (n as f64).sqrt(), "{what} mean {m}");
        assert!((s / (sigma * 0.9866) - 1.0).abs() < 0.05, "{what} spread {s}");
    }
}

/// Gusts come at the times of a Poisson process of the set mean interval, each drawn
/// when the previous one ends (bug: the next gust timed from the wrong origin, so that
/// gusts almost stop after the first: 7 in 120 s instead of 29). Over 2000 s with a
/// mean interval of 3 s and gusts of 1 s: about 500 gusts; the quiet gaps between them
/// are exponential with mean 3 s (mean within four standard errors, 3/√N; standard
/// deviation equal to the mean within 30 %; a share e⁻¹ of them longer than the mean,
/// within 0.09); the count within 70 of 2000 / (3 + 1) (four standard deviations of a
/// renewal count, √(2000 · 9 / 4³) ≈ 17).
#[test]
fn gusts_arrive_as_a_poisson_process_of_the_set_mean_interval() {
    let (h, total, interval, duration) = (1e-3, 2000.0, 3.0, 1.0);
    let s =
        WindSettings { gust_amplitude: 2.0, gust_duration: duration, gust_interval: interval, ..WindSettings::CALM };
    let mut wind = Wind::new(s, h, 17);
    let steps = (total / h) as usize;
    // First sample of each gust (the first step with wind after a calm one).
    let mut starts = Vec::new();
    let mut blowing = false;
    for k in 0..steps {
        let t = k as f64 * h;
        let on = wind.sample(t).norm() > 0.0;
        if on && !blowing {
            starts.push(t);
        }
        blowing = on;
    }
    let n = starts.len();
    let expected = total / (interval + duration);
    assert!((n as f64 - expected).abs() < 70.0, "{n} gusts in {total} s, expected about {expected}");
    // The gap from the end of one gust to the start of the next, to a step.
    let gaps: Vec<f64> = starts.windows(2).map(|w| w[1] - w[0] - duration).collect();
    let (m, sd) = mean_sd(&gaps);
    let se = interval / (gaps.len() as f64).sqrt();
    assert!((m - interval).abs() < 4.0 * se, "mean gap {m} s, expected {interval} ± {}", 4.0 * se);
    assert!((sd / m - 1.0).abs() < 0.3, "gap spread {sd} s against its mean {m} s");
    let long = gaps.iter().filter(|g| **g > interval).count() as f64 / gaps.len() as f64;
    assert!((long - (-1.0f64).exp()).abs() < 0.09, "share of gaps above the mean: {long}");
    assert!(gaps.iter().all(|g| *g >= -h), "gusts overlap");
}

/// The gyro bias alone (`sensors.gyro_bias`, no walk, no vibration): the gyro reads the
/// true rate plus the bias `gyro_bias()` reports, at every step (bug: the gyro's errors
/// switched on only by the walk or the vibration, so the gyro read no bias while
/// `gyro_bias()` still reported one); and over 400 seeds the bias has the σ set (within
/// 10 %).
#[test]
fn a_gyro_bias_alone_is_read_by_the_gyro() {
    let mut errors = InertialErrors::PAPER;
    errors.gyro_bias = 0.01;
    errors.accelerometer_noise = 0.0;
    let mut x = State::at_rest(Vector3::zeros());
    x.angular_velocity = Vector3::new(0.3, -0.2, 0.1);
    let mut sq = 0.0;
    for seed in 0..400 {
        let mut s = Sensors::with_errors(NoiseLevels::NONE, Delays::NONE, errors, 1e-3, seed).unwrap();
        let b = s.gyro_bias();
        assert!(b.amax() > 0.0, "seed {seed}: no bias drawn");
        for k in 0..5 {
            let m = s.measure(k as f64 * 1e-3, &x, &Vector3::zeros(), 0.0);
            assert_eq!(m.angular_velocity, x.angular_velocity + b, "seed {seed}, step {k}");
            assert_eq!(s.gyro_bias(), b, "a constant bias does not walk");
        }
        sq += b.norm_squared();
    }
    let sd = (sq / 1200.0).sqrt();
    assert!((sd / 0.01 - 1.0).abs() < 0.1, "bias spread {sd}");
}

/// The reduced law's feed-forward against a moving thrust direction with a known answer
/// (bug: `ω_d = R̃ᵀḃ₃` instead of `e₃ × R̃ᵀḃ₃`, turned by 90° about the thrust axis).
///
/// On the circle `p = ρ (cos θ, sin θ, 0)`, `θ = w t`, the reference's thrust direction is
/// `b₃ = f/|f|` with `f = g e₃ − a = (c cos θ, c sin θ, g)`, `c = ρ w²`; `ḟ = −j =
/// c w (−sin θ, cos θ, 0)` is normal to `f`, so `ḃ₃ = ḟ / |f|` and `|ḃ₃| = c w / |f|`. A
/// body whose thrust axis lies on `b₃` (`R̃ e₃ = b₃`, any yaw), at rest, with the force
/// along `b₃` (no attitude error), must turn its thrust axis with it: `ω_d = R̃ᵀ (b₃ × ḃ₃)`,
/// and the law's torque is then `k_Ω M̂ ω_d` (rate gain 9.6, inertia diagonal, no
/// gyroscopic term at rest).
#[test]
fn the_reduced_laws_feedforward_turns_the_thrust_axis_with_a_moving_reference() {
    let j = Matrix3::from_diagonal(&Vector3::new(0.226, 0.224, 0.355));
    let (radius, w) = (7.5, 0.9);
    let c = radius * w * w;
    let e3 = Vector3::z();
    for theta in [0.0, 0.7, 2.4, -1.9] {
        let (s, co) = f64::sin_cos(theta);
        let target = ReferencePoint {
            position: Vector3::new(co, s, 0.0) * radius,
            velocity: Vector3::new(-s, co, 0.0) * (radius * w),
            acceleration: Vector3::new(co, s, 0.0) * -c,
            jerk: Vector3::new(s, -co, 0.0) * (c * w),
            snap: Vector3::new(co, s, 0.0) * (c * w * w),
            yaw: 0.4,
        };
        let f = Vector3::new(c * co, c * s, GRAVITY);
        let b3 = f / f.norm();
        let b3_dot = Vector3::new(-s, co, 0.0) * (c * w / f.norm());
        for body_yaw in [0.0, 1.1, -2.6] {
            let tilt = Rotation3::rotation_between(&e3, &b3).unwrap();
            let attitude = (tilt * Rotation3::from_axis_angle(&Unit::new_normalize(e3), body_yaw)).into_inner();
            let m = Measurement {
                time: 0.0,
                angular_velocity: Vector3::zeros(),
                attitude,
                velocity: target.velocity,
                position: target.position,
                specific_force: -f,
            };
            let omega_d = attitude.transpose() * b3.cross(&b3_dot);
            assert!(omega_d.z.abs() < 1e-15 && (omega_d.norm() - c * w / f.norm()).abs() < 1e-12);
            let expected = j * omega_d * 9.6;
            let torque = reduced_attitude_torque(&m, &(b3 * 6.05 * f.norm()), &target, &j, 36.0, 9.6);
            assert!(
                (torque - expected).norm() < 1e-9 * expected.norm(),
                "θ {theta}, body yaw {body_yaw}: torque {torque:?}, expected {expected:?}"
            );
        }
    }
}

/// `Controller::set_allocation` returns to the full law, as documented, also after
/// `set_mode(Reduced)` (bug: the reduced rows kept, the mode left at Reduced).
#[test]
fn installing_an_allocation_returns_the_controller_to_the_full_law() {
    let a = presets::paper_hexarotor();
    let alloc = a.allocation_matrix();
    let max: Vec<f64> = a.rotors().iter().map(|r| r.max_speed.unwrap()).collect();
    let min = vec![0.0; max.len()];
    let mut c =
        Controller::new(a.mass().unwrap(), a.inertia().unwrap(), alloc.clone(), &min, &max, Gains::NOTES).unwrap();
    assert_eq!(c.mode(), AttitudeMode::Full);
    c.set_mode(AttitudeMode::Reduced).unwrap();
    assert_eq!(c.mode(), AttitudeMode::Reduced);
    // The allocation of a half loss on rotor 1, then the healthy one again.
    let half = AllocationMatrix::from_columns(
        (0..alloc.rotor_count()).map(|k| alloc.column(k).map(|v| if k == 0 { 0.5 * v } else { v })),
    );
    c.set_allocation(half).unwrap();
    assert_eq!(c.mode(), AttitudeMode::Full, "set_allocation after set_mode(Reduced)");
    c.set_mode(AttitudeMode::Reduced).unwrap();
    c.set_allocation(alloc).unwrap();
    assert_eq!(c.mode(), AttitudeMode::Full);
}

/// The mode rule gives up yaw only where the ACAI without yaw is positive (bug: Reduced
/// returned where it is ≤ 0). A frame where it is negative: the paper hexarotor with
/// rotor 1 lost, asked to hover at 5 % more thrust than its five other rotors can give
/// at full speed (so no attitude law can hold it: the full ACAI is below the threshold
/// and the one without yaw negative); and the rule at the boundary `ρ₃ = 0`.
#[test]
fn the_mode_rule_keeps_the_full_law_where_the_acai_without_yaw_is_not_positive() {
    let a = presets::paper_hexarotor();
    let full = a.allocation_matrix();
    let lost = AllocationMatrix::from_columns((0..6).map(|k| if k == 0 { [0.0; 4] } else { full.column(k) }));
    let limits: Vec<[f64; 2]> = a.rotors().iter().map(|r| [0.0, r.max_speed.unwrap().powi(2)]).collect();
    let most: f64 = (1..6).map(|k| full.get(3, k) * limits[k][1]).sum();
    let g = [0.0, 0.0, 0.0, 1.05 * most];
    let (rho, rho3) = reduced::indices(&lost, &limits, &g).unwrap();
    assert!(rho < REDUCED_ATTITUDE_THRESHOLD * g[3] && rho3 < 0.0, "ρ = {rho}, ρ₃ = {rho3}");
    assert_eq!(reduced::attitude_mode(&lost, &limits, &g).unwrap(), AttitudeMode::Full);
    // The same frame at a feasible hover (half the thrust) does give up yaw.
    let hover = [0.0, 0.0, 0.0, 0.5 * most];
    assert_eq!(reduced::attitude_mode(&lost, &limits, &hover).unwrap(), AttitudeMode::Reduced);
    // At the boundary: ρ₃ = 0 keeps the full law, the least positive ρ₃ gives it up.
    assert_eq!(reduced::mode_from_indices(0.0, 0.0, 1.0), AttitudeMode::Full);
    assert_eq!(reduced::mode_from_indices(0.0, -1e-3, 1.0), AttitudeMode::Full);
    assert_eq!(reduced::mode_from_indices(0.0, f64::MIN_POSITIVE, 1.0), AttitudeMode::Reduced);
}

/// The detector's noise scale never falls below half the told gyro noise (bug: the floor
/// removed, so that noise-free input drives `σ̂` to 0 and every statistic divides by
/// it). Noise-free input (the paper hexarotor at a steady hover, rates zero) and a gyro
/// at a fifth of the told noise, each for 2 s at 1 kHz: `σ̂` is the told σ at first, and
/// once warm (after 1 s) never below half of it, and exactly half on noise-free input.
#[test]
fn the_noise_scale_never_falls_below_half_the_told_noise() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let config = DetectorConfig::default();
    let told = config.gyro_noise;
    let effect = vec![1.5e5; 6];
    for quiet in [0.0, 0.2 * told] {
        let mut d = SequentialDetector::new(&a, &(Matrix3::identity() * 0.2), config.clone()).unwrap();
        assert_eq!(d.noise_scale(), told);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let mut lowest = f64::INFINITY;
        for k in 0..2000 {
            let n = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal) * quiet);
            d.update(k as f64 * 1e-3, &n, &effect).unwrap();
            if k >= 1000 {
                lowest = lowest.min(d.noise_scale());
            }
        }
        assert!(lowest >= 0.5 * told, "gyro σ {quiet}: σ̂ fell to {lowest}, below half of {told}");
        assert!(d.noise_scale() < told, "gyro σ {quiet}: the estimate is not in use ({})", d.noise_scale());
        if quiet == 0.0 {
            assert_eq!(d.noise_scale(), 0.5 * told);
        }
        assert!(d.declarations().is_empty());
    }
}

const LOG_HEADER: &str = "t,wx,wy,wz,vx,vy,vz,r11,r12,r13,r21,r22,r23,r31,r32,r33";

fn first_row_of(rotation: &Matrix3<f64>) -> Result<(), String> {
    let r: Vec<String> = rotation.transpose().iter().map(|v| format!("{v}")).collect();
    let text = format!("{LOG_HEADER}\n0,0,0,0,0,0,0,{}\n", r.join(","));
    let mut reader = LogReader::new("log.csv", text.as_bytes(), 6).map_err(|e| e.to_string())?;
    reader.next_row().map(|_| ()).map_err(|e| e.to_string())
}

/// A logged attitude must be a rotation, determinant +1 (bug: a reflection, orthonormal
/// with determinant −1, accepted): each of the three axis flips and the full inversion
/// is refused with the line and the column, a proper rotation read.
#[test]
fn a_logged_reflection_is_refused() {
    for d in [[-1.0f64, 1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, -1.0], [-1.0, -1.0, -1.0]] {
        let reflection =
            Matrix3::from_diagonal(&Vector3::from(d)) * Rotation3::from_euler_angles(0.3, -0.2, 1.0).into_inner();
        assert!((reflection.determinant() + 1.0).abs() < 1e-12);
        let e = first_row_of(&reflection).unwrap_err();
        assert!(e.contains("log.csv: line 2, column `r11`: expected r11..r33 to form a rotation"), "{d:?}: {e}");
        assert!(e.contains("det +1"), "{e}");
    }
    first_row_of(&Rotation3::from_euler_angles(0.3, -0.2, 1.0).into_inner()).unwrap();
}

const SCENARIO: &str =
    "airframe = \"paper-hexarotor\"\nduration = 0.2\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -1.0]\n";

fn scenario_with(step: f64, rate: f64) -> Result<Scenario, String> {
    let text = SCENARIO.replace("duration = 0.2", &format!("duration = 0.2\nstep = {step:?}\noutput_rate = {rate:?}"));
    Scenario::from_toml_str(&text, "s.toml", "s", Path::new("")).map_err(|e| e.to_string())
}

/// The output rate is at most one row per step (bug: only the fixed 1000 rows/s limit
/// checked, so `step = 0.01` with `output_rate = 1000` was accepted): at a step of
/// 0.01 s, 100 rows/s is the most, and the message names the field and the limit.
#[test]
fn the_output_rate_is_at_most_one_row_per_step() {
    for rate in [1000.0, 101.0, 100.5] {
        let e = scenario_with(0.01, rate).unwrap_err();
        assert!(e.starts_with("s.toml: ") && e.contains("`output_rate`"), "{rate}: {e}");
        assert!(e.contains("at most 100 rows/s"), "{rate}: {e}");
    }
    for rate in [100.0, 50.0] {
        scenario_with(0.01, rate).unwrap();
    }
    scenario_with(0.001, 1000.0).unwrap();
}

/// The known answer of the feed-forward test, `ḃ₃ = c w (−sin θ, cos θ, 0) / |f|`,
/// checked against central differences of `b₃(t)` itself, so that the hand formula the
/// test relies on is right independently of the code.
#[test]
fn the_circles_thrust_direction_turns_at_the_rate_by_hand() {
    let (radius, w) = (7.5f64, 0.9f64);
    let c = radius * w * w;
    let b3 = |t: f64| {
        let f = Vector3::new(c * (w * t).cos(), c * (w * t).sin(), GRAVITY);
        f / f.norm()
    };
    let h = 1e-5;
    for t in [0.0, 0.7 / w, 2.4 / w] {
        let fd = (b3(t + h) - b3(t - h)) / (2.0 * h);
        let f_norm = (c * c + GRAVITY * GRAVITY).sqrt();
        let by_hand = Vector3::new(-(w * t).sin(), (w * t).cos(), 0.0) * (c * w / f_norm);
        assert!((fd - by_hand).norm() < 1e-8, "{fd:?} vs {by_hand:?}");
    }
}
