//! Why an incoming message was refused: [`Rejection`] carries the numbers that
//! explain it, [`RejectReason`] is the plain counter index for statistics.

/// The reason a message was dropped, as a counter index.
///
/// `DaemonStatus::rejected[reason as usize]` counts each. The numeric values are part
/// of the wire contract (see `docs/interface.md`): new reasons get new numbers, old
/// numbers never change meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum RejectReason {
    /// `header.protocol_version` is not [`crate::PROTOCOL_VERSION`].
    ProtocolVersion = 0,
    /// A floating-point field that is used is NaN or infinite.
    NotFinite = 1,
    /// A finite value outside its documented range.
    OutOfRange = 2,
    /// `joint_count` outside `1..=MAX_JOINTS`.
    JointCount = 3,
    /// `joint_count` differs from the count the receiver expects.
    JointCountMismatch = 4,
    /// `obstacle_count` above [`crate::MAX_OBSERVED_OBSTACLES`].
    ObstacleCount = 5,
    /// Joint limits that contradict themselves (`min >= max`, `max_velocity <= 0`).
    InconsistentLimits = 6,
    /// A flag bit that this protocol version does not define is set.
    UnknownFlags = 7,
    /// An enumerated field (phase, path kind, control command) has an undefined value.
    UnknownValue = 8,
    /// A text field is not UTF-8.
    InvalidText = 9,
    /// The sequence number did not move forward for its source (old or duplicate).
    SequenceNotIncreasing = 10,
    /// `stamp_ns` lies further in the future than the tolerance allows.
    StampInFuture = 11,
    /// `stamp_ns` lies further in the past than the maximum age allows.
    StampTooOld = 12,
    /// A command from a second source while another still commands the plant (one
    /// commander per arm, `docs/interface.md` 3.2).
    SecondCommander = 13,
}

impl RejectReason {
    /// Number of defined reasons.
    pub const COUNT: usize = 14;

    /// Every reason, in counter order (`ALL[i] as usize == i`).
    pub const ALL: [RejectReason; Self::COUNT] = [
        Self::ProtocolVersion,
        Self::NotFinite,
        Self::OutOfRange,
        Self::JointCount,
        Self::JointCountMismatch,
        Self::ObstacleCount,
        Self::InconsistentLimits,
        Self::UnknownFlags,
        Self::UnknownValue,
        Self::InvalidText,
        Self::SequenceNotIncreasing,
        Self::StampInFuture,
        Self::StampTooOld,
        Self::SecondCommander,
    ];

    /// The counter index, `self as usize`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// A short snake_case name for logs and status displays.
    pub const fn name(self) -> &'static str {
        match self {
            Self::ProtocolVersion => "protocol_version",
            Self::NotFinite => "not_finite",
            Self::OutOfRange => "out_of_range",
            Self::JointCount => "joint_count",
            Self::JointCountMismatch => "joint_count_mismatch",
            Self::ObstacleCount => "obstacle_count",
            Self::InconsistentLimits => "inconsistent_limits",
            Self::UnknownFlags => "unknown_flags",
            Self::UnknownValue => "unknown_value",
            Self::InvalidText => "invalid_text",
            Self::SequenceNotIncreasing => "sequence_not_increasing",
            Self::StampInFuture => "stamp_in_future",
            Self::StampTooOld => "stamp_too_old",
            Self::SecondCommander => "second_commander",
        }
    }
}

/// Slots for reject counters in `DaemonStatus` (room for reasons added later without
/// changing the layout; slots at and above [`RejectReason::COUNT`] stay 0).
pub const REJECT_COUNTER_SLOTS: usize = 16;

const _: () = assert!(RejectReason::COUNT <= REJECT_COUNTER_SLOTS);

/// Which reasons were seen already: a receiver logs the first refusal of each kind
/// and only counts the rest (so a hostile publisher cannot flood the log).
/// Fixed size, allocation-free.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FirstOfKind([bool; REJECT_COUNTER_SLOTS]);

impl FirstOfKind {
    /// Nothing seen yet.
    pub const fn new() -> Self {
        Self([false; REJECT_COUNTER_SLOTS])
    }

