//! The stats/status thread: drains the stats rings into the [`StatsCollector`], logs
//! the control thread's events (the first rejection of each kind, phase changes,
//! plant and scene losses), publishes [`DaemonStatus`] at `status_rate_hz` and at
//! once on every change of phase, connection or loss counters, acts on
//! [`ControlRequest`]s (stop, hold, resume), and cleans up dead iceoryx2 nodes
//! whenever a peer is lost.
//!
//! It ends when a stop was requested and both producer threads (control, planner)
//! have ended, after a last drain; it returns the collector for the files on exit.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use pursuit_interface::daemon_to_client::{
    LATENCY_SLOTS, STATUS_BLOCKED, STATUS_RT_FIFO, STATUS_RT_MLOCK, STATUS_RT_PINNED,
};
use pursuit_interface::reject::FirstOfKind;
use pursuit_interface::{
    ControlCommand, ControlRequest, DaemonStatus, Header, LatencySummary, LatestPublisher,
    SequenceTracker, ServiceNames, Topic, ValidationParams, open_node, publisher, subscriber,
};
use tracing::{error, info, warn};

use crate::DaemonError;
use crate::shared::{Event, Shared};
use crate::stats::{Metric, StatsCollector, StatsSummary};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::rt::RtReport;

/// How often the status thread wakes to look for changes, requests and events.
pub const STATUS_POLL: Duration = Duration::from_millis(5);
/// How long after a stop request the status thread waits for the producers.
pub const STOP_GRACE: Duration = Duration::from_secs(3);

/// What the status thread needs.
#[derive(Debug)]
pub struct StatusSetup {
    /// iceoryx2 config (prefix set).
    pub iceoryx2: Config,
    /// Service names.
    pub names: ServiceNames,
    /// Shared counters.
    pub shared: Arc<Shared>,
    /// The statistics.
    pub collector: StatsCollector,
    /// Events from the control thread.
    pub events: rtrb::Consumer<Event>,
    /// Status messages per second.
    pub status_rate_hz: f64,
    /// Configured control rate, Hz.
    pub rate_hz: f64,
    /// Acceptance ranges (control requests).
    pub validation: ValidationParams,
    /// When the daemon started, monotonic ns (older control requests are ignored).
    pub started_ns: u64,
}

/// The `DaemonStatus` flags for what the real-time setup achieved.
pub fn rt_flags(rt: Option<&RtReport>) -> u32 {
    rt.map_or(0, |r| {
        pursuit_interface::bits(&[
            (r.fifo, STATUS_RT_FIFO),
            (r.mlock, STATUS_RT_MLOCK),
            (r.pinned, STATUS_RT_PINNED),
        ])
    })
}

/// Fills `status` from the shared counters and the statistics summary.
pub fn fill_status(
    status: &mut DaemonStatus,
    shared: &Shared,
    summary: &StatsSummary,
    last_error: &str,
) {
    let rl = Ordering::Relaxed;
    status.phase = shared.phase.load(rl);
    status.joint_count = shared.joint_count.load(rl);
    status.flags = shared.connection_flags.load(rl)
        | rt_flags(shared.rt.get())
        | pursuit_interface::bits(&[(shared.blocked.load(rl), STATUS_BLOCKED)]);
    status.path_changes = shared.path_changes.load(rl);
    status.blocked_ns = shared.blocked_ns.load(rl);
    status.path = shared.path.load(rl);
    status.path_obstacle_id = shared.path_obstacle_id.load(rl);
    status.ticks = shared.ticks.load(rl);
    status.missed_deadlines = shared.missed_deadlines.load(rl);
    status.plant_losses = shared.plant_losses.load(rl);
    status.scene_losses = shared.scene_losses.load(rl);
    status.phase_transitions = shared.phase_transitions.load(rl);
    status.error_count = shared.error_count.load(rl);
    status.rejected = shared.rejected_counts();
    status.latency = [LatencySummary::default(); LATENCY_SLOTS];
    for m in Metric::ALL {
        let s = summary.metric(m);
        status.latency[m.index()] = LatencySummary {
            count: s.count,
            p50_ns: s.p50_ns,
            p99_ns: s.p99_ns,
            p999_ns: s.p999_ns,
            max_ns: s.max_ns,
        };
    }
    status.set_last_error(last_error);
}

