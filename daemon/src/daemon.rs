//! Start-up, the threads, and the clean stop (docs/architecture.md, "daemon").
//!
//! ```text
//! main thread      start-up cleanup of dead nodes; spawns the status thread; finds
//!                  the plant and fits the arm model to it (`discover`); spawns the
//!                  other threads; waits for a stop (Ctrl-C/SIGTERM, a Stop request,
//!                  --duration, a failing thread); joins; writes the statistics;
//!                  removes shared memory
//! status thread    spawned 1st, SCHED_OTHER: stats drain, DaemonStatus, requests
//! planner thread   spawned 2nd (once the plant is found), SCHED_OTHER: history,
//!                  prediction, path choice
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
use crate::claim::Claim;
use crate::config::Settings;
use crate::control::{ControlLogic, ControlLoop, ControlParams};
use crate::discover::{Search, find_plant};
use crate::planner::{PlannerSetup, run_planner_thread};
use crate::scenario::Algorithm;
use crate::shared::{EventSink, Shared, event_channel};
use crate::stats::{Metric, StatsCollector, StatsConfig, StatsSummary, TickSink, stats_channels};
use crate::status::{StatusSetup, run_status_thread};
use pursuit_core::pipeline::PlanOutcome;
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::cpus::{ProcessLayout, Role};
use pursuit_rt::handoff::{self, handoff};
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

/// What the control thread needs.
struct ControlSetup {
    iceoryx2: Config,
    names: ServiceNames,
    rate_hz: f64,
    rt: rt::RtConfig,
    algorithm: Algorithm,
    params: ControlParams,
    events: EventSink,
    plans: handoff::Reader<PlanOutcome>,
    sink: TickSink,
    shared: Arc<Shared>,
}

/// The control thread: ports, logic, real-time setup, the loop, the final hold.
fn control_thread(s: ControlSetup) -> Result<(), DaemonError> {
    let node = open_node::<ipc::Service>(&s.iceoryx2, "pursuitd-control")
        .map_err(|e| DaemonError::ipc("control thread", e))?;
    let logic = ControlLogic::new(s.params, s.algorithm.guidance(), s.shared.clone(), s.events);
    let mut control = ControlLoop::new(node, &s.names, logic, s.plans, s.sink, s.shared.clone())
        .map_err(|e| DaemonError::ipc("control thread", e))?;
    let mut periodic = Periodic::new(s.rate_hz)?;
    let report = rt::apply(&s.rt);
    let _ = s.shared.rt.set(report);
    // From here on the control thread's small allocations (iceoryx2's per-send box)
    // come from the fixed pool, not malloc; set-up above used malloc.
    pursuit_rt::tick_pool::enable_for_current_thread();
    control.run(&mut periodic);
    pursuit_rt::tick_pool::disable_for_current_thread();
    control.send_final_hold();
    Ok(())
}

/// What every thread is built from.
struct Start<'a> {
    iceoryx2: &'a Config,
    names: &'a ServiceNames,
    settings: &'a Settings,
    algorithm: &'a Algorithm,
    shared: &'a Arc<Shared>,
    /// The control thread's real-time setup, pinned to its CPUs.
    rt: rt::RtConfig,
    /// When the daemon started, monotonic ns.
    started_ns: u64,
}

type Handle<T> = JoinHandle<Result<T, DaemonError>>;

/// The daemon's three threads, spawned in the order of the module docs (planner and
/// control only once a plant was found).
struct Threads {
    status: Handle<StatsCollector>,
    planner: Option<Handle<()>>,
    control: Option<Handle<()>>,
}

