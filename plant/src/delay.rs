//! The transport-delay line: a fixed ring of commands waiting for their release time.
//! Allocated once; `push`, `pop_due` and `clear` allocate nothing.

use pursuit_interface::ValidJointCommand;

/// A command and the time it is to be applied, monotonic ns.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    release_ns: u64,
    command: ValidJointCommand,
}

/// First-in first-out commands with release times, capacity fixed at construction.
/// When full, a push drops the oldest entry (and counts it): the arm takes at most one
/// command per period, so a capacity of `delay / period + 2` never overflows.
#[derive(Debug, Clone)]
pub struct DelayRing {
    slots: Box<[Option<Entry>]>,
    head: usize,
    len: usize,
    dropped: u64,
}

impl DelayRing {
    /// A ring holding up to `capacity` commands (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self {
            slots: vec![None; capacity.max(1)].into_boxed_slice(),
            head: 0,
            len: 0,
            dropped: 0,
        }
    }

    /// Capacity, entries.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }

    /// Entries waiting.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Nothing waiting.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Entries dropped because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Queues `command` for `release_ns`. Release times are expected in
    /// non-decreasing order (each is receive time plus the same delay).
    pub fn push(&mut self, release_ns: u64, command: ValidJointCommand) {
        let cap = self.slots.len();
        if self.len == cap {
            self.head = (self.head + 1) % cap;
            self.len -= 1;
            self.dropped += 1;
        }
        let tail = (self.head + self.len) % cap;
        self.slots[tail] = Some(Entry {
            release_ns,
            command,
        });
        self.len += 1;
    }

    /// Removes every entry due at `now_ns` and returns the newest of them (the older
    /// ones are superseded: the arm only ever follows the latest command).
    pub fn pop_due(&mut self, now_ns: u64) -> Option<ValidJointCommand> {
        let mut newest = None;
        while self.len > 0 {
            match self.slots[self.head] {
                Some(e) if e.release_ns <= now_ns => {
                    newest = Some(e.command);
                    self.slots[self.head] = None;
                    self.head = (self.head + 1) % self.slots.len();
                    self.len -= 1;
                }
                _ => break,
            }
        }
        newest
    }

    /// Drops every waiting entry (not counted as overflow).
    pub fn clear(&mut self) {
        for s in self.slots.iter_mut() {
            *s = None;
        }
        self.head = 0;
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::{Header, MAX_JOINTS};

    fn cmd(seq: u64) -> ValidJointCommand {
        ValidJointCommand {
            header: Header::new(1, seq, seq * 10),
            joint_count: 1,
            hold: false,
            position_rad: [seq as f64; MAX_JOINTS],
            velocity_rad_s: [0.0; MAX_JOINTS],
        }
    }

    #[test]
    fn releases_in_order_and_only_when_due() {
        let mut r = DelayRing::new(4);
        r.push(100, cmd(1));
        r.push(200, cmd(2));
        r.push(300, cmd(3));
        assert_eq!(r.pop_due(99), None);
        assert_eq!(r.pop_due(100).map(|c| c.header.sequence), Some(1));
        // Two due at once: the newer wins, both leave.
        assert_eq!(r.pop_due(350).map(|c| c.header.sequence), Some(3));
        assert!(r.is_empty());
        assert_eq!(r.pop_due(u64::MAX), None);
    }

    #[test]
    fn wraps_around_and_drops_the_oldest_when_full() {
        let mut r = DelayRing::new(3);
        for k in 1..=10u64 {
            r.push(k * 10, cmd(k));
            if k % 2 == 0 {
                assert_eq!(
                    r.pop_due(k * 10 - 10).map(|c| c.header.sequence),
                    Some(k - 1)
                );
            }
        }
        assert_eq!(
            r.dropped(),
            0,
            "popping every other push keeps it below capacity"
        );
        let mut full = DelayRing::new(2);
        full.push(1, cmd(1));
        full.push(2, cmd(2));
        full.push(3, cmd(3));
        assert_eq!(full.dropped(), 1);
        assert_eq!(full.len(), 2);
        assert_eq!(full.pop_due(1), None, "the oldest (release 1) was dropped");
        assert_eq!(full.pop_due(2).map(|c| c.header.sequence), Some(2));
        full.clear();
        assert!(full.is_empty());
        assert_eq!(full.pop_due(u64::MAX), None);
    }
}
