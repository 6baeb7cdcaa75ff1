//! A whole control tick never calls the system allocator: real iceoryx2 ports under
//! a test prefix, a fake plant and scene publishing from this thread, the plan
//! hand-off and the stats ring. The ticks run on the test thread and include receive,
//! validation, the observing phase, the plan hand-over, tracking, the publish and the
//! stats push.
//!
//! Why a pool: the tick's own code allocates nothing, but iceoryx2 0.10's `Publisher`
//! boxes a 48-byte `Rc` per loan (`send_copy` -> `loan_uninit` ->
//! `SampleMutUninit::new` -> `ChunkMutSharedState::new`), freed again when the sample
//! is sent. The daemon installs `pursuit_rt::tick_pool::PoolAlloc` as its global
//! allocator and the control thread enables it, so that box comes from a fixed
//! static pool instead of malloc.
//!
//! This test installs `PoolAlloc<CountingAlloc>` (the counter then sees exactly what
//! reaches the system allocator) and, after a warm-up:
//! - with the pool enabled on this thread around each tick, counts 2000 ticks: zero
//!   system allocations, the pool served exactly iceoryx2's cost of one send (one
//!   block) per published command, no miss, nothing too large, and the blocks in use
//!   are back at their baseline afterwards (nothing kept);
//! - with the pool disabled, 500 more ticks reach the system allocator exactly
//!   iceoryx2's cost per command, and at least once per command (so the first part
//!   can fail: the counter does see the tick's allocations when the pool is off).
//!
//! "No lock": `ControlLoop` holds no `Mutex`; it uses only the wait-free
//! `triple_buffer` hand-off, `rtrb` rings, atomics and iceoryx2's lock-free ports
//! (see `pursuitd::control`); the pool is one CAS / one `fetch_or` on a bitmap.

mod common;

use std::sync::Arc;

use iceoryx2::prelude::*;
use pursuit_interface::{JointCommand, JointState, Observation, open_node, publisher, subscriber};
use pursuit_rt::alloc_count::{CountingAlloc, count_allocs};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::handoff::handoff;
use pursuit_rt::tick_pool::{BLOCKS, PoolAlloc, enabled_scope};
use pursuit_rt::timing::Periodic;
use pursuitd::control::{ControlLogic, ControlLoop, ControlParams, TICK_COMMAND};
use pursuitd::scenario::{Algorithm, load_scenario, to_core_observation};
use pursuitd::shared::{Shared, event_channel};
use pursuitd::stats::{Metric, StatsConfig, stats_channels};

use common::{TestPrefix, fig12_initial, joint_state, observation};

#[global_allocator]
static A: PoolAlloc<CountingAlloc> = PoolAlloc::new(CountingAlloc);

/// Ticks before counting (pool enabled, as on the daemon's control thread).
const WARMUP: usize = 200;
/// Counted ticks with the pool enabled.
const COUNTED: usize = 2000;
/// Counted ticks with the pool disabled, after those.
const UNPOOLED: usize = 500;
const TOTAL: usize = WARMUP + COUNTED + UNPOOLED;

