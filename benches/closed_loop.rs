//! Closed-loop throughput at 1 kHz: one `Simulation::step` (reference, sensors with
//! noise and delays, controller with allocation, motors, plant RKMK4) on the hexarotor
//! of case 1 without its fault, and each part on its own.

use std::hint::black_box;

#[path = "support/steps.rs"]
mod steps;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Vector3;
use rotor_ftc::identification::RigidBodyModel;
use rotor_ftc::simulation::flight::trajectory::ReferencePoint;
use rotor_ftc::simulation::runner::{NoFaultTolerance, Reference};
use rotor_ftc::simulation::scenario::{Scenario, BUILT_IN};
use rotor_ftc::simulation::world::plant::{rkmk4_step, Disturbance, Wrench, GRAVITY};
use rotor_ftc::simulation::world::sensors::{Delays, NoiseLevels, Sensors};
use steps::timed_steps;

/// Case 1 (hexarotor, minimum snap, noise, delays, mismatch) without the fault, so the
/// flight stays on its path for the whole 40 s.
fn case1_fault_free() -> Scenario {
    let text = BUILT_IN[0].1;
    let text = &text[..text.find("[[fault]]").expect("case 1 has a fault table")];
    Scenario::from_toml_str(text, "bench", "bench", std::path::Path::new("")).expect("valid scenario")
}

fn closed_loop(c: &mut Criterion) {
    let scenario = case1_fault_free();
    let fresh = scenario.build(NoFaultTolerance).expect("builds");
    let mut group = c.benchmark_group("closed_loop");
    group.throughput(Throughput::Elements(1));
    group.bench_function("step_hexarotor_case1_1khz", |b| b.iter_custom(|iters| timed_steps(&fresh, iters)));
    // Everything on: the realistic world (spread, offset, wind with turbulence and gusts,
    // aerodynamics, gyro bias walk and vibration, accelerometer).
    let realistic = {
        let sets: Vec<(String, String)> = [("world", "realistic"), ("wind.gust_amplitude", "2"), ("fault", "[]")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Scenario::load_with_overrides("paper-case1", &sets).expect("valid scenario")
    };
    let fresh_realistic = realistic.build(NoFaultTolerance).expect("builds");
    group.bench_function("step_hexarotor_case1_realistic_world_1khz", |b| {
        b.iter_custom(|iters| timed_steps(&fresh_realistic, iters))
    });
    group.finish();

    let mut parts = c.benchmark_group("closed_loop_parts");
    parts.throughput(Throughput::Elements(1));
    let body = RigidBodyModel::new(6.05, nalgebra::Matrix3::from_diagonal(&Vector3::new(0.226249, 0.224466, 0.354769)))
        .expect("valid body");
    let x = *fresh.state();
    let w = Wrench { torque: Vector3::new(0.01, -0.02, 0.001), thrust: 6.05 * GRAVITY };
    parts.bench_function("plant_rkmk4_step", |b| {
        b.iter(|| rkmk4_step(&body, black_box(&x), &w, &w, &Disturbance::default(), 1e-3))
    });
    let mut sensors = Sensors::new(NoiseLevels::PAPER, Delays::PAPER, 1e-3, 1).expect("valid sensors");
    let f = Vector3::new(0.0, 0.0, -GRAVITY);
    parts.bench_function("sensors_measure", |b| b.iter(|| sensors.measure(0.0, black_box(&x), &f, 0.3)));
    let mut controller = fresh.controller().clone();
    let m = *fresh.measurement();
    let target: ReferencePoint = scenario.trajectory.target(12.3);
    parts.bench_function("controller_compute", |b| {
        b.iter(|| {
            controller.compute(black_box(&m), black_box(&target));
            black_box(controller.commanded_speed()[0])
        })
    });
    parts.bench_function("reference_minimum_snap", |b| b.iter(|| scenario.trajectory.target(black_box(12.3))));
    parts.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