impl Threads {
    /// Spawns status, finds the plant, spawns planner and control; if one cannot
    /// start, or the plant is refused, stops and joins the ones already running. A
    /// stop (or `deadline`) before a plant is found leaves only the status thread.
    fn spawn(s: &Start, deadline: Option<Instant>) -> Result<Self, DaemonError> {
        let validation = ValidationParams::default();
        let (tick_sink, planner_sink, collector) = stats_channels(&StatsConfig::default())?;
        let (events_tx, events_rx) = event_channel();
        let (plan_tx, plan_rx) = handoff();
        let status_setup = StatusSetup {
            iceoryx2: s.iceoryx2.clone(),
            names: s.names.clone(),
            shared: s.shared.clone(),
            collector,
            events: events_rx,
            status_rate_hz: s.settings.status_rate_hz,
            rate_hz: s.settings.rate_hz,
            validation,
            started_ns: s.started_ns,
        };
        let status = spawn("status", s.shared, move || run_status_thread(status_setup))?;
        let mut events_tx = events_tx;
        let search = Search {
            iceoryx2: s.iceoryx2,
            names: s.names,
            scenario: s.algorithm,
            validation,
            shared: s.shared,
            deadline,
        };
        let algorithm = match find_plant(&search, &mut events_tx) {
            Ok(Some(a)) => a,
            Ok(None) => {
                return Ok(Self {
                    status,
                    planner: None,
                    control: None,
                });
            }
            Err(e) => {
                s.shared.request_stop();
                drop((tick_sink, planner_sink));
                let _ = join("status", status);
                return Err(e);
            }
        };
        s.shared.joint_count.store(
            algorithm.joints() as u32,
            std::sync::atomic::Ordering::Relaxed,
        );
        let planner_setup = PlannerSetup {
            iceoryx2: s.iceoryx2.clone(),
            names: s.names.clone(),
            algorithm: algorithm.clone(),
            rate_hz: s.settings.planner_rate_hz,
            validation,
            plans: plan_tx,
            sink: planner_sink,
            shared: s.shared.clone(),
        };
        let planner = match spawn("planner", s.shared, move || {
            run_planner_thread(planner_setup)
        }) {
            Ok(h) => h,
            Err(e) => {
                s.shared.request_stop();
                let _ = join("status", status);
                return Err(e);
            }
        };
        let control_setup = ControlSetup {
            iceoryx2: s.iceoryx2.clone(),
            names: s.names.clone(),
            rate_hz: s.settings.rate_hz,
            rt: s.rt.clone(),
            algorithm: algorithm.clone(),
            params: ControlParams {
                joints: algorithm.joints(),
                dt_s: 1.0 / s.settings.rate_hz,
                plant_timeout_ns: s.settings.plant_timeout_ns,
                observation_stale_ns: s.settings.observation_stale_ns,
                validation,
                source_id: std::process::id(),
                started_ns: s.started_ns,
            },
            events: events_tx,
            plans: plan_rx,
            sink: tick_sink,
            shared: s.shared.clone(),
        };
        let control = match spawn("control", s.shared, move || control_thread(control_setup)) {
            Ok(h) => h,
            Err(e) => {
                s.shared.request_stop();
                let _ = join("planner", planner);
                let _ = join("status", status);
                return Err(e);
            }
        };
        Ok(Self {
            status,
            planner: Some(planner),
            control: Some(control),
        })
    }

    /// Whether a thread has ended (a failing thread has asked for a stop).
    fn any_finished(&self) -> bool {
        let done = |h: &Option<Handle<()>>| h.as_ref().is_some_and(JoinHandle::is_finished);
        done(&self.control) || done(&self.planner) || self.status.is_finished()
    }

    /// Joins the control thread, stops the CPU layout's keep-awake spinner, joins the
    /// planner and the status thread; returns the statistics.
    fn join(self, layout: ProcessLayout) -> Result<StatsCollector, DaemonError> {
        let control = self.control.map_or(Ok(()), |h| join("control", h));
        drop(layout);
        let planner = self.planner.map_or(Ok(()), |h| join("planner", h));
        let collector = join("status", self.status)?;
        control?;
        planner?;
        Ok(collector)
    }
}

