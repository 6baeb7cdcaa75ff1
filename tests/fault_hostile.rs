//! A hostile publisher in the test process, a second publisher on each of
//! `joint_state`, `observation` and `joint_command` (iceoryx2's default allows two
//! per service, so no special config is needed), sends bad messages at 10 kHz for
//! 5 s while the real daemon and plant run fig12: NaN, infinity, huge values,
//! out-of-range counts, an old sequence number (the genuine publisher's source id
//! with sequence 1) and a wrong protocol version, in turn. Each is a copy of the
//! newest genuine message with exactly one defect and a fresh stamp.
//!
//! Asserted:
//! - every command the daemon publishes (all of them are checked: the recorder
//!   polls at 200 us and sequence gaps are counted) is finite and within fig12's
//!   joint and speed limits;
//! - neither process crashes, and both stop cleanly afterwards;
//! - accounting. With latest-value ports (one slot per publisher, safe overflow),
//!   the daemon sees at most one hostile sample per topic per 1 ms tick: at 10 kHz
//!   about nine in ten are overwritten unseen, which no counter can count. So:
//!   (a) during the 10 kHz burst, the rejections are at most the number sent and
//!   at least 80 % of one per tick per topic (each tick's drain saw a bad sample and
//!   counted it); (b) then three rounds of every kind in lock-step (one message
//!   per topic, then wait until the daemon's status and the plant's joint state
//!   have counted it), so no sample is overwritten unseen however the processes are
//!   scheduled: the counters by reason grow by exactly what was sent
//!   (joint_state + observation; the planner thread validates too but does not
//!   count). The plant's refused-command counter (its exit log) covers at least the
//!   lock-step commands and at most all sent. (A fixed 100 Hz phase here lost two
//!   samples on a loaded CI machine when the daemon stalled for over 10 ms.)
//! - the genuine peers are not drowned: during the burst the daemon does not lose
//!   the plant or the scene, and the plant does not fall into its watchdog hold
//!   (the plant runs its arm thread at SCHED_FIFO 70 here, see below).

mod common;

use common::{Ipc, Recorder};
use pursuit_core::scenario::Scenario;
use pursuit_interface::plant_to_daemon::JOINT_STATE_HOLDING_WATCHDOG;
use pursuit_interface::{
    DaemonStatus, JointCommand, JointState, Message, Observation, RejectReason, open_node,
    publisher, subscriber,
};
use std::time::{Duration, Instant};

const KINDS: usize = 6;
/// The defect of each kind, in turn.
const KIND_NAMES: [&str; KINDS] = [
    "nan",
    "infinity",
    "huge",
    "count",
    "old_sequence",
    "version",
];
const HOSTILE_ID: u32 = 0x0BAD_F00D;

fn header(h: &mut pursuit_interface::Header, kind: usize, genuine_source: u32, seq: u64) {
    h.stamp_ns = common::monotonic_ns();
    if kind == 4 {
        h.source_id = genuine_source;
        h.sequence = 1;
    } else {
        h.source_id = HOSTILE_ID;
        h.sequence = seq;
    }
    if kind == 5 {
        h.protocol_version = 999;
    }
}

fn spoil_value(kind: usize) -> f64 {
    match kind {
        0 => f64::NAN,
        1 => f64::INFINITY,
        _ => 1e300,
    }
}

fn bad_state(g: &JointState, kind: usize, seq: u64) -> JointState {
    let mut m = *g;
    header(&mut m.header, kind, g.header.source_id, seq);
    match kind {
        0..=2 => m.position_rad[1] = spoil_value(kind),
        3 => m.joint_count = 99,
        _ => {}
    }
    m
}

fn bad_observation(g: &Observation, kind: usize, seq: u64) -> Observation {
    let mut m = *g;
    header(&mut m.header, kind, g.header.source_id, seq);
    match kind {
        0..=2 => m.object_pose[0] = spoil_value(kind),
        3 => m.obstacle_count = 99,
        _ => {}
    }
    m
}

fn bad_command(g: &JointCommand, kind: usize, seq: u64) -> JointCommand {
    let mut m = *g;
    m.flags = 0;
    header(&mut m.header, kind, g.header.source_id, seq);
    match kind {
        0..=2 => m.position_rad[2] = spoil_value(kind),
        3 => m.joint_count = 99,
        _ => {}
    }
    m
}

/// The reason the daemon counts for a bad joint state / observation of `kind`.
fn reason(kind: usize, observation: bool) -> RejectReason {
    match kind {
        0 | 1 => RejectReason::NotFinite,
        2 => RejectReason::OutOfRange,
        3 if observation => RejectReason::ObstacleCount,
        3 => RejectReason::JointCount,
        4 => RejectReason::SequenceNotIncreasing,
        _ => RejectReason::ProtocolVersion,
    }
}

