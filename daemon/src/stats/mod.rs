//! The measured figures the daemon keeps (docs/architecture.md, "Measured figures"), in ns.
//!
//! Data flow, with nothing on the control thread that allocates, locks or logs:
//!
//! ```text
//! control thread --TickRecord-->    [rtrb SPSC ring] --\
//!                                                       >-- StatsCollector (stats thread)
//! planner thread --PlannerRecord--> [rtrb SPSC ring] --/     HdrHistograms, counters,
//!                                                            summary(), files on exit
//! ```
//!
//! A full ring never blocks the producer: the record is dropped and counted (an
//! atomic shared with the collector). Each [`Metric`] has one preallocated
//! HdrHistogram covering [`HIST_LOW_NS`]..=[`HIST_HIGH_NS`] at [`HIST_SIGFIG`]
//! significant digits, without auto-resize; larger values are clamped to the top and
//! counted as saturated.

mod collector;
mod export;
mod record;
mod sink;

pub use collector::{MetricSummary, StatsCollector, StatsSummary};
pub use record::{FLAG_BITS, Metric, NONE, PlannerRecord, TickRecord};
pub use sink::{PlannerSink, Sink, TickSink};

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicU64;

/// Lowest value the histograms resolve, ns.
pub const HIST_LOW_NS: u64 = 1;
/// Highest value the histograms hold (10 s), ns; larger values are clamped.
pub const HIST_HIGH_NS: u64 = 10_000_000_000;
/// Significant decimal digits the histograms keep.
pub const HIST_SIGFIG: u8 = 3;

/// Sizes of the rings between the producing threads and the stats thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatsConfig {
    /// Tick records the ring holds before it drops. The stats thread must drain
    /// within `capacity / rate`; typical 8192 (8 s at 1 kHz, 0.8 s at 10 kHz; 72
    /// bytes a record).
    pub tick_ring_capacity: usize,
    /// Planner records the ring holds before it drops. Typical 1024 (51 s at 20 Hz).
    pub planner_ring_capacity: usize,
}

impl Default for StatsConfig {
    fn default() -> Self {
        Self {
            tick_ring_capacity: 8192,
            planner_ring_capacity: 1024,
        }
    }
}

/// Errors of the statistics module.
#[derive(Debug, thiserror::Error)]
pub enum StatsError {
    /// A ring capacity of zero.
    #[error("{ring} ring capacity must be at least 1, got {capacity}")]
    ZeroCapacity {
        /// Which ring ("tick" or "planner").
        ring: &'static str,
        /// The rejected capacity.
        capacity: usize,
    },
    /// Creating a histogram failed (cannot happen with the fixed bounds).
    #[error("cannot create histogram {low}..={high} ns at {sigfig} digits: {source:?}")]
    Histogram {
        /// Lowest value, ns.
        low: u64,
        /// Highest value, ns.
        high: u64,
        /// Significant digits.
        sigfig: u8,
        /// The crate's error.
        source: hdrhistogram::CreationError,
    },
    /// Writing a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file (or directory).
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Serialising a histogram into the interval log failed.
    #[error("cannot serialise histogram {metric} into {}: {reason}", path.display())]
    Serialize {
        /// The interval log file.
        path: PathBuf,
        /// The metric whose histogram failed.
        metric: &'static str,
        /// The serialiser's message.
        reason: String,
    },
}

/// Creates the two producer ends and the collector that drains them.
/// Everything is allocated here; pushing and draining allocate nothing.
pub fn stats_channels(
    cfg: &StatsConfig,
) -> Result<(TickSink, PlannerSink, StatsCollector), StatsError> {
    if cfg.tick_ring_capacity == 0 {
        return Err(StatsError::ZeroCapacity {
            ring: "tick",
            capacity: 0,
        });
    }
    if cfg.planner_ring_capacity == 0 {
        return Err(StatsError::ZeroCapacity {
            ring: "planner",
            capacity: 0,
        });
    }
    let (tick_tx, tick_rx) = rtrb::RingBuffer::new(cfg.tick_ring_capacity);
    let (plan_tx, plan_rx) = rtrb::RingBuffer::new(cfg.planner_ring_capacity);
    let tick_dropped = Arc::new(AtomicU64::new(0));
    let plan_dropped = Arc::new(AtomicU64::new(0));
    let collector =
        StatsCollector::new(tick_rx, plan_rx, tick_dropped.clone(), plan_dropped.clone())?;
    Ok((
        TickSink::new(tick_tx, tick_dropped),
        PlannerSink::new(plan_tx, plan_dropped),
        collector,
    ))
}
