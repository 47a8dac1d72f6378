//! The sequential detector (`rotor_ftc::isolation::detector`): its statistic
//! and false-alarm bound on a synthetic stream (`proofs/detector_false_alarm_bound.md`),
//! and the detector's goals on shortened campaigns in closed loop (every threshold as
//! in the goals; the full campaigns are tables of `docs/src/detector.md`).

use nalgebra::{Matrix3, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rotor_ftc::airframe::presets;
use rotor_ftc::ftc::fault_loop::{DetectorKind, FaultTolerantLoop, LoopSettings};
use rotor_ftc::identification::{Identifier, RiccatiParams, RigidBodyModel, StructuredRiccati};
use rotor_ftc::isolation::detector::{
    expected_false_alarms, normal_tail, threshold_for, DetectorConfig, DetectorEvent, SequentialDetector,
};
use rotor_ftc::isolation::monitor::Declaration;
use rotor_ftc::simulation::scenario::{Mismatch, Scenario};
use rotor_ftc::simulation::world::motors::Fault;
use rotor_ftc::simulation::world::plant::Disturbance;

#[test]
fn the_normal_tail_and_the_bound_match_known_values() {
    assert!((normal_tail(0.0) - 0.5).abs() < 1e-7);
    assert!((normal_tail(1.959_963_985) - 0.025).abs() < 1e-8);
    assert!((normal_tail(-1.959_963_985) - 0.975).abs() < 1e-8);
    // Φ̄(7) = 1.279813e-12 (tables).
    assert!((normal_tail(7.0) / 1.279_813e-12 - 1.0).abs() < 1e-5);
    // Default threshold: the bound for 10 h of an 8-rotor vehicle at 1 kHz.
    let alarms = expected_false_alarms(7.0, 8, 1e-3, 36_000.0);
    assert!((alarms - 3.686e-4).abs() < 1e-6, "{alarms}");
    let h = threshold_for(alarms, 8, 1e-3, 36_000.0);
    assert!((h - 7.0).abs() < 1e-6, "{h}");
}

/// A synthetic open-loop stream: the rigid body of the paper's hexarotor driven by an
/// effect that does not depend on the noise, integrated independently of the detector
/// (20 sub-steps of RK4 per sample), gyro noise `σ`.
struct Stream {
    inertia: Matrix3<f64>,
    inverse: Matrix3<f64>,
    columns: Vec<Vector3<f64>>,
    omega: Vector3<f64>,
    t: f64,
    factors: Vec<f64>,
    rng: StdRng,
    sigma: f64,
    /// A body torque the model does not know, N·m, as a function of time.
    disturbance: fn(f64) -> Vector3<f64>,
    /// Each rotor's effect relative to the common one (1 unless a test sets it).
    scale: Vec<f64>,
}

fn no_disturbance(_: f64) -> Vector3<f64> {
    Vector3::zeros()
}

impl Stream {
    fn new(a: &rotor_ftc::allocation::AllocationMatrix, inertia: Matrix3<f64>, sigma: f64, seed: u64) -> Self {
        let columns = (0..a.rotor_count())
            .map(|j| {
                let c = a.column(j);
                Vector3::new(c[0], c[1], c[2])
            })
            .collect();
        Stream {
            inertia,
            inverse: inertia.try_inverse().unwrap(),
            columns,
            omega: Vector3::zeros(),
            t: 0.0,
            factors: vec![1.0; a.rotor_count()],
            rng: StdRng::seed_from_u64(seed),
            sigma,
            disturbance: no_disturbance,
            scale: vec![1.0; a.rotor_count()],
        }
    }

    fn effect(&self, t: f64) -> Vec<f64> {
        (0..self.columns.len()).map(|j| 1.5e5 * self.scale[j] * (1.0 + 0.05 * (3.0 * t + j as f64).sin())).collect()
    }

    fn rate(&self, t: f64, w: &Vector3<f64>) -> Vector3<f64> {
        let e = self.effect(t);
        let tau: Vector3<f64> =
            self.columns.iter().zip(&e).zip(&self.factors).map(|((c, w), f)| c * (w * f)).sum::<Vector3<f64>>()
                + (self.disturbance)(t);
        self.inverse * (tau - w.cross(&(self.inertia * w)))
    }

    /// Advance by `h`; return (t, measured ω, effect at t).
    fn next(&mut self, h: f64) -> (f64, Vector3<f64>, Vec<f64>) {
        let sub = 20;
        let dt = h / sub as f64;
        for _ in 0..sub {
            let (t, w) = (self.t, self.omega);
            let k1 = self.rate(t, &w);
            let k2 = self.rate(t + dt / 2.0, &(w + k1 * (dt / 2.0)));
            let k3 = self.rate(t + dt / 2.0, &(w + k2 * (dt / 2.0)));
            let k4 = self.rate(t + dt, &(w + k3 * dt));
            self.omega += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
            self.t += dt;
        }
        let n: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(&mut self.rng));
        (self.t, self.omega + n * self.sigma, self.effect(self.t))
    }
}

