//! The closed loop with the fault-tolerant loop on does not allocate per step (a
//! counting global allocator); a declaration allocates (once).

use std::sync::atomic::Ordering;

use rotor_ftc::ftc::fault_loop::DetectorKind;
use rotor_ftc::ftc::FaultTolerantLoop;
use rotor_ftc::simulation::scenario::Scenario;

#[path = "support/counting_allocator.rs"]
mod counting_allocator;

use counting_allocator::{Counting, ALLOCATIONS};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Both decisions (the default `glr` and `paper`), one after the other in one test (the
/// counter is global, so no other test may run beside it).
#[test]
fn steps_with_the_loop_on_do_not_allocate_until_a_declaration() {
    for (kind, unread) in [(DetectorKind::Glr, false), (DetectorKind::Paper, false), (DetectorKind::Glr, true)] {
        steps_do_not_allocate_until_a_declaration(kind, unread);
    }
}

/// `unread`: the loop of a campaign run ([`FaultTolerantLoop::without_unread_identifier`]).
fn steps_do_not_allocate_until_a_declaration(kind: DetectorKind, unread: bool) {
    let s = Scenario::load("paper-case1").unwrap();
    let settings = FaultTolerantLoop::scenario_settings(&s, kind);
    let hook = FaultTolerantLoop::for_scenario_with(&s, settings).unwrap();
    let mut sim = s.build(if unread { hook.without_unread_identifier() } else { hook }).unwrap();
    for _ in 0..100 {
        sim.step().unwrap();
    }
    // From 0.1 s to 9.9 s: identifier throughout, decisions from 5 s, no fault yet.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 100..9900 {
        sim.step().unwrap();
    }
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst) - before, 0, "{kind:?}: allocations per step");
    // The counter counts: the declaration after the fault at 10 s allocates.
    for _ in 9900..12_000 {
        sim.step().unwrap();
    }
    assert!(!sim.fault_tolerance().declarations().is_empty());
    assert!(ALLOCATIONS.load(Ordering::SeqCst) - before > 0);
}