/// Sleeps until a stop is requested, `deadline` has passed or a thread ended.
fn wait_for_stop(shared: &Shared, threads: &Threads, deadline: Option<Instant>) {
    while !shared.stopping() {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            info!("duration reached");
            break;
        }
        if threads.any_finished() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    shared.request_stop();
}

/// Runs the daemon until `shared` asks for a stop (or `duration` passed).
pub fn run(
    settings: &Settings,
    algorithm: &Algorithm,
    duration: Option<Duration>,
    shared: Arc<Shared>,
) -> Result<RunReport, DaemonError> {
    let names = ServiceNames::new(&settings.prefix)?;
    if let Some(dir) = &settings.stats_dir {
        check_stats_dir(dir)?;
    }
    let iox = iceoryx2_config(&names, settings.iceoryx2_config.as_deref())
        .map_err(|e| DaemonError::ipc("iceoryx2 config", e))?;
    let started_ns = monotonic_ns();
    let deadline = duration.map(|d| Instant::now() + d);
    // CPU layout first: every thread spawned below inherits the main thread's
    // affinity; the control thread then pins itself to its own CPUs.
    let layout = ProcessLayout::start(
        Role::Owner,
        &settings.cpus,
        &settings.process_cpus,
        settings.keep_awake,
    );
    // One commander per arm: refused here, before any port, when another daemon
    // holds the prefix. Reclaims dead nodes first.
    let claim = Claim::take(&iox, &names)?;
    let c = claim.reclaimed;
    if c.cleaned > 0 || c.failed > 0 {
        info!(
            "start-up: cleaned up {} dead iceoryx2 node(s) of prefix {:?}, {} failed",
            c.cleaned, c.failed, settings.prefix
        );
    }
    let threads = Threads::spawn(
        &Start {
            iceoryx2: &iox,
            names: &names,
            settings,
            algorithm,
            shared: &shared,
            rt: layout.pin(&settings.rt),
            started_ns,
        },
        deadline,
    )?;
    info!(
        "pursuitd {} running: prefix {:?}, scenario {}, {} Hz, pid {}",
        env!("CARGO_PKG_VERSION"),
        settings.prefix,
        algorithm.name,
        settings.rate_hz,
        std::process::id()
    );
    wait_for_stop(&shared, &threads, deadline);
    info!("stopping");
    let collector = threads.join(layout)?;
    drop(claim);
    let summary = collector.summary();
    let files = match &settings.stats_dir {
        Some(dir) => write_stats(dir, &collector, &summary, settings, algorithm, &shared)?,
        None => Vec::new(),
    };
    let tidy = cleanup::last_one_out(&iox, &names);
    match &tidy.error {
        Some(_) => warn!("shared memory of prefix {:?}: {tidy}", settings.prefix),
        None => info!("shared memory: {tidy}"),
    }
    Ok(RunReport {
        summary,
        files,
        rt: shared.rt.get().cloned(),
        shm_removed: tidy.removed,
    })
}

/// Creates `dir` and writes (and removes) a probe file in it, so that a directory
/// the statistics could not be written to is refused at start, not at exit.
pub fn check_stats_dir(dir: &Path) -> Result<(), DaemonError> {
    let fail = |what, source| DaemonError::StatsDir {
        dir: dir.to_path_buf(),
        what,
        source,
    };
    std::fs::create_dir_all(dir).map_err(|e| fail("cannot create it", e))?;
    let probe = dir.join(format!(".pursuitd-probe-{}", std::process::id()));
    std::fs::write(&probe, b"probe\n").map_err(|e| fail("cannot write into it", e))?;
    std::fs::remove_file(&probe).map_err(|e| fail("cannot remove a file from it", e))?;
    Ok(())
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
        path_changes: shared.path_changes.load(Relaxed),
        blocked_s: shared.blocked_ns.load(Relaxed) as f64 / 1e9,
        guard_escapes: shared.guard_escapes.load(Relaxed),
        guard_escape_s: shared.guard_escape_ns.load(Relaxed) as f64 / 1e9,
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
