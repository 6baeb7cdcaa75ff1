//! A counting global allocator for tests that prove code allocation-free.
//!
//! Install it in a test binary and count what a closure allocates on the *current
//! thread* only (a thread-local counter), so other threads (the test harness, a stats
//! thread) do not pollute the count:
//!
//! ```
//! use pursuit_rt::alloc_count::{CountingAlloc, count_allocs};
//! #[global_allocator]
//! static A: CountingAlloc = CountingAlloc;
//!
//! fn main() {
//!     let x = std::hint::black_box(2u64);
//!     assert_eq!(count_allocs(|| { std::hint::black_box(x + 1); }), 0);
//!     assert!(count_allocs(|| { std::hint::black_box(Box::new(x)); }) >= 1);
//! }
//! ```
//!
//! `unsafe` is denied workspace-wide; implementing `GlobalAlloc` cannot be done
//! without it, so this module (test support only: the daemon never installs it by
//! default) allows it for the forwarding impl.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    // Const-initialised and without a destructor: touching it from inside the
    // allocator never allocates and is valid during thread teardown.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, counting allocations (alloc, alloc_zeroed, realloc) per
/// thread. Frees are not counted.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAlloc;

fn bump() {
    // try_with: during thread teardown the slot may be gone; then just don't count.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged,
// so `System`'s guarantees hold; the counter update neither allocates nor unwinds.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: forwarded unchanged; the caller upholds `alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: forwarded unchanged; the caller upholds `alloc_zeroed`'s contract.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged; `ptr` came from `System` via the methods above.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: forwarded unchanged; `ptr` came from `System` via the methods above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made by the current thread so far (only meaningful when
/// [`CountingAlloc`] is the global allocator; otherwise always 0).
pub fn thread_allocs() -> usize {
    ALLOCS.try_with(Cell::get).unwrap_or(0)
}

/// Runs `f` and returns how many allocations the current thread made during it.
pub fn count_allocs(f: impl FnOnce()) -> usize {
    let before = thread_allocs();
    f();
    thread_allocs() - before
}

/// How many allocations the current thread makes while a `Vec` gets its first
/// element: at least 1 when [`CountingAlloc`] is the global allocator. A test
/// binary's control that its counter counts at all (so its zero counts can fail).
pub fn count_a_vec_push() -> usize {
    count_allocs(|| {
        let mut v: Vec<u64> = std::hint::black_box(Vec::new());
        v.push(std::hint::black_box(1));
        std::hint::black_box(&v);
    })
}
