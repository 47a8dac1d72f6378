//! The per-sample paths of the 1 kHz loop do not touch the heap: a counting global
//! allocator around `Isolator::isolate` and `FaultMonitor::update` (between declarations).

use std::sync::atomic::Ordering;

use rotor_ftc::airframe::presets;
use rotor_ftc::isolation::monitor::{FaultMonitor, MonitorConfig};
use rotor_ftc::isolation::Isolator;

#[path = "support/counting_allocator.rs"]
mod counting_allocator;

use counting_allocator::{Counting, ALLOCATIONS};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// One test only: the counter is global to this binary.
#[test]
fn isolate_and_monitor_update_do_not_allocate() {
    let a = presets::x8_octorotor().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    let mut out = iso.new_result();
    let w = vec![1.5e5; 8];
    let mut actual = w.clone();
    actual[3] *= 0.5;
    let faulty = a.wrench(&actual);
    let healthy = a.wrench(&w);
    let mut monitor = FaultMonitor::new(&a, MonitorConfig::default()).unwrap();

    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for s in 0..2000 {
        let chi = if s % 2 == 0 { faulty } else { healthy };
        iso.isolate(&w, &chi, &mut out).unwrap();
        // Alternating evidence never holds for 0.3 s: no declaration, no rebuild.
        let declared = monitor.update(s as f64 * 1e-3, &chi, &w).unwrap();
        assert!(declared.is_none());
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations in the loop");

    // The counter does count: a declaration rebuilds the model and allocates.
    for s in 2000..3000 {
        monitor.update(s as f64 * 1e-3, &faulty, &w).unwrap();
    }
    assert_eq!(monitor.declarations().len(), 1);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > after);
}
