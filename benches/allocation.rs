//! Benchmarks of the allocation core: `AllocationMatrix::factorize` (SVD of `D A`,
//! rank, null basis, pseudo-inverse) and `assumptions::check` (factorise plus every
//! column pair and every row-deletion pair), for n = 6, 8, 12 rotors. Neither runs in
//! the 1 kHz loop: they run once per airframe (and once per reconfiguration).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::Vector3;
use rotor_ftc::airframe::{presets, Airframe, Rotor, Spin};
use rotor_ftc::allocation::{assumptions, AllocationMatrix};

/// A flat ring of 12 rotors, radius 0.6 m, alternating spins.
fn dodecarotor() -> Airframe {
    let rotors: Vec<Rotor> = (0..12)
        .map(|k| {
            let (s, c) = (k as f64 * std::f64::consts::TAU / 12.0).sin_cos();
            Rotor::builder()
                .position(Vector3::new(0.6 * c, 0.6 * s, 0.0))
                .spin(if k % 2 == 0 { Spin::Ccw } else { Spin::Cw })
                .thrust_coefficient(6.5e-5)
                .torque_coefficient(1.7e-6)
                .max_speed(625.0)
                .build()
                .expect("a valid rotor")
        })
        .collect();
    Airframe::builder("dodecarotor").origin("bench").rotors(rotors).build().expect("a valid ring")
}

fn matrices() -> Vec<(usize, AllocationMatrix)> {
    vec![
        (6, presets::paper_hexarotor().allocation_matrix()),
        (8, presets::x8_octorotor().allocation_matrix()),
        (12, dodecarotor().allocation_matrix()),
    ]
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("allocation");
    for (n, a) in matrices() {
        group.bench_with_input(BenchmarkId::new("factorize", n), &a, |b, a| {
            b.iter(|| black_box(a).factorize().expect("finite"))
        });
        group.bench_with_input(BenchmarkId::new("check", n), &a, |b, a| {
            b.iter(|| assumptions::check(black_box(a)).expect("finite"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
