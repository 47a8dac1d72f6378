//! The fault decision rule on synthetic 1 kHz streams.
//!
//! Stream model: commanded effects `W̄_k(t) = 1.5e5 (1 + 0.05 sin(π t + k))` (hover of the
//! S900-class body, 62 % of the speed range), true wrench `A Λ(t) W̄`, identified wrench
//! = the true one through a first-order lag of 20 ms (an identifier's transient) plus
//! coloured noise: AR(1) with correlation time 50 ms and stationary standard deviation
//! `σ = (0.2, 0.2, 0.04, 0.8)` (N·m, N·m, N·m, N) on `(τx, τy, τz, T)`, i.e. about
//! 1.4 % of the hover thrust, 10 % of one rotor's roll torque and 15 % of its yaw torque.
//! On the hexarotor this puts a per-sample standard deviation of about
//! `σ_α = ‖diag(σ) (A⁺)_{i,:}‖ / (p_i W̄_i) ≈ 5000 / 1e5 = 0.05` on `α̂`
//! (`proofs/isolation_error_bound.md`); the run's low-pass (0.1 s) averages coloured
//! noise of 50 ms correlation down to about `σ_α √(0.05/0.15) ≈ 0.03` (tolerance 0.12,
//! 4σ, on a declared factor), the 1 s running estimate to `σ_α √(0.05/1.05) ≈ 0.011`
//! (tolerance 0.04).

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::AllocationMatrix;
use rotor_ftc::isolation::monitor::{Declaration, FaultMonitor, MonitorConfig, MonitorError};

const DT: f64 = 1e-3;
const SIGMA: [f64; 4] = [0.2, 0.2, 0.04, 0.8];

/// One synthetic flight: `faults` are `(time, rotor, factor)` steps on the healthy airframe.
struct Stream {
    a: AllocationMatrix,
    rng: StdRng,
    noise: [f64; 4],
    lagged: [f64; 4],
    started: bool,
}

impl Stream {
    fn new(a: AllocationMatrix, seed: u64) -> Self {
        Stream { a, rng: StdRng::seed_from_u64(seed), noise: [0.0; 4], lagged: [0.0; 4], started: false }
    }

    fn sample(&mut self, t: f64, faults: &[(f64, usize, f64)]) -> (Vec<f64>, [f64; 4]) {
        let n = self.a.rotor_count();
        let w: Vec<f64> = (0..n).map(|k| 1.5e5 * (1.0 + 0.05 * (std::f64::consts::PI * t + k as f64).sin())).collect();
        let mut actual = w.clone();
        for &(onset, rotor, factor) in faults {
            if t >= onset {
                actual[rotor] *= factor;
            }
        }
        let truth = self.a.wrench(&actual);
        let lag = DT / 0.02;
        let rho = (-DT / 0.05f64).exp();
        let std_normal = Normal::new(0.0, 1.0).unwrap();
        for k in 0..4 {
            self.lagged[k] = if self.started { self.lagged[k] + lag * (truth[k] - self.lagged[k]) } else { truth[k] };
            // AR(1) with stationary standard deviation SIGMA[k].
            self.noise[k] =
                rho * self.noise[k] + SIGMA[k] * (1.0 - rho * rho).sqrt() * std_normal.sample(&mut self.rng);
        }
        self.started = true;
        let chi = [0, 1, 2, 3].map(|k| self.lagged[k] + self.noise[k]);
        (w, chi)
    }
}

/// Run the monitor over `[0, duration)` and collect its declarations.
fn run(
    a: AllocationMatrix,
    seed: u64,
    duration: f64,
    faults: &[(f64, usize, f64)],
) -> (FaultMonitor, Vec<Declaration>) {
    run_with(a, MonitorConfig::default(), seed, duration, faults)
}

fn run_with(
    a: AllocationMatrix,
    config: MonitorConfig,
    seed: u64,
    duration: f64,
    faults: &[(f64, usize, f64)],
) -> (FaultMonitor, Vec<Declaration>) {
    let mut monitor = FaultMonitor::new(&a, config).unwrap();
    let mut stream = Stream::new(a, seed);
    let mut declared = Vec::new();
    let steps = (duration / DT).round() as usize;
    for s in 0..steps {
        let t = s as f64 * DT;
        let (w, chi) = stream.sample(t, faults);
        if let Some(d) = monitor.update(t, &chi, &w).unwrap() {
            declared.push(d);
        }
    }
    (monitor, declared)
}

