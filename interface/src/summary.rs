//! The daemon's run summary: `summary.json` in its `--stats-dir`, written on exit
//! beside its histogram files, read by `pursuit run` and `pursuit bench`. A file,
//! not a shared-memory message: JSON through serde, one typed struct for the writer
//! and every reader.
//!
//! Latencies are in microseconds (`p50`, `p99`, `p999`, `max`, `mean`) with the
//! number of samples; counters are totals since the daemon started.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Name of the summary file in the daemon's statistics directory.
pub const SUMMARY_FILE: &str = "summary.json";

/// One latency histogram, in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LatencyUs {
    /// Samples recorded.
    pub count: u64,
    /// Median, us.
    pub p50: f64,
    /// 99th percentile, us.
    pub p99: f64,
    /// 99.9th percentile, us.
    pub p999: f64,
    /// Largest value (to the histogram's resolution), us.
    pub max: f64,
    /// Mean, us.
    pub mean: f64,
}

/// The daemon's histograms, one per measured figure (the names of its `.hgrm`
/// files).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SummaryLatencies {
    /// Control-thread wake-up lateness after its absolute deadline.
    pub wake_lateness: LatencyUs,
    /// Compute time of one control tick.
    pub tick_compute: LatencyUs,
    /// Time between successive ticks.
    pub period: LatencyUs,
    /// Age of the observation at its use.
    pub observation_age: LatencyUs,
    /// Observation stamp to the command computed from it.
    pub observation_to_command: LatencyUs,
    /// Command to the joint state echoing it (round trip through the plant).
    pub command_to_state: LatencyUs,
    /// Compute time of one planner run.
    pub planner_compute: LatencyUs,
}

/// What the real-time setup of the control thread achieved.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SummaryRt {
    /// `SCHED_FIFO` in effect.
    pub fifo: bool,
    /// Memory locked.
    pub mlock: bool,
    /// Pinned to its CPUs.
    pub pinned: bool,
    /// The setup report (each step and the errors of refused ones); `None` when the
    /// control thread never ran.
    pub report: Option<String>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DaemonSummary {
    /// Scenario name.
    pub scenario: String,
    /// Service prefix.
    pub prefix: String,
    /// Process id of the daemon.
    pub pid: u32,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Seconds the statistics ran.
    pub elapsed_s: f64,
    /// Control ticks run.
    pub ticks: u64,
    /// Deadlines skipped because a tick woke a whole period late or more.
    pub missed_deadlines: u64,
    /// Tick records the statistics received.
    pub tick_records: u64,
    /// Tick records dropped (the ring to the statistics thread was full).
    pub dropped_tick_records: u64,
    /// Planner runs.
    pub planner_runs: u64,
    /// Values above the histograms' range (clamped to the top).
    pub saturated_values: u64,
    /// Phase at the end (`waiting` .. `holding`).
    pub phase: String,
    /// Chosen path C_k at the end (0: none).
    pub path: u32,
    /// Times the path in force changed after the first plan.
    #[serde(default)]
    pub path_changes: u64,
    /// Time the avoidance constraints held the arm back from its goal, s.
    #[serde(default)]
    pub blocked_s: f64,
    /// Escapes of the guard for link 1 (times it began to turn joint 1 out of a
    /// way that moving obstacles were closing).
    #[serde(default)]
    pub guard_escapes: u64,
    /// Time the guard for link 1 spent turning joint 1, s.
    #[serde(default)]
    pub guard_escape_s: f64,
    /// Times the plant went silent.
    pub plant_losses: u64,
    /// Times the observations went stale.
    pub scene_losses: u64,
    /// Phase changes.
    pub phase_transitions: u64,
    /// Faults counted.
    pub error_count: u64,
    /// Messages refused, by reason name (`docs/interface.md` section 4).
    pub rejected: BTreeMap<String, u64>,
    /// Real-time setup.
    pub rt: SummaryRt,
    /// Latencies, us.
    pub latency_us: SummaryLatencies,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_json_with_the_documented_keys() {
        let mut s = DaemonSummary {
            scenario: "fig12".into(),
            ticks: 9500,
            missed_deadlines: 2,
            ..DaemonSummary::default()
        };
        s.latency_us.tick_compute.p99 = 14.9;
        s.rejected.insert("not_finite".into(), 3);
        let text = serde_json::to_string(&s).expect("serialize");
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(v["ticks"], 9500);
        assert_eq!(v["latency_us"]["tick_compute"]["p99"], 14.9);
        assert_eq!(v["rt"]["pinned"], false);
        assert_eq!(v["rejected"]["not_finite"], 3);
        let back: DaemonSummary = serde_json::from_str(&text).expect("deserialize");
        assert_eq!(back, s);
    }
}
