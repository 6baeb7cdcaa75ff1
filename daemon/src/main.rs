//! `pursuitd`: the Pursuit real-time control daemon (see the library docs).

use std::alloc::System;
use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context;
use clap::Parser;
use pursuit_rt::errors::chain_text;
use pursuit_rt::tick_pool::{PoolAlloc, PoolStats};
use pursuitd::cli::Args;
use pursuitd::config::load_settings;
use pursuitd::scenario::{Algorithm, load_scenario};
use pursuitd::shared::Shared;

/// The system allocator behind a small block pool that the control thread draws
/// from, so a tick never calls malloc (iceoryx2 0.10 boxes a small `Rc` per send).
#[global_allocator]
static ALLOC: PoolAlloc<System> = PoolAlloc::new(System);

fn main() -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);
    let result = run();
    log_pool_stats();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Our errors already carry their cause in the text; add only causes
            // (anyhow contexts) not yet said.
            eprintln!("pursuitd: error: {}", chain_text(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

/// How the control thread's allocation pool was used; a miss means a tick fell back
/// to the system allocator because every pool block was taken.
fn log_pool_stats() {
    let p = ALLOC.stats();
    if p == (PoolStats {
        capacity: p.capacity,
        ..PoolStats::default()
    }) {
        return; // the control loop never ran (e.g. a refused config): nothing to say
    }
    tracing::info!(
        "control-thread allocation pool: {} blocks served, {} fell back (pool full), {} larger than a block (system allocator: iceoryx2 setting up a connection when a peer's port appeared or went); {} of {} in use, high-water {}",
        p.served,
        p.misses,
        p.oversize,
        p.in_use,
        p.capacity,
        p.high_water,
    );
    if p.misses > 0 {
        tracing::warn!(
            "allocation pool: {} allocation(s) of the control thread reached the system allocator because all {} blocks were taken",
            p.misses,
            p.capacity
        );
    }
}

fn run() -> anyhow::Result<()> {
    let args = Args::parse();
    let settings = load_settings(args.config.as_deref(), &args.overrides())?;
    let duration = args.duration()?;
    let scenario = load_scenario(&args.scenario, &scenario_overrides(&args.set)?)?;
    let algorithm = Algorithm::from_scenario(&scenario, 1.0 / settings.rate_hz)?;
    let shared = Arc::new(Shared::default());
    let on_signal = shared.clone();
    ctrlc::set_handler(move || on_signal.request_stop())
        .context("installing the SIGINT/SIGTERM handler")?;
    let report = pursuitd::daemon::run(&settings, &algorithm, duration, shared)?;
    let s = &report.summary;
    let tc = s.metric(pursuitd::stats::Metric::TickCompute);
    let wl = s.metric(pursuitd::stats::Metric::WakeLateness);
    tracing::info!(
        "stopped after {} ticks, {} missed deadlines; tick compute p50 {:.1} us p99 {:.1} us; wake lateness p50 {:.1} us p99 {:.1} us",
        s.ticks,
        s.missed_deadlines,
        tc.p50_ns as f64 / 1e3,
        tc.p99_ns as f64 / 1e3,
        wl.p50_ns as f64 / 1e3,
        wl.p99_ns as f64 / 1e3,
    );
    for f in &report.files {
        tracing::info!("wrote {}", f.display());
    }
    Ok(())
}

/// `--set KEY=VALUE` arguments as scenario overrides.
fn scenario_overrides(
    args: &[String],
) -> Result<Vec<pursuit_core::scenario::Override>, pursuit_core::scenario::OverrideError> {
    args.iter()
        .map(|a| pursuit_core::scenario::Override::parse(a))
        .collect()
}
