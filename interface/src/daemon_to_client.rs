//! Daemon → client: [`DaemonStatus`], service `{prefix}/status`, about 10 Hz.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::Header;
use crate::message::impl_message;
use crate::reject::{REJECT_COUNTER_SLOTS, RejectReason, Rejection};
use crate::validate::{self, ValidationParams, check_header};
use crate::{MAX_OBSERVED_OBSTACLES, Topic};

/// The daemon's phase (docs/architecture.md, "Phases"), as `DaemonStatus::phase`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Phase {
    /// No plant or no scene yet.
    Waiting = 0,
    /// Collecting observation history; the arm holds.
    Observing = 1,
    /// A plan is chosen; the arm tracks the object.
    Tracking = 2,
    /// The object is grasped.
    Grasped = 3,
    /// Safe hold after a fault; back to tracking when it clears.
    Holding = 4,
}

impl Phase {
    /// The phase with wire value `v`, if defined.
    pub const fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Waiting),
            1 => Some(Self::Observing),
            2 => Some(Self::Tracking),
            3 => Some(Self::Grasped),
            4 => Some(Self::Holding),
            _ => None,
        }
    }

    /// Lower-case name, as in docs/architecture.md.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Waiting => "waiting",
            Self::Observing => "observing",
            Self::Tracking => "tracking",
            Self::Grasped => "grasped",
            Self::Holding => "holding",
        }
    }
}

/// Which latency a `DaemonStatus::latency` slot summarises (slot = `self as usize`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum LatencyMetric {
    /// Control-thread wake-up lateness after its absolute deadline.
    WakeLateness = 0,
    /// Compute time of one control tick.
    TickCompute = 1,
    /// Time between successive ticks.
    Period = 2,
    /// Age of the observation at its use (now minus its stamp).
    ObservationAge = 3,
    /// Observation stamp to the stamp of the first command computed from it.
    ObservationToCommand = 4,
    /// Command stamp to the stamp of the first joint state echoing it.
    CommandToState = 5,
    /// Compute time of one planner run.
    Planner = 6,
}

impl LatencyMetric {
    /// Number of defined metrics.
    pub const COUNT: usize = 7;
    /// Every metric in slot order.
    pub const ALL: [LatencyMetric; Self::COUNT] = [
        Self::WakeLateness,
        Self::TickCompute,
        Self::Period,
        Self::ObservationAge,
        Self::ObservationToCommand,
        Self::CommandToState,
        Self::Planner,
    ];

    /// snake_case name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::WakeLateness => "wake_lateness",
            Self::TickCompute => "tick_compute",
            Self::Period => "period",
            Self::ObservationAge => "observation_age",
            Self::ObservationToCommand => "observation_to_command",
            Self::CommandToState => "command_to_state",
            Self::Planner => "planner",
        }
    }
}

/// Slots in `DaemonStatus::latency` (slots at and above `LatencyMetric::COUNT` stay 0).
pub const LATENCY_SLOTS: usize = 8;
const _: () = assert!(LatencyMetric::COUNT <= LATENCY_SLOTS);

/// Bytes of `DaemonStatus::last_error` (UTF-8, NUL-padded).
pub const STATUS_TEXT_BYTES: usize = 128;

/// Percentile summary of one latency histogram since the daemon started. 40 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::LatencySummary")]
pub struct LatencySummary {
    /// Offset 0. Samples recorded.
    pub count: u64,
    /// Offset 8. Median, ns.
    pub p50_ns: u64,
    /// Offset 16. 99th percentile, ns.
    pub p99_ns: u64,
    /// Offset 24. 99.9th percentile, ns.
    pub p999_ns: u64,
    /// Offset 32. Maximum, ns.
    pub max_ns: u64,
}