fn hexarotor_detector(config: DetectorConfig) -> (SequentialDetector, Stream) {
    let hex = presets::paper_hexarotor();
    let a = hex.allocation_matrix();
    let j = hex.inertia().unwrap();
    (SequentialDetector::new(&a, &j, config).unwrap(), Stream::new(&a, j, config.gyro_noise, 7))
}

/// Feed `det` `samples` samples of `stream` at the steps `step()` gives, and check that
/// past the first `warm` each `z_i` has mean 0 and variance 1 (to 0.1: `z` is
/// autocorrelated over the 30 ms window, thousands of independent samples); `seen` gets
/// every checked step's statistics.
fn check_standard_normal(
    det: &mut SequentialDetector,
    stream: &mut Stream,
    (samples, warm): (usize, usize),
    mut step: impl FnMut() -> f64,
    mut seen: impl FnMut(&[f64]),
) {
    let n = det.statistics().len();
    let (mut sum, mut sum_sq, mut count) = (vec![0.0; n], vec![0.0; n], 0usize);
    for k in 0..samples {
        let (t, w, e) = stream.next(step());
        det.update(t, &w, &e).unwrap();
        if k < warm {
            continue;
        }
        let z = det.statistics();
        for i in 0..n {
            sum[i] += z[i];
            sum_sq[i] += z[i] * z[i];
        }
        count += 1;
        seen(z);
    }
    for i in 0..n {
        let mean = sum[i] / count as f64;
        let var = sum_sq[i] / count as f64 - mean * mean;
        assert!(mean.abs() < 0.1, "rotor {}: mean {mean}", i + 1);
        assert!((var - 1.0).abs() < 0.1, "rotor {}: variance {var}", i + 1);
    }
    assert!(det.declarations().is_empty());
}

/// `proofs/detector_false_alarm_bound.md`: without a fault each `z_i` is standard normal
/// at every step, and the fraction of steps at which some `z_i` exceeds `h` is at most
/// `n Φ̄(h)`.
#[test]
fn without_a_fault_the_statistic_is_standard_normal_and_the_union_bound_holds() {
    // The proof's part 2 is of the statistic alone: the disturbance estimate (part 5, whose
    // own noise is coloured) switched off by a window far longer than the stream.
    let mut config = DetectorConfig::default();
    config.bias_window = 1e6;
    let (mut det, mut stream) = hexarotor_detector(config);
    det.arm(false);
    let n = 6;
    let (h, mut exceed, mut count) = (2.5, 0usize, 0usize);
    check_standard_normal(
        &mut det,
        &mut stream,
        (60_000, 200),
        || 1e-3,
        |z| {
            count += 1;
            if z.iter().any(|&x| x > h) {
                exceed += 1;
            }
        },
    );
    let fraction = exceed as f64 / count as f64;
    let bound = n as f64 * normal_tail(h);
    assert!(fraction <= bound, "fraction {fraction} above the union bound {bound}");
    // ... and not vacuous: the exceedances happen (the bound is within a factor 10).
    assert!(fraction > bound / 10.0, "fraction {fraction}, bound {bound}");
}

/// Part 7 of `proofs/detector_false_alarm_bound.md`: with uneven steps (1–10 ms, drawn
/// independently of the noise, the rates of real logs) the weights are `e^{−(t_k − t_m)/T}`
/// and each `z_i` is still standard normal at every step.
#[test]
fn with_uneven_steps_the_statistic_is_still_standard_normal() {
    // As above, the disturbance estimate off; and the noise scale's window as long in
    // samples as at 1 kHz (part 2 is of the statistic at the true scale: the online
    // scale, the largest of three axes' estimates, is biased upwards by their spread when
    // its window holds fewer samples — z's variance 0.90 at a fixed 10 ms step with the
    // default 1 s window, measured: conservative, part 5).
    let mut config = DetectorConfig::default();
    config.bias_window = 1e6;
    config.scale_window = 10.0;
    let (mut det, mut stream) = hexarotor_detector(config);
    det.arm(false);
    let mut steps = StdRng::seed_from_u64(99);
    let uniform = rand_distr::Uniform::new(1e-3, 1e-2).unwrap();
    check_standard_normal(&mut det, &mut stream, (40_000, 100), || uniform.sample(&mut steps), |_| {});
}

