//! The closed loop: hover equilibrium, recovery from large errors, reproducibility,
//! divergence handling and the fault-tolerance hook.

use std::path::Path;

use rotor_ftc::allocation::AllocationMatrix;
use rotor_ftc::geometry::rotation_angle;
use rotor_ftc::simulation::output::record::{self, Record, RecordOptions};
use rotor_ftc::simulation::runner::{AllocationUpdate, FaultTolerance, NoFaultTolerance};
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::sensors::Measurement;

const NO_NOISE: &str = "[noise]\nangular_velocity = 0.0\nattitude = 0.0\nvelocity = 0.0\nposition = 0.0\n";

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "test.toml", "test", Path::new("")).unwrap()
}

fn run_with<F: FaultTolerance>(s: &Scenario, ftc: F) -> (Record, F) {
    let mut sim = s.build(ftc).unwrap();
    let options = RecordOptions { duration: s.duration, output_rate: 100.0, flight_log: true, alpha_window: 5.0 };
    let rec = record::run(
        &mut sim,
        &options,
        &record::RunLabels { scenario: &s.name, ftc: false, seed: s.seed },
        &mut |_| {},
    )
    .unwrap();
    (rec, sim.into_fault_tolerance())
}

fn run(s: &Scenario) -> Record {
    run_with(s, NoFaultTolerance).0
}

/// Hover on the reference with the delays and the 0.8 mismatch but no noise: nothing
/// moves (to rounding) for 20 s, and the rotors keep their speeds.
#[test]
fn hover_is_an_equilibrium_without_noise() {
    let s = scenario(&format!(
        "airframe = \"paper-hexarotor\"\nduration = 20.0\n[trajectory]\nkind = \"hover\"\nposition = [1.0, -2.0, -5.0]\nyaw_deg = 30.0\n{NO_NOISE}"
    ));
    let mut sim = s.build(NoFaultTolerance).unwrap();
    let p0 = sim.state().position;
    let r0 = sim.state().attitude;
    let w0: Vec<f64> = sim.motors().speeds().to_vec();
    for _ in 0..20_000 {
        sim.step().unwrap();
        assert!((sim.state().position - p0).amax() < 1e-9, "position moved to {:?}", sim.state().position);
    }
    assert!(rotation_angle(&(r0.transpose() * sim.state().attitude)) < 1e-9);
    for (a, b) in sim.motors().speeds().iter().zip(&w0) {
        assert!((a - b).abs() < 1e-9, "rotor speed {a} vs {b}");
    }
}

fn recovery_scenario(attitude: &str, noise: &str, duration: f64) -> Scenario {
    scenario(&format!(
        "airframe = \"paper-hexarotor\"\nduration = {duration}\nseed = 3\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -10.0]\n[initial]\nposition = [20.0, 0.0, -10.0]\n{attitude}\n{noise}"
    ))
}

fn tail_max(rec: &Record, column: &str, seconds: f64) -> f64 {
    let t = rec.timeseries_column("t").unwrap();
    let v = rec.timeseries_column(column).unwrap();
    let end = *t.last().unwrap();
    t.iter().zip(&v).filter(|(ti, _)| **ti >= end - seconds).map(|(_, x)| x.abs()).fold(0.0, f64::max)
}

/// 170° of attitude error (upside down) and 20 m of position error at once, no noise:
/// the vehicle turns over, flies back and settles within 2 cm in 30 s.
#[test]
fn recovers_from_170_degrees_and_20_metres_without_noise() {
    for attitude in ["attitude_deg = [170.0, 0.0, 0.0]", "rotation = [[-0.606749133, 0.718224100, 0.340601866], [0.794010378, 0.527426725, 0.302272342], [0.037456754, 0.453844898, -0.890293098]]"] {
        let s = recovery_scenario(attitude, NO_NOISE, 30.0);
        let r = s.initial.attitude;
        let angle = rotation_angle(&r).to_degrees();
        assert!((angle - 170.0).abs() < 1e-6, "initial attitude error {angle}°");
        assert!((r.transpose() * r - nalgebra::Matrix3::identity()).abs().max() < 1e-14);
        let rec = run(&s);
        assert!(!rec.summary.diverged, "{attitude}: diverged");
        let e = tail_max(&rec, "pos_err", 2.0);
        assert!(e < 0.02, "{attitude}: position error {e} m over the last 2 s");
        assert!(tail_max(&rec, "roll_deg", 2.0) < 1.0 && tail_max(&rec, "pitch_deg", 2.0) < 1.0);
    }
}