    /// True the first time `reason` is seen, false after.
    pub fn first(&mut self, reason: RejectReason) -> bool {
        let seen = &mut self.0[reason.index()];
        !std::mem::replace(seen, true)
    }
}

/// A refused message, with the numbers that explain the refusal.
///
/// Every variant names the `source_id` from the message header, so a log line says
/// which publisher misbehaves. `field` names the message field as in
/// `docs/interface.md`; `index` is the array element (joint or obstacle), 0 for
/// scalar fields.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// The header's protocol version is not the one this build speaks.
    #[error("protocol version {got} from source {source_id}, expected {expected}")]
    ProtocolVersion {
        /// Version in the message.
        got: u32,
        /// [`crate::PROTOCOL_VERSION`].
        expected: u32,
        /// Header source id.
        source_id: u32,
    },
    /// NaN or infinity in a field that is used.
    #[error("{field}[{index}] = {value} from source {source_id} is not finite")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// Element index.
        index: usize,
        /// The offending value.
        value: f64,
        /// Header source id.
        source_id: u32,
    },
    /// A finite value outside `[min, max]`.
    #[error("{field}[{index}] = {value} from source {source_id} outside [{min}, {max}]")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// Element index.
        index: usize,
        /// The offending value.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// Header source id.
        source_id: u32,
    },
    /// `joint_count` outside the accepted range.
    #[error("joint count {got} from source {source_id} outside {min}..={max}")]
    JointCount {
        /// Count in the message.
        got: u32,
        /// Smallest accepted count.
        min: u32,
        /// Largest accepted count.
        max: u32,
        /// Header source id.
        source_id: u32,
    },
    /// `joint_count` is valid on the wire but not what the receiver is configured for.
    #[error("joint count {got} from source {source_id}, expected {expected}")]
    JointCountMismatch {
        /// Count in the message.
        got: u32,
        /// Count the receiver expects.
        expected: u32,
        /// Header source id.
        source_id: u32,
    },
    /// `obstacle_count` above the array size.
    #[error("obstacle count {got} from source {source_id} above {max}")]
    ObstacleCount {
        /// Count in the message.
        got: u32,
        /// [`crate::MAX_OBSERVED_OBSTACLES`].
        max: u32,
        /// Header source id.
        source_id: u32,
    },
    /// Joint limits of one joint contradict each other.
    #[error(
        "joint {index} limits from source {source_id}: min {min} rad, max {max} rad, max velocity {max_velocity} rad/s"
    )]
    InconsistentLimits {
        /// Joint index.
        index: usize,
        /// Reported lower limit, rad.
        min: f64,
        /// Reported upper limit, rad.
        max: f64,
        /// Reported velocity limit, rad/s.
        max_velocity: f64,
        /// Header source id.
        source_id: u32,
    },
    /// Undefined flag bits are set.
    #[error("{field} = {value:#x} from source {source_id} sets bits outside {known:#x}")]
    UnknownFlags {
        /// Field name.
        field: &'static str,
        /// Value in the message.
        value: u32,
        /// Mask of the defined bits.
        known: u32,
        /// Header source id.
        source_id: u32,
    },
    /// An enumerated field has an undefined value.
    #[error("{field} = {value} from source {source_id} is not a defined value")]
    UnknownValue {
        /// Field name.
        field: &'static str,
        /// Value in the message.
        value: u32,
        /// Header source id.
        source_id: u32,
    },
    /// A text field is not UTF-8 (up to its first NUL byte).
    #[error("{field} from source {source_id} is not UTF-8 (error at byte {valid_up_to})")]
    InvalidText {
        /// Field name.
        field: &'static str,
        /// Length of the valid UTF-8 prefix.
        valid_up_to: usize,
        /// Header source id.
        source_id: u32,
    },
    /// The sequence number did not increase for this source.
    #[error("sequence {got} from source {source_id} does not follow {last}")]
    SequenceNotIncreasing {
        /// Sequence in the message.
        got: u64,
        /// Last accepted sequence from this source.
        last: u64,
        /// Header source id.
        source_id: u32,
    },
    /// The stamp is ahead of the receiver's clock by more than the tolerance.
    #[error(
        "stamp {stamp_ns} ns from source {source_id} is ahead of now {now_ns} ns by more than {tolerance_ns} ns"
    )]
    StampInFuture {
        /// Stamp in the message, CLOCK_MONOTONIC ns.
        stamp_ns: u64,
        /// Receiver's clock, CLOCK_MONOTONIC ns.
        now_ns: u64,
        /// Accepted lead, ns.
        tolerance_ns: u64,
        /// Header source id.
        source_id: u32,
    },
    /// The stamp is older than the maximum age.
    #[error(
        "stamp {stamp_ns} ns from source {source_id} is older than {max_age_ns} ns at now {now_ns} ns"
    )]
    StampTooOld {
        /// Stamp in the message, CLOCK_MONOTONIC ns.
        stamp_ns: u64,
        /// Receiver's clock, CLOCK_MONOTONIC ns.
        now_ns: u64,
        /// Accepted age, ns.
        max_age_ns: u64,
        /// Header source id.
        source_id: u32,
    },
    /// A valid command from `source_id` while `commander` still commands the plant
    /// (its newest command is younger than the watchdog).
    #[error(
        "command from source {source_id} while source {commander} commands this plant (one commander at a time; it may take over {watchdog_ns} ns after the other's last command)"
    )]
    SecondCommander {
        /// Header source id of the refused command.
        source_id: u32,
        /// Source id of the commander in charge.
        commander: u32,
        /// The plant's command watchdog, ns.
        watchdog_ns: u64,
    },
}