/// The default settings with one change (the settings struct is `#[non_exhaustive]`).
fn monitor_config(change: impl FnOnce(&mut MonitorConfig)) -> MonitorConfig {
    let mut c = MonitorConfig::default();
    change(&mut c);
    c
}

#[test]
fn no_false_alarm_on_a_fault_free_noisy_minute() {
    for (seed, airframe) in [(1, presets::paper_hexarotor()), (2, presets::x8_octorotor())] {
        let (monitor, declared) = run(airframe.allocation_matrix(), seed, 60.0, &[]);
        assert!(declared.is_empty(), "{}: false alarm {:?}", airframe.name(), declared);
        assert!(monitor.alpha_estimates().iter().all(|&x| x == 1.0));
    }
}

/// The same stream does raise false alarms when the rule is made careless (no hold, no
/// confidence, threshold 0.97): the defaults above are what keeps it quiet.
#[test]
fn careless_thresholds_raise_false_alarms_on_the_same_stream() {
    let mut config = MonitorConfig::default();
    (config.alpha_threshold, config.min_confidence, config.hold_time) = (0.97, 0.0, 0.0);
    let (_, declared) = run_with(presets::paper_hexarotor().allocation_matrix(), config, 1, 10.0, &[]);
    assert!(!declared.is_empty());
}

#[test]
fn step_fault_is_declared_after_the_hold_time() {
    let (monitor, declared) = run(presets::paper_hexarotor().allocation_matrix(), 3, 12.0, &[(5.0, 2, 0.4)]);
    assert_eq!(declared.len(), 1, "{declared:?}");
    let d = declared[0];
    assert_eq!(d.rotor, 2);
    assert!(d.onset >= 5.0 && d.onset < 5.05, "onset {}", d.onset);
    assert!(d.time >= 5.3 && d.time < 5.4, "declared at {}", d.time);
    assert!((d.alpha - 0.4).abs() < 0.12, "declared alpha {}", d.alpha);
    // The running estimate has converged after ~6 time constants.
    let estimate = monitor.alpha_estimates()[2];
    assert!((estimate - 0.4).abs() < 0.04, "running estimate {estimate}");
    assert!((monitor.model().factors()[2] - d.alpha).abs() < 1e-12);
}

#[test]
fn two_sequential_faults_on_the_x8_are_declared() {
    let faults = [(3.0, 0, 0.5), (8.0, 5, 0.6)];
    let (monitor, declared) = run(presets::x8_octorotor().allocation_matrix(), 4, 15.0, &faults);
    assert_eq!(declared.len(), 2, "{declared:?}");
    assert_eq!((declared[0].rotor, declared[1].rotor), (0, 5));
    assert!(declared[0].time > 3.3 && declared[0].time < 3.4);
    assert!(declared[1].time > 8.3 && declared[1].time < 8.4);
    // The second fault is measured relative to the reconstructed model.
    assert!((declared[0].factor - 0.5).abs() < 0.12, "{:?}", declared[0]);
    assert!((declared[1].factor - 0.6).abs() < 0.12, "{:?}", declared[1]);
    let est = monitor.alpha_estimates();
    assert!((est[5] - 0.6).abs() < 0.04, "{est:?}");
    // Rotor 0's estimate pauses while the run for rotor 5 is in progress, then goes on.
    assert!((est[0] - 0.5).abs() < 0.04, "{est:?}");
    assert_eq!(monitor.declarations(), &declared[..]);
}

