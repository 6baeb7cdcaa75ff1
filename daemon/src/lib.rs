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
//! | [`tick_pool`] | fixed block pool in front of the global allocator for the control thread |
//!
//! and the daemon built on it:
//!
//! | module | what |
//! |---|---|
//! | [`cli`], [`config`] | command line and `config/daemon.toml` |
//! | [`scenario`] | the algorithm's parameters from a scenario |
//! | [`control`] | the control thread: [`control::ControlLoop::tick`], watchdogs |
//! | [`planner`] | the planner thread |
//! | [`status`] | the stats/status thread: histograms, `DaemonStatus`, requests |
//! | [`shared`] | atomics and events shared by the threads |
//! | [`cleanup`] | dead-node cleanup, shared memory removal on exit |
//! | [`daemon`] | start-up, threads, clean stop, files on exit |
//!
//! Rule for the control thread: nothing it calls per tick allocates, locks, logs or
//! makes a syscall beyond the deadline sleep (and the IPC receive/send). The test
//! `tests/no_alloc_infra.rs` checks the allocation part for the infrastructure,
//! `tests/no_alloc_tick.rs` for a whole control tick with real iceoryx2 ports.

pub mod alloc_count;
pub mod cleanup;
pub mod cli;
pub mod clock;
pub mod config;
pub mod control;
pub mod cpus;
pub mod daemon;
mod error;
pub mod handoff;
pub mod planner;
pub mod rt;
pub mod scenario;
pub mod shared;
pub mod stats;
pub mod status;
pub mod tick_pool;
pub mod timing;

pub use error::DaemonError;
