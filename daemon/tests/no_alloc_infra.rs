//! Proves the control-thread side of the infrastructure allocates nothing after
//! construction: ring pushes (including the full-ring drop path), `Periodic::wait`,
//! `monotonic_ns`, hand-off writes and reads, and the collector's drain/summary.
//! The control test shows the counter does count (so these can fail).

use std::hint::black_box;

use pursuit_rt::alloc_count::{CountingAlloc, count_a_vec_push, count_allocs};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::handoff::handoff;
use pursuit_rt::timing::Periodic;
use pursuitd::stats::{PlannerRecord, StatsConfig, TickRecord, stats_channels};

#[global_allocator]
static A: CountingAlloc = CountingAlloc;

const N: u64 = 1000;

#[test]
fn control_the_counter_sees_a_vec_push() {
    let n = count_a_vec_push();
    assert!(n >= 1, "a Vec push must count, got {n}");
    let grows = count_allocs(|| {
        let mut v: Vec<u64> = Vec::new();
        for i in 0..N {
            v.push(black_box(i));
        }
        black_box(&v);
    });
    assert!(
        grows >= 5,
        "growing a Vec to {N} reallocates several times, got {grows}"
    );
}

#[test]
fn other_threads_do_not_pollute_the_count() {
    let n = count_allocs(|| {
        std::thread::scope(|s| {
            // Spawning allocates on this thread; measure only the other thread's work
            // by subtracting a baseline spawn.
            s.spawn(|| black_box(vec![0u8; 1 << 20]));
        });
    });
    let baseline = count_allocs(|| {
        std::thread::scope(|s| {
            s.spawn(|| black_box(0u8));
        });
    });
    assert_eq!(n, baseline, "the child's Vec must not count on this thread");
}

#[test]
fn tick_ring_push_allocates_nothing_even_when_full() {
    let cfg = StatsConfig {
        tick_ring_capacity: 512,
        planner_ring_capacity: 64,
    };
    let (mut ticks, mut plans, collector) = stats_channels(&cfg).expect("channels");
    let n = count_allocs(|| {
        for i in 0..N {
            let mut r = TickRecord::new(i);
            r.wake_lateness_ns = black_box(i);
            black_box(ticks.push(r));
            black_box(plans.push(PlannerRecord {
                run: i,
                compute_ns: i,
            }));
        }
    });
    assert_eq!(
        n, 0,
        "pushing {N} tick + planner records allocated {n} times"
    );
    assert!(ticks.dropped() > 0, "the full-ring path was exercised");
    drop(collector);
}

#[test]
fn collector_drain_and_summary_allocate_nothing() {
    let (mut ticks, mut plans, mut collector) =
        stats_channels(&StatsConfig::default()).expect("channels");
    for i in 0..N {
        let mut r = TickRecord::new(i);
        r.wake_lateness_ns = 1000 + i;
        r.period_ns = 1_000_000;
        ticks.push(r);
        plans.push(PlannerRecord {
            run: i,
            compute_ns: 5_000 * i,
        });
    }
    let n = count_allocs(|| {
        black_box(collector.drain());
        black_box(collector.summary());
    });
    assert_eq!(n, 0, "drain + summary allocated {n} times");
    assert_eq!(collector.summary().ticks, N);
}

#[test]
fn periodic_wait_and_monotonic_allocate_nothing() {
    let mut p = Periodic::new(10_000.0).expect("10 kHz");
    let n = count_allocs(|| {
        for _ in 0..N {
            black_box(p.wait());
            black_box(monotonic_ns());
        }
    });
    assert_eq!(n, 0, "{N} waits allocated {n} times");
}

#[test]
fn handoff_write_and_read_allocate_nothing() {
    let (mut w, mut r) = handoff::<[f64; 64]>();
    let n = count_allocs(|| {
        for i in 0..N {
            w.write([i as f64; 64]);
            black_box(r.latest());
            w.write([i as f64 + 0.5; 64]);
            black_box(r.take_new());
            black_box(r.take_new());
        }
    });
    assert_eq!(n, 0, "{N} hand-off rounds allocated {n} times");
    assert_eq!(r.latest().map(|v| v[0]), Some((N - 1) as f64 + 0.5));
}