/// The same with the sensor noise of §4: back within 0.5 m, tilts within 5°.
#[test]
fn recovers_from_170_degrees_and_20_metres_with_noise() {
    let s = recovery_scenario("attitude_deg = [170.0, 0.0, 0.0]", "", 30.0);
    let rec = run(&s);
    assert!(!rec.summary.diverged);
    let e = tail_max(&rec, "pos_err", 5.0);
    assert!(e < 0.5, "position error {e} m over the last 5 s");
    assert!(tail_max(&rec, "roll_deg", 5.0) < 5.0 && tail_max(&rec, "pitch_deg", 5.0) < 5.0);
}

fn short_case2(seed: u64) -> Scenario {
    let text = rotor_ftc::simulation::scenario::BUILT_IN[1]
        .1
        .replace("duration = 40.0", "duration = 2.0")
        .replace("seed = 2", &format!("seed = {seed}"));
    scenario(&text)
}

/// The same seed gives bit-identical flight logs and time series; another seed differs.
#[test]
fn same_seed_same_output_other_seed_other_output() {
    let a = run(&short_case2(11));
    let b = run(&short_case2(11));
    let c = run(&short_case2(12));
    assert_eq!(a.flight_log.len(), 2000 * a.flight_log_columns.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.flight_log), bits(&b.flight_log));
    assert_eq!(bits(&a.timeseries), bits(&b.timeseries));
    assert_ne!(bits(&a.flight_log), bits(&c.flight_log));
}

/// The flight log holds what the identifier sees: the measured (noisy, delayed) state.
/// Check the delays: the logged velocity at t equals the true velocity at t − 0.1 s plus
/// noise of σ = 0.02 m/s, which stays within 5σ.
#[test]
fn flight_log_holds_the_delayed_noisy_measurements() {
    let s = short_case2(5);
    let rec = run(&s);
    let w = rec.flight_log_columns.len();
    assert_eq!(rec.flight_log_columns[..8], ["t", "wx", "wy", "wz", "vx", "vy", "vz", "r11"]);
    assert_eq!(rec.flight_log_columns[w - 4..], ["cmd8", "ax", "ay", "az"], "commands, then the accelerometer");
    let vx_true = rec.timeseries_column("vx").unwrap();
    // Time-series rows every 10 ms; flight-log rows every step.
    for (k, row) in rec.flight_log.chunks_exact(w).enumerate().skip(100).step_by(10) {
        let t = row[0];
        assert!((t - k as f64 * 1e-3).abs() < 1e-12);
        let sample = ((t - 0.1) / 0.01).round() as usize;
        if ((t - 0.1) / 0.01 - sample as f64).abs() < 1e-9 {
            assert!((row[4] - vx_true[sample]).abs() < 5.0 * 0.02, "t = {t}: {} vs {}", row[4], vx_true[sample]);
        }
    }
}

