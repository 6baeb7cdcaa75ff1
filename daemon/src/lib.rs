//! # pursuitd
//!
//! The Pursuit daemon as a library (`docs/architecture.md`, "daemon"), built on the
//! real-time infrastructure of `pursuit-rt` (clock, timing, real-time setup, CPU
//! layout, the tick's allocation pool, the plan hand-off):
//!
//! | module | what |
//! |---|---|
//! | [`stats`] | the measured figures: wait-free rings in, HdrHistograms out |
//! | [`cli`], [`config`] | command line and `config/daemon.toml` |
//! | [`scenario`] | the algorithm's parameters from a scenario |
//! | [`control`] | the control thread: [`control::ControlLoop::tick`], watchdogs |
//! | [`planner`] | the planner thread |
//! | [`status`] | the stats/status thread: histograms, `DaemonStatus`, requests |
//! | [`shared`] | atomics and events shared by the threads |
//! | [`discover`] | finding the plant, fitting the arm model to its description |
//! | [`daemon`] | start-up, threads, clean stop, files on exit |
//!
//! Rule for the control thread: nothing it calls per tick allocates, locks, logs or
//! makes a syscall beyond the deadline sleep (and the IPC receive/send). The test
//! `tests/no_alloc_infra.rs` checks the allocation part for the infrastructure,
//! `tests/no_alloc_tick.rs` for a whole control tick with real iceoryx2 ports.

pub mod claim;
pub mod cli;
pub mod config;
pub mod control;
pub mod daemon;
pub mod discover;
mod error;
pub mod planner;
pub mod scenario;
pub mod shared;
pub mod stats;
pub mod status;

pub use error::DaemonError;