/// Messages sent, by topic (state, observation, command) and kind.
type Sent = [[u64; KINDS]; 3];

fn newest<T: Message>(sub: &pursuit_interface::LatestSubscriber<Ipc, T>, keep: &mut Option<T>) {
    while let Ok(Some(s)) = sub.inner().receive() {
        if s.payload().header().source_id != HOSTILE_ID {
            *keep = Some(*s.payload());
        }
    }
}

/// The hostile node: subscribers that track the newest genuine message on each
/// topic, and the second publisher on each.
struct Hostile {
    ss: pursuit_interface::LatestSubscriber<Ipc, JointState>,
    os: pursuit_interface::LatestSubscriber<Ipc, Observation>,
    cs: pursuit_interface::LatestSubscriber<Ipc, JointCommand>,
    sp: pursuit_interface::LatestPublisher<Ipc, JointState>,
    op: pursuit_interface::LatestPublisher<Ipc, Observation>,
    cp: pursuit_interface::LatestPublisher<Ipc, JointCommand>,
    genuine: (
        Option<JointState>,
        Option<Observation>,
        Option<JointCommand>,
    ),
    sent: Sent,
    n: u64,
    _node: iceoryx2::node::Node<Ipc>,
}

impl Hostile {
    fn open(prefix: &str) -> Self {
        let (names, config) = common::ipc_config(prefix);
        let node = open_node::<Ipc>(&config, "test-hostile").expect("node");
        Self {
            ss: subscriber::<Ipc, JointState>(&node, &names).expect("sub"),
            os: subscriber::<Ipc, Observation>(&node, &names).expect("sub"),
            cs: subscriber::<Ipc, JointCommand>(&node, &names).expect("sub"),
            sp: publisher::<Ipc, JointState>(&node, &names).expect("second joint_state publisher"),
            op: publisher::<Ipc, Observation>(&node, &names).expect("second observation publisher"),
            cp: publisher::<Ipc, JointCommand>(&node, &names)
                .expect("second joint_command publisher"),
            genuine: (None, None, None),
            sent: [[0; KINDS]; 3],
            n: 0,
            _node: node,
        }
    }

    /// Sends the next kind of bad message on every topic that has a genuine one to
    /// copy; returns which topics were sent.
    fn send_next(&mut self) -> [bool; 3] {
        newest(&self.ss, &mut self.genuine.0);
        newest(&self.os, &mut self.genuine.1);
        newest(&self.cs, &mut self.genuine.2);
        let kind = (self.n % KINDS as u64) as usize;
        self.n += 1;
        let n = self.n;
        let mut out = [false; 3];
        if let Some(g) = &self.genuine.0 {
            self.sp.send(&bad_state(g, kind, n)).expect("send");
            out[0] = true;
        }
        if let Some(g) = &self.genuine.1 {
            self.op.send(&bad_observation(g, kind, n)).expect("send");
            out[1] = true;
        }
        if let Some(g) = &self.genuine.2 {
            self.cp.send(&bad_command(g, kind, n)).expect("send");
            out[2] = true;
        }
        for (t, sent) in out.iter().enumerate() {
            self.sent[t][kind] += u64::from(*sent);
        }
        out
    }
}

/// Sends bad messages on the three topics at `rate_hz` each for `duration`.
fn hostile(prefix: &str, rate_hz: f64, duration: Duration) -> Sent {
    let mut h = Hostile::open(prefix);
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let t0 = Instant::now();
    let mut next = t0;
    while t0.elapsed() < duration {
        h.send_next();
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else if now - next > Duration::from_millis(2) {
            next = now; // fell behind (scheduling): do not burst to catch up
        }
    }
    h.sent
}

/// Sends `rounds` of every kind on the three topics one message per topic at a
/// time, and waits before the next until the daemon's status counts both its
/// rejections and the plant's joint state counts its refusal. No sample can be
/// overwritten unseen, however late either process is scheduled (a fixed 100 Hz
/// lost two when the daemon stalled for over 10 ms on a loaded CI machine).
fn hostile_lockstep(
    prefix: &str,
    rounds: usize,
    status: &Recorder<DaemonStatus>,
    states: &Recorder<JointState>,
) -> Sent {
    let mut h = Hostile::open(prefix);
    let now = common::monotonic_ns();
    let mut rejected = status_after(status, now).rejected.iter().sum::<u64>();
    let mut refused = genuine_state_after(states, now).commands_refused;
    for step in 0..rounds * KINDS {
        let sent = h.send_next();
        assert!(
            sent.iter().all(|s| *s),
            "no genuine message to copy: {sent:?}"
        );
        rejected += 2;
        refused += 1;
        let counted = status.wait_for(Duration::from_secs(5), 0, |m| {
            m.rejected.iter().sum::<u64>() >= rejected
        });
        assert!(
            counted.is_some(),
            "step {step}: the daemon never counted {rejected} rejections"
        );
        let counted = states.wait_for(Duration::from_secs(5), 0, |m| {
            m.header.source_id != HOSTILE_ID && m.commands_refused >= refused
        });
        assert!(
            counted.is_some(),
            "step {step}: the plant never counted {refused} refused commands"
        );
    }
    h.sent
}

