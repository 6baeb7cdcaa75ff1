//! What the daemon's threads share: atomic counters and flags (wait-free, no lock),
//! and the events the control thread reports for logging on another thread.
//!
//! The control thread only stores into atomics and pushes `Copy` events into a
//! wait-free ring (`rtrb`); the status thread reads the atomics, logs the events and
//! publishes them. Nothing here allocates after construction.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};

use pursuit_interface::daemon_to_client::NO_OBSTACLE_ID;
use pursuit_interface::reject::REJECT_COUNTER_SLOTS;
use pursuit_interface::{Phase, RejectReason, Rejection, Topic};

use pursuit_rt::rt::RtReport;

/// Events the ring between control and status thread holds before it drops.
pub const EVENT_RING_CAPACITY: usize = 256;

/// State and counters shared by every thread of the daemon.
#[derive(Debug)]
pub struct Shared {
    /// Set by Ctrl-C / SIGTERM, a `Stop` request, `--duration`, or a failing thread.
    pub stop: AtomicBool,
    /// A client asked for a safe hold (`ControlRequest` hold; cleared by resume).
    pub hold_requested: AtomicBool,
    /// The daemon's phase, as `Phase as u32`.
    pub phase: AtomicU32,
    /// Joints of the arm model: 0 until the plant is found (`crate::discover`).
    pub joint_count: AtomicU32,
    /// `STATUS_PLANT_CONNECTED | STATUS_SCENE_CONNECTED` as they stand.
    pub connection_flags: AtomicU32,
    /// Chosen path C_k (0 = none yet).
    pub path: AtomicU32,
    /// `id` of the via obstacle, or `NO_OBSTACLE_ID`.
    pub path_obstacle_id: AtomicU32,
    /// The control side has committed to a plan; without re-planning
    /// (`planner.replan = false`) the planner stops planning.
    pub plan_accepted: AtomicBool,
    /// Times the path in force changed after the first plan.
    pub path_changes: AtomicU64,
    /// The avoidance constraints hold the arm back from its goal now
    /// (`Guidance::is_blocked`); the planner plans its motion anew when set.
    pub blocked: AtomicBool,
    /// Time the arm has spent blocked so far, ns.
    pub blocked_ns: AtomicU64,
    /// Escapes of the guard for link 1 so far.
    pub guard_escapes: AtomicU64,
    /// Time the guard for link 1 has spent turning joint 1 so far, ns.
    pub guard_escape_ns: AtomicU64,
    /// Control ticks run.
    pub ticks: AtomicU64,
    /// Deadlines skipped because a tick woke a whole period late or more.
    pub missed_deadlines: AtomicU64,
    /// Times the plant went silent.
    pub plant_losses: AtomicU64,
    /// Times the observations went stale.
    pub scene_losses: AtomicU64,
    /// Phase changes.
    pub phase_transitions: AtomicU64,
    /// Faults: refused real-time steps, plant losses, stale episodes, IPC failures,
    /// unusable controller outputs.
    pub error_count: AtomicU64,
    /// Messages refused, by [`RejectReason`] code.
    pub rejected: [AtomicU64; REJECT_COUNTER_SLOTS],
    /// Events dropped because the event ring was full.
    pub events_dropped: AtomicU64,
    /// What the real-time setup achieved (set once by the control thread).
    pub rt: OnceLock<RtReport>,
}

impl Default for Shared {
    fn default() -> Self {
        Self {
            stop: AtomicBool::new(false),
            hold_requested: AtomicBool::new(false),
            phase: AtomicU32::new(Phase::Waiting as u32),
            joint_count: AtomicU32::new(0),
            connection_flags: AtomicU32::new(0),
            path: AtomicU32::new(0),
            path_obstacle_id: AtomicU32::new(NO_OBSTACLE_ID),
            plan_accepted: AtomicBool::new(false),
            path_changes: AtomicU64::new(0),
            blocked: AtomicBool::new(false),
            blocked_ns: AtomicU64::new(0),
            guard_escapes: AtomicU64::new(0),
            guard_escape_ns: AtomicU64::new(0),
            ticks: AtomicU64::new(0),
            missed_deadlines: AtomicU64::new(0),
            plant_losses: AtomicU64::new(0),
            scene_losses: AtomicU64::new(0),
            phase_transitions: AtomicU64::new(0),
            error_count: AtomicU64::new(0),
            rejected: std::array::from_fn(|_| AtomicU64::new(0)),
            events_dropped: AtomicU64::new(0),
            rt: OnceLock::new(),
        }
    }
}

impl Shared {
    /// Asks every thread to stop.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was requested.
    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The rejection counters as plain numbers.
    pub fn rejected_counts(&self) -> [u64; REJECT_COUNTER_SLOTS] {
        std::array::from_fn(|i| self.rejected[i].load(Ordering::Relaxed))
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        Phase::from_u32(self.phase.load(Ordering::Relaxed)).unwrap_or(Phase::Waiting)
    }

    /// Counts `reason`.
    pub fn count_rejection(&self, reason: RejectReason) {
        self.rejected[reason.index()].fetch_add(1, Ordering::Relaxed);
    }
}

/// Which I/O step failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IoFailure {
    /// iceoryx2 `send` failed.
    Send(iceoryx2::port::SendError),
    /// iceoryx2 `receive` failed.
    Receive(iceoryx2::port::ReceiveError),
}

