//! The 1 kHz identifier step does not allocate: counted with a global allocator.

mod identification_support;

use std::sync::atomic::Ordering;

use identification_support::hexarotor_model;
use nalgebra::{Matrix4, Vector3};
use rotor_ftc::geometry::exp_so3;
use rotor_ftc::identification::{ChiWeight, Identifier, RiccatiParams};

#[path = "support/counting_allocator.rs"]
mod counting_allocator;

use counting_allocator::{Counting, ALLOCATIONS};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn identifier_step_does_not_allocate() {
    let mut p0 = nalgebra::Matrix6::identity();
    p0[(0, 4)] = 0.1;
    p0[(4, 0)] = 0.1;
    let layouts = [
        RiccatiParams::default(),
        RiccatiParams {
            q0: Matrix4::identity(),
            weight: ChiWeight::Constant(Matrix4::identity() * 1e-3),
            ..RiccatiParams::default()
        },
        RiccatiParams { p0, ..RiccatiParams::default() },
    ];
    let rs: Vec<_> = (0..500).map(|k| exp_so3(&Vector3::new(0.3, -0.1, 0.002 * k as f64))).collect();
    let (w, v) = (Vector3::new(0.1, 0.0, -0.2), Vector3::new(1.0, 0.0, 0.3));
    for params in layouts {
        let mut id = Identifier::new(hexarotor_model(), params).unwrap();
        id.step(1e-3, &w, &v, &rs[0]).unwrap();
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut sum = 0.0;
        for r in &rs {
            sum += id.step(1e-3, &w, &v, r).unwrap()[3];
        }
        id.reset();
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert!(sum.is_finite());
        assert_eq!(after - before, 0, "{} allocations in 500 steps", after - before);
    }
}
