//! A small fixed block pool in front of the global allocator, for the control thread.
//!
//! Why: the control tick allocates nothing of its own, but iceoryx2 0.10's
//! `Publisher` boxes a 48-byte `Rc` per send (`send_copy` -> `loan_uninit` ->
//! `SampleMutUninit::new` -> `ChunkMutSharedState::new`) and frees it when the sample
//! is sent. [`PoolAlloc`] serves such small, short-lived allocations of *enabled*
//! threads from a static array of [`BLOCKS`] blocks of [`BLOCK`] bytes, so the
//! control thread never calls into the system allocator (malloc) during a tick:
//!
//! ```
//! use pursuit_rt::tick_pool::{PoolAlloc, enable_for_current_thread};
//! #[global_allocator]
//! static ALLOC: PoolAlloc<std::alloc::System> = PoolAlloc::new(std::alloc::System);
//!
//! fn main() {
//!     enable_for_current_thread(); // first thing on the control thread
//!     let before = ALLOC.stats();
//!     let small = std::hint::black_box(Box::new([0u8; 48])); // from the pool
//!     assert_eq!(ALLOC.stats().served, before.served + 1);
//!     drop(small); // back to the pool
//!     assert_eq!(ALLOC.stats().in_use, before.in_use);
//! }
//! ```
//!
//! Rules:
//! - `alloc`/`alloc_zeroed` on an enabled thread with `size <= BLOCK` and
//!   `align <= BLOCK` take a free block (lock-free: one CAS on a 64-bit bitmap);
//!   everything else, and an enabled request when every block is taken (a *miss*,
//!   counted), goes to the inner allocator.
//! - `dealloc` of a pointer inside the pool releases its block (one `fetch_or`), from
//!   any thread; other pointers go to the inner allocator.
//! - `realloc` moves blocks into or out of the pool as needed (see the impl).
//!
//! The pool is part of the [`PoolAlloc`] value: a block points into it, so a
//! `PoolAlloc` must stay in place while any of its blocks is allocated (install it as
//! a `static`, which cannot move). With the pool installed, [`PoolAlloc::stats`] says
//! how it was used; enabling a thread in a binary that does not install it is
//! harmless (no allocator reads the flag).
//!
//! Composes with [`crate::alloc_count::CountingAlloc`]: as
//! `PoolAlloc<CountingAlloc>` the counter sees exactly the allocations the pool did
//! not serve, i.e. those that reach the system allocator.
//!
//! `unsafe` is denied workspace-wide; a `GlobalAlloc` cannot be written without it,
//! so this module allows it. Every unsafe block says why it is sound.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout};
use std::cell::{Cell, UnsafeCell};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Bytes per block (and the blocks' alignment). 64 covers iceoryx2 0.10's 48-byte
/// `Rc` per send with room to spare, and is a cache line on x86-64 and most
/// aarch64, so two blocks never share a line (no false sharing between a block the
/// control thread writes and one another thread frees).
pub const BLOCK: usize = 64;

/// Number of blocks. One tick needs one block at a time (each `Rc` is freed when its
/// sample is sent); 64 leaves ample slack for a few allocations alive at once, and
/// is exactly one `AtomicU64` bitmap, so taking and releasing a block stays a single
/// atomic operation. The whole pool is 64 * 64 B = 4 KiB of static memory.
pub const BLOCKS: usize = 64;

/// Bytes in the pool.
pub const POOL_BYTES: usize = BLOCK * BLOCKS;

const _: () = assert!(
    BLOCKS >= 1 && BLOCKS <= 64,
    "one u64 bitmap holds the blocks"
);
const _: () = assert!(BLOCK.is_power_of_two());

/// The bitmap with every block free (bit `i` set = block `i` free).
const ALL_FREE: u64 = if BLOCKS == 64 {
    u64::MAX
} else {
    (1u64 << BLOCKS) - 1
};

/// The pool's memory, aligned to a block.
#[repr(C, align(64))]
struct Storage(UnsafeCell<[u8; POOL_BYTES]>);

const _: () = assert!(std::mem::align_of::<Storage>() >= BLOCK);

thread_local! {
    // Const-initialised, `Cell<bool>` has no destructor: reading it from inside the
    // allocator never allocates (no lazy init) and stays valid during thread
    // teardown; `try_with` covers the case where the slot is already gone.
    static ENABLED: Cell<bool> = const { Cell::new(false) };
}

/// Makes the current thread draw small allocations from the pool (when the
/// process's global allocator is a [`PoolAlloc`]).
pub fn enable_for_current_thread() {
    let _ = ENABLED.try_with(|e| e.set(true));
}

/// Makes the current thread allocate from the inner allocator only (the default).
/// Blocks it already holds stay valid and are returned on free as usual.
pub fn disable_for_current_thread() {
    let _ = ENABLED.try_with(|e| e.set(false));
}

/// Whether the current thread draws from the pool.
pub fn is_enabled_for_current_thread() -> bool {
    ENABLED.try_with(Cell::get).unwrap_or(false)
}

/// Enables the pool for the current thread until dropped, then restores the previous
/// setting. Not `Send`: it belongs to the thread that made it.
#[must_use = "the pool is disabled again when the guard is dropped"]
#[derive(Debug)]
pub struct PoolScope {
    previous: bool,
    _thread_bound: PhantomData<*const ()>,
}

/// See [`PoolScope`].
pub fn enabled_scope() -> PoolScope {
    let previous = is_enabled_for_current_thread();
    enable_for_current_thread();
    PoolScope {
        previous,
        _thread_bound: PhantomData,
    }
}

impl Drop for PoolScope {
    fn drop(&mut self) {
        let previous = self.previous;
        let _ = ENABLED.try_with(|e| e.set(previous));
    }
}

/// How the pool was used since start (all counts from relaxed atomics: a consistent
/// snapshot only when no thread is allocating meanwhile).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoolStats {
    /// Allocations (including reallocs moved into the pool) served by a pool block.
    pub served: u64,
    /// Allocations on an enabled thread that fitted a block but found every block
    /// taken, so went to the inner allocator. Non-zero means the pool is too small
    /// for what the enabled threads keep alive.
    pub misses: u64,
    /// Allocations on an enabled thread too large (or too aligned) for a block, so
    /// went to the inner allocator (expected during set-up, not per tick).
    pub oversize: u64,
    /// Blocks allocated now.
    pub in_use: usize,
    /// Most blocks allocated at once.
    pub high_water: usize,
    /// Blocks in the pool ([`BLOCKS`]).
    pub capacity: usize,
}