impl Rejection {
    /// The counter this rejection increments.
    pub const fn reason(&self) -> RejectReason {
        match self {
            Self::ProtocolVersion { .. } => RejectReason::ProtocolVersion,
            Self::NotFinite { .. } => RejectReason::NotFinite,
            Self::OutOfRange { .. } => RejectReason::OutOfRange,
            Self::JointCount { .. } => RejectReason::JointCount,
            Self::JointCountMismatch { .. } => RejectReason::JointCountMismatch,
            Self::ObstacleCount { .. } => RejectReason::ObstacleCount,
            Self::InconsistentLimits { .. } => RejectReason::InconsistentLimits,
            Self::UnknownFlags { .. } => RejectReason::UnknownFlags,
            Self::UnknownValue { .. } => RejectReason::UnknownValue,
            Self::InvalidText { .. } => RejectReason::InvalidText,
            Self::SequenceNotIncreasing { .. } => RejectReason::SequenceNotIncreasing,
            Self::StampInFuture { .. } => RejectReason::StampInFuture,
            Self::StampTooOld { .. } => RejectReason::StampTooOld,
            Self::SecondCommander { .. } => RejectReason::SecondCommander,
        }
    }
}

/// The reason of a refused validation, `None` when it passed (the message tests'
/// shorthand).
#[cfg(test)]
pub(crate) fn reason_of<T>(r: Result<T, Rejection>) -> Option<RejectReason> {
    r.err().map(|e| e.reason())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_is_in_counter_order_and_names_are_distinct() {
        for (i, r) in RejectReason::ALL.iter().enumerate() {
            assert_eq!(r.index(), i);
        }
        for a in RejectReason::ALL {
            for b in RejectReason::ALL {
                if a != b {
                    assert_ne!(a.name(), b.name());
                }
            }
        }
    }

    #[test]
    fn protocol_version_message_names_both_versions_and_the_source() {
        let r = Rejection::ProtocolVersion {
            got: 0,
            expected: 1,
            source_id: 7,
        };
        assert_eq!(
            r.to_string(),
            "protocol version 0 from source 7, expected 1"
        );
        assert_eq!(r.reason(), RejectReason::ProtocolVersion);
    }

    #[test]
    fn first_of_kind_is_true_once_per_reason() {
        let mut f = FirstOfKind::new();
        assert!(f.first(RejectReason::NotFinite));
        assert!(!f.first(RejectReason::NotFinite));
        assert!(f.first(RejectReason::StampTooOld));
        assert!(!f.first(RejectReason::StampTooOld));
    }
}