fn genuine_state_after(rec: &Recorder<JointState>, after_ns: u64) -> JointState {
    rec.wait_for(Duration::from_secs(2), 0, |m| {
        m.header.source_id != HOSTILE_ID && m.header.stamp_ns > after_ns
    })
    .expect("joint state")
    .1
}

fn status_after(rec: &Recorder<DaemonStatus>, after_ns: u64) -> DaemonStatus {
    rec.wait_for(Duration::from_secs(2), 0, |m| m.header.stamp_ns > after_ns)
        .expect("status")
        .1
}

fn rejected_delta(a: &DaemonStatus, b: &DaemonStatus) -> [u64; RejectReason::COUNT] {
    std::array::from_fn(|i| b.rejected[i] - a.rejected[i])
}

#[test]
fn hostile_publisher_at_10_khz_changes_nothing_and_is_counted() {
    let prefix = common::prefix("hostile");
    let dir = common::temp_dir("hostile");
    let status = Recorder::<DaemonStatus>::start(&prefix, Duration::from_millis(1));
    let cmds = Recorder::<JointCommand>::start(&prefix, Duration::from_micros(200));
    let states = Recorder::<JointState>::start(&prefix, Duration::from_micros(500));
    let mut d = common::daemon(&prefix, &dir, "d.log", &[]);
    // The plant's arm thread at SCHED_FIFO 70 (below the daemon's 80), as
    // docs/faults.md advises on a busy machine: the hostile thread's own CPU use on
    // 2 cores can otherwise delay a SCHED_OTHER arm past the daemon's 5 ms plant
    // watchdog, and this test is about bad bytes, not CPU starvation.
    let plant_cfg = dir.join("plant.toml");
    std::fs::write(&plant_cfg, "[rt]\nfifo_priority = 70\n").expect("plant config");
    let plant_cfg = plant_cfg.to_str().expect("utf-8").to_owned();
    let mut p = common::Proc::start(
        "sim-plant",
        &["--prefix", &prefix, "--config", &plant_cfg],
        &dir.join("p.log"),
    );
    common::wait_tracking(&status, &dir.join("d.log"));
    let daemon_pid = d.pid() as u32;

    // (a) 10 kHz for 5 s.
    let s0 = status_after(&status, common::monotonic_ns());
    let burst_start = common::monotonic_ns();
    let fast = hostile(&prefix, 10_000.0, Duration::from_secs(5));
    let burst_end = common::monotonic_ns();
    std::thread::sleep(Duration::from_millis(20));
    let s1 = status_after(&status, common::monotonic_ns());
    // (b) lock-step, one message per topic at a time: every sample seen.
    let slow = hostile_lockstep(&prefix, 3, &status, &states);
    std::thread::sleep(Duration::from_millis(20));
    let s2 = status_after(&status, common::monotonic_ns());

    assert!(
        d.child.try_wait().expect("try_wait").is_none(),
        "daemon crashed"
    );
    assert!(
        p.child.try_wait().expect("try_wait").is_none(),
        "plant crashed"
    );
    let cmds = cmds.finish();
    let states = states.finish();
    drop(status);

    let total = |s: &Sent, t: usize| s[t].iter().sum::<u64>();
    let ticks = s1.ticks - s0.ticks;
    let fast_d = rejected_delta(&s0, &s1);
    let fast_rej: u64 = fast_d.iter().sum();
    eprintln!(
        "10 kHz burst: sent {} states, {} observations, {} commands in 5 s; daemon ticks {ticks}, rejections {fast_rej} {fast_d:?}",
        total(&fast, 0),
        total(&fast, 1),
        total(&fast, 2)
    );
    for t in 0..3 {
        assert!(total(&fast, t) >= 40_000, "hostile rate too low: {fast:?}");
    }
    assert!(
        fast_rej <= total(&fast, 0) + total(&fast, 1),
        "counted more than sent"
    );
    assert!(
        fast_rej as f64 >= 0.8 * 2.0 * ticks as f64,
        "{fast_rej} rejections in {ticks} ticks: bad samples seen but not counted"
    );

    // (b): exact, by reason.
    let mut want = [0u64; RejectReason::COUNT];
    for k in 0..KINDS {
        want[reason(k, false).index()] += slow[0][k];
        want[reason(k, true).index()] += slow[1][k];
    }
    let got = rejected_delta(&s1, &s2);
    eprintln!("lock-step: sent {slow:?} ({KIND_NAMES:?}); rejections by reason {got:?}");
    assert_eq!(
        got, want,
        "rejection counters by reason vs messages sent in lock-step"
    );

    // Every daemon command finite and within the limits.
    let sc = Scenario::from_toml(include_str!("../config/scenarios/fig12.toml")).expect("fig12");
    let (lo, hi, vmax) = (
        sc.arm.joint_min_rad,
        sc.arm.joint_max_rad,
        sc.arm.max_velocity_rad_s,
    );
    // The daemon's commands: its source id, strictly increasing sequence (the
    // hostile "old sequence" copies carry the daemon's id with sequence 1).
    let mut ours: Vec<&JointCommand> = Vec::new();
    for (_, c) in &cmds {
        let newer = ours
            .last()
            .is_none_or(|l| c.header.sequence > l.header.sequence);
        if c.header.source_id == daemon_pid && c.header.sequence > 1 && newer {
            ours.push(c);
        }
    }
    let span = ours.last().expect("commands").header.sequence - ours[0].header.sequence + 1;
    eprintln!(
        "checked {} of the daemon's {span} commands in the window",
        ours.len()
    );
    assert!(
        ours.len() as f64 >= 0.9 * span as f64,
        "too few commands seen"
    );
    for c in &ours {
        let n = c.joint_count as usize;
        assert_eq!(n, 6, "{c:?}");
        for i in 0..n {
            let (q, v) = (c.position_rad[i], c.velocity_rad_s[i]);
            assert!(q.is_finite() && v.is_finite(), "non-finite command {c:?}");
            assert!(
                (lo..=hi).contains(&q),
                "joint {i} at {q} rad outside [{lo}, {hi}]"
            );
            assert!(
                v.abs() <= vmax * (1.0 + 1e-9),
                "joint {i} at {v} rad/s beyond {vmax}"
            );
        }
    }

    // The genuine peers kept talking. (Before every drained sample was validated,
    // the hostile sample hid the plant's in every tick: the plant was lost for the
    // whole burst and no command went out.) The daemon publishes commands only
    // while it has the plant, so commands in >= 95 % of the burst's milliseconds
    // show it kept the plant; a late plant thread on the shared machine may still
    // trip the 5 ms watchdog once or twice (resumed at once), which is reported.
    let in_burst = |t: u64| t > burst_start && t < burst_end;
    let burst_cmds = ours.iter().filter(|c| in_burst(c.header.stamp_ns)).count();
    let burst_ms = (burst_end - burst_start) / 1_000_000;
    let held = states
        .iter()
        .filter(|(_, m)| {
            m.header.source_id != HOSTILE_ID
                && in_burst(m.header.stamp_ns)
                && m.flags & JOINT_STATE_HOLDING_WATCHDOG != 0
        })
        .count();
    eprintln!(
        "during the burst: {burst_cmds} daemon commands in {burst_ms} ms, plant losses {}, scene losses {}, plant states in watchdog hold {held}",
        s1.plant_losses - s0.plant_losses,
        s1.scene_losses - s0.scene_losses
    );
    assert!(
        burst_cmds as f64 >= 0.95 * burst_ms as f64,
        "the daemon lost the plant during the burst: {burst_cmds} commands in {burst_ms} ms"
    );
    assert!(
        s1.plant_losses - s0.plant_losses <= 3,
        "plant lost repeatedly"
    );
    assert_eq!(
        s1.scene_losses, s0.scene_losses,
        "scene lost during the burst"
    );
    assert!(
        held <= 50,
        "plant fell into its watchdog hold during the burst ({held} states)"
    );

    assert!(d.stop(Duration::from_secs(5)).success(), "daemon exit");
    assert!(p.stop(Duration::from_secs(5)).success(), "plant exit");
    let log = common::log_text(&dir.join("p.log"));
    let refused: u64 = log
        .split(" refused, clamped")
        .next()
        .and_then(|s| s.rsplit(" / ").next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("plant's refused count not in its log: {log}"));
    eprintln!("plant refused {refused} commands");
    assert!(
        refused >= total(&slow, 2),
        "plant refused {refused} < {} sent in lock-step",
        total(&slow, 2)
    );
    assert!(
        refused <= total(&slow, 2) + total(&fast, 2),
        "plant refused more than sent"
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