/// What makes a status message due at once when it changes. The phase and the
/// connection flags are read with `Acquire`, pairing with the control thread's
/// `Release` stores: the event that explains a change (pushed before it) is then
/// in the event ring when the status thread drains it next.
fn change_key(shared: &Shared) -> (u32, u32, u64, u64, u32, u64, bool) {
    let rl = Ordering::Relaxed;
    (
        shared.phase.load(Ordering::Acquire),
        shared.connection_flags.load(Ordering::Acquire),
        shared.plant_losses.load(rl),
        shared.scene_losses.load(rl),
        shared.path.load(rl),
        shared.path_changes.load(rl),
        shared.blocked.load(rl),
    )
}

fn log_event(e: &Event, last_error: &mut String) {
    let text = e.to_string();
    match e {
        Event::PlantLost { .. } | Event::SceneStale { .. } | Event::UnusableCommand => {
            warn!("{text}");
            *last_error = text;
        }
        Event::Io { .. } => {
            error!("{text}");
            *last_error = text;
        }
        Event::Rejected { .. } => {
            warn!("{text} (first of its kind; further ones are only counted)");
            *last_error = text;
        }
        _ => info!("{text}"),
    }
}

fn cleanup_dead_nodes(node: &Node<ipc::Service>, why: &str) {
    let c = pursuit_interface::cleanup::reclaim_with(node);
    if c.cleaned > 0 || c.failed > 0 {
        info!(
            "{why}: cleaned up {} dead iceoryx2 node(s), {} failed",
            c.cleaned, c.failed
        );
    }
}

/// What the status thread keeps between polls.
struct StatusState {
    status: DaemonStatus,
    seq: u64,
    last_error: String,
    rt_logged: bool,
    control_seq: SequenceTracker,
    control_rejections: FirstOfKind,
}

impl StatusState {
    /// Logs the events the control thread queued.
    fn log_events(&mut self, events: &mut rtrb::Consumer<Event>) {
        while let Ok(e) = events.pop() {
            log_event(&e, &mut self.last_error);
        }
    }

    /// Once the control thread has set up: logs what the real-time setup achieved
    /// (a refused step counts as a fault and becomes the last error).
    fn log_rt_once(&mut self, shared: &Shared) {
        if self.rt_logged {
            return;
        }
        let Some(r) = shared.rt.get() else { return };
        self.rt_logged = true;
        if r.all_ok() {
            info!("real-time setup: {r}");
        } else {
            warn!("real-time setup partly refused, running on without it: {r}");
            shared
                .error_count
                .fetch_add(r.errors.len() as u64, Ordering::Relaxed);
            self.last_error = format!("real-time setup: {r}");
        }
    }

    /// Obeys a client's request (stop, hold, resume) if it is valid, in sequence
    /// and newer than the daemon; counts (and logs the first of each kind of) a
    /// refused one.
    fn obey(&mut self, req: &ControlRequest, now: u64, s: &StatusSetup) {
        if req.header.stamp_ns < s.started_ns {
            return;
        }
        let checked = req
            .validate(now, &s.validation)
            .and_then(|c| self.control_seq.accept(&req.header).map(|_| c));
        let client = req.header.source_id;
        match checked {
            Ok(ControlCommand::Stop) => {
                info!("stop requested by client {client}");
                s.shared.request_stop();
            }
            Ok(ControlCommand::Hold) => {
                info!("hold requested by client {client}");
                s.shared.hold_requested.store(true, Ordering::Relaxed);
            }
            Ok(ControlCommand::Resume) => {
                info!("resume requested by client {client}");
                s.shared.hold_requested.store(false, Ordering::Relaxed);
            }
            Err(rej) => {
                s.shared.count_rejection(rej.reason());
                if self.control_rejections.first(rej.reason()) {
                    let e = Event::Rejected {
                        topic: Topic::Control,
                        rejection: rej,
                    };
                    log_event(&e, &mut self.last_error);
                }
            }
        }
    }

    /// Publishes the status as it stands now.
    fn publish(
        &mut self,
        publisher: &LatestPublisher<ipc::Service, DaemonStatus>,
        shared: &Shared,
        summary: &StatsSummary,
    ) {
        self.seq += 1;
        fill_status(&mut self.status, shared, summary, &self.last_error);
        self.status.header = Header::new(self.status.pid, self.seq, monotonic_ns());
        if let Err(e) = publisher.send(&self.status) {
            warn!("status: {e}");
        }
    }
}

