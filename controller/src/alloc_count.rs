//! A counting global allocator, so tests and the benchmark can prove the step allocates nothing.
//!
//! Install it in a binary or test with
//! `#[global_allocator] static A: CountingAllocator = CountingAllocator;`. Counts are kept per
//! thread, so other threads (a test harness, a logger) do not show up in a measurement.

#![allow(
    unsafe_code,
    reason = "a global allocator is an unsafe trait; it forwards to System unchanged"
)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

std::thread_local! {
    // `const` initialisation: reading it never allocates, which the allocator relies on.
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting allocations (alloc, alloc_zeroed, realloc) per thread.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAllocator;

fn bump() {
    // During thread teardown the slot may be gone; such allocations are not the step's.
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged, so the
// `GlobalAlloc` contract holds exactly as it does for `System`; the count has no effect on
// the memory returned.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: the caller upholds `alloc`'s contract, which `System::alloc` shares.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, i.e. from `System`, with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: as for `dealloc`; `new_size` is the caller's, checked by its contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made so far by this thread through [`CountingAllocator`].
pub fn thread_allocations() -> u64 {
    COUNT.try_with(Cell::get).unwrap_or(0)
}

/// Whether [`CountingAllocator`] is this program's global allocator (probed with one box).
pub fn is_installed() -> bool {
    let before = thread_allocations();
    let b = std::hint::black_box(std::boxed::Box::new(0u64));
    drop(b);
    thread_allocations() > before
}
