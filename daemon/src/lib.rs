//! # pursuitd
//!
//! The Pursuit daemon as a library (see `shared/DESIGN.md`, "Threads and timing in
//! `pursuitd`"). This part holds the real-time infrastructure the control loop is
//! built on:
//!
//! | module | what |
//! |---|---|
//! | [`clock`] | `CLOCK_MONOTONIC` nanoseconds, the stamp used everywhere |
//! | [`timing`] | absolute-deadline periodic sleeper, the bare floor loop |
//! | [`rt`] | `mlockall`, `SCHED_FIFO`, CPU pinning where permitted, with a report |
//! | [`stats`] | the measured figures: wait-free rings in, HdrHistograms out |
//! | [`handoff`] | wait-free latest-value slot (planner -> control thread) |
//! | [`alloc_count`] | counting global allocator for allocation-free tests |
//!
//! Rule for the control thread: nothing it calls per tick allocates, locks, logs or
//! makes a syscall beyond the deadline sleep (and the IPC receive/send). The test
//! `tests/no_alloc_infra.rs` checks the allocation part for everything here.

pub mod alloc_count;
pub mod clock;
pub mod handoff;
pub mod rt;
pub mod stats;
pub mod timing;
