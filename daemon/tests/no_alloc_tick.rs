//! A whole control tick allocates nothing of its own: real iceoryx2 ports under a
//! test prefix, a fake plant and scene publishing from this thread, the plan hand-off
//! and the stats ring. After a warm-up, 2000 ticks at 1 kHz are counted with the
//! counting allocator (per thread: the ticks run on the test thread); they include
//! receive, validation, the observing phase, the plan hand-over, tracking, the
//! publish and the stats push.
//!
//! The one allocation that remains is iceoryx2's: in 0.10 every `Publisher` loan
//! (`send_copy` -> `loan_uninit` -> `SampleMutUninit::new` ->
//! `ChunkMutSharedState::new`) boxes a 48-byte `Rc`, freed again when the sample is
//! sent. The test measures that cost on another publisher of the same process and
//! asserts that the ticks allocate exactly that per published command and nothing
//! else (receives allocate nothing).
//!
//! "No lock": `ControlLoop` holds no `Mutex`; it uses only the wait-free
//! `triple_buffer` hand-off, `rtrb` rings, atomics and iceoryx2's lock-free ports
//! (see `pursuitd::control`).

mod common;

use std::sync::Arc;

use iceoryx2::prelude::*;
use pursuit_interface::{JointCommand, JointState, Observation, open_node, publisher, subscriber};
use pursuitd::alloc_count::{CountingAlloc, count_allocs};
use pursuitd::clock::monotonic_ns;
use pursuitd::control::{ControlLogic, ControlLoop, ControlParams, TICK_COMMAND};
use pursuitd::handoff::handoff;
use pursuitd::scenario::{Algorithm, load_scenario, to_core_observation};
use pursuitd::shared::{Shared, event_channel};
use pursuitd::stats::{Metric, StatsConfig, stats_channels};
use pursuitd::timing::Periodic;

use common::{TestPrefix, fig12_initial, joint_state, observation};

#[global_allocator]
static A: CountingAlloc = CountingAlloc;

const WARMUP: usize = 200;
const COUNTED: usize = 2000;

#[test]
fn control_tick_allocates_nothing() {
    let p = TestPrefix::new(1);
    let mut scenario = load_scenario("fig12").expect("fig12");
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
    let mut commands = 0u64;
    let mut plan_written = false;
    let mut obs_seq = 0;
    let mut silent_ticks = 0;
    let mut counted_commands = 0usize;
    let mut per_send = Vec::with_capacity(1 + (WARMUP + COUNTED) / 20);
    for k in 0..WARMUP + COUNTED {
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

        if k < WARMUP {
            control.tick(&wake);
        } else {
            counted_allocs += count_allocs(|| control.tick(&wake));
            if control.last_output().flags & TICK_COMMAND != 0 {
                counted_commands += 1;
            }
        }
        if control.last_output().flags & TICK_COMMAND == 0 {
            silent_ticks += 1;
        }
    }
    // iceoryx2's own cost of one send, the same for every send.
    let send_cost = per_send[per_send.len() / 2];
    assert!(
        per_send[5..].iter().all(|&n| n == send_cost),
        "{per_send:?}"
    );
    assert!(send_cost <= 1, "iceoryx2 send allocates {send_cost}");
    assert_eq!(
        counted_allocs,
        counted_commands * send_cost,
        "allocations in {COUNTED} ticks with {counted_commands} commands published \
         (iceoryx2 send: {send_cost} each): the tick's own code must allocate nothing"
    );
    // A stalled test thread can make the plant look lost for a few ticks; most ticks
    // must have commanded.
    assert!(
        silent_ticks < (WARMUP + COUNTED) / 10,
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
    assert_eq!(s.ticks, (WARMUP + COUNTED) as u64);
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
