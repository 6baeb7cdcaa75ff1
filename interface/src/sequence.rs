//! Refusing old and duplicate messages: one [`SequenceTracker`] per subscribed topic.

use crate::header::Header;
use crate::reject::Rejection;

/// How an accepted sequence number relates to the previous one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SequenceStep {
    /// The first message seen (or the first after [`SequenceTracker::reset`]).
    First,
    /// Same source, sequence moved forward; `skipped` messages were never seen
    /// (normal with latest-value delivery when the publisher is faster than the reader).
    Next {
        /// `sequence - last - 1`.
        skipped: u64,
    },
    /// A different `source_id` than before: a restarted or replaced publisher. Its
    /// numbering starts afresh.
    NewSource {
        /// The source seen before.
        previous_source: u32,
    },
}

/// Tracks the last accepted `(source_id, sequence)` of one topic and refuses a
/// sequence that does not move forward for the same source.
///
/// Use [`accept`](Self::accept) only after the message passed content validation, so a
/// bad message does not advance the tracker. A publisher restarted with the same
/// `source_id` (publishers should use their process id to avoid that) would be
/// refused until [`reset`](Self::reset): call it when the data-level watchdog declares
/// the peer lost, which happens on its own because refused messages do not feed the
/// watchdog.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceTracker {
    last: Option<(u32, u64)>,
}

impl SequenceTracker {
    /// A tracker that has seen nothing.
    pub const fn new() -> Self {
        Self { last: None }
    }

    /// What accepting `h` would mean, without recording it.
    pub fn check(&self, h: &Header) -> Result<SequenceStep, Rejection> {
        match self.last {
            None => Ok(SequenceStep::First),
            Some((source, _)) if source != h.source_id => Ok(SequenceStep::NewSource {
                previous_source: source,
            }),
            Some((_, last)) if h.sequence > last => Ok(SequenceStep::Next {
                skipped: h.sequence - last - 1,
            }),
            Some((_, last)) => Err(Rejection::SequenceNotIncreasing {
                got: h.sequence,
                last,
                source_id: h.source_id,
            }),
        }
    }

    /// [`check`](Self::check), and record `h` when accepted.
    pub fn accept(&mut self, h: &Header) -> Result<SequenceStep, Rejection> {
        let step = self.check(h)?;
        self.last = Some((h.source_id, h.sequence));
        Ok(step)
    }

    /// Forget the last message (after a peer loss).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The last accepted `(source_id, sequence)`.
    pub const fn last(&self) -> Option<(u32, u64)> {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reject::RejectReason;

    fn h(source: u32, seq: u64) -> Header {
        Header::new(source, seq, 0)
    }

    #[test]
    fn forward_old_duplicate_and_new_source() {
        let mut t = SequenceTracker::new();
        assert_eq!(t.accept(&h(1, 5)), Ok(SequenceStep::First));
        assert_eq!(t.accept(&h(1, 6)), Ok(SequenceStep::Next { skipped: 0 }));
        assert_eq!(t.accept(&h(1, 10)), Ok(SequenceStep::Next { skipped: 3 }));
        let dup = t.accept(&h(1, 10)).map_err(|e| e.reason());
        assert_eq!(dup, Err(RejectReason::SequenceNotIncreasing));
        let old = t.accept(&h(1, 2));
        assert_eq!(
            old,
            Err(Rejection::SequenceNotIncreasing {
                got: 2,
                last: 10,
                source_id: 1
            })
        );
        assert_eq!(t.last(), Some((1, 10)), "refusals do not move the tracker");
        assert_eq!(
            t.accept(&h(2, 0)),
            Ok(SequenceStep::NewSource { previous_source: 1 })
        );
        assert_eq!(t.accept(&h(2, 1)), Ok(SequenceStep::Next { skipped: 0 }));
    }

    #[test]
    fn check_does_not_record_and_reset_forgets() {
        let mut t = SequenceTracker::new();
        assert_eq!(t.accept(&h(1, 100)), Ok(SequenceStep::First));
        assert!(t.check(&h(1, 101)).is_ok());
        assert!(t.check(&h(1, 101)).is_ok(), "check alone records nothing");
        assert!(t.accept(&h(1, 1)).is_err());
        t.reset();
        assert_eq!(t.accept(&h(1, 1)), Ok(SequenceStep::First));
        assert_eq!(
            t.accept(&h(1, u64::MAX)),
            Ok(SequenceStep::Next {
                skipped: u64::MAX - 2
            })
        );
    }
}