/// A global allocator that serves small allocations of enabled threads from a fixed
/// pool and everything else from `inner` (see the module docs).
#[derive(Debug)]
pub struct PoolAlloc<A: GlobalAlloc> {
    inner: A,
    pool: Storage,
    /// Bit `i` set = block `i` free.
    free: AtomicU64,
    served: AtomicU64,
    misses: AtomicU64,
    oversize: AtomicU64,
    high_water: AtomicUsize,
}

impl std::fmt::Debug for Storage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Storage({POOL_BYTES} bytes)")
    }
}

// SAFETY: the only non-`Sync` part is the pool memory (`UnsafeCell`). Each block is
// handed to at most one owner at a time: a block is taken by clearing its bit with a
// successful CAS (only one thread can clear a set bit) and is touched only by that
// owner until `dealloc` sets the bit again (Release, paired with the next taker's
// Acquire). `PoolAlloc` itself never reads or writes block contents except on behalf
// of the owner (zeroing in `alloc_zeroed`, copying in `realloc`). The inner allocator
// must be `Sync` itself.
unsafe impl<A: GlobalAlloc + Sync> Sync for PoolAlloc<A> {}

impl<A: GlobalAlloc> PoolAlloc<A> {
    /// A pool (every block free) in front of `inner`.
    pub const fn new(inner: A) -> Self {
        Self {
            inner,
            pool: Storage(UnsafeCell::new([0; POOL_BYTES])),
            free: AtomicU64::new(ALL_FREE),
            served: AtomicU64::new(0),
            misses: AtomicU64::new(0),
            oversize: AtomicU64::new(0),
            high_water: AtomicUsize::new(0),
        }
    }

