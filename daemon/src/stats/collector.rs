//! The stats thread's side: drains the rings into the histograms and counters.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::SystemTime;

use hdrhistogram::Histogram;

use super::record::{FLAG_BITS, Metric, PlannerRecord, TickRecord};
use super::{HIST_HIGH_NS, HIST_LOW_NS, HIST_SIGFIG, StatsError};
use pursuit_rt::clock::monotonic_ns;

/// One metric's distribution, ns. All zero when `count == 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MetricSummary {
    /// Values recorded.
    pub count: u64,
    /// Median, ns.
    pub p50_ns: u64,
    /// 99th percentile, ns.
    pub p99_ns: u64,
    /// 99.9th percentile, ns.
    pub p999_ns: u64,
    /// Largest value (to histogram resolution), ns.
    pub max_ns: u64,
    /// Mean, ns.
    pub mean_ns: f64,
}

/// Everything the collector knows, as plain `Copy` data for status and reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StatsSummary {
    /// Per metric, indexed by [`Metric::index`]; see [`StatsSummary::metric`].
    pub metrics: [MetricSummary; Metric::COUNT],
    /// Tick records received.
    pub ticks: u64,
    /// Deadlines missed (sum of `TickRecord::missed`).
    pub missed_deadlines: u64,
    /// Tick records dropped because the ring was full.
    pub dropped_tick_records: u64,
    /// Planner records received.
    pub planner_runs: u64,
    /// Planner records dropped because the ring was full.
    pub dropped_planner_records: u64,
    /// Values above the histogram range, clamped to its top (all metrics).
    pub saturated_values: u64,
    /// Ticks with flag bit `i` set, for `i` in 0..[`FLAG_BITS`].
    pub flag_counts: [u64; FLAG_BITS],
    /// Seconds the collector has been running.
    pub elapsed_s: f64,
}

impl StatsSummary {
    /// The summary of `metric`.
    pub fn metric(&self, metric: Metric) -> &MetricSummary {
        &self.metrics[metric.index()]
    }
}

/// Owns the histograms and counters; lives on the stats thread.
pub struct StatsCollector {
    tick_rx: rtrb::Consumer<TickRecord>,
    plan_rx: rtrb::Consumer<PlannerRecord>,
    tick_dropped: Arc<AtomicU64>,
    plan_dropped: Arc<AtomicU64>,
    hists: [Histogram<u64>; Metric::COUNT],
    ticks: u64,
    missed: u64,
    planner_runs: u64,
    saturated: u64,
    flag_counts: [u64; FLAG_BITS],
    pub(super) started_mono_ns: u64,
    pub(super) started_wall: SystemTime,
}

fn new_hist() -> Result<Histogram<u64>, StatsError> {
    let mut h =
        Histogram::new_with_bounds(HIST_LOW_NS, HIST_HIGH_NS, HIST_SIGFIG).map_err(|source| {
            StatsError::Histogram {
                low: HIST_LOW_NS,
                high: HIST_HIGH_NS,
                sigfig: HIST_SIGFIG,
                source,
            }
        })?;
    h.auto(false);
    Ok(h)
}

impl StatsCollector {
    pub(super) fn new(
        tick_rx: rtrb::Consumer<TickRecord>,
        plan_rx: rtrb::Consumer<PlannerRecord>,
        tick_dropped: Arc<AtomicU64>,
        plan_dropped: Arc<AtomicU64>,
    ) -> Result<Self, StatsError> {
        let hists = [
            new_hist()?,
            new_hist()?,
            new_hist()?,
            new_hist()?,
            new_hist()?,
            new_hist()?,
            new_hist()?,
        ];
        Ok(Self {
            tick_rx,
            plan_rx,
            tick_dropped,
            plan_dropped,
            hists,
            ticks: 0,
            missed: 0,
            planner_runs: 0,
            saturated: 0,
            flag_counts: [0; FLAG_BITS],
            started_mono_ns: monotonic_ns(),
            started_wall: SystemTime::now(),
        })
    }