/// On the synthetic stream a loss is declared within 0.1 s, on the right rotor, with its
/// factor to 0.01, once; a loss well below the detectable one is not declared.
#[test]
fn a_synthetic_loss_is_declared_once_with_its_factor_and_a_tiny_one_is_not() {
    for (rotor, alpha) in [(0usize, 0.3), (3, 0.0), (4, 0.8)] {
        let (mut det, mut stream) = hexarotor_detector(DetectorConfig::default());
        let mut settled = None;
        for k in 0..2000 {
            if k == 1000 {
                stream.factors[rotor] = alpha;
            }
            let (t, w, e) = stream.next(1e-3);
            if let DetectorEvent::Settled { factor, .. } = det.update(t, &w, &e).unwrap() {
                settled = Some(factor);
            }
        }
        let d: &[Declaration] = det.declarations();
        assert_eq!(d.len(), 1, "rotor {} alpha {alpha}: {d:?}", rotor + 1);
        assert_eq!(d[0].rotor, rotor);
        assert!(d[0].time - 1.0 < 0.1, "latency {}", d[0].time - 1.0);
        let f = settled.unwrap();
        assert!((f - alpha).abs() < 0.01, "rotor {} alpha {alpha}: settled {f}", rotor + 1);
        assert!((det.factors()[rotor] - alpha).abs() < 0.01);
    }
    // A tenth of the smallest detectable loss at this effect (the minimum loss of interest
    // plus what the noise needs, under 0.01): never declared in 5 s.
    let (mut det, mut stream) = hexarotor_detector(DetectorConfig::default());
    let beta_min = det.minimum_detectable_loss(0, 1.5e5, 1e-3).unwrap();
    let by_noise = beta_min - DetectorConfig::default().minimum_loss;
    assert!(by_noise > 0.0 && by_noise < 0.01, "{beta_min}");
    stream.factors[0] = 1.0 - 0.1 * beta_min;
    for _ in 0..5000 {
        let (t, w, e) = stream.next(1e-3);
        det.update(t, &w, &e).unwrap();
    }
    assert!(det.declarations().is_empty(), "{:?}", det.declarations());
}

fn glr_run(s: &Scenario, faults: &[Fault], duration: f64) -> (Vec<Declaration>, Vec<f64>, f64, f64) {
    glr_run_with(s, faults, duration, FaultTolerantLoop::scenario_settings(s, DetectorKind::Glr))
}

fn glr_run_with(
    s: &Scenario,
    faults: &[Fault],
    duration: f64,
    settings: LoopSettings,
) -> (Vec<Declaration>, Vec<f64>, f64, f64) {
    let mut s = s.clone();
    s.faults = faults.to_vec();
    s.duration = duration;
    let fl = FaultTolerantLoop::for_scenario_with(&s, settings).unwrap();
    let mut sim = s.build(fl).unwrap();
    let t_f = faults.first().map_or(f64::INFINITY, |f| f.time);
    let mut max_dev: f64 = 0.0;
    while sim.time() < duration - 1e-9 {
        sim.step().unwrap();
        if sim.time() >= t_f {
            max_dev = max_dev.max(sim.position_error());
        }
        if sim.divergence().is_some() {
            break;
        }
    }
    let fl = sim.into_fault_tolerance();
    let max_z = fl.sequential_detector().unwrap().max_statistic();
    (fl.declarations().to_vec(), fl.installed_factors().to_vec(), max_dev, max_z)
}

/// The single-run goal: the paper's two cases with the default detector.
#[test]
fn the_paper_cases_are_declared_within_a_tenth_of_a_second_once_and_fly_close() {
    for (name, max_deviation) in [("paper-case1", 1.0), ("paper-case2", 0.6)] {
        let s = Scenario::load(name).unwrap();
        assert_eq!(s.ftc.detector, DetectorKind::Glr, "the default");
        let f = s.faults[0];
        let (d, installed, dev, _) = glr_run(&s, &s.faults, s.duration);
        assert_eq!(d.len(), 1, "{name}: {d:?}");
        assert_eq!(d[0].rotor, f.rotor);
        assert!(d[0].time - f.time <= 0.1, "{name}: latency {}", d[0].time - f.time);
        assert!((installed[f.rotor] - f.alpha).abs() <= 0.05, "{name}: {installed:?}");
        assert!((d[0].factor - installed[f.rotor]).abs() < 1e-12, "the declaration holds the settled factor");
        assert!(dev <= max_deviation, "{name}: maximum deviation {dev} m");
    }
}

/// The accuracy and latency goals, shortened: every rotor, three losses, one onset and seed (the full
/// campaign is the table of `docs/src/detector.md`). Each run: one declaration, the right rotor, the factor
/// within 0.05, latency at most 0.1 s.
#[test]
fn a_shortened_campaign_meets_the_goals_run_by_run() {
    for (name, alphas) in [("paper-case1", [0.0, 0.3, 0.6]), ("paper-case2", [0.1, 0.4, 0.7])] {
        let s = Scenario::load(name).unwrap();
        for rotor in 0..s.airframe.rotor_count() {
            for alpha in alphas {
                let fault = Fault { rotor, alpha, time: 10.0 };
                let (d, installed, _, _) = glr_run(&s, &[fault], 12.0);
                let what = format!("{name} rotor {} alpha {alpha}", rotor + 1);
                assert_eq!(d.len(), 1, "{what}: {d:?}");
                assert_eq!(d[0].rotor, rotor, "{what}");
                assert!(d[0].time - 10.0 <= 0.1, "{what}: latency {}", d[0].time - 10.0);
                assert!((installed[rotor] - alpha).abs() <= 0.05, "{what}: {}", installed[rotor]);
            }
        }
    }
}