/// `DaemonStatus::flags`: a valid joint state arrived within the plant watchdog.
pub const STATUS_PLANT_CONNECTED: u32 = 1 << 0;
/// `DaemonStatus::flags`: a valid observation arrived within the scene watchdog.
pub const STATUS_SCENE_CONNECTED: u32 = 1 << 1;
/// `DaemonStatus::flags`: the control thread runs under `SCHED_FIFO`.
pub const STATUS_RT_FIFO: u32 = 1 << 2;
/// `DaemonStatus::flags`: memory is locked (`mlockall`).
pub const STATUS_RT_MLOCK: u32 = 1 << 3;
/// `DaemonStatus::flags`: the control thread is pinned to a CPU.
pub const STATUS_RT_PINNED: u32 = 1 << 4;
/// `DaemonStatus::flags`: the avoidance constraints hold the arm back from its goal
/// now (it keeps them and slides along them rather than push).
pub const STATUS_BLOCKED: u32 = 1 << 5;
/// Every defined `DaemonStatus::flags` bit.
pub const STATUS_KNOWN_FLAGS: u32 = STATUS_PLANT_CONNECTED
    | STATUS_SCENE_CONNECTED
    | STATUS_RT_FIFO
    | STATUS_RT_MLOCK
    | STATUS_RT_PINNED
    | STATUS_BLOCKED;

/// `DaemonStatus::path_obstacle_id` when the path passes no obstacle.
pub const NO_OBSTACLE_ID: u32 = u32::MAX;
/// Largest `DaemonStatus::path`: C_1 direct plus one path per observable obstacle.
pub const MAX_PATH_INDEX: u32 = 1 + MAX_OBSERVED_OBSTACLES as u32;

/// The daemon's state, counters and latency summary. 696 bytes, align 8.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::DaemonStatus")]
pub struct DaemonStatus {
    /// Offset 0.
    pub header: Header,
    /// Offset 24. [`Phase`] as u32.
    pub phase: u32,
    /// Offset 28. `STATUS_*` bits.
    pub flags: u32,
    /// Offset 32. Process id of the daemon.
    pub pid: u32,
    /// Offset 36. Chosen path, the paper's C_k: 0 = none yet, 1 = C_1 (direct),
    /// k >= 2 = C_k, via the (k-1)-th obstacle in clockwise sweep order.
    pub path: u32,
    /// Offset 40. `id` of the obstacle the path passes, or [`NO_OBSTACLE_ID`].
    pub path_obstacle_id: u32,
    /// Offset 44. Joints of the daemon's arm model.
    pub joint_count: u32,
    /// Offset 48. Configured control rate, Hz.
    pub rate_hz: f64,
    /// Offset 56. Control ticks run.
    pub ticks: u64,
    /// Offset 64. Ticks that woke after their next deadline had already passed.
    pub missed_deadlines: u64,
    /// Offset 72. Times the plant went silent (no valid joint state within its watchdog).
    pub plant_losses: u64,
    /// Offset 80. Times the scene went silent.
    pub scene_losses: u64,
    /// Offset 88. Phase transitions so far.
    pub phase_transitions: u64,
    /// Offset 96. Errors so far (the last is in `last_error`).
    pub error_count: u64,
    /// Offset 104. Messages rejected, indexed by [`RejectReason`].
    pub rejected: [u64; REJECT_COUNTER_SLOTS],
    /// Offset 232. Latencies, indexed by [`LatencyMetric`].
    pub latency: [LatencySummary; LATENCY_SLOTS],
    /// Offset 552. Last error, UTF-8, NUL-padded; all 0 when none.
    pub last_error: [u8; STATUS_TEXT_BYTES],
    /// Offset 680. Times the path in force changed after the first plan (the
    /// planner handed over another path while tracking).
    pub path_changes: u64,
    /// Offset 688. Time the constraints held the arm back from the goal so far, ns
    /// (`STATUS_BLOCKED` says whether it is now).
    pub blocked_ns: u64,
}

const _: () = assert!(size_of::<LatencySummary>() == 40);
pin_layout!(
    /// Size of [`DaemonStatus`] in bytes.
    DAEMON_STATUS_SIZE: DaemonStatus = 696, fields 24 + 6 * 4 + 7 * 8 + REJECT_COUNTER_SLOTS * 8 + LATENCY_SLOTS * 40 + STATUS_TEXT_BYTES + 2 * 8
);