/// Something the control thread saw, for the log and `last_error` (it cannot log
/// itself). `Copy`, fixed size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The phase changed.
    PhaseChanged {
        /// Before.
        from: Phase,
        /// After.
        to: Phase,
    },
    /// A plant connected (first time) or returned after a loss.
    PlantConnected {
        /// Its `source_id`.
        source_id: u32,
        /// After a loss (else the first connection).
        returned: bool,
        /// Joints.
        joints: usize,
        /// Reported joint angles, rad (first `joints` used); the first command.
        position: [f64; pursuit_interface::MAX_JOINTS],
    },
    /// No fresh joint state within the watchdog.
    PlantLost {
        /// Age of the last joint state at detection, ns.
        age_ns: u64,
        /// The watchdog, ns.
        timeout_ns: u64,
    },
    /// The first valid observation of the object.
    SceneConnected {
        /// Its `source_id`.
        source_id: u32,
    },
    /// No observation of the object within the budget: holding.
    SceneStale {
        /// Age of the last object observation, ns.
        age_ns: u64,
        /// The budget, ns.
        budget_ns: u64,
    },
    /// Observations are back after a stale episode.
    SceneResumed {
        /// Its `source_id`.
        source_id: u32,
    },
    /// The first rejection of its kind on this topic (later ones are only counted).
    Rejected {
        /// Where it came in.
        topic: Topic,
        /// Why it was refused.
        rejection: Rejection,
    },
    /// The control side committed to the planner's path (the first, or another one
    /// the planner handed over while tracking).
    PlanAccepted {
        /// Path changes before this one (0: the first plan).
        changes: u64,
        /// C_k.
        path: u32,
        /// Via obstacle id, or `NO_OBSTACLE_ID`.
        obstacle_id: u32,
        /// Whether any path was feasible.
        feasible: bool,
        /// Predicted grasp point, mm.
        grasp_point: [f64; 2],
    },
    /// The controller produced a non-finite command; the arm held instead.
    UnusableCommand,
    /// Sending or receiving failed.
    Io {
        /// The topic.
        topic: Topic,
        /// What failed.
        failure: IoFailure,
    },
}

impl Event {
    /// Whether the event is a fault (counted in `error_count`).
    pub fn is_error(&self) -> bool {
        matches!(
            self,
            Event::PlantLost { .. }
                | Event::SceneStale { .. }
                | Event::UnusableCommand
                | Event::Io { .. }
        )
    }
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Event::PhaseChanged { from, to } => {
                write!(f, "phase {} -> {}", from.name(), to.name())
            }
            Event::PlantConnected {
                source_id,
                returned,
                joints,
                position,
            } => write!(
                f,
                "plant {} (source {source_id}, {joints} joints) at {:?} rad",
                if *returned { "returned" } else { "connected" },
                &position[..(*joints).min(position.len())]
            ),
            Event::PlantLost { age_ns, timeout_ns } => write!(
                f,
                "plant lost: no fresh joint state for {:.1} ms (watchdog {:.1} ms); holding, commanding nothing",
                *age_ns as f64 / 1e6,
                *timeout_ns as f64 / 1e6
            ),
            Event::SceneConnected { source_id } => {
                write!(f, "scene connected (source {source_id})")
            }
            Event::SceneStale { age_ns, budget_ns } => write!(
                f,
                "observations stale: none of the object for {:.0} ms (budget {:.0} ms); holding",
                *age_ns as f64 / 1e6,
                *budget_ns as f64 / 1e6
            ),
            Event::SceneResumed { source_id } => {
                write!(f, "observations resumed (source {source_id})")
            }
            Event::Rejected { topic, rejection } => write!(
                f,
                "rejected {topic} ({}): {rejection}",
                rejection.reason().name()
            ),
            Event::PlanAccepted {
                changes,
                path,
                obstacle_id,
                feasible,
                grasp_point,
            } => {
                if *changes > 0 {
                    write!(f, "path change {changes}: ")?;
                }
                write!(f, "path C{path}")?;
                if *obstacle_id != NO_OBSTACLE_ID {
                    write!(f, " via obstacle {obstacle_id}")?;
                }
                write!(
                    f,
                    ", grasp point ({:.1}, {:.1}) mm{}",
                    grasp_point[0],
                    grasp_point[1],
                    if *feasible {
                        ""
                    } else {
                        " (no feasible path: direct fallback)"
                    }
                )
            }
            Event::UnusableCommand => {
                f.write_str("controller output not finite; held at the measured position")
            }
            Event::Io { topic, failure } => match failure {
                IoFailure::Send(e) => write!(f, "send on {topic} failed: {e:?}"),
                IoFailure::Receive(e) => write!(f, "receive on {topic} failed: {e:?}"),
            },
        }
    }
}

/// The control thread's end of the event ring: wait-free, never blocks, drops (and
/// counts) when full.
#[derive(Debug)]
pub struct EventSink {
    tx: rtrb::Producer<Event>,
}

impl EventSink {
    /// Queues `e`; counts it in `shared.error_count` if it is a fault.
    pub fn push(&mut self, shared: &Shared, e: Event) {
        if e.is_error() {
            shared.error_count.fetch_add(1, Ordering::Relaxed);
        }
        if self.tx.push(e).is_err() {
            shared.events_dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// Creates the event ring: the control thread's sink and the status thread's end.
pub fn event_channel() -> (EventSink, rtrb::Consumer<Event>) {
    let (tx, rx) = rtrb::RingBuffer::new(EVENT_RING_CAPACITY);
    (EventSink { tx }, rx)
}
