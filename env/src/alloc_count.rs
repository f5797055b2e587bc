//! A heap-allocation counter for the "allocates nothing" tests of this crate and the main one.
//! A test binary installs it with
//! `#[global_allocator] static GLOBAL: CountingAllocator = CountingAllocator;` and reads
//! [`allocations_on_this_thread`] before and after the code under test.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    // Counted per thread: the code under test runs on the test's thread, while the harness's own
    // thread may allocate at any time (it did, 4 times, on a loaded machine).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, counting each allocation on the thread that makes it.
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to `System`; the counter is a const-initialised
// thread-local `Cell`, which neither allocates nor panics (`try_with` during thread teardown).
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Heap allocations made so far on the calling thread (0 unless [`CountingAllocator`] is the
/// global allocator).
pub fn allocations_on_this_thread() -> usize {
    ALLOCATIONS.with(Cell::get)
}
