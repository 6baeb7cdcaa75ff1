//! Start-up, the threads, and the clean stop (DESIGN.md "Threads and timing").
//!
//! ```text
//! main thread      start-up cleanup of dead nodes; spawns the threads below; waits
//!                  for a stop (Ctrl-C/SIGTERM, a Stop request, --duration, a failing
//!                  thread); joins; writes the statistics; removes shared memory
//! status thread    spawned 1st, SCHED_OTHER: stats drain, DaemonStatus, requests
//! planner thread   spawned 2nd, SCHED_OTHER: history, prediction, path choice
//! control thread   spawned last; rt::apply on itself only (mlock, SCHED_FIFO,
//!                  pinning, timer slack): the deadline loop
//! ```
//!
//! Threads inherit scheduling and affinity from their creator, so the helpers are
//! created by the main thread before the control thread raises its own priority.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use pursuit_interface::cleanup;
use pursuit_interface::summary::{DaemonSummary, LatencyUs, SummaryLatencies, SummaryRt};
use pursuit_interface::{RejectReason, ServiceNames, ValidationParams, iceoryx2_config, open_node};
use tracing::{info, warn};

use crate::DaemonError;
use crate::config::Settings;
use crate::control::{ControlLogic, ControlLoop, ControlParams};
use crate::planner::{PlannerSetup, run_planner_thread};
use crate::scenario::Algorithm;
use crate::shared::{Shared, event_channel};
use crate::stats::{Metric, StatsCollector, StatsConfig, StatsSummary, stats_channels};
use crate::status::{StatusSetup, run_status_thread};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::cpus::{ProcessLayout, Role};
use pursuit_rt::handoff::handoff;
use pursuit_rt::rt::{self, RtReport};
use pursuit_rt::timing::Periodic;

/// Name of the interval log written into the statistics directory.
pub const INTERVAL_LOG_FILE: &str = "pursuitd.hlog";
/// Name of the JSON summary written into the statistics directory.
pub use pursuit_interface::summary::SUMMARY_FILE;

/// What a run ended with.
#[derive(Debug)]
pub struct RunReport {
    /// The statistics at the end.
    pub summary: StatsSummary,
    /// Statistics files written.
    pub files: Vec<PathBuf>,
    /// What the real-time setup achieved.
    pub rt: Option<RtReport>,
    /// Shared-memory files removed on exit.
    pub shm_removed: Vec<String>,
}

fn spawn<T: Send + 'static>(
    name: &'static str,
    shared: &Arc<Shared>,
    f: impl FnOnce() -> Result<T, DaemonError> + Send + 'static,
) -> Result<JoinHandle<Result<T, DaemonError>>, DaemonError> {
    let shared = shared.clone();
    std::thread::Builder::new()
        .name(format!("pursuitd-{name}"))
        .spawn(move || {
            let r = f();
            if let Err(e) = &r {
                tracing::error!("{name} thread: {e}");
                shared.request_stop();
            }
            r
        })
        .map_err(|source| DaemonError::Spawn {
            thread: name,
            source,
        })
}

fn join<T>(name: &'static str, h: JoinHandle<Result<T, DaemonError>>) -> Result<T, DaemonError> {
    h.join()
        .map_err(|_| DaemonError::Panicked { thread: name })?
}

/// The control thread: ports, logic, real-time setup, the loop, the final hold.
fn control_thread(
    iox: Config,
    names: ServiceNames,
    settings: Settings,
    rt_config: rt::RtConfig,
    algorithm: Algorithm,
    logic_parts: (ControlParams, crate::shared::EventSink),
    plans: pursuit_rt::handoff::Reader<pursuit_core::pipeline::PlanOutcome>,
    sink: crate::stats::TickSink,
    shared: Arc<Shared>,
) -> Result<(), DaemonError> {
    let node = open_node::<ipc::Service>(&iox, "pursuitd-control")
        .map_err(|e| DaemonError::ipc("control thread", e))?;
    let (params, events) = logic_parts;
    let logic = ControlLogic::new(params, algorithm.guidance(), shared.clone(), events);
    let mut control = ControlLoop::new(node, &names, logic, plans, sink, shared.clone())
        .map_err(|e| DaemonError::ipc("control thread", e))?;
    let mut periodic = Periodic::new(settings.rate_hz)?;
    let report = rt::apply(&rt_config);
    let _ = shared.rt.set(report);
    // From here on the control thread's small allocations (iceoryx2's per-send box)
    // come from the fixed pool, not malloc; set-up above used malloc.
    pursuit_rt::tick_pool::enable_for_current_thread();
    control.run(&mut periodic);
    pursuit_rt::tick_pool::disable_for_current_thread();
    control.send_final_hold();
    Ok(())
}