#[test]
fn total_failure_is_declared_with_factor_near_zero() {
    // α = 0: about half the samples have α̂ < 0 and are omitted, not counted against.
    let (monitor, declared) = run(presets::paper_hexarotor().allocation_matrix(), 5, 8.0, &[(2.0, 4, 0.0)]);
    assert_eq!(declared.len(), 1, "{declared:?}");
    assert_eq!(declared[0].rotor, 4);
    // Declared on time although the settled α̂ hovers around 0 (omitted samples with
    // α̂ < 0 support the run).
    assert!(declared[0].time >= 2.3 && declared[0].time < 2.35, "{:?}", declared[0]);
    assert!(declared[0].alpha >= 0.0 && declared[0].alpha < 0.12, "{:?}", declared[0]);
    assert!(monitor.alpha_estimates()[4] < 0.04, "{:?}", monitor.alpha_estimates());
    // After a dead rotor the hexarotor's five living rotors still isolate a further fault.
    assert!(
        monitor.model().further_fault_isolable(),
        "{:?} {:?}",
        monitor.unavailable(),
        monitor.model().living_report()
    );
    assert!(monitor.unavailable().is_none());
}

#[test]
fn fault_above_the_threshold_is_not_declared() {
    // α = 0.92 > alpha_threshold = 0.85: by design below the detection limit.
    let (_, declared) = run(presets::paper_hexarotor().allocation_matrix(), 6, 8.0, &[(2.0, 1, 0.92)]);
    assert!(declared.is_empty(), "{declared:?}");
}

#[test]
fn non_isolable_airframe_never_declares_and_says_why() {
    let a = presets::paper_octorotor_as_printed().allocation_matrix();
    let monitor = FaultMonitor::new(&a, MonitorConfig::default()).unwrap();
    let reason = monitor.unavailable().unwrap().to_string();
    assert!(reason.contains("(6, 8)"), "{reason}");
    let (_, declared) = run(a, 7, 5.0, &[(1.0, 5, 0.3)]);
    assert!(declared.is_empty());
}

#[test]
fn bad_time_and_inputs_are_errors() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let mut m = FaultMonitor::new(&a, MonitorConfig::default()).unwrap();
    let w = vec![1.5e5; 6];
    let chi = a.wrench(&w);
    m.update(0.0, &chi, &w).unwrap();
    assert!(matches!(m.update(0.0, &chi, &w), Err(MonitorError::TimeNotIncreasing { .. })));
    assert!(matches!(m.update(f64::NAN, &chi, &w), Err(MonitorError::TimeNotIncreasing { .. })));
    let bad = [chi[0], f64::NAN, chi[2], chi[3]];
    let err = m.update(1.0, &bad, &w).unwrap_err().to_string();
    assert_eq!(err, "isolator: wrench[1] is NaN, expected a finite number");
    let err = m.update(2.0, &chi, &w[..5]).unwrap_err().to_string();
    assert_eq!(err, "isolator: commanded effect has 5 entries, expected 6 (one per rotor)");
}

#[test]
fn config_is_validated() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let cases = [
        (monitor_config(|c| c.alpha_threshold = 1.0), "alpha_threshold"),
        (monitor_config(|c| c.min_confidence = -0.1), "min_confidence"),
        (monitor_config(|c| c.hold_time = f64::NAN), "hold_time"),
        (monitor_config(|c| c.alpha_time_constant = 0.0), "alpha_time_constant"),
    ];
    for (config, field) in cases {
        let err = FaultMonitor::new(&a, config).unwrap_err();
        assert!(matches!(err, MonitorError::InvalidConfig { name, .. } if name == field), "{err}");
    }
}