#[test]
fn control_tick_allocates_nothing() {
    let p = TestPrefix::new(1);
    let mut scenario = load_scenario("fig12", &[]).expect("fig12");
    scenario.planner.observe_s = 0.5;
    let alg = Algorithm::from_scenario(&scenario, 0.001).expect("algorithm");
    let scene = scenario.scene();

    // The fake plant and scene, on this thread.
    let peer = open_node::<ipc::Service>(&p.config, "test-peer").expect("peer node");
    let state_pub = publisher::<_, JointState>(&peer, &p.names).expect("state publisher");
    let obs_pub = publisher::<_, Observation>(&peer, &p.names).expect("observation publisher");
    let cmd_sub = subscriber::<_, JointCommand>(&peer, &p.names).expect("command subscriber");

    // The daemon's control side, as the control thread builds it.
    let shared = Arc::new(Shared::default());
    let (events, mut events_rx) = event_channel();
    let (mut tick_sink_tx, _planner_sink, mut collector) = {
        let (t, pl, c) = stats_channels(&StatsConfig::default()).expect("stats");
        (Some(t), pl, c)
    };
    let (mut plan_tx, plan_rx) = handoff();
    let started = monotonic_ns();
    let params = ControlParams {
        joints: 6,
        dt_s: 0.001,
        plant_timeout_ns: 5_000_000,
        observation_stale_ns: 200_000_000,
        validation: Default::default(),
        source_id: std::process::id(),
        started_ns: started,
    };
    let logic = ControlLogic::new(params, alg.guidance(), shared.clone(), events);
    let node = open_node::<ipc::Service>(&p.config, "test-control").expect("control node");
    let mut control = ControlLoop::new(
        node,
        &p.names,
        logic,
        plan_rx,
        tick_sink_tx.take().expect("sink"),
        shared.clone(),
    )
    .expect("control loop");
    let mut planner = alg.planner().expect("planner");
    let mut core_obs = pursuit_core::pipeline::Observation::empty(0.0);

    let mut q = fig12_initial();
    let mut echo = (0u64, 0u64);
    let mut periodic = Periodic::new(1000.0).expect("1 kHz");
    let mut counted_allocs = 0usize;
    let mut unpooled_allocs = 0usize;
    let mut unpooled_commands = 0usize;
    let mut pool_before = None;
    let mut pool_after = None;
    let mut commands = 0u64;
    let mut plan_written = false;
    let mut obs_seq = 0;
    let mut silent_ticks = 0;
    let mut counted_commands = 0usize;
    let mut per_send = Vec::with_capacity(1 + TOTAL / 20);
    for k in 0..TOTAL {
        let wake = periodic.wait();
        // Peer side (not counted): observation every 20 ms, state every tick, apply
        // the latest command like an ideal plant.
        let now = monotonic_ns();
        if k % 20 == 0 {
            obs_seq += 1;
            let t = (now - started) as f64 * 1e-9;
            let m = observation(&scene, t, 9, obs_seq, now);
            let n = count_allocs(|| {
                obs_pub.send(&m).expect("send observation");
            });
            per_send.push(n);
            if let Ok(v) = m.validate(now, &Default::default()) {
                to_core_observation(&v, &mut core_obs);
                planner.observe(&core_obs);
            }
        }
        if let Ok(Some(r)) = cmd_sub.latest() {
            let c = r.message;
            q.copy_from_slice(&c.position_rad[..6]);
            echo = (c.header.sequence, c.header.stamp_ns);
            commands += 1;
        }
        state_pub
            .send(&joint_state(7, k as u64 + 1, monotonic_ns(), &q, echo))
            .expect("send state");
        // The planner's hand-over, once there is history (not counted).
        if !plan_written && (now - started) as f64 * 1e-9 > 0.55 {
            let frames = alg
                .arm
                .frames(&pursuit_core::arm::joints_from(&q).expect("q"));
            if let Some(plan) = planner.plan(&frames, alg.arm.reach()) {
                plan_tx.write(plan);
                plan_written = true;
            }
        }

        let commanded = |c: &ControlLoop| c.last_output().flags & TICK_COMMAND != 0;
        if k < WARMUP {
            let _pool = enabled_scope();
            control.tick(&wake);
        } else if k < WARMUP + COUNTED {
            if k == WARMUP {
                pool_before = Some(A.stats());
            }
            counted_allocs += {
                let _pool = enabled_scope();
                count_allocs(|| control.tick(&wake))
            };
            if k == WARMUP + COUNTED - 1 {
                pool_after = Some(A.stats());
            }
            if commanded(&control) {
                counted_commands += 1;
            }
        } else {
            unpooled_allocs += count_allocs(|| control.tick(&wake));
            if commanded(&control) {
                unpooled_commands += 1;
            }
        }
        if !commanded(&control) {
            silent_ticks += 1;
        }
    }
    // iceoryx2's own cost of one send (pool disabled here), the same for every send.
    let send_cost = per_send[per_send.len() / 2];
    assert!(
        per_send[5..].iter().all(|&n| n == send_cost),
        "{per_send:?}"
    );
    assert!(send_cost <= 1, "iceoryx2 send allocates {send_cost}");

    // Pool enabled: nothing reaches the system allocator, the pool served iceoryx2's
    // box, one per command, and gave every block back.
    let (before, after) = (
        pool_before.expect("stats before"),
        pool_after.expect("stats after"),
    );
    assert_eq!(
        counted_allocs, 0,
        "system allocations in {COUNTED} ticks with the pool enabled \
         ({counted_commands} commands, pool {before:?} -> {after:?})"
    );
    assert_eq!(
        after.served - before.served,
        (counted_commands * send_cost) as u64,
        "pool blocks served in {COUNTED} ticks with {counted_commands} commands \
         (iceoryx2 send: {send_cost} each): the tick's own code allocates nothing"
    );
    assert_eq!(after.misses, before.misses, "pool exhausted: {after:?}");
    assert_eq!(
        after.oversize, before.oversize,
        "too large for a block: {after:?}"
    );
    assert_eq!(
        after.in_use, before.in_use,
        "blocks kept by the ticks: {before:?} -> {after:?}"
    );
    assert!(
        after.high_water <= before.in_use + 2 && after.high_water < BLOCKS,
        "each box is freed when its sample is sent: {after:?}"
    );

    // Pool disabled: the same ticks reach the system allocator, once per command (so
    // the zero above is the pool's doing, not a blind counter).
    assert!(
        unpooled_commands > UNPOOLED / 2,
        "{unpooled_commands} commands"
    );
    assert_eq!(
        unpooled_allocs,
        unpooled_commands * send_cost,
        "system allocations in {UNPOOLED} ticks without the pool, \
         {unpooled_commands} commands (iceoryx2 send: {send_cost} each)"
    );
    assert!(
        unpooled_allocs >= unpooled_commands,
        "iceoryx2 no longer allocates per send ({unpooled_allocs} in \
         {unpooled_commands} commands): the pool is no longer needed, update this test"
    );
    // A stalled test thread can make the plant look lost for a few ticks; most ticks
    // must have commanded.
    assert!(
        silent_ticks < TOTAL / 10,
        "{silent_ticks} ticks without a command"
    );

    // The ticks did the real work: observing, the plan, tracking, commands, stats.
    assert!(plan_written, "a plan was handed over");
    let phase = control.logic().phase();
    assert!(
        matches!(
            phase,
            pursuit_interface::Phase::Tracking | pursuit_interface::Phase::Grasped
        ),
        "phase {phase:?}"
    );
    assert!(control.logic().guidance().plan().is_some(), "plan taken");
    assert!(
        commands > (COUNTED as u64) / 2,
        "{commands} commands seen by the plant"
    );
    collector.drain();
    let s = collector.summary();
    assert_eq!(s.ticks, TOTAL as u64);
    assert!(s.metric(Metric::ObservationToCommand).count > 50);
    assert!(s.metric(Metric::CommandToState).count > 500);
    let mut phases = Vec::new();
    while let Ok(e) = events_rx.pop() {
        if let pursuitd::shared::Event::PhaseChanged { to, .. } = e {
            phases.push(to);
        }
    }
    assert!(
        phases.contains(&pursuit_interface::Phase::Observing),
        "{phases:?}"
    );
    assert!(
        phases.contains(&pursuit_interface::Phase::Tracking),
        "{phases:?}"
    );
    drop(control);
}
