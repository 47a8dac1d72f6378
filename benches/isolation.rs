//! Reference (literal Algorithm 1 with faer) vs closed-form isolator, n = 6, 8, 12.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::AllocationMatrix;
use rotor_ftc::isolation::{isolate_reference, Isolator};

/// A flat ring of `n` rotors with alternating spin and S900 coefficients.
fn ring(n: usize) -> AllocationMatrix {
    let (kt, kd, r) = (6.5e-5, 1.7e-6, 0.45);
    AllocationMatrix::from_columns((0..n).map(|k| {
        let angle = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        [-kt * r * angle.sin(), kt * r * angle.cos(), s * kd, kt]
    }))
}

fn bench(c: &mut Criterion) {
    let cases = [
        ("6 (paper-hexarotor)", presets::paper_hexarotor().allocation_matrix()),
        ("8 (x8-octorotor)", presets::x8_octorotor().allocation_matrix()),
        ("12 (ring)", ring(12)),
    ];
    let mut group = c.benchmark_group("isolation");
    for (label, a) in &cases {
        let n = a.rotor_count();
        let w: Vec<f64> = (0..n).map(|k| 1.5e5 + 1e3 * k as f64).collect();
        let mut actual = w.clone();
        actual[1] *= 0.4;
        let exact = a.wrench(&actual);
        let chi = [exact[0] + 0.01, exact[1] - 0.02, exact[2] + 0.001, exact[3] + 0.1];
        let iso = Isolator::new(a).unwrap();
        let mut out = iso.new_result();
        group.bench_with_input(BenchmarkId::new("fast", label), &chi, |b, chi| {
            b.iter(|| {
                iso.isolate(black_box(&w), black_box(chi), &mut out).unwrap();
                black_box(out.best)
            })
        });
        group.bench_with_input(BenchmarkId::new("reference", label), &chi, |b, chi| {
            b.iter(|| black_box(isolate_reference(black_box(a), black_box(&w), black_box(chi)).unwrap().rotor))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