impl Default for DaemonStatus {
    fn default() -> Self {
        Self {
            header: Header::default(),
            phase: Phase::Waiting as u32,
            flags: 0,
            pid: 0,
            path: 0,
            path_obstacle_id: NO_OBSTACLE_ID,
            joint_count: 0,
            rate_hz: 0.0,
            ticks: 0,
            missed_deadlines: 0,
            plant_losses: 0,
            scene_losses: 0,
            phase_transitions: 0,
            error_count: 0,
            rejected: [0; REJECT_COUNTER_SLOTS],
            latency: [LatencySummary::default(); LATENCY_SLOTS],
            last_error: [0; STATUS_TEXT_BYTES],
            path_changes: 0,
            blocked_ns: 0,
        }
    }
}

impl DaemonStatus {
    /// The reject counter for `reason`.
    pub fn rejected_for(&self, reason: RejectReason) -> u64 {
        self.rejected[reason.index()]
    }

    /// The summary for `metric`.
    pub fn latency_for(&self, metric: LatencyMetric) -> &LatencySummary {
        &self.latency[metric as usize]
    }

    /// Stores `text` in `last_error`, cut at a character boundary to fit (at most
    /// `STATUS_TEXT_BYTES` bytes), NUL-padded.
    pub fn set_last_error(&mut self, text: &str) {
        let mut end = text.len().min(STATUS_TEXT_BYTES);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        self.last_error = [0; STATUS_TEXT_BYTES];
        self.last_error[..end].copy_from_slice(&text.as_bytes()[..end]);
    }

    /// `last_error` up to its first NUL, or the UTF-8 error.
    pub fn last_error(&self) -> Result<&str, core::str::Utf8Error> {
        let end = self
            .last_error
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(STATUS_TEXT_BYTES);
        core::str::from_utf8(&self.last_error[..end])
    }

    /// Checks header, phase, flags, `path <= MAX_PATH_INDEX`, `rate_hz` finite in
    /// `(0, 1e6]`, and `last_error` UTF-8. Returns the message itself.
    pub fn validate(&self, now_ns: u64, p: &ValidationParams) -> Result<&Self, Rejection> {
        check_header(&self.header, now_ns, p)?;
        let src = self.header.source_id;
        if Phase::from_u32(self.phase).is_none() {
            return Err(Rejection::UnknownValue {
                field: "phase",
                value: self.phase,
                source_id: src,
            });
        }
        validate::flags("flags", self.flags, STATUS_KNOWN_FLAGS, src)?;
        if self.path > MAX_PATH_INDEX {
            return Err(Rejection::UnknownValue {
                field: "path",
                value: self.path,
                source_id: src,
            });
        }
        let rate = validate::within("rate_hz", 0, self.rate_hz, 0.0..=1.0e6, src)?;
        if rate == 0.0 {
            return Err(Rejection::OutOfRange {
                field: "rate_hz",
                index: 0,
                value: rate,
                min: f64::MIN_POSITIVE,
                max: 1.0e6,
                source_id: src,
            });
        }
        if let Err(e) = self.last_error() {
            return Err(Rejection::InvalidText {
                field: "last_error",
                valid_up_to: e.valid_up_to(),
                source_id: src,
            });
        }
        Ok(self)
    }
}

