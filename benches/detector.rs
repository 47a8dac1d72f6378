//! The sequential fault detector, one gyro row at a time: the cost `rotor-ftc identify`
//! and Python's `Detector.update` / `Detector.run` pay per row (the Python figures add
//! the crossing of the boundary). A healthy paper hexarotor at hover, the gyro's white
//! noise at the paper's σ, rows at 1 kHz: the path every row of a flight takes while no
//! fault is being isolated.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rotor_ftc::airframe::presets;
use rotor_ftc::ftc::log_detector::LogDetector;
use rotor_ftc::isolation::detector::{DetectorConfig, SequentialDetector};
use std::hint::black_box;

const STEP: f64 = 1e-3;
const ROWS: usize = 4096;

/// `ROWS` gyro rows of white noise and the hover effect of every rotor.
fn stream() -> (Vec<Vector3<f64>>, Vec<f64>) {
    let hexa = presets::paper_hexarotor();
    let effect = 6.05 * 9.80665 / (6.0 * hexa.rotors()[0].thrust_coefficient);
    let noise = Normal::new(0.0, DetectorConfig::default().gyro_noise).expect("a valid σ");
    let mut rng = StdRng::seed_from_u64(11);
    let omega = (0..ROWS).map(|_| Vector3::from_fn(|_, _| noise.sample(&mut rng))).collect();
    (omega, vec![effect; 6])
}

fn bench(c: &mut Criterion) {
    let hexa = presets::paper_hexarotor();
    let (omega, effect) = stream();
    let inertia = hexa.inertia().expect("the preset has an inertia");
    let mut group = c.benchmark_group("detector");
    group.bench_function("sequential_update_hexarotor_row", |b| {
        let mut det = SequentialDetector::new(&hexa.allocation_matrix(), &inertia, DetectorConfig::default())
            .expect("valid settings");
        // Past the warm-up (the online scale is ready), as in flight.
        let mut k = 0usize;
        for _ in 0..3000 {
            det.update(k as f64 * STEP, &omega[k % ROWS], &effect).expect("a valid row");
            k += 1;
        }
        b.iter(|| {
            let event = det.update(k as f64 * STEP, black_box(&omega[k % ROWS]), black_box(&effect));
            k += 1;
            black_box(event)
        })
    });
    group.bench_function("log_detector_update_hexarotor_row", |b| {
        let mut det = LogDetector::new(&hexa, DetectorConfig::default(), 0.02).expect("valid settings");
        let mut k = 0usize;
        for _ in 0..3000 {
            det.update(k as f64 * STEP, &omega[k % ROWS], &effect, true).expect("a valid row");
            k += 1;
        }
        b.iter(|| {
            let event = det.update(k as f64 * STEP, black_box(&omega[k % ROWS]), black_box(&effect), true);
            k += 1;
            black_box(event)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
