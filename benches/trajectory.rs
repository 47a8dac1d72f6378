//! Cost of the reference trajectories: sampling (every control step) and construction.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rotor_ftc::simulation::flight::trajectory::{paper_case1, paper_case1_waypoints, paper_case2, MinimumSnap};

fn sampling(c: &mut Criterion) {
    let case1 = paper_case1();
    let case2 = paper_case2();
    let mut t = 0.0;
    c.bench_function("sample minimum snap (case 1, 4 segments)", |b| {
        b.iter(|| {
            t = (t + 0.001) % 40.0;
            black_box(case1.sample(black_box(t)))
        })
    });
    let mut t = 0.0;
    c.bench_function("sample circle (case 2)", |b| {
        b.iter(|| {
            t += 0.001;
            black_box(case2.sample(black_box(t)))
        })
    });
}

fn construction(c: &mut Criterion) {
    let w = paper_case1_waypoints();
    c.bench_function("MinimumSnap::new (case 1, given times)", |b| {
        b.iter(|| black_box(MinimumSnap::new(black_box(&w), black_box(&[7.0, 10.4, 13.3, 9.3]))))
    });
    c.bench_function("paper_case1 (min-snap-cost time allocation)", |b| b.iter(|| black_box(paper_case1())));
}

criterion_group!(benches, sampling, construction);
criterion_main!(benches);