/// The false-alarm goal, shortened: fault-free flights on seeds not used for
/// tuning, no declaration, the statistic below its threshold with a margin.
#[test]
fn fault_free_flights_declare_nothing() {
    for name in ["paper-case1", "paper-case2"] {
        let mut s = Scenario::load(name).unwrap();
        for seed in [3001, 3002] {
            s.seed = seed;
            let (d, _, _, max_z) = glr_run(&s, &[], 40.0);
            assert!(d.is_empty(), "{name} seed {seed}: {d:?}");
            assert!(max_z < 6.5, "{name} seed {seed}: max z {max_z}");
        }
    }
}

/// Sequential faults: a fault on another rotor later, and a further loss on the same rotor
/// after the first has settled, are each declared once more.
#[test]
fn later_faults_are_declared_again() {
    let s = Scenario::load("paper-case2").unwrap();
    let other = [Fault { rotor: 0, alpha: 0.4, time: 14.0 }, Fault { rotor: 4, alpha: 0.5, time: 18.0 }];
    let (d, installed, _, _) = glr_run(&s, &other, 21.0);
    assert_eq!(d.iter().map(|d| d.rotor).collect::<Vec<_>>(), vec![0, 4], "{d:?}");
    assert!((installed[0] - 0.4).abs() <= 0.05 && (installed[4] - 0.5).abs() <= 0.05, "{installed:?}");
    // The motors take absolute factors: rotor 1 at 0.7, then 0.35.
    let same = [Fault { rotor: 0, alpha: 0.7, time: 14.0 }, Fault { rotor: 0, alpha: 0.35, time: 18.0 }];
    let (d, installed, _, _) = glr_run(&s, &same, 21.0);
    assert_eq!(d.iter().map(|d| d.rotor).collect::<Vec<_>>(), vec![0, 0], "{d:?}");
    assert!((d[0].factor - 0.7).abs() <= 0.05, "{d:?}");
    assert!((installed[0] - 0.35).abs() <= 0.05, "{installed:?}");
    assert!((d[1].alpha - 0.5).abs() <= 0.08, "relative factor of the second: {d:?}");
}

/// The non-uniform mismatch, shortened: with mass 1.1, inertia 0.8, k_t 0.9, k_d 1.2 the right
/// rotor is declared first, and the fault-free flight declares nothing.
#[test]
fn a_non_uniform_mismatch_still_names_the_right_rotor_and_stays_silent() {
    let mut s = Scenario::load("paper-case1").unwrap();
    s.mismatch =
        Mismatch { mass: 1.1, inertia: 0.8, thrust_coefficient: 0.9, torque_coefficient: 1.2, ..Mismatch::NONE };
    let (d, _, _, max_z) = glr_run(&s, &[], 40.0);
    assert!(d.is_empty(), "{d:?}");
    assert!(max_z < 7.0, "{max_z}");
    for rotor in [0, 2, 3] {
        let (d, installed, _, _) = glr_run(&s, &[Fault { rotor, alpha: 0.3, time: 10.0 }], 12.0);
        assert_eq!(d.first().map(|d| d.rotor), Some(rotor), "{d:?}");
        assert!((installed[rotor] - 0.3).abs() <= 0.05, "{installed:?}");
    }
}

/// The identifier's step: it integrates eq. (11) over each step with the
/// regressor of the previous sample at the start and the new one at the end. With an
/// attitude that turns fast between samples, its Riccati state equals a structured
/// Riccati stepped with (previous, new) and differs from one stepped with the new
/// regressor alone.
#[test]
fn the_identifier_steps_the_riccati_equation_from_the_previous_to_the_new_regressor() {
    let hex = presets::paper_hexarotor();
    let model = RigidBodyModel::from_airframe(&hex).unwrap();
    let params = RiccatiParams::default();
    let mut id = Identifier::new(model.clone(), params).unwrap();
    let mut both = StructuredRiccati::for_inertia(params, model.inertia_inverse()).unwrap();
    let mut end_only = both.clone();
    let h = 0.01;
    let rotation = |k: usize| rotor_ftc::geometry::exp_so3(&Vector3::new(0.3 * k as f64, -0.2 * k as f64, 0.1));
    let (w, v) = (Vector3::new(0.01, 0.0, 0.0), Vector3::zeros());
    id.step(h, &w, &v, &rotation(0)).unwrap();
    let mut previous = model.regressor(&rotation(0));
    for k in 1..20 {
        let r = rotation(k);
        id.step(h, &w, &v, &r).unwrap();
        let a = model.regressor(&r);
        both.step(h, &previous, &a).unwrap();
        end_only.step(h, &a, &a).unwrap();
        previous = a;
    }
    let got = id.riccati().coupling();
    let diff_both = (got - both.coupling()).abs().max();
    let diff_end = (got - end_only.coupling()).abs().max();
    let scale = got.abs().max();
    assert!(diff_both <= 1e-12 * scale, "identifier vs (previous, new): {diff_both}");
    assert!(diff_end >= 1e-4 * scale, "the test must tell the two wirings apart: {diff_end} vs scale {scale}");
}