/// Runs the status thread; returns the collector once the daemon stops.
pub fn run_status_thread(mut s: StatusSetup) -> Result<StatsCollector, DaemonError> {
    let ipc = |e| DaemonError::ipc("status thread", e);
    let node = open_node::<ipc::Service>(&s.iceoryx2, "pursuitd-status").map_err(ipc)?;
    let status_pub = publisher::<_, DaemonStatus>(&node, &s.names).map_err(ipc)?;
    let control_sub = subscriber::<_, ControlRequest>(&node, &s.names).map_err(ipc)?;
    let mut state = StatusState {
        status: DaemonStatus {
            pid: std::process::id(),
            rate_hz: s.rate_hz,
            ..DaemonStatus::default()
        },
        seq: 0,
        last_error: String::new(),
        rt_logged: false,
        control_seq: SequenceTracker::new(),
        control_rejections: FirstOfKind::new(),
    };
    let period = Duration::from_secs_f64(1.0 / s.status_rate_hz);
    let mut next_status = Instant::now();
    let mut last_key = change_key(&s.shared);
    let mut losses = (0u64, 0u64);
    let mut summary = s.collector.summary();
    let mut stop_seen: Option<Instant> = None;

    loop {
        state.log_rt_once(&s.shared);
        let now = monotonic_ns();
        if let Ok(Some(r)) = control_sub.latest() {
            state.obey(&r.message, now, &s);
        }
        let rl = Ordering::Relaxed;
        let now_losses = (
            s.shared.plant_losses.load(rl),
            s.shared.scene_losses.load(rl),
        );
        if now_losses != losses {
            losses = now_losses;
            cleanup_dead_nodes(&node, "peer lost");
        }
        // What changed first, then the events: an event is pushed before the change
        // it explains, so a status published for a change carries its reason as
        // the last error (a plant-lost status once went out with none: the event
        // came in between the drain and the look at the phase).
        let key = change_key(&s.shared);
        state.log_events(&mut s.events);
        s.collector.drain();
        let due = Instant::now() >= next_status;
        if due {
            summary = s.collector.summary();
            next_status += period;
            if next_status < Instant::now() {
                next_status = Instant::now() + period;
            }
        }
        if due || key != last_key {
            last_key = key;
            state.publish(&status_pub, &s.shared, &summary);
        }
        if s.shared.stopping() {
            let since = *stop_seen.get_or_insert_with(Instant::now);
            if s.collector.producers_gone() || since.elapsed() > STOP_GRACE {
                break;
            }
        }
        std::thread::sleep(STATUS_POLL);
    }
    s.collector.drain();
    state.log_events(&mut s.events);
    state.publish(&status_pub, &s.shared, &s.collector.summary());
    Ok(s.collector)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::{StatsConfig, TickRecord, stats_channels};
    use pursuit_interface::daemon_to_client::{STATUS_PLANT_CONNECTED, STATUS_SCENE_CONNECTED};
    use pursuit_interface::{Phase, RejectReason};
    use pursuit_rt::rt::RtConfig;

    #[test]
    fn status_carries_counters_flags_latencies_and_refused_rt_steps() {
        let shared = Shared::default();
        shared
            .phase
            .store(Phase::Tracking as u32, Ordering::Relaxed);
        shared.connection_flags.store(
            STATUS_PLANT_CONNECTED | STATUS_SCENE_CONNECTED,
            Ordering::Relaxed,
        );
        shared.ticks.store(1234, Ordering::Relaxed);
        shared.plant_losses.store(2, Ordering::Relaxed);
        shared.path.store(2, Ordering::Relaxed);
        shared.count_rejection(RejectReason::StampTooOld);
        let refused = RtReport {
            requested: RtConfig::default(),
            fifo: false,
            mlock: true,
            pinned: false,
            slack: true,
            errors: Vec::new(),
        };
        shared.rt.set(refused).expect("first set");
        let (mut t, _p, mut c) = stats_channels(&StatsConfig::default()).expect("stats");
        for i in 0..100 {
            let mut r = TickRecord::new(i);
            r.tick_compute_ns = 10_000 + i;
            t.push(r);
        }
        c.drain();
        let mut st = DaemonStatus::default();
        fill_status(&mut st, &shared, &c.summary(), "plant lost");
        assert_eq!(st.phase, Phase::Tracking as u32);
        assert_eq!(
            st.flags,
            STATUS_PLANT_CONNECTED | STATUS_SCENE_CONNECTED | STATUS_RT_MLOCK,
            "FIFO refused: flag clear"
        );
        assert_eq!((st.ticks, st.plant_losses, st.path), (1234, 2, 2));
        assert_eq!(st.rejected_for(RejectReason::StampTooOld), 1);
        let tc = st.latency[Metric::TickCompute.index()];
        assert_eq!(tc.count, 100);
        assert!((10_000..=10_200).contains(&tc.p50_ns), "{tc:?}");
        assert_eq!(st.last_error(), Ok("plant lost"));
        assert_eq!(rt_flags(None), 0);
    }
}