/// Runs the daemon until `shared` asks for a stop (or `duration` passed).
pub fn run(
    settings: &Settings,
    algorithm: &Algorithm,
    duration: Option<Duration>,
    shared: Arc<Shared>,
) -> Result<RunReport, DaemonError> {
    let names = ServiceNames::new(&settings.prefix)?;
    let iox = iceoryx2_config(&names, settings.iceoryx2_config.as_deref())
        .map_err(|e| DaemonError::ipc("iceoryx2 config", e))?;
    let started_ns = monotonic_ns();
    // CPU layout first: every thread spawned below inherits the main thread's
    // affinity; the control thread then pins itself to its own CPUs.
    let layout = ProcessLayout::start(
        Role::Owner,
        &settings.cpus,
        &settings.process_cpus,
        settings.keep_awake,
    );
    let rt_config = layout.pin(&settings.rt);
    let c = cleanup::reclaim_dead_nodes(&iox, "pursuitd-cleanup")
        .map_err(|e| DaemonError::ipc("start-up cleanup", e))?;
    if c.cleaned > 0 || c.failed > 0 {
        info!(
            "start-up: cleaned up {} dead iceoryx2 node(s) of prefix {:?}, {} failed",
            c.cleaned, c.failed, settings.prefix
        );
    }
    let validation = ValidationParams::default();
    let (tick_sink, planner_sink, collector) = stats_channels(&StatsConfig::default())?;
    let (events_tx, events_rx) = event_channel();
    let (plan_tx, plan_rx) = handoff();

    let status = {
        let setup = StatusSetup {
            iceoryx2: iox.clone(),
            names: names.clone(),
            shared: shared.clone(),
            collector,
            events: events_rx,
            status_rate_hz: settings.status_rate_hz,
            rate_hz: settings.rate_hz,
            joints: algorithm.joints(),
            validation,
            started_ns,
        };
        spawn("status", &shared, move || run_status_thread(setup))?
    };
    let planner = {
        let setup = PlannerSetup {
            iceoryx2: iox.clone(),
            names: names.clone(),
            algorithm: algorithm.clone(),
            rate_hz: settings.planner_rate_hz,
            validation,
            plans: plan_tx,
            sink: planner_sink,
            shared: shared.clone(),
        };
        spawn("planner", &shared, move || run_planner_thread(setup))
    };
    let planner = match planner {
        Ok(h) => h,
        Err(e) => {
            shared.request_stop();
            let _ = join("status", status);
            return Err(e);
        }
    };
    let control = {
        let params = ControlParams {
            joints: algorithm.joints(),
            dt_s: 1.0 / settings.rate_hz,
            plant_timeout_ns: settings.plant_timeout_ns,
            observation_stale_ns: settings.observation_stale_ns,
            validation,
            source_id: std::process::id(),
            started_ns,
        };
        let (iox, names, settings, alg, sh, rt_config) = (
            iox.clone(),
            names.clone(),
            settings.clone(),
            algorithm.clone(),
            shared.clone(),
            rt_config.clone(),
        );
        spawn("control", &shared, move || {
            control_thread(
                iox,
                names,
                settings,
                rt_config,
                alg,
                (params, events_tx),
                plan_rx,
                tick_sink,
                sh,
            )
        })
    };
    let control = match control {
        Ok(h) => h,
        Err(e) => {
            shared.request_stop();
            let _ = join("planner", planner);
            let _ = join("status", status);
            return Err(e);
        }
    };
    info!(
        "pursuitd {} running: prefix {:?}, scenario {}, {} Hz, pid {}",
        env!("CARGO_PKG_VERSION"),
        settings.prefix,
        algorithm.name,
        settings.rate_hz,
        std::process::id()
    );

    let deadline = duration.map(|d| Instant::now() + d);
    while !shared.stopping() {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            info!("duration reached");
            shared.request_stop();
            break;
        }
        if control.is_finished() || planner.is_finished() || status.is_finished() {
            shared.request_stop();
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    info!("stopping");
    shared.request_stop();
    let control_result = join("control", control);
    drop(layout);
    let planner_result = join("planner", planner);
    let collector = join("status", status)?;
    control_result?;
    planner_result?;

    let summary = collector.summary();
    let rt = shared.rt.get().cloned();
    let files = match &settings.stats_dir {
        Some(dir) => write_stats(dir, &collector, &summary, settings, algorithm, &shared)?,
        None => Vec::new(),
    };
    let tidy = cleanup::last_one_out(&iox, &names);
    match &tidy.error {
        Some(_) => warn!("shared memory of prefix {:?}: {tidy}", settings.prefix),
        None => info!("shared memory: {tidy}"),
    }
    let shm_removed = tidy.removed;
    Ok(RunReport {
        summary,
        files,
        rt,
        shm_removed,
    })
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1000.0
}

/// The summary file's content: the [`StatsSummary`] figures in us, the counters and
/// the real-time flags.
pub fn daemon_summary(
    summary: &StatsSummary,
    settings: &Settings,
    algorithm: &Algorithm,
    shared: &Shared,
) -> DaemonSummary {
    use std::sync::atomic::Ordering::Relaxed;
    let latency = |m: Metric| {
        let s = summary.metric(m);
        LatencyUs {
            count: s.count,
            p50: us(s.p50_ns),
            p99: us(s.p99_ns),
            p999: us(s.p999_ns),
            max: us(s.max_ns),
            mean: s.mean_ns / 1000.0,
        }
    };
    let counts = shared.rejected_counts();
    let rt = shared.rt.get();
    DaemonSummary {
        scenario: algorithm.name.clone(),
        prefix: settings.prefix.clone(),
        pid: std::process::id(),
        rate_hz: settings.rate_hz,
        elapsed_s: summary.elapsed_s,
        ticks: shared.ticks.load(Relaxed),
        missed_deadlines: shared.missed_deadlines.load(Relaxed),
        tick_records: summary.ticks,
        dropped_tick_records: summary.dropped_tick_records,
        planner_runs: summary.planner_runs,
        saturated_values: summary.saturated_values,
        phase: shared.phase().name().to_owned(),
        path: shared.path.load(Relaxed),
        plant_losses: shared.plant_losses.load(Relaxed),
        scene_losses: shared.scene_losses.load(Relaxed),
        phase_transitions: shared.phase_transitions.load(Relaxed),
        error_count: shared.error_count.load(Relaxed),
        rejected: RejectReason::ALL
            .iter()
            .map(|r| (r.name().to_owned(), counts[r.index()]))
            .collect(),
        rt: SummaryRt {
            fifo: rt.is_some_and(|r| r.fifo),
            mlock: rt.is_some_and(|r| r.mlock),
            pinned: rt.is_some_and(|r| r.pinned),
            report: rt.map(ToString::to_string),
        },
        latency_us: SummaryLatencies {
            wake_lateness: latency(Metric::WakeLateness),
            tick_compute: latency(Metric::TickCompute),
            period: latency(Metric::Period),
            observation_age: latency(Metric::ObservationAge),
            observation_to_command: latency(Metric::ObservationToCommand),
            command_to_state: latency(Metric::CommandToState),
            planner_compute: latency(Metric::PlannerCompute),
        },
    }
}

fn write_stats(
    dir: &Path,
    collector: &StatsCollector,
    summary: &StatsSummary,
    settings: &Settings,
    algorithm: &Algorithm,
    shared: &Shared,
) -> Result<Vec<PathBuf>, DaemonError> {
    std::fs::create_dir_all(dir).map_err(|source| DaemonError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let log = dir.join(INTERVAL_LOG_FILE);
    collector.write_interval_log(&log)?;
    let mut files = vec![log];
    files.extend(collector.write_percentile_tables(dir)?);
    let path = dir.join(SUMMARY_FILE);
    let text = serde_json::to_string_pretty(&daemon_summary(summary, settings, algorithm, shared))
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    std::fs::write(&path, text + "\n").map_err(|source| DaemonError::Write {
        path: path.clone(),
        source,
    })?;
    files.push(path);
    Ok(files)
}