/// `simulate --detector`: the default is the sequential detector (declares within 0.1 s),
/// `paper` keeps the paper's path (its first declaration comes after 0.5 s), a bad name
/// exits 2 naming the option.
#[test]
fn simulate_takes_the_detector_option() {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-detector-cli-{}", std::process::id()));
    let run = |extra: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
            .args(["simulate", "paper-case1", "--out"])
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        (s["isolated_rotor"].as_u64(), s["detection_time_s"].as_f64().unwrap())
    };
    let (rotor, t) = run(&[]);
    assert_eq!(rotor, Some(1));
    assert!(t > 10.0 && t <= 10.1, "glr: {t}");
    let (rotor, t) = run(&["--detector", "paper"]);
    assert_eq!(rotor, Some(1));
    assert!(t > 10.5, "paper: {t}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
        .args(["simulate", "paper-case1", "--detector", "cusum", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--detector") && e.contains("cusum"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Replayed logs: `identify --detector glr` on the logs of the two cases flown with FTC
/// (by the paper's decision, as measured before the detector) names rotor 1 only, with the factor
/// within 0.05 of the truth.
#[test]
fn identify_with_the_sequential_detector_names_the_right_rotor_once_on_ftc_logs() {
    let bin = env!("CARGO_BIN_EXE_rotor-ftc");
    for (case, airframe, alpha) in [("paper-case1", "paper-hexarotor", 0.3), ("paper-case2", "x8-octorotor", 0.4)] {
        let dir = std::env::temp_dir().join(format!("rotor-ftc-identify-glr-{}-{case}", std::process::id()));
        let sim = std::process::Command::new(bin)
            .args(["simulate", case, "--detector", "paper", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert_eq!(sim.status.code(), Some(0), "{}", String::from_utf8_lossy(&sim.stderr));
        let out = std::process::Command::new(bin)
            .args(["identify", airframe])
            .arg(dir.join("flight_log.csv"))
            .arg("--out")
            .arg(dir.join("est.csv"))
            .args(["--detector", "glr"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        let declared: Vec<&str> = text.lines().filter(|l| l.starts_with("fault: rotor")).collect();
        assert_eq!(declared.len(), 1, "{case}: {text}");
        assert!(declared[0].starts_with("fault: rotor 1 declared"), "{case}: {text}");
        let est = std::fs::read_to_string(dir.join("est.csv")).unwrap();
        let last: Vec<&str> = est.lines().last().unwrap().split(',').collect();
        assert_eq!(last[5], "1", "{case}: {last:?}");
        let factor: f64 = last[6].parse().unwrap();
        assert!((factor - alpha).abs() <= 0.05, "{case}: final factor {factor}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Run `det` on `stream` for `steps` samples; `at` is called before each sample with its
/// index (to inject a fault).
fn run_stream(det: &mut SequentialDetector, stream: &mut Stream, steps: usize, mut at: impl FnMut(usize, &mut Stream)) {
    for k in 0..steps {
        at(k, stream);
        let (t, w, e) = stream.next(1e-3);
        det.update(t, &w, &e).unwrap();
    }
}

/// Rotor 1 loses `loss` of its effect from 1 s on, in a 6 s stream whose rotors are
/// commanded at `scale` of the common effect: it is declared exactly when `declared`, then
/// once, on rotor 1, within 0.1 s, with its factor within `tolerance` of `1 − loss`; and
/// nothing is withdrawn.
fn check_loss_from_one_second(scale: &[f64], loss: f64, declared: bool, tolerance: f64) {
    let (mut det, mut stream) = hexarotor_detector(DetectorConfig::default());
    stream.scale.copy_from_slice(scale);
    run_stream(&mut det, &mut stream, 6000, |k, s| {
        if k == 1000 {
            s.factors[0] = 1.0 - loss;
        }
    });
    let d = det.declarations();
    assert_eq!(!d.is_empty(), declared, "loss {loss}: {d:?}");
    if declared {
        assert_eq!((d.len(), d[0].rotor), (1, 0), "{d:?}");
        assert!(d[0].time - 1.0 < 0.1, "latency {}", d[0].time - 1.0);
        assert!((d[0].factor - (1.0 - loss)).abs() < tolerance, "{d:?}");
    }
    assert!(det.withdrawn().is_empty(), "{:?}", det.withdrawn());
}

/// The minimum loss of interest (`DetectorConfig::minimum_loss`, 0.1; the composite test,
/// `proofs/detector_false_alarm_bound.md` part 5): a loss of 0.05 from 1 s on — twenty
/// times the smallest loss the plain statistic detects at this noise — is never declared
/// in 6 s; a loss of 0.2 (the goals' smallest, α = 0.8) is, on the right rotor, within
/// 0.1 s.
#[test]
fn a_loss_below_the_minimum_of_interest_is_never_declared() {
    let (det, _) = hexarotor_detector(DetectorConfig::default());
    assert!(det.minimum_detectable_loss(0, 1.5e5, 1e-3).unwrap() - 0.1 < 0.0025);
    check_loss_from_one_second(&[1.0; 6], 0.05, false, 0.02);
    check_loss_from_one_second(&[1.0; 6], 0.2, true, 0.02);
}

/// The minimum loss of interest is of a typical rotor's effect
/// (`proofs/detector_false_alarm_bound.md` part 6): rotors 1 and 4 (opposite torques, so
/// the stream stays balanced) commanded at a fifth of the others' effect give a typical
/// effect `W̄ = (4 + 2 · 0.2)/6 ≈ 0.733` of the others' and rotor 1 a minimum of
/// `0.1 · 0.733 / 0.2 ≈ 0.367` of its own effect. A loss of 0.3 of it — three times the
/// fixed minimum, and far above what this noise hides at that effect — is never declared
/// in 5 s; a loss of 0.6 (lost effect 0.12 of the others', against the minimum's 0.073) is,
/// on the right rotor, within 0.1 s, refined to within 0.05 (at a fifth of the effect the
/// factor's noise is five times that of the full-effect test's 0.02).
#[test]
fn a_rotor_commanded_below_the_typical_effect_needs_a_loss_of_the_typical_size() {
    let (det, _) = hexarotor_detector(DetectorConfig::default());
    // Without the scaled minimum the smallest detectable loss at that effect is far below 0.3.
    assert!(det.minimum_detectable_loss(0, 0.2 * 1.5e5, 1e-3).unwrap() < 0.12);
    let scale = [0.2, 1.0, 1.0, 0.2, 1.0, 1.0];
    check_loss_from_one_second(&scale, 0.3, false, 0.05);
    check_loss_from_one_second(&scale, 0.6, true, 0.05);
}

/// Told a fifth of the true gyro noise (0.001 for 0.005 rad/s, the RotorPy flights'),
/// the online scale finds the truth within 10 % and 20 s without a fault declare nothing;
/// a loss of 0.3 is still declared on the right rotor within 0.1 s.
#[test]
fn the_online_noise_scale_replaces_a_wrong_told_noise() {
    let hex = presets::paper_hexarotor();
    let (a, j) = (hex.allocation_matrix(), hex.inertia().unwrap());
    let mut config = DetectorConfig::default();
    config.gyro_noise = 0.001;
    let mut det = SequentialDetector::new(&a, &j, config).unwrap();
    let mut stream = Stream::new(&a, j, 0.005, 31);
    run_stream(&mut det, &mut stream, 20_000, |_, _| {});
    assert!(det.declarations().is_empty(), "{:?}", det.declarations());
    let scale = det.noise_scale();
    assert!((scale / 0.005 - 1.0).abs() < 0.1, "scale {scale}");
    run_stream(&mut det, &mut stream, 1000, |k, s| {
        if k == 0 {
            s.factors[1] = 0.7;
        }
    });
    let d = det.declarations();
    assert_eq!((d.len(), d.first().map(|d| d.rotor)), (1, Some(1)), "{d:?}");
    assert!(d[0].time - 20.0 < 0.1, "latency {}", d[0].time - 20.0);
}

/// The torque rotor 1 would lose at a loss of 0.3, at the stream's mean effect.
fn rotor_one_torque() -> Vector3<f64> {
    let c = presets::paper_hexarotor().allocation_matrix().column(0);
    Vector3::new(c[0], c[1], c[2]) * (-0.3 * 1.5e5)
}

fn torque_from_the_start(_: f64) -> Vector3<f64> {
    rotor_one_torque()
}

fn torque_step_at_two_seconds(t: f64) -> Vector3<f64> {
    if t >= 2.0 {
        rotor_one_torque()
    } else {
        Vector3::zeros()
    }
}

fn torque_pulse_at_two_seconds(t: f64) -> Vector3<f64> {
    if (2.0..2.04).contains(&t) {
        rotor_one_torque()
    } else {
        Vector3::zeros()
    }
}

/// A torque the model does not know, along rotor 1's column and as large as its loss of
/// 0.3 (≈ 1 N·m): present from take-off, the disturbance estimate takes it and nothing
/// is declared in 6 s; the same torque as a step at 2 s is a jump, and is declared (at
/// constant commands a step torque along a column and a loss are the same to a gyro).
#[test]
fn a_steady_torque_is_a_disturbance_and_a_jump_is_a_loss() {
    for (disturbance, declared) in
        [(torque_from_the_start as fn(f64) -> Vector3<f64>, false), (torque_step_at_two_seconds, true)]
    {
        let (mut det, mut stream) = hexarotor_detector(DetectorConfig::default());
        stream.disturbance = disturbance;
        run_stream(&mut det, &mut stream, 6000, |_, _| {});
        let d = det.declarations();
        assert_eq!(!d.is_empty(), declared, "{d:?}");
        if declared {
            assert_eq!(d[0].rotor, 0, "{d:?}");
            assert!(d[0].time - 2.0 < 0.1, "{d:?}");
        }
    }
}

/// The thrust confirmation (the accelerometer): the same torque step along rotor 1's
/// column at 2 s, with the accelerometer seeing no thrust change (σ 0.02 m/s²), is not a
/// loss and is never declared; a true loss of 0.7 of rotor 1 at 2 s, whose thrust the
/// accelerometer sees go, is declared at once with its factor.
#[test]
fn a_torque_step_without_a_thrust_drop_is_not_a_loss() {
    let hex = presets::paper_hexarotor();
    let a = hex.allocation_matrix();
    let mass = hex.mass().unwrap();
    let mut noise = StdRng::seed_from_u64(99);
    for loss in [false, true] {
        let (det, mut stream) = hexarotor_detector(DetectorConfig::default());
        let mut det = det.with_thrust_confirmation(&a, mass);
        if !loss {
            stream.disturbance = torque_step_at_two_seconds;
        }
        for _ in 0..6000 {
            let (t, w, e) = stream.next(1e-3);
            if loss && t >= 2.0 {
                stream.factors[0] = 0.3;
            }
            let thrust: f64 = (0..6).map(|j| a.column(j)[3] * e[j] * stream.factors[j]).sum();
            let n: f64 = StandardNormal.sample(&mut noise);
            det.observe_specific_force(-thrust / mass + 0.02 * n);
            det.update(t, &w, &e).unwrap();
        }
        let d = det.declarations();
        if loss {
            assert_eq!(d.len(), 1, "{d:?}");
            assert_eq!(d[0].rotor, 0);
            assert!(d[0].time - 2.0 < 0.1 && (d[0].factor - 0.3).abs() <= 0.05, "{d:?}");
        } else {
            assert!(d.is_empty(), "a torque step without a thrust drop was declared: {d:?}");
        }
    }
}

/// A steady torque bias of 0.02 N·m (on x, y or z, from take-off) and then a loss of 0.7
/// of rotor 1, 2 or 3 at 10 s (paper world, seed 7105, not used for tuning): only the lost
/// rotor is declared, its factor within 0.05, and the vehicle flies on. Without the
/// thrust confirmation the bias corrupted the gain and motor-lag nuisances, healthy rotors
/// were declared after the loss, and 10 of 18 such runs crashed (seeds 7101, 7102).
#[test]
fn a_torque_bias_then_a_loss_names_only_the_lost_rotor_and_flies_on() {
    let mut s = Scenario::load("paper-case1").unwrap();
    s.seed = 7105;
    for axis in 0..3 {
        let mut torque = Vector3::zeros();
        torque[axis] = 0.02;
        s.disturbance = Disturbance { force: Vector3::zeros(), torque };
        for rotor in 0..3 {
            let (d, installed, dev, _) = glr_run(&s, &[Fault { rotor, alpha: 0.3, time: 10.0 }], 16.0);
            let what = format!("torque on axis {axis}, rotor {}", rotor + 1);
            assert_eq!(d.iter().map(|d| d.rotor).collect::<Vec<_>>(), vec![rotor], "{what}: {d:?}");
            assert!((installed[rotor] - 0.3).abs() <= 0.05, "{what}: {installed:?}");
            assert!(dev <= 1.0, "{what}: maximum deviation {dev} m");
        }
    }
}

/// A centre of mass 3 mm off and a 2 % rotor spread (the realistic world's, here alone in
/// the paper's world, the loop told the nominal vehicle; seed 7106, not used for tuning),
/// then a loss of 0.7 of any rotor at 10 s. With the motor-lag error not learnt (the
/// default, `learn_motor_lag = false`): the right rotor first, its factor within 0.05.
/// With it learnt, the steady torque reads as a lag and the factor of rotor 1 settles more
/// than 0.05 off: why it is off by default (`docs/src/decision.md`, "The motor-lag error").
#[test]
fn a_steady_torque_from_the_centre_of_mass_biases_the_refined_loss_only_through_the_motor_lag() {
    let mut s = Scenario::load("paper-case1").unwrap();
    s.seed = 7106;
    s.mismatch = Mismatch { com_offset: 0.003, rotor_spread: 0.02, ..Mismatch::NONE };
    assert!(!FaultTolerantLoop::scenario_settings(&s, DetectorKind::Glr).sequential.learn_motor_lag);
    for rotor in 0..6 {
        let (d, installed, _, _) = glr_run(&s, &[Fault { rotor, alpha: 0.3, time: 10.0 }], 12.0);
        assert_eq!(d.first().map(|d| d.rotor), Some(rotor), "rotor {}: {d:?}", rotor + 1);
        assert!((installed[rotor] - 0.3).abs() <= 0.05, "rotor {}: {installed:?}", rotor + 1);
    }
    let mut with_lag = FaultTolerantLoop::scenario_settings(&s, DetectorKind::Glr);
    with_lag.sequential.learn_motor_lag = true;
    let (_, installed, _, _) = glr_run_with(&s, &[Fault { rotor: 0, alpha: 0.3, time: 10.0 }], 12.0, with_lag);
    assert!((installed[0] - 0.3).abs() > 0.05, "the lag learnt: {installed:?}");
}

/// A torque pulse of 40 ms as large as rotor 1's loss of 0.3: declared, then the
/// refinement finds no lasting loss, and the declaration is withdrawn with the factor
/// restored.
#[test]
fn a_declaration_the_later_evidence_contradicts_is_withdrawn() {
    let (mut det, mut stream) = hexarotor_detector(DetectorConfig::default());
    stream.disturbance = torque_pulse_at_two_seconds;
    let mut events = Vec::new();
    for _ in 0..4000 {
        let (t, w, e) = stream.next(1e-3);
        match det.update(t, &w, &e).unwrap() {
            DetectorEvent::None | DetectorEvent::Refined { .. } => {}
            other => events.push(other),
        }
    }
    assert!(det.declarations().is_empty(), "{:?}", det.declarations());
    assert_eq!(det.withdrawn().len(), 1, "{events:?}");
    assert_eq!(det.withdrawn()[0].rotor, 0);
    assert!(
        matches!(events[..], [DetectorEvent::Declared(_), DetectorEvent::Withdrawn { rotor: 0, factor }] if factor == 1.0),
        "{events:?}"
    );
    assert_eq!(det.factors(), &[1.0; 6]);
}

/// The realistic world shortened (case 1, the loop told nominal values, turbulence 0,
/// seeds 9001–9004, rotor 1 loses 0.7 at 10 s; `docs/src/decision.md`, "A minimum loss in
/// effect"): with the default decision the right rotor, no healthy one, and its factor
/// within 0.05 at 12 s in every run (in the campaign of these runs, seeds 9001–9020, the
/// decision before it declared a healthy rotor in 19 of 20).
#[test]
fn in_the_realistic_world_only_the_lost_rotor_is_declared() {
    let sets: Vec<(String, String)> =
        [("world", "realistic"), ("mismatch.factor", "1.0"), ("mismatch.inertia", "0.85"), ("wind.turbulence", "0")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    let base = Scenario::load_with_overrides("paper-case1", &sets).unwrap();
    let fault = [Fault { rotor: 0, alpha: 0.3, time: 10.0 }];
    for seed in 9001..=9004 {
        let mut s = base.clone();
        s.seed = seed;
        let (d, installed, _, _) = glr_run(&s, &fault, 12.0);
        assert!(!d.is_empty() && d.iter().all(|d| d.rotor == 0), "seed {seed}: {d:?}");
        assert!((installed[0] - 0.3).abs() <= 0.05, "seed {seed}: {installed:?}");
    }
}

/// A transient is not a loss: a large loss of rotor 1 for 5–20 ms that then settles at
/// 2–9 % (below the minimum of interest, `MINIMUM_LOSS` = 10 %) makes the detection
/// statistic leap far past its threshold, and is still not declared (nor declared and
/// withdrawn).
#[test]
fn a_brief_large_loss_that_settles_below_the_minimum_is_not_declared() {
    for (pulse, steps, after) in [
        (0.5, 10, 0.03),
        (0.3, 20, 0.02),
        (0.9, 5, 0.03),
        (0.5, 10, 0.045),
        (0.3, 20, 0.04),
        (0.5, 10, 0.09),
        (0.3, 20, 0.08),
    ] {
        let (mut det, mut stream) = hexarotor_detector(DetectorConfig::default());
        let mut largest = 0.0f64;
        for k in 0..3000 {
            if k == 1000 {
                stream.factors[0] = 1.0 - pulse;
            }
            if k == 1000 + steps {
                stream.factors[0] = 1.0 - after;
            }
            let (t, w, e) = stream.next(1e-3);
            det.update(t, &w, &e).unwrap();
            largest = largest.max(det.statistics().iter().copied().fold(0.0, f64::max));
        }
        let what = format!("a loss of {pulse} for {steps} ms, then {after}");
        assert!(largest > 10.0 * det.config().threshold, "{what}: detected (largest statistic {largest})");
        assert!(det.declarations().is_empty() && det.withdrawn().is_empty(), "{what}: {:?}", det.declarations());
    }
}
