//! The records the producing threads push, and the fixed set of metrics.

/// Sentinel for "no value this tick" in a [`TickRecord`] field (e.g. no observation
/// used yet, no round trip measured).
pub const NONE: u64 = u64::MAX;

/// Number of low bits of [`TickRecord::flags`] the collector counts.
pub const FLAG_BITS: usize = 16;

/// The measured figures, each one histogram of ns values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Wake-up lateness of the control thread: woke - deadline.
    WakeLateness,
    /// Control tick compute time: wake to command published.
    TickCompute,
    /// Actual period: this wake - previous wake.
    Period,
    /// Age of the observation used by the tick: tick time - observation stamp.
    ObservationAge,
    /// Observation stamp (at its source) to command published.
    ObservationToCommand,
    /// Command published to the joint state that reflects it (round trip).
    CommandToState,
    /// Planner compute time per planning run.
    PlannerCompute,
}

impl Metric {
    /// Number of metrics.
    pub const COUNT: usize = 7;
    /// All metrics in index order.
    pub const ALL: [Metric; Metric::COUNT] = [
        Metric::WakeLateness,
        Metric::TickCompute,
        Metric::Period,
        Metric::ObservationAge,
        Metric::ObservationToCommand,
        Metric::CommandToState,
        Metric::PlannerCompute,
    ];

    /// Index into per-metric arrays (`ALL[m.index()] == m`).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Stable snake_case name: file names, interval-log tags, CSV rows.
    pub const fn name(self) -> &'static str {
        match self {
            Metric::WakeLateness => "wake_lateness",
            Metric::TickCompute => "tick_compute",
            Metric::Period => "period",
            Metric::ObservationAge => "observation_age",
            Metric::ObservationToCommand => "observation_to_command",
            Metric::CommandToState => "command_to_state",
            Metric::PlannerCompute => "planner_compute",
        }
    }
}

/// One control tick's figures. `Copy`, 72 bytes; fields that may be absent use
/// [`NONE`] (see [`TickRecord::opt`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TickRecord {
    /// Tick number (0, 1, 2, ...).
    pub tick: u64,
    /// Wake-up lateness, ns.
    pub wake_lateness_ns: u64,
    /// Tick compute time, ns.
    pub tick_compute_ns: u64,
    /// Period since the previous wake, ns; [`NONE`] on the first tick.
    pub period_ns: u64,
    /// Age of the observation used, ns; [`NONE`] if none used.
    pub obs_age_ns: u64,
    /// Observation stamp to command, ns; [`NONE`] if none.
    pub obs_to_cmd_ns: u64,
    /// Command to joint-state round trip, ns; [`NONE`] if not measured this tick.
    pub cmd_to_state_ns: u64,
    /// Whole periods skipped before this tick (`Wake::missed`).
    pub missed: u64,
    /// Bit flags defined by the control loop; the collector counts bits
    /// 0..[`FLAG_BITS`] separately.
    pub flags: u32,
}

impl TickRecord {
    /// A record for `tick` with every optional figure absent and zero timings.
    pub const fn new(tick: u64) -> Self {
        Self {
            tick,
            wake_lateness_ns: 0,
            tick_compute_ns: 0,
            period_ns: NONE,
            obs_age_ns: NONE,
            obs_to_cmd_ns: NONE,
            cmd_to_state_ns: NONE,
            missed: 0,
            flags: 0,
        }
    }

    /// `Option` to the sentinel encoding (`None` -> [`NONE`]).
    pub const fn opt(v: Option<u64>) -> u64 {
        match v {
            Some(x) => x,
            None => NONE,
        }
    }

    /// The value of `metric` in this record, `None` if absent (or not a tick metric).
    pub const fn get(&self, metric: Metric) -> Option<u64> {
        let v = match metric {
            Metric::WakeLateness => self.wake_lateness_ns,
            Metric::TickCompute => self.tick_compute_ns,
            Metric::Period => self.period_ns,
            Metric::ObservationAge => self.obs_age_ns,
            Metric::ObservationToCommand => self.obs_to_cmd_ns,
            Metric::CommandToState => self.cmd_to_state_ns,
            Metric::PlannerCompute => NONE,
        };
        if v == NONE { None } else { Some(v) }
    }
}

/// One planner run's figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlannerRecord {
    /// Planner run number.
    pub run: u64,
    /// Compute time of the run, ns.
    pub compute_ns: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_indices_and_names_are_consistent() {
        let mut names = std::collections::HashSet::new();
        for (i, m) in Metric::ALL.iter().enumerate() {
            assert_eq!(m.index(), i);
            assert!(names.insert(m.name()), "duplicate name {}", m.name());
            assert!(m.name().chars().all(|c| c.is_ascii_lowercase() || c == '_'));
        }
    }

    #[test]
    fn sentinel_round_trip() {
        let mut r = TickRecord::new(7);
        assert_eq!(r.get(Metric::Period), None);
        assert_eq!(r.get(Metric::WakeLateness), Some(0));
        r.obs_age_ns = TickRecord::opt(Some(42));
        r.cmd_to_state_ns = TickRecord::opt(None);
        assert_eq!(r.get(Metric::ObservationAge), Some(42));
        assert_eq!(r.get(Metric::CommandToState), None);
        assert_eq!(r.get(Metric::PlannerCompute), None);
        assert!(std::mem::size_of::<TickRecord>() <= 72);
    }
}
