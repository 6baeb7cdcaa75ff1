//! The producing ends: wait-free, allocation-free, never blocking.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use super::record::{PlannerRecord, TickRecord};

/// The control thread's end of the tick ring.
pub struct TickSink {
    tx: rtrb::Producer<TickRecord>,
    dropped: Arc<AtomicU64>,
}

impl TickSink {
    pub(super) fn new(tx: rtrb::Producer<TickRecord>, dropped: Arc<AtomicU64>) -> Self {
        Self { tx, dropped }
    }

    /// Queues `rec`; if the ring is full, counts a dropped record instead and returns
    /// false. Wait-free, allocation-free.
    pub fn push(&mut self, rec: TickRecord) -> bool {
        match self.tx.push(rec) {
            Ok(()) => true,
            Err(_) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Records dropped so far because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

/// The planner thread's end of the planner ring.
pub struct PlannerSink {
    tx: rtrb::Producer<PlannerRecord>,
    dropped: Arc<AtomicU64>,
}

impl PlannerSink {
    pub(super) fn new(tx: rtrb::Producer<PlannerRecord>, dropped: Arc<AtomicU64>) -> Self {
        Self { tx, dropped }
    }

    /// Queues `rec`; if the ring is full, counts a dropped record and returns false.
    pub fn push(&mut self, rec: PlannerRecord) -> bool {
        match self.tx.push(rec) {
            Ok(()) => true,
            Err(_) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Records dropped so far because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

impl std::fmt::Debug for TickSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TickSink")
            .field("free", &self.tx.slots())
            .field("dropped", &self.dropped())
            .finish()
    }
}

impl std::fmt::Debug for PlannerSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlannerSink")
            .field("free", &self.tx.slots())
            .field("dropped", &self.dropped())
            .finish()
    }
}
