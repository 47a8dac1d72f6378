//! A campaign run's loop ([`FaultTolerantLoop::without_unread_identifier`]) skips the
//! identifier only where the decision does not read it: under the sequential detector
//! (`glr`, the default) case 1 flies bit for bit as with it (state, declarations,
//! installed factors) and only the logged `χ̂` is gone; under the paper's decision,
//! which reads it, the identifier keeps running.

use rotor_ftc::ftc::fault_loop::DetectorKind;
use rotor_ftc::ftc::FaultTolerantLoop;
use rotor_ftc::simulation::runner::{FaultTolerance, Simulation};
use rotor_ftc::simulation::scenario::Scenario;

type Flight = Simulation<rotor_ftc::simulation::flight::trajectory::Trajectory, FaultTolerantLoop>;

fn flights(kind: DetectorKind, steps: usize) -> (Flight, Flight) {
    let s = Scenario::load("paper-case1").expect("built-in");
    let settings = FaultTolerantLoop::scenario_settings(&s, kind);
    let hook = || FaultTolerantLoop::for_scenario_with(&s, settings).expect("loop");
    let mut with = s.build(hook()).expect("builds");
    let mut without = s.build(hook().without_unread_identifier()).expect("builds");
    for k in 0..steps {
        with.step().expect("steps");
        without.step().expect("steps");
        assert_eq!(with.state(), without.state(), "{kind:?}: the flights part at step {k}");
        assert_eq!(with.controller().commanded_speed(), without.controller().commanded_speed(), "{kind:?}: step {k}");
    }
    (with, without)
}

#[test]
fn under_the_sequential_detector_the_flight_is_the_same_without_the_identifier() {
    // 14 s: the fault at 10 s, its declaration and the refinements after it.
    let (with, without) = flights(DetectorKind::Glr, 14_000);
    let (a, b) = (with.fault_tolerance(), without.fault_tolerance());
    assert!(!a.declarations().is_empty(), "the fault of case 1 is declared");
    assert_eq!(a.declarations(), b.declarations());
    assert_eq!(a.installed_factors(), b.installed_factors());
    assert_eq!(a.fault_factors(), b.fault_factors());
    assert!(a.failure().is_none() && b.failure().is_none());
    // What it no longer computes is no longer reported.
    let logged = a.identified_wrench().expect("the loop with the identifier logs it");
    assert!(logged[3] > 10.0, "the identified thrust of a 6 kg hover, {logged:?}");
    assert_eq!(b.identified_wrench(), None);
    let s = Scenario::load("paper-case1").expect("built-in");
    let fresh = FaultTolerantLoop::for_scenario(&s).expect("loop");
    assert_eq!(b.identifier().wrench(), fresh.identifier().wrench(), "the identifier never ran");
    assert_ne!(a.identifier().wrench(), fresh.identifier().wrench());
}

#[test]
fn under_the_papers_decision_the_identifier_keeps_running() {
    let (with, without) = flights(DetectorKind::Paper, 11_000);
    let (a, b) = (with.fault_tolerance(), without.fault_tolerance());
    assert!(!a.declarations().is_empty(), "the paper's decision declares the fault of case 1");
    assert_eq!(a.declarations(), b.declarations());
    assert_eq!(a.identified_wrench(), b.identified_wrench());
    assert!(b.identified_wrench().is_some());
}