    fn record_value(&mut self, metric: Metric, value: u64) {
        if value > HIST_HIGH_NS {
            self.saturated += 1;
        }
        self.hists[metric.index()].saturating_record(value);
    }

    /// Records one tick directly (what [`drain`](Self::drain) does per record).
    pub fn record_tick(&mut self, rec: &TickRecord) {
        self.ticks += 1;
        self.missed += rec.missed;
        for m in Metric::ALL {
            if let Some(v) = rec.get(m) {
                self.record_value(m, v);
            }
        }
        for (bit, count) in self.flag_counts.iter_mut().enumerate() {
            if rec.flags & (1 << bit) != 0 {
                *count += 1;
            }
        }
    }

    /// Records one planner run directly.
    pub fn record_planner(&mut self, rec: &PlannerRecord) {
        self.planner_runs += 1;
        self.record_value(Metric::PlannerCompute, rec.compute_ns);
    }

    /// Drains both rings; returns the number of records taken. Allocation-free.
    /// Call it often enough that the rings never fill (see `StatsConfig`).
    pub fn drain(&mut self) -> usize {
        let mut n = 0;
        while let Ok(rec) = self.tick_rx.pop() {
            self.record_tick(&rec);
            n += 1;
        }
        while let Ok(rec) = self.plan_rx.pop() {
            self.record_planner(&rec);
            n += 1;
        }
        n
    }

    /// True when both producers are gone (their threads ended) and the rings are
    /// empty: the stats thread can stop.
    pub fn producers_gone(&self) -> bool {
        self.tick_rx.is_abandoned()
            && self.plan_rx.is_abandoned()
            && self.tick_rx.is_empty()
            && self.plan_rx.is_empty()
    }

    /// The histogram of `metric` (values in ns).
    pub fn histogram(&self, metric: Metric) -> &Histogram<u64> {
        &self.hists[metric.index()]
    }

    /// Current figures.
    pub fn summary(&self) -> StatsSummary {
        let mut metrics = [MetricSummary::default(); Metric::COUNT];
        for (s, h) in metrics.iter_mut().zip(self.hists.iter()) {
            if !h.is_empty() {
                *s = MetricSummary {
                    count: h.len(),
                    p50_ns: h.value_at_quantile(0.5),
                    p99_ns: h.value_at_quantile(0.99),
                    p999_ns: h.value_at_quantile(0.999),
                    max_ns: h.max(),
                    mean_ns: h.mean(),
                };
            }
        }
        StatsSummary {
            metrics,
            ticks: self.ticks,
            missed_deadlines: self.missed,
            dropped_tick_records: self.tick_dropped.load(Ordering::Relaxed),
            planner_runs: self.planner_runs,
            dropped_planner_records: self.plan_dropped.load(Ordering::Relaxed),
            saturated_values: self.saturated,
            flag_counts: self.flag_counts,
            elapsed_s: monotonic_ns().saturating_sub(self.started_mono_ns) as f64 * 1e-9,
        }
    }
}

