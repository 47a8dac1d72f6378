//! A global allocator that counts allocations (and reallocations), shared by the
//! no-allocation tests. Each test binary installs it itself:
//!
//! ```ignore
//! #[path = "support/counting_allocator.rs"]
//! mod counting_allocator;
//! #[global_allocator]
//! static GLOBAL: counting_allocator::Counting = counting_allocator::Counting;
//! ```
//!
//! Allocations are counted **per thread**: [`ALLOCATIONS`]`.load(..)` is the number made
//! so far by the calling thread, so the test harness's own threads (its main thread
//! reporting a slow test under load, say) are never counted against the code measured.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::Ordering;

/// Wraps the system allocator and counts every `alloc` and `realloc`, per thread.
pub struct Counting;

thread_local! {
    // `const` and without a destructor: reading it never allocates.
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

/// The calling thread's allocation count (`ALLOCATIONS.load(Ordering::SeqCst)`).
pub struct ThreadAllocations;

impl ThreadAllocations {
    /// Allocations and reallocations made so far by the calling thread (the ordering is
    /// accepted for the callers' `AtomicUsize`-style reads; a thread-local needs none).
    pub fn load(&self, _ordering: Ordering) -> usize {
        COUNT.try_with(Cell::get).unwrap_or(0)
    }
}

/// Allocations so far, of the calling thread.
pub static ALLOCATIONS: ThreadAllocations = ThreadAllocations;

fn count() {
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