    /// How the pool was used so far.
    pub fn stats(&self) -> PoolStats {
        PoolStats {
            served: self.served.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            oversize: self.oversize.load(Ordering::Relaxed),
            in_use: BLOCKS - self.free.load(Ordering::Relaxed).count_ones() as usize,
            high_water: self.high_water.load(Ordering::Relaxed),
            capacity: BLOCKS,
        }
    }

    fn base(&self) -> *mut u8 {
        self.pool.0.get().cast::<u8>()
    }

    /// The block index of `ptr` if it points into the pool.
    fn block_of(&self, ptr: *mut u8) -> Option<usize> {
        let offset = (ptr as usize).wrapping_sub(self.base() as usize);
        (offset < POOL_BYTES).then_some(offset / BLOCK)
    }

    /// Whether `layout` fits a block.
    fn fits(layout: &Layout) -> bool {
        layout.size() <= BLOCK && layout.align() <= BLOCK
    }

    /// Takes a free block (lowest free bit) or `None` when all are taken. Lock-free:
    /// the loop retries only when another thread changed the bitmap in between.
    fn take(&self) -> Option<*mut u8> {
        let mut current = self.free.load(Ordering::Relaxed);
        loop {
            if current == 0 {
                return None;
            }
            let index = current.trailing_zeros() as usize;
            let next = current & !(1u64 << index);
            match self.free.compare_exchange_weak(
                current,
                next,
                Ordering::Acquire,
                Ordering::Relaxed,
            ) {
                Ok(_) => {
                    let in_use = BLOCKS - next.count_ones() as usize;
                    // A plain load first: the read-modify-write only when the mark
                    // actually rises (rarely), keeping the common path to one RMW
                    // plus the `served` count.
                    if in_use > self.high_water.load(Ordering::Relaxed) {
                        self.high_water.fetch_max(in_use, Ordering::Relaxed);
                    }
                    self.served.fetch_add(1, Ordering::Relaxed);
                    // `index < BLOCKS`, so the offset stays inside the pool:
                    // `wrapping_add` is exact here and needs no unsafe.
                    return Some(self.base().wrapping_add(index * BLOCK));
                }
                Err(actual) => current = actual,
            }
        }
    }

    /// Returns block `index` to the pool.
    fn release(&self, index: usize) {
        let bit = 1u64 << index;
        let before = self.free.fetch_or(bit, Ordering::Release);
        debug_assert!(before & bit == 0, "pool block {index} freed twice");
    }

    /// A pool block for `layout` if the current thread is enabled and one fits and is
    /// free; counts the misses and oversize requests of enabled threads.
    fn try_pool(&self, layout: &Layout) -> Option<*mut u8> {
        if !is_enabled_for_current_thread() {
            return None;
        }
        if !Self::fits(layout) {
            self.oversize.fetch_add(1, Ordering::Relaxed);
            return None;
        }
        let block = self.take();
        if block.is_none() {
            self.misses.fetch_add(1, Ordering::Relaxed);
        }
        block
    }
}