/// Deterministic: a run started by candidates (α̂ = 0.3) and continued by samples with
/// α̂ = −0.01 (omitted: not physical) is declared when the hold time is over; the
/// omitted samples never start a run on their own.
#[test]
fn negative_alpha_samples_support_but_do_not_start_a_run() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let w = vec![1.5e5; 6];
    let wrench_with = |alpha: f64| {
        let mut actual = w.clone();
        actual[1] *= alpha;
        a.wrench(&actual)
    };
    // Only omitted samples: nothing happens.
    let mut m = FaultMonitor::new(&a, MonitorConfig::default()).unwrap();
    for s in 0..1000 {
        assert!(m.update(s as f64 * DT, &wrench_with(-0.01), &w).unwrap().is_none());
    }
    // Ten candidates, then omitted samples only.
    let mut m = FaultMonitor::new(&a, MonitorConfig::default()).unwrap();
    let mut declared = None;
    for s in 0..1000 {
        let alpha = if s < 10 { 0.3 } else { -0.01 };
        if let Some(d) = m.update(s as f64 * DT, &wrench_with(alpha), &w).unwrap() {
            declared = Some(d);
            break;
        }
    }
    let d = declared.expect("declared");
    assert_eq!(d.rotor, 1);
    assert!((d.time - 0.3).abs() < 1.5 * DT, "{d:?}");
    // The run's low-pass (gain dt·3/hold_time = 0.01 per sample) starts at 0.3 and is
    // pulled towards −0.01 by the ~291 omitted samples up to t = 0.3 s.
    let expect = -0.01 + 0.31 * 0.99f64.powi(291);
    assert!((d.alpha - expect).abs() < 2e-3, "{} vs {expect}", d.alpha);

    // A run whose low-passed α̂ ends below 0 is declared with the factor clamped to 0
    // (§4.1: the negative value is not acted on).
    let mut m = FaultMonitor::new(&a, MonitorConfig::default()).unwrap();
    let mut declared = None;
    for s in 0..1000 {
        let alpha = if s == 0 { 0.0 } else { -0.2 };
        if let Some(d) = m.update(s as f64 * DT, &wrench_with(alpha), &w).unwrap() {
            declared = Some(d);
            break;
        }
    }
    let d = declared.expect("declared");
    assert_eq!((d.rotor, d.alpha, d.factor), (1, 0.0, 0.0));
    assert_eq!(m.model().factors()[1], 0.0);
}

/// The input filter (`input_time_constant`): a stream whose samples alternate between
/// the exact wrench of rotor 2 at α = 0.3 and the healthy wrench never holds a run on
/// raw samples (every other sample is healthy), while its low-pass settles on the
/// wrench of α = 0.65 (the wrench is linear in α): rotor 2 is declared, and after 3 s
/// the running estimate of its factor is 0.65.
#[test]
fn the_input_filter_declares_what_alternating_raw_samples_cannot() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let w = vec![1.5e5; 6];
    let mut faulty = w.clone();
    faulty[1] *= 0.3;
    let (healthy_wrench, fault_wrench) = (a.wrench(&w), a.wrench(&faulty));
    let run = |tau: f64| {
        let config = monitor_config(|c| c.input_time_constant = tau);
        let mut m = FaultMonitor::new(&a, config).unwrap();
        for k in 0..3000 {
            let wrench = if k % 2 == 0 { fault_wrench } else { healthy_wrench };
            m.update(k as f64 * DT, &wrench, &w).unwrap();
        }
        m
    };
    assert!(run(0.0).declarations().is_empty(), "raw alternating samples must not hold a run");
    let m = run(0.1);
    assert!(!m.declarations().is_empty(), "the filtered stream is declared");
    assert!(m.declarations().iter().all(|d| d.rotor == 1));
    let estimate = m.alpha_estimates()[1];
    assert!((estimate - 0.65).abs() < 0.01, "running estimate {estimate}");
}

/// With the input filter on, a non-finite input is refused without poisoning the
/// filter, and a negative time constant is a configuration error.
#[test]
fn the_input_filter_refuses_non_finite_inputs_and_negative_time_constants() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let w = vec![1.5e5; 6];
    let healthy = a.wrench(&w);
    let mut m = FaultMonitor::new(&a, monitor_config(|c| c.input_time_constant = 0.1)).unwrap();
    m.update(0.0, &healthy, &w).unwrap();
    let mut bad = healthy;
    bad[3] = f64::NAN;
    assert!(matches!(m.update(0.001, &bad, &w), Err(MonitorError::Isolation(_))));
    m.update(0.002, &healthy, &w).unwrap();
    assert!(m.last_isolation().deficit_norm.is_finite());
    let e = FaultMonitor::new(&a, monitor_config(|c| c.input_time_constant = -1.0));
    assert!(matches!(e, Err(MonitorError::InvalidConfig { name: "input_time_constant", .. })));
}