impl_message!(DaemonStatus, Topic::Status, DAEMON_STATUS_SIZE, |r| {
    let mut m = Self {
        header: Header::read(r),
        phase: r.u32(),
        flags: r.u32(),
        pid: r.u32(),
        path: r.u32(),
        path_obstacle_id: r.u32(),
        joint_count: r.u32(),
        rate_hz: r.f64(),
        ticks: r.u64(),
        missed_deadlines: r.u64(),
        plant_losses: r.u64(),
        scene_losses: r.u64(),
        phase_transitions: r.u64(),
        error_count: r.u64(),
        rejected: r.u64s(),
        ..Self::default()
    };
    for l in &mut m.latency {
        let [count, p50_ns, p99_ns, p999_ns, max_ns] = r.u64s();
        *l = LatencySummary {
            count,
            p50_ns,
            p99_ns,
            p999_ns,
            max_ns,
        };
    }
    m.last_error = r.bytes();
    m.path_changes = r.u64();
    m.blocked_ns = r.u64();
    m
});

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reject::reason_of;
    use std::mem::offset_of;

    const NOW: u64 = 5_000_000_000;

    fn good() -> DaemonStatus {
        let mut m = DaemonStatus {
            header: Header::new(1234, 10, NOW),
            phase: Phase::Tracking as u32,
            flags: STATUS_PLANT_CONNECTED | STATUS_SCENE_CONNECTED,
            pid: 1234,
            path: 2,
            path_obstacle_id: 11,
            joint_count: 6,
            rate_hz: 1000.0,
            ticks: 5000,
            ..DaemonStatus::default()
        };
        m.rejected[RejectReason::StampTooOld.index()] = 3;
        m.set_last_error("plant lost at tick 4000");
        m
    }

    fn reason(m: &DaemonStatus) -> Option<RejectReason> {
        reason_of(m.validate(NOW, &ValidationParams::default()))
    }

    #[test]
    fn layout_matches_the_specification() {
        assert_eq!(offset_of!(DaemonStatus, phase), 24);
        assert_eq!(offset_of!(DaemonStatus, flags), 28);
        assert_eq!(offset_of!(DaemonStatus, pid), 32);
        assert_eq!(offset_of!(DaemonStatus, path), 36);
        assert_eq!(offset_of!(DaemonStatus, path_obstacle_id), 40);
        assert_eq!(offset_of!(DaemonStatus, joint_count), 44);
        assert_eq!(offset_of!(DaemonStatus, rate_hz), 48);
        assert_eq!(offset_of!(DaemonStatus, ticks), 56);
        assert_eq!(offset_of!(DaemonStatus, missed_deadlines), 64);
        assert_eq!(offset_of!(DaemonStatus, plant_losses), 72);
        assert_eq!(offset_of!(DaemonStatus, scene_losses), 80);
        assert_eq!(offset_of!(DaemonStatus, phase_transitions), 88);
        assert_eq!(offset_of!(DaemonStatus, error_count), 96);
        assert_eq!(offset_of!(DaemonStatus, rejected), 104);
        assert_eq!(offset_of!(DaemonStatus, latency), 232);
        assert_eq!(offset_of!(DaemonStatus, last_error), 552);
        assert_eq!(offset_of!(LatencySummary, p999_ns), 24);
        assert_eq!(offset_of!(DaemonStatus, path_changes), 680);
        assert_eq!(offset_of!(DaemonStatus, blocked_ns), 688);
        assert_eq!(size_of::<DaemonStatus>(), 696);
    }

    #[test]
    fn phases_round_trip_and_nothing_else_is_a_phase() {
        for v in 0..10u32 {
            match Phase::from_u32(v) {
                Some(p) => assert_eq!(p as u32, v),
                None => assert!(v > 4),
            }
        }
        assert_eq!(Phase::Holding.name(), "holding");
    }

    #[test]
    fn last_error_is_cut_at_a_char_boundary() {
        let mut m = DaemonStatus::default();
        assert_eq!(m.last_error(), Ok(""));
        let long = "é".repeat(100); // 200 bytes
        m.set_last_error(&long);
        let s = m.last_error().expect("valid utf-8");
        assert_eq!(s.len(), 128);
        assert_eq!(s, &long[..128]);
        m.set_last_error("short");
        assert_eq!(m.last_error(), Ok("short"));
    }

    #[test]
    fn each_bad_field_is_refused_with_its_reason() {
        let cases: &[crate::validate::Spoil<DaemonStatus>] = &[
            (|m| m.phase = 5, RejectReason::UnknownValue),
            (|m| m.path = MAX_PATH_INDEX + 1, RejectReason::UnknownValue),
            (|m| m.flags = 1 << 20, RejectReason::UnknownFlags),
            (|m| m.rate_hz = f64::NAN, RejectReason::NotFinite),
            (|m| m.rate_hz = 0.0, RejectReason::OutOfRange),
            (|m| m.last_error[0] = 0xFF, RejectReason::InvalidText),
        ];
        crate::validate::assert_refusals(good, |m| &mut m.header, reason, NOW, cases);
    }
}
