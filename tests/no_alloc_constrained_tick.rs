//! The constrained tick (`Tracker::tick` with the default scenario's tracker: the
//! constrained method, its link-1 guard on) never calls the allocator after the
//! tracker is built, on the bench's scene with obstacles crossing near the base
//! (`pursuit_client::measurement::tick::TickScene::near_base`): the pairs, the
//! gaps, the guard's sweep with near obstacles, its alarms and escapes, and the
//! relaxed solve all run in the storage `Tracker::new` made. Counted from the very
//! first tick (no warm-up). The daemon's whole-tick test (`daemon/tests/no_alloc_tick.rs`)
//! runs fig12, whose obstacles stay far from the base, so the guard there sweeps
//! with no obstacle: this one covers the rest. The control case shows the counter
//! counts (so the test can fail).

use pursuit_client::measurement::tick::{Activity, DT, EPISODE_TICKS, TickScene};
use pursuit_core::types::MAX_OBSTACLES;
use pursuit_rt::alloc_count::{CountingAlloc, count_a_vec_push, count_allocs};

#[global_allocator]
static A: CountingAlloc = CountingAlloc;

#[test]
fn control_the_counter_sees_a_vec_push() {
    let n = count_a_vec_push();
    assert!(n >= 1, "a Vec push must count, got {n}");
}

#[test]
fn constrained_tick_near_the_base_allocates_nothing() {
    let mut relaxed = 0;
    for n in [4, 16, MAX_OBSTACLES] {
        let mut scene = TickScene::near_base(n);
        let mut tracker = TickScene::constrained().expect("the default scenario loads");
        let mut activity = Activity::default();
        let mut allocs = 0;
        for _ in 0..3 * EPISODE_TICKS {
            let (q, goal, obstacles, restart) = scene.next_inputs();
            let mut out = None;
            allocs += count_allocs(|| {
                if restart {
                    tracker.reset();
                }
                out = Some(tracker.tick(&q, &goal, obstacles, DT));
            });
            let out = out.expect("ticked");
            activity.record(&tracker, &out);
            scene.apply(out.command);
        }
        assert_eq!(
            allocs, 0,
            "{n} obstacles: {allocs} allocations in {} ticks ({activity:?})",
            activity.ticks
        );
        // The ticks went down the paths this test is for.
        assert!(
            activity.guard_near > activity.ticks / 2,
            "{n}: the guard's sweep seldom carried a near obstacle: {activity:?}"
        );
        assert!(activity.guard_alarms >= 1, "{n}: no alarm: {activity:?}");
        assert!(activity.active > 0, "{n}: no active pair: {activity:?}");
        relaxed += activity.relaxed;
    }
    assert!(relaxed > 0, "no tick took the relaxed solve");
    // The counter sees the tracker's own storage being made.
    let built = count_allocs(|| {
        std::hint::black_box(TickScene::constrained().expect("the default scenario loads"));
    });
    assert!(
        built >= 1,
        "building the tracker counted {built} allocations"
    );
}
