//! The default decision (`glr`) in closed loop at the scenario's coarser steps: 2, 5 and
//! 10 ms (500 to 100 Hz; the scenario allows steps up to 10 ms). Its constants are times,
//! not counts of 1 ms steps, so the loop declares the lost rotor there as at 1 kHz, and
//! nothing on a fault-free flight (latency figures:
//! `cargo test --release --test ftc_rates -- --nocapture`).

use rotor_ftc::ftc::fault_loop::{DetectorKind, FaultTolerantLoop};
use rotor_ftc::isolation::monitor::Declaration;
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::motors::Fault;

/// `name` flown for `duration` s at `step` with `faults` and the default decision: its
/// declarations and the largest composite statistic seen.
fn run(name: &str, step: f64, faults: &[Fault], duration: f64, seed: u64) -> (Vec<Declaration>, f64) {
    let mut s = Scenario::load(name).unwrap();
    assert_eq!(s.ftc.detector, DetectorKind::Glr, "the default");
    s.step = step;
    s.output_rate = s.output_rate.min(1.0 / step);
    s.faults = faults.to_vec();
    s.duration = duration;
    s.seed = seed;
    let fl =
        FaultTolerantLoop::for_scenario_with(&s, FaultTolerantLoop::scenario_settings(&s, DetectorKind::Glr)).unwrap();
    let mut sim = s.build(fl).unwrap();
    while sim.time() < duration - 1e-9 {
        sim.step().unwrap();
        assert!(sim.divergence().is_none(), "{name} at {step} s: diverged at {} s", sim.time());
    }
    let fl = sim.into_fault_tolerance();
    let max_z = fl.sequential_detector().unwrap().max_statistic();
    (fl.declarations().to_vec(), max_z)
}

const STEPS: [f64; 3] = [0.002, 0.005, 0.01];

#[test]
fn the_default_decision_names_the_lost_rotor_at_coarse_steps() {
    for name in ["paper-case1", "paper-case2"] {
        let f = Scenario::load(name).unwrap().faults[0];
        for step in STEPS {
            let (d, _) = run(name, step, &[f], f.time + 1.0, 1);
            eprintln!(
                "{name} step {step}: {:?}, latency {:.4} s",
                d.iter().map(|d| (d.rotor + 1, d.time, d.factor)).collect::<Vec<_>>(),
                d.first().map_or(f64::NAN, |d| d.time - f.time)
            );
            assert_eq!(d.len(), 1, "{name} at {step} s: {d:?}");
            assert_eq!(d[0].rotor, f.rotor, "{name} at {step} s");
            assert!(
                d[0].time > f.time && d[0].time - f.time <= 0.1,
                "{name} at {step} s: latency {}",
                d[0].time - f.time
            );
            assert!((d[0].factor - f.alpha).abs() <= 0.05, "{name} at {step} s: factor {}", d[0].factor);
        }
    }
}

#[test]
fn the_default_decision_declares_nothing_on_fault_free_flights_at_coarse_steps() {
    for name in ["paper-case1", "paper-case2"] {
        for step in STEPS {
            let (d, max_z) = run(name, step, &[], 30.0, 3001);
            eprintln!("{name} step {step}: fault-free, largest composite statistic {max_z:.2} (threshold 7)");
            assert!(d.is_empty(), "{name} at {step} s: {d:?}");
        }
    }
}
