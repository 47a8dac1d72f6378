//! One identifier step at 1 kHz: Riccati (11) + estimator (10), the parts alone, the
//! literal faer 10×10 reference step, and the structured right-hand side written
//! with faer (`matmul` into preallocated buffers) to compare with nalgebra.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use nalgebra::{Matrix3, Vector3, Vector6};
use rotor_ftc::airframe::presets;
use rotor_ftc::geometry::exp_so3;
use rotor_ftc::identification::estimator::implicit_step;
use rotor_ftc::identification::reference::ReferenceRiccati;
use rotor_ftc::identification::{Identifier, RiccatiParams, RigidBodyModel, StructuredRiccati};

const DT: f64 = 1e-3;

fn attitudes() -> Vec<Matrix3<f64>> {
    (0..1000).map(|k| exp_so3(&Vector3::new(0.3 * (k as f64 * 1e-3).sin(), -0.1, 0.2 * k as f64 * 1e-3))).collect()
}

fn bench(c: &mut Criterion) {
    let airframe = presets::paper_hexarotor();
    let model = RigidBodyModel::from_airframe(&airframe).unwrap();
    let rs = attitudes();
    let omega = Vector3::new(0.1, -0.2, 0.05);
    let velocity = Vector3::new(1.0, 0.5, -0.2);

    let mut id = Identifier::new(model.clone(), RiccatiParams::default()).unwrap();
    id.step(DT, &omega, &velocity, &rs[0]).unwrap();
    for r in &rs {
        id.step(DT, &omega, &velocity, r).unwrap();
    }
    let mut k = 0usize;
    c.bench_function("identifier step (Riccati + estimator), paper Q", |b| {
        b.iter(|| {
            k = (k + 1) % rs.len();
            let w = id.step(black_box(DT), black_box(&omega), black_box(&velocity), black_box(&rs[k])).unwrap();
            black_box(w[3])
        })
    });

    let params_const = RiccatiParams {
        q0: nalgebra::Matrix4::identity(),
        weight: rotor_ftc::identification::ChiWeight::Constant(nalgebra::Matrix4::identity() * 1e-3),
        ..RiccatiParams::default()
    };
    let mut id_c = Identifier::new(model.clone(), params_const).unwrap();
    id_c.step(DT, &omega, &velocity, &rs[0]).unwrap();
    c.bench_function("identifier step (Riccati + estimator), constant Q", |b| {
        b.iter(|| {
            k = (k + 1) % rs.len();
            let w = id_c.step(black_box(DT), black_box(&omega), black_box(&velocity), black_box(&rs[k])).unwrap();
            black_box(w[3])
        })
    });

    let regs: Vec<_> = rs.iter().map(|r| model.regressor(r)).collect();
    for (name, mut riccati) in [
        ("6x4 whole", StructuredRiccati::new_coupled(RiccatiParams::default()).unwrap()),
        ("rotation 3x3 + translation 3x1", StructuredRiccati::new(RiccatiParams::default()).unwrap()),
        (
            "3 rotation axes + translation 3x1",
            StructuredRiccati::for_inertia(RiccatiParams::default(), model.inertia_inverse()).unwrap(),
        ),
    ] {
        c.bench_function(&format!("structured Riccati step (RK4 on Pi, P, S), {name}"), |b| {
            b.iter(|| {
                k = (k + 1) % regs.len();
                riccati.step(black_box(DT), &regs[k], &regs[(k + 1) % regs.len()]).unwrap();
                black_box(riccati.time())
            })
        });
    }

    let y = Vector6::new(0.1, -0.2, 0.05, 1.0, 0.5, -0.2);
    let b_vec = model.drift(&omega);
    let (x0, chi0) = (*id.state_estimate(), nalgebra::Vector4::from(*id.wrench()));
    let settled = id.riccati().clone();
    c.bench_function("estimator step (backward Euler, block elimination), axes layout", |b| {
        b.iter(|| {
            let r = implicit_step(&settled, black_box(DT), &regs[3], &b_vec, black_box(&y), &x0, &chi0).unwrap();
            black_box(r.1[3])
        })
    });
    let mut whole = StructuredRiccati::new_coupled(RiccatiParams::default()).unwrap();
    for j in 0..999 {
        whole.step(DT, &regs[j], &regs[j + 1]).unwrap();
    }
    c.bench_function("estimator step (backward Euler, block elimination), 6x4 whole", |b| {
        b.iter(|| {
            let r = implicit_step(&whole, black_box(DT), &regs[3], &b_vec, black_box(&y), &x0, &chi0).unwrap();
            black_box(r.1[3])
        })
    });

    let mut reference = ReferenceRiccati::new(RiccatiParams::default()).unwrap();
    c.bench_function("reference Riccati step (RK4 on 10x10 eq. 11, faer operators)", |b| {
        b.iter(|| {
            // Restart now and then: the literal integration is not meant for long runs.
            if reference.time() > 0.05 {
                reference = ReferenceRiccati::new(RiccatiParams::default()).unwrap();
            }
            k = (k + 1) % regs.len();
            reference.step(black_box(DT), &regs[k], &regs[(k + 1) % regs.len()]).unwrap();
            black_box(reference.sigma()[(0, 0)])
        })
    });

    // The structured right-hand side with faer into preallocated buffers: 4 of these
    // are the floor of a faer RK4 step of (Π, P, S).
    let pi = Mat::<f64>::from_fn(6, 6, |i, j| if i == j { 3.0 } else { 0.1 });
    let p = Mat::<f64>::from_fn(6, 4, |i, j| 0.1 * (i + j) as f64 - 0.3);
    let s = Mat::<f64>::from_fn(4, 4, |i, j| if i == j { 3e-7 } else { 0.0 });
    let w = Mat::<f64>::from_fn(4, 4, |i, j| if i == j { 10.0 } else { 0.0 });
    let a = Mat::<f64>::from_fn(6, 4, |i, j| regs[0].dense()[(i, j)]);
    let (mut pw, mut dpi, mut dp, mut sw, mut ds) =
        (Mat::<f64>::zeros(6, 4), Mat::<f64>::zeros(6, 6), Mat::<f64>::zeros(6, 4), Mat::zeros(4, 4), Mat::zeros(4, 4));
    c.bench_function("structured right-hand side, faer matmul into buffers (x1)", |bch| {
        bch.iter(|| {
            matmul(pw.as_mut(), Accum::Replace, p.as_ref(), w.as_ref(), 1.0, Par::Seq);
            dpi.copy_from(Mat::<f64>::identity(6, 6));
            matmul(dpi.as_mut(), Accum::Add, pi.as_ref(), pi.as_ref(), -1.0, Par::Seq);
            matmul(dpi.as_mut(), Accum::Add, pw.as_ref(), p.transpose(), 1.0, Par::Seq);
            dp.copy_from(&a);
            matmul(dp.as_mut(), Accum::Add, pi.as_ref(), p.as_ref(), 1.0, Par::Seq);
            matmul(dp.as_mut(), Accum::Add, pw.as_ref(), s.as_ref(), 1.0, Par::Seq);
            matmul(sw.as_mut(), Accum::Replace, s.as_ref(), w.as_ref(), 1.0, Par::Seq);
            matmul(ds.as_mut(), Accum::Replace, sw.as_ref(), s.as_ref(), -1.0, Par::Seq);
            black_box((dpi[(0, 0)], dp[(0, 0)], ds[(0, 0)]))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
