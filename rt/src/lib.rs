//! # pursuit-rt
//!
//! The real-time infrastructure every Pursuit process shares (the daemon, the
//! plants, the client's benches), apart from the programs that use it:
//!
//! | module | what |
//! |---|---|
//! | [`clock`] | `CLOCK_MONOTONIC` nanoseconds, the stamp of every message |
//! | [`timing`] | absolute-deadline periodic sleeper ([`timing::Periodic`]), the bare floor loop |
//! | [`rt`] | `mlockall`, `SCHED_FIFO`, CPU pinning and timer slack where permitted, with a report |
//! | [`cpus`] | the CPU layout (a CPU for the real-time thread, the rest for the others) and the keep-awake spinner |
//! | [`tick_pool`] | fixed block pool in front of the global allocator for the real-time thread |
//! | [`alloc_count`] | counting global allocator for allocation-free tests |
//! | [`handoff`] | wait-free latest-value slot between two threads |
//! | [`config`] | the one `[rt]` table of every process's config file; the TOML error locator |
//! | [`source`] | where TOML comes from: named sources (scenarios) with `KEY=VALUE` overrides, config files |
//! | [`errors`] | an error with its causes as one line, each said once |
//!
//! Rule for a real-time thread: nothing it calls per period allocates, locks, logs or
//! makes a syscall beyond the deadline sleep (and its IPC). `pursuitd`'s tests
//! `no_alloc_infra.rs` and `no_alloc_tick.rs` check the allocation part.

pub mod alloc_count;
pub mod clock;
pub mod config;
pub mod cpus;
pub mod errors;
pub mod handoff;
pub mod rt;
pub mod source;
pub mod tick_pool;
pub mod timing;
