//! The producing ends: wait-free, allocation-free, never blocking.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use super::record::{PlannerRecord, TickRecord};

/// A producing thread's end of a record ring: pushes never block; a full ring drops
/// the record and counts it.
pub struct Sink<T> {
    tx: rtrb::Producer<T>,
    dropped: Arc<AtomicU64>,
}

/// The control thread's end of the tick ring.
pub type TickSink = Sink<TickRecord>;
/// The planner thread's end of the planner ring.
pub type PlannerSink = Sink<PlannerRecord>;

impl<T> Sink<T> {
    pub(super) fn new(tx: rtrb::Producer<T>, dropped: Arc<AtomicU64>) -> Self {
        Self { tx, dropped }
    }

    /// Queues `rec`; if the ring is full, counts a dropped record instead and returns
    /// false. Wait-free, allocation-free.
    pub fn push(&mut self, rec: T) -> bool {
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

impl<T> std::fmt::Debug for Sink<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sink")
            .field("record", &std::any::type_name::<T>())
            .field("free", &self.tx.slots())
            .field("dropped", &self.dropped())
            .finish()
    }
}
