//! Closed-loop throughput with the fault-tolerant loop on (hexarotor, case 1, 1 kHz):
//! one `Simulation::step` including the identifier, alignment and the decision — the
//! default sequential detector (`step_case1_with_ftc`) or the paper's monitor and
//! isolator (`step_case1_with_ftc_paper`), and a campaign run's loop, without the
//! identifier nothing reads (`step_case1_with_ftc_campaign`). Goal: ≥ 600 000 steps/s on
//! one core.

use std::hint::black_box;

#[path = "support/steps.rs"]
mod steps;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rotor_ftc::ftc::fault_loop::DetectorKind;
use rotor_ftc::ftc::FaultTolerantLoop;
use rotor_ftc::simulation::runner::NoFaultTolerance;
use rotor_ftc::simulation::scenario::Scenario;
use steps::timed_steps;

fn ftc_loop(c: &mut Criterion) {
    let scenario = Scenario::load("paper-case1").expect("built-in");
    let with = scenario.build(FaultTolerantLoop::for_scenario(&scenario).expect("loop")).expect("builds");
    let paper = FaultTolerantLoop::scenario_settings(&scenario, DetectorKind::Paper);
    let with_paper =
        scenario.build(FaultTolerantLoop::for_scenario_with(&scenario, paper).expect("loop")).expect("builds");
    // A campaign run's loop: the identifier off where nothing reads it.
    let campaign = scenario
        .build(FaultTolerantLoop::for_scenario(&scenario).expect("loop").without_unread_identifier())
        .expect("builds");
    let without = scenario.build(NoFaultTolerance).expect("builds");
    let mut group = c.benchmark_group("ftc_loop");
    group.throughput(Throughput::Elements(1));
    // Whole 40 s flights of case 1 (fault at 10 s, declarations included), fresh copies.
    group.bench_function("step_case1_with_ftc", |b| b.iter_custom(|iters| timed_steps(&with, iters)));
    group.bench_function("step_case1_with_ftc_paper", |b| b.iter_custom(|iters| timed_steps(&with_paper, iters)));
    group.bench_function("step_case1_with_ftc_campaign", |b| b.iter_custom(|iters| timed_steps(&campaign, iters)));
    group.bench_function("step_case1_without_ftc", |b| b.iter_custom(|iters| timed_steps(&without, iters)));
    group.finish();
    let mut whole = c.benchmark_group("ftc_case1_flight");
    whole.sample_size(10);
    whole.bench_function("case1_40s_with_ftc", |b| {
        b.iter(|| {
            let mut sim = with.clone();
            for _ in 0..40_000 {
                sim.step().expect("valid allocation updates");
            }
            black_box(sim.position_error())
        })
    });
    whole.finish();
}

criterion_group!(benches, ftc_loop);
criterion_main!(benches);