impl std::fmt::Debug for StatsCollector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StatsCollector")
            .field("ticks", &self.ticks)
            .field("planner_runs", &self.planner_runs)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::super::{StatsConfig, stats_channels};
    use super::*;

    fn small() -> StatsConfig {
        StatsConfig {
            tick_ring_capacity: 16,
            planner_ring_capacity: 4,
        }
    }

    #[test]
    fn records_flow_into_histograms_and_counters() {
        let (mut ticks, mut plans, mut c) = stats_channels(&small()).expect("channels");
        for i in 0..10u64 {
            let mut r = TickRecord::new(i);
            r.wake_lateness_ns = 1000 * (i + 1);
            r.tick_compute_ns = 50_000;
            r.period_ns = if i == 0 {
                super::super::NONE
            } else {
                1_000_000
            };
            r.missed = u64::from(i == 5) * 2;
            r.flags = if i % 2 == 0 { 0b101 } else { 0 };
            assert!(ticks.push(r));
        }
        assert!(plans.push(PlannerRecord {
            run: 0,
            compute_ns: 3_000_000
        }));
        assert_eq!(c.drain(), 11);
        let s = c.summary();
        assert_eq!(s.ticks, 10);
        assert_eq!(s.missed_deadlines, 2);
        assert_eq!(s.planner_runs, 1);
        assert_eq!(
            (s.flag_counts[0], s.flag_counts[1], s.flag_counts[2]),
            (5, 0, 5)
        );
        let wl = s.metric(Metric::WakeLateness);
        assert_eq!(wl.count, 10);
        // 3 significant digits: within 0.1 %.
        assert!(wl.max_ns.abs_diff(10_000) <= 10, "{wl:?}");
        assert!(wl.p50_ns.abs_diff(5_000) <= 5, "{wl:?}");
        assert!((wl.mean_ns - 5_500.0).abs() < 10.0, "{wl:?}");
        assert_eq!(
            s.metric(Metric::Period).count,
            9,
            "first tick has no period"
        );
        assert_eq!(s.metric(Metric::ObservationAge).count, 0);
        assert_eq!(*s.metric(Metric::ObservationAge), MetricSummary::default());
        let pc = s.metric(Metric::PlannerCompute);
        assert_eq!(pc.count, 1);
        assert!(pc.p999_ns.abs_diff(3_000_000) <= 3_000);
    }

    #[test]
    fn full_ring_drops_and_counts_without_blocking() {
        let (mut ticks, mut plans, mut c) = stats_channels(&small()).expect("channels");
        let pushed = (0..40).filter(|&i| ticks.push(TickRecord::new(i))).count();
        assert_eq!(pushed, 16);
        assert_eq!(ticks.dropped(), 24);
        for i in 0..6 {
            plans.push(PlannerRecord {
                run: i,
                compute_ns: 1,
            });
        }
        assert_eq!(c.drain(), 20);
        let s = c.summary();
        assert_eq!((s.ticks, s.dropped_tick_records), (16, 24));
        assert_eq!((s.planner_runs, s.dropped_planner_records), (4, 2));
        // After draining there is room again.
        assert!(ticks.push(TickRecord::new(99)));
    }

    #[test]
    fn out_of_range_values_are_clamped_and_counted() {
        let (mut ticks, _p, mut c) = stats_channels(&small()).expect("channels");
        let mut r = TickRecord::new(0);
        r.tick_compute_ns = 20 * HIST_HIGH_NS;
        ticks.push(r);
        c.drain();
        let s = c.summary();
        assert_eq!(s.saturated_values, 1);
        let tc = s.metric(Metric::TickCompute);
        assert_eq!(tc.count, 1);
        assert!(tc.max_ns >= HIST_HIGH_NS && tc.max_ns < 2 * HIST_HIGH_NS);
    }

    #[test]
    fn zero_capacity_is_an_error_naming_the_ring() {
        let e = stats_channels(&StatsConfig {
            tick_ring_capacity: 8,
            planner_ring_capacity: 0,
        })
        .expect_err("zero");
        assert!(e.to_string().contains("planner"), "{e}");
    }

    #[test]
    fn drains_concurrently_from_another_thread() {
        let (mut ticks, plans, mut c) = stats_channels(&StatsConfig::default()).expect("ch");
        let n = 50_000u64;
        let producer = std::thread::spawn(move || {
            for i in 0..n {
                let mut r = TickRecord::new(i);
                r.wake_lateness_ns = i % 1000 + 1;
                ticks.push(r);
            }
            drop(plans);
        });
        while !c.producers_gone() {
            c.drain();
            std::thread::yield_now();
        }
        producer.join().expect("producer");
        c.drain();
        let s = c.summary();
        assert_eq!(s.ticks + s.dropped_tick_records, n);
        assert_eq!(s.metric(Metric::WakeLateness).count, s.ticks);
    }
}