// SAFETY: pool blocks are `BLOCK`-aligned (the storage is, and blocks start at
// multiples of `BLOCK`), `BLOCK` bytes long, inside the pool, and owned exclusively
// between `take` and `release` (see the `Sync` impl), so they satisfy any layout with
// `size <= BLOCK && align <= BLOCK`, which is all they are given for. Every other
// request is forwarded unchanged to `inner`, whose pointers never lie inside the pool
// (the pool is memory this value owns), so `dealloc`/`realloc` route each pointer
// back to the allocator that made it. Nothing here allocates or unwinds (atomics, a
// const thread-local read, `try_with`).
unsafe impl<A: GlobalAlloc> GlobalAlloc for PoolAlloc<A> {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        match self.try_pool(&layout) {
            Some(block) => block,
            // SAFETY: forwarded unchanged; the caller upholds `alloc`'s contract.
            None => unsafe { self.inner.alloc(layout) },
        }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        match self.try_pool(&layout) {
            Some(block) => {
                // SAFETY: `block` is a fresh pool block we own, at least
                // `layout.size()` (<= BLOCK) bytes long, valid for writes.
                unsafe { block.write_bytes(0, layout.size()) };
                block
            }
            // SAFETY: forwarded unchanged; the caller upholds the contract.
            None => unsafe { self.inner.alloc_zeroed(layout) },
        }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        match self.block_of(ptr) {
            Some(index) => self.release(index),
            // SAFETY: not a pool pointer, so it came from `inner` (see above) with
            // this layout; forwarded unchanged.
            None => unsafe { self.inner.dealloc(ptr, layout) },
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let new_fits = new_size <= BLOCK && layout.align() <= BLOCK;
        if let Some(index) = self.block_of(ptr) {
            if new_fits {
                // The block already holds `BLOCK` bytes: grow or shrink in place.
                return ptr;
            }
            // Out of the pool: a new block from `inner` (new_size > BLOCK).
            // SAFETY: the caller guarantees `new_size`, rounded up to `align`, does
            // not overflow isize, so this layout is valid.
            let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
            // SAFETY: non-zero size (new_size > BLOCK).
            let new = unsafe { self.inner.alloc(new_layout) };
            if !new.is_null() {
                // SAFETY: `ptr` holds `layout.size()` (<= BLOCK < new_size) valid
                // bytes, `new` has room for `new_size`; distinct allocations, so no
                // overlap.
                unsafe { std::ptr::copy_nonoverlapping(ptr, new, layout.size()) };
                self.release(index);
            }
            // On failure the old block stays allocated, as `realloc` requires.
            return new;
        }
        if new_fits {
            // Into the pool, if this thread is enabled and a block is free.
            // SAFETY: valid layout, as above (new_size <= BLOCK); non-zero per the
            // caller's contract.
            let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
            if let Some(block) = self.try_pool(&new_layout) {
                // SAFETY: `ptr` is valid for `layout.size()` bytes, `block` for
                // BLOCK >= new_size; distinct allocations.
                unsafe {
                    std::ptr::copy_nonoverlapping(ptr, block, layout.size().min(new_size));
                    self.inner.dealloc(ptr, layout);
                }
                return block;
            }
        } else if is_enabled_for_current_thread() {
            self.oversize.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: not a pool pointer, so from `inner` with `layout`; forwarded
        // unchanged.
        unsafe { self.inner.realloc(ptr, layout, new_size) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alloc_count::{CountingAlloc, count_allocs};
    use std::alloc::System;

    fn layout(size: usize, align: usize) -> Layout {
        Layout::from_size_align(size, align).expect("layout")
    }

    fn in_pool<A: GlobalAlloc>(p: &PoolAlloc<A>, ptr: *mut u8) -> bool {
        p.block_of(ptr).is_some()
    }

    // SAFETY (all tests): the pools are locals that are not moved while blocks are
    // out, every pointer is freed once with the layout it was allocated with, and
    // byte accesses stay within the allocated sizes.

    #[test]
    fn blocks_are_distinct_aligned_and_exhaustion_falls_back() {
        let p = PoolAlloc::new(System);
        let _on = enabled_scope();
        let l = layout(48, 8);
        let mut ptrs = Vec::with_capacity(BLOCKS + 3);
        for i in 0..BLOCKS + 3 {
            // SAFETY: see above.
            let ptr = unsafe { p.alloc(l) };
            assert!(!ptr.is_null());
            assert_eq!(in_pool(&p, ptr), i < BLOCKS, "allocation {i}");
            // SAFETY: 48 bytes valid for writes.
            unsafe { ptr.write_bytes(i as u8, 48) };
            ptrs.push(ptr);
        }
        let mut starts: Vec<usize> = ptrs[..BLOCKS].iter().map(|&x| x as usize).collect();
        assert!(starts.iter().all(|a| a % BLOCK == 0), "aligned to {BLOCK}");
        starts.sort_unstable();
        assert!(
            starts.windows(2).all(|w| w[1] - w[0] >= BLOCK),
            "blocks overlap"
        );
        // Nobody overwrote anybody.
        for (i, &ptr) in ptrs.iter().enumerate() {
            // SAFETY: 48 initialised bytes.
            let bytes = unsafe { std::slice::from_raw_parts(ptr, 48) };
            assert!(bytes.iter().all(|&b| b == i as u8), "allocation {i}");
        }
        let s = p.stats();
        assert_eq!((s.served, s.misses, s.in_use), (BLOCKS as u64, 3, BLOCKS));
        assert_eq!(s.high_water, BLOCKS);
        for ptr in ptrs {
            // SAFETY: see above.
            unsafe { p.dealloc(ptr, l) };
        }
        let s = p.stats();
        assert_eq!((s.in_use, s.high_water), (0, BLOCKS));
        // Every block is usable again.
        // SAFETY: see above.
        let again = unsafe { p.alloc(l) };
        assert!(in_pool(&p, again));
        // SAFETY: see above.
        unsafe { p.dealloc(again, l) };
    }

    #[test]
    fn too_large_or_too_aligned_goes_to_inner_and_zeroed_is_zeroed() {
        let p = PoolAlloc::new(System);
        let _on = enabled_scope();
        for l in [layout(BLOCK + 1, 8), layout(16, 2 * BLOCK)] {
            // SAFETY: see above.
            let ptr = unsafe { p.alloc(l) };
            assert!(!ptr.is_null() && !in_pool(&p, ptr), "{l:?}");
            assert_eq!(ptr as usize % l.align(), 0);
            // SAFETY: see above.
            unsafe { p.dealloc(ptr, l) };
        }
        assert_eq!(p.stats().oversize, 2);
        // Dirty a block, free it, and ask for a zeroed one: the same block, zeroed.
        let l = layout(BLOCK, BLOCK);
        // SAFETY: see above.
        unsafe {
            let a = p.alloc(l);
            a.write_bytes(0xAB, BLOCK);
            p.dealloc(a, l);
            let z = p.alloc_zeroed(l);
            assert_eq!(z, a, "lowest free block again");
            assert!(std::slice::from_raw_parts(z, BLOCK).iter().all(|&b| b == 0));
            p.dealloc(z, l);
        }
    }

    #[test]
    fn disabled_threads_never_get_pool_blocks() {
        let p = PoolAlloc::new(System);
        assert!(!is_enabled_for_current_thread(), "off by default");
        let l = layout(8, 8);
        let outside = std::thread::scope(|s| {
            s.spawn(|| {
                // SAFETY: see above.
                let ptrs: Vec<_> = (0..10).map(|_| unsafe { p.alloc(l) }).collect();
                let outside = ptrs.iter().all(|&x| !in_pool(&p, x));
                // SAFETY: see above.
                ptrs.into_iter().for_each(|x| unsafe { p.dealloc(x, l) });
                outside
            })
            .join()
            .expect("thread")
        });
        assert!(outside);
        {
            let _on = enabled_scope();
            // SAFETY: see above.
            let x = unsafe { p.alloc(l) };
            assert!(in_pool(&p, x));
            // SAFETY: see above.
            unsafe { p.dealloc(x, l) };
        }
        assert!(!is_enabled_for_current_thread(), "the guard restores");
        // SAFETY: see above.
        let y = unsafe { p.alloc(l) };
        assert!(!in_pool(&p, y));
        // SAFETY: see above.
        unsafe { p.dealloc(y, l) };
        let s = p.stats();
        assert_eq!((s.served, s.misses, s.oversize, s.in_use), (1, 0, 0, 0));
    }

    #[test]
    fn dealloc_from_another_thread_returns_the_block() {
        let p = PoolAlloc::new(System);
        let l = layout(48, 16);
        let addr = {
            let _on = enabled_scope();
            // SAFETY: see above.
            let ptr = unsafe { p.alloc(l) };
            assert!(in_pool(&p, ptr));
            ptr as usize
        };
        assert_eq!(p.stats().in_use, 1);
        std::thread::scope(|s| {
            s.spawn(|| {
                // Disabled thread: still returns the block to the pool.
                // SAFETY: see above (the block is handed over to this thread).
                unsafe { p.dealloc(addr as *mut u8, l) };
            });
        });
        assert_eq!(p.stats().in_use, 0);
    }

    #[test]
    fn concurrent_enabled_threads_never_share_a_block() {
        let p = PoolAlloc::new(System);
        let l = layout(32, 8);
        std::thread::scope(|s| {
            for t in 0..4u8 {
                let p = &p;
                s.spawn(move || {
                    let _on = enabled_scope();
                    for _ in 0..2000 {
                        // SAFETY: see above.
                        unsafe {
                            let x = p.alloc(l);
                            x.write_bytes(t, 32);
                            std::hint::black_box(x);
                            let ok = std::slice::from_raw_parts(x, 32).iter().all(|&b| b == t);
                            assert!(ok, "block shared between threads");
                            p.dealloc(x, l);
                        }
                    }
                });
            }
        });
        let s = p.stats();
        assert_eq!(s.in_use, 0);
        assert_eq!(s.served + s.misses, 8000);
        assert!(s.high_water <= 4);
        assert_eq!(
            s.misses, 0,
            "4 threads holding one block each never exhaust 64"
        );
    }

    #[test]
    fn realloc_into_and_out_of_the_pool_keeps_the_bytes() {
        let p = PoolAlloc::new(System);
        let _on = enabled_scope();
        // SAFETY: see above.
        unsafe {
            // Inner, 200 bytes -> shrink to 40: moves into the pool.
            let big = layout(200, 8);
            let a = p.alloc(big);
            assert!(!in_pool(&p, a));
            for i in 0..200 {
                a.add(i).write(i as u8);
            }
            let b = p.realloc(a, big, 40);
            assert!(in_pool(&p, b), "moved into the pool");
            assert!((0..40).all(|i| b.add(i).read() == i as u8));
            // Within the block: in place.
            let c = p.realloc(b, layout(40, 8), BLOCK);
            assert_eq!(c, b);
            for i in 40..BLOCK {
                c.add(i).write(i as u8);
            }
            // Out of the pool: 300 bytes from inner, the 64 kept, the block freed.
            let d = p.realloc(c, layout(BLOCK, 8), 300);
            assert!(!in_pool(&p, d), "moved out of the pool");
            assert!((0..BLOCK).all(|i| d.add(i).read() == i as u8));
            assert_eq!(p.stats().in_use, 0);
            p.dealloc(d, layout(300, 8));
        }
        // A disabled thread's realloc to a small size stays with inner.
        disable_for_current_thread();
        // SAFETY: see above.
        unsafe {
            let a = p.alloc(layout(100, 8));
            let b = p.realloc(a, layout(100, 8), 10);
            assert!(!in_pool(&p, b));
            p.dealloc(b, layout(10, 8));
        }
    }

    #[test]
    fn over_a_counting_allocator_only_unserved_allocations_are_counted() {
        let p = PoolAlloc::new(CountingAlloc);
        let l = layout(48, 8);
        let mut held = Vec::with_capacity(BLOCKS + 2);
        // CountingAlloc counts the current thread's calls that reach it.
        let on = count_allocs(|| {
            let _on = enabled_scope();
            for _ in 0..BLOCKS + 2 {
                // SAFETY: see above.
                held.push(unsafe { p.alloc(l) });
            }
        });
        assert_eq!(on, 2, "only the two misses reach the counting allocator");
        let off = count_allocs(|| {
            // SAFETY: see above.
            let x = unsafe { p.alloc(l) };
            held.push(x);
        });
        assert_eq!(off, 1, "a disabled thread always reaches it");
        for x in held {
            // SAFETY: see above.
            unsafe { p.dealloc(x, l) };
        }
        assert_eq!(p.stats().in_use, 0);
    }
}