/// Without fault tolerance, case 1's fault makes the hexarotor diverge (the paper's
/// Figure 4(a) claim holds in this model): the run stops when the error passes 50 m,
/// after the fault, and says so.
#[test]
fn case1_without_ftc_diverges_after_the_fault_and_stops() {
    let s = Scenario::load("paper-case1").unwrap();
    let rec = run(&s);
    assert!(rec.summary.diverged);
    let t = rec.summary.diverged_at_s.unwrap();
    assert!(t > 10.0 && t < 40.0, "stopped at {t}");
    assert!(rec.summary.max_pos_err_after_fault_m.unwrap() > 50.0);
    // Before the fault the baseline tracks the path.
    let times = rec.timeseries_column("t").unwrap();
    let err = rec.timeseries_column("pos_err").unwrap();
    let before = times.iter().zip(&err).filter(|(t, _)| **t < 10.0).map(|(_, e)| *e).fold(0.0, f64::max);
    assert!(before < 0.5, "error before the fault {before} m");
}

/// A test hook that knows the truth: from the fault time on it installs `A Λ` with the
/// true fault factor (the reconstruction of eq. 34 with a perfect isolator).
struct Oracle {
    nominal: AllocationMatrix,
    factors: Vec<f64>,
    fault_time: f64,
    installed: bool,
    calls: u64,
    last_effect: Vec<f64>,
    effects_match: bool,
    previous_command: Vec<f64>,
}

impl FaultTolerance for Oracle {
    fn update(&mut self, t: f64, _m: &Measurement, commanded_effect: &[f64]) -> Option<AllocationUpdate> {
        self.calls += 1;
        self.last_effect.copy_from_slice(commanded_effect);
        if self.calls > 1 && commanded_effect != self.previous_command.as_slice() {
            self.effects_match = false;
        }
        if t >= self.fault_time && !self.installed {
            self.installed = true;
            return Some(AllocationUpdate::full(self.nominal.with_fault_factors(&self.factors)));
        }
        None
    }

    fn fault_factors(&self) -> Option<&[f64]> {
        Some(&self.factors)
    }

    fn isolated_rotor(&self) -> Option<usize> {
        self.installed.then_some(0)
    }
}

/// The hook is called every step with the commanded effect after saturation of the
/// previous step, and an allocation it installs is used: with the true `A Λ`, case 1
/// no longer diverges and tracks the path after the fault.
#[test]
fn fault_tolerance_hook_installs_a_new_allocation() {
    let s = Scenario::load("paper-case1").unwrap();
    let n = s.airframe.rotor_count();
    let mut factors = vec![1.0; n];
    factors[0] = 0.3;
    let oracle = Oracle {
        nominal: s.model_airframe().allocation_matrix(),
        factors,
        fault_time: 10.0,
        installed: false,
        calls: 0,
        last_effect: vec![0.0; n],
        effects_match: true,
        previous_command: vec![0.0; n],
    };
    let mut sim = s.build(oracle).unwrap();
    let steps = (s.duration / s.step).round() as u64;
    let mut max_err_after = 0.0f64;
    for _ in 0..steps {
        sim.step().unwrap();
        // What the controller commanded in this step is what the hook must see next.
        let cmd = sim.controller().commanded_effect().to_vec();
        sim.fault_tolerance_mut().previous_command.copy_from_slice(&cmd);
        if sim.time() > 10.0 {
            max_err_after = max_err_after.max(sim.position_error());
        }
    }
    let oracle = sim.into_fault_tolerance();
    eprintln!("case 1 with the true reconstruction: max error after the fault {max_err_after:.3} m");
    assert_eq!(oracle.calls, steps);
    assert!(oracle.effects_match, "the hook did not see the previous step's commanded effect");
    assert!(oracle.installed);
    assert!(max_err_after < 1.0, "with the true reconstruction the error after the fault reached {max_err_after} m");
    // And through the recorder: summary fields come from the hook.
    let (rec, _) = run_with(&s, Oracle { installed: false, calls: 0, ..oracle });
    assert!(!rec.summary.diverged);
    assert_eq!(rec.summary.isolated_rotor, Some(0)); // 0-based in the library (1-based in summary.json)
    let alpha = rec.summary.alpha_hat.as_ref().unwrap();
    assert_eq!(alpha[0], 0.3);
    assert_eq!(alpha[1], 1.0);
}
