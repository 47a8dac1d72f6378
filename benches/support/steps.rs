//! Timing of closed-loop steps, shared by the closed-loop benches.

use std::hint::black_box;
use std::time::{Duration, Instant};

use rotor_ftc::simulation::flight::trajectory::Trajectory;
use rotor_ftc::simulation::runner::{FaultTolerance, Simulation};

/// Time `iters` calls of `Simulation::step`, in flights of at most 40 s (40 000 steps),
/// each from a fresh copy of `fresh`; only the steps are timed.
pub fn timed_steps<F: FaultTolerance + Clone>(fresh: &Simulation<Trajectory, F>, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let batch = left.min(40_000);
        let mut sim = fresh.clone();
        let start = Instant::now();
        for _ in 0..batch {
            sim.step().expect("valid allocation updates");
        }
        total += start.elapsed();
        black_box(sim.state());
        left -= batch;
    }
    total
}
