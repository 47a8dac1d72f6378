//! `Simulation::step` does no heap allocation: counted by a global allocator that
//! wraps the system one (this test binary only).

use std::sync::atomic::Ordering;

use rotor_ftc::simulation::runner::NoFaultTolerance;
use rotor_ftc::simulation::scenario::Scenario;

#[path = "support/counting_allocator.rs"]
mod counting_allocator;

use counting_allocator::{Counting, ALLOCATIONS};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// 20 000 steps of each built-in case (noise, delays, the fault, minimum snap and
/// circle references) without a single allocation.
#[test]
fn closed_loop_step_does_not_allocate() {
    for name in ["paper-case1", "paper-case2"] {
        let s = Scenario::load(name).unwrap();
        let mut sim = s.build(NoFaultTolerance).unwrap();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for _ in 0..20_000 {
            sim.step().unwrap();
        }
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        assert_eq!(after - before, 0, "{name}: {} allocations in 20 000 steps", after - before);
    }
}

/// The realistic world (wind, turbulence, gusts, aerodynamics, gyro bias walk, vibration,
/// accelerometer) allocates nothing per step either.
#[test]
fn closed_loop_step_in_the_realistic_world_does_not_allocate() {
    let sets: Vec<(String, String)> =
        [("world", "realistic"), ("wind.gust_amplitude", "2.0"), ("wind.gust_interval", "3.0")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    let s = Scenario::load_with_overrides("paper-case1", &sets).unwrap();
    let mut sim = s.build(NoFaultTolerance).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..20_000 {
        sim.step().unwrap();
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "{} allocations in 20 000 steps", after - before);
}
