//! `sim-plant` as a process, talked to over iceoryx2 with the interface helpers, each
//! test under its own prefix. Timing bounds are generous (2 shared cores, debug build).

mod common;

use std::time::{Duration, Instant};

use iceoryx2::prelude::ipc;
use nix::sys::signal::Signal;
use pursuit_core::arm::ArmModel;
use pursuit_core::scenario::{Scenario, builtin};
use pursuit_core::types::Joints;
use pursuit_interface::plant_to_daemon::JOINT_STATE_HOLDING_WATCHDOG;
use pursuit_interface::scene_to_client::EVAL_ARM_KNOWN;
use pursuit_interface::{
    GroundTruth, Header, JointCommand, JointState, Observation, ValidationParams, transport,
};
use pursuit_rt::clock::monotonic_ns;

const MS: u64 = 1_000_000;

fn fig12() -> Scenario {
    Scenario::from_toml(builtin::text("fig12").expect("built in")).expect("valid")
}

#[test]
fn arm_and_scene_rates_commands_watchdog_and_clean_sigint() {
    let prefix = common::prefix(10);
    let mut plant = common::Plant::start(&prefix, &[]);
    let names = plant.names.clone();
    let ice = transport::iceoryx2_config(&names, None).expect("config");
    let node = transport::open_node::<ipc::Service>(&ice, "test").expect("node");
    let states = transport::subscriber::<_, JointState>(&node, &names).expect("state sub");
    let obs = transport::subscriber::<_, Observation>(&node, &names).expect("obs sub");
    let commands = transport::publisher::<_, JointCommand>(&node, &names).expect("cmd pub");
    let vp = ValidationParams::default();
    let s = fig12();

    // 1. Rates and sequence numbers, before any command.
    let mut first: Option<JointState> = None;
    let mut last: Option<JointState> = None;
    let mut obs_first: Option<Observation> = None;
    let mut obs_last: Option<Observation> = None;
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut window_end: Option<Instant> = None;
    loop {
        // The clock is read after the receive, so no stamp can be ahead of it.
        if let Some(r) = states.latest().expect("receive") {
            let m = r.message;
            m.validate(monotonic_ns(), &vp, Some(6))
                .expect("valid joint state");
            if let Some(l) = &last {
                assert!(m.header.sequence > l.header.sequence, "sequence increases");
            }
            assert_eq!(m.header.source_id, plant.pid(), "source id is the pid");
            assert_ne!(
                m.flags & JOINT_STATE_HOLDING_WATCHDOG,
                0,
                "holding before commands"
            );
            assert_eq!(m.position_rad[..6], s.arm.initial_rad[..]);
            first.get_or_insert(m);
            last = Some(m);
        }
        if let Some(r) = obs.latest().expect("receive") {
            let m = r.message;
            m.validate(monotonic_ns(), &vp).expect("valid observation");
            assert_eq!(m.obstacle_count, 4);
            obs_first.get_or_insert(m);
            obs_last = Some(m);
        }
        if first.is_some() && obs_first.is_some() && window_end.is_none() {
            window_end = Some(Instant::now() + Duration::from_millis(1500));
        }
        if window_end.is_some_and(|w| Instant::now() >= w) {
            break;
        }
        assert!(Instant::now() < deadline, "sim-plant publishes within 20 s");
        std::thread::sleep(Duration::from_micros(300));
    }
    let rate = |a: &Header, b: &Header| {
        (b.sequence - a.sequence) as f64 / ((b.stamp_ns - a.stamp_ns) as f64 / 1e9)
    };
    let (f, l) = (first.expect("state"), last.expect("state"));
    let state_hz = rate(&f.header, &l.header);
    assert!(
        (500.0..=1100.0).contains(&state_hz),
        "joint states at {state_hz} Hz"
    );
    let (f, l) = (obs_first.expect("obs"), obs_last.expect("obs"));
    let obs_hz = rate(&f.header, &l.header);
    assert!(
        (35.0..=55.0).contains(&obs_hz),
        "observations at {obs_hz} Hz"
    );

    // 2. Commands move the joints towards the target (2 rad/s limit: 0.2 rad in 0.1 s).
    let target0 = s.arm.initial_rad[0] + 0.2;
    let mut seq = 0u64;
    let mut last_stamp = 0;
    let start = Instant::now();
    let mut reached = None;
    let mut latest_state = l_state(&states);
    while start.elapsed() < Duration::from_millis(400) {
        seq += 1;
        last_stamp = monotonic_ns();
        let mut c = JointCommand {
            header: Header::new(std::process::id(), seq, last_stamp),
            joint_count: 6,
            ..JointCommand::default()
        };
        c.position_rad[..6].copy_from_slice(&s.arm.initial_rad);
        c.position_rad[0] = target0;
        commands.send(&c).expect("send");
        std::thread::sleep(Duration::from_millis(1));
        if let Some(m) = l_state_opt(&states) {
            latest_state = m;
            if reached.is_none() && (m.position_rad[0] - target0).abs() < 1e-9 {
                reached = Some(start.elapsed());
            }
        }
    }
    let reached = reached.expect("joint 0 reached the commanded angle");
    assert!(
        reached >= Duration::from_millis(60),
        "speed limit respected: {reached:?}"
    );
    assert_eq!(latest_state.flags & JOINT_STATE_HOLDING_WATCHDOG, 0);
    assert!(
        latest_state.last_command_sequence > seq - 20,
        "echoes our commands"
    );
    assert_eq!(latest_state.position_rad[1], s.arm.initial_rad[1]);

    // 3. Commands stop: the arm holds (velocity 0, watchdog flag) within 20 ms.
    let stopped = Instant::now();
    let hold = loop {
        let m = l_state(&states);
        if m.flags & JOINT_STATE_HOLDING_WATCHDOG != 0 {
            break m;
        }
        assert!(
            stopped.elapsed() < Duration::from_secs(2),
            "the watchdog fires"
        );
        std::thread::sleep(Duration::from_micros(300));
    };
    let after = hold.header.stamp_ns - last_stamp;
    assert!(
        after <= 20 * MS,
        "held {} ms after the last command",
        after / MS
    );
    eprintln!(
        "joint states {state_hz:.0} Hz, observations {obs_hz:.1} Hz, target reached after {reached:?}, hold {:.1} ms after the last command",
        after as f64 / 1e6
    );
    assert_eq!(hold.velocity_rad_s[..6], [0.0; 6]);
    assert_eq!(hold.watchdog_holds, 1);
    std::thread::sleep(Duration::from_millis(20));
    let later = l_state(&states);
    assert_eq!(later.position_rad, hold.position_rad, "still");

    // 4. SIGINT: exit 0 within 2 s, no shared memory left (the test's node goes first,
    //    so the plant is the last user of the prefix and removes its last file).
    drop(states);
    drop(obs);
    drop(commands);
    drop(node);
    plant.signal(Signal::SIGINT);
    let status = plant
        .wait(Duration::from_secs(2))
        .expect("exits within 2 s");
    let stderr = plant.stderr_text();
    assert!(status.success(), "exit 0: {stderr}");
    assert!(stderr.contains(&format!("prefix \"{prefix}\"")), "{stderr}");
    assert!(stderr.contains("last on the prefix"), "{stderr}");
    assert_eq!(transport::shm_files(&names), Vec::<String>::new());
}

/// The newest joint state, waiting for one if none is pending.
fn l_state(sub: &transport::LatestSubscriber<ipc::Service, JointState>) -> JointState {
    let until = Instant::now() + Duration::from_secs(2);
    loop {
        if let Some(m) = l_state_opt(sub) {
            return m;
        }
        assert!(Instant::now() < until, "joint states keep coming");
        std::thread::sleep(Duration::from_micros(200));
    }
}

fn l_state_opt(sub: &transport::LatestSubscriber<ipc::Service, JointState>) -> Option<JointState> {
    sub.latest().expect("receive").map(|r| r.message)
}

#[test]
fn scene_alone_evaluates_another_plants_joint_states_and_stops_on_sigterm() {
    let prefix = common::prefix(11);
    let mut plant = common::Plant::start(&prefix, &["--no-arm"]);
    let names = plant.names.clone();
    let ice = transport::iceoryx2_config(&names, None).expect("config");
    let node = transport::open_node::<ipc::Service>(&ice, "other-plant").expect("node");
    let states = transport::publisher::<_, JointState>(&node, &names).expect("state pub");
    let own = transport::subscriber::<_, JointState>(&node, &names).expect("state sub");
    let truths = transport::subscriber::<_, GroundTruth>(&node, &names).expect("truth sub");
    let s = fig12();
    let arm = ArmModel::new(&s.arm.lengths_mm).expect("arm");
    let mut q = Joints::zeros();
    for i in 0..6 {
        q[i] = s.arm.initial_rad[i] + 0.1;
    }
    let ee = arm.frames(&q).pose();
    let me = std::process::id() ^ 0x5a5a;
    let start = Instant::now();
    let mut seq = 0;
    let mut judged = None;
    while start.elapsed() < Duration::from_secs(20) {
        seq += 1;
        let mut m = JointState {
            header: Header::new(me, seq, monotonic_ns()),
            joint_count: 6,
            ..JointState::default()
        };
        for i in 0..6 {
            m.position_rad[i] = q[i];
            m.position_min_rad[i] = -2.9;
            m.position_max_rad[i] = 2.9;
            m.velocity_max_rad_s[i] = 2.0;
        }
        states.send(&m).expect("send");
        while let Some(r) = own.latest().expect("receive") {
            assert_eq!(r.message.header.source_id, me, "no arm of sim-plant's own");
        }
        if let Some(r) = truths.latest().expect("receive") {
            let g = r.message;
            g.validate(monotonic_ns(), &ValidationParams::default())
                .expect("valid ground truth");
            if g.evaluation.flags & EVAL_ARM_KNOWN != 0
                && start.elapsed() > Duration::from_millis(300)
            {
                judged = Some(g);
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let g = judged.expect("the scene evaluated our joint states");
    let e = &g.evaluation;
    assert!(e.joint_state_sequence <= seq && e.joint_state_sequence > 0);
    let dx = g.object_pose[0] - ee.x;
    let dy = g.object_pose[1] - ee.y;
    // The object moves 17.7 mm/s; truth and evaluation are at most a period apart.
    assert!(
        (e.ee_position_error_mm - dx.hypot(dy)).abs() < 1.0,
        "{} vs {}",
        e.ee_position_error_mm,
        dx.hypot(dy)
    );
    assert!(e.scenario_start_ns > 0 && e.scenario_start_ns <= g.header.stamp_ns);
    drop((states, own, truths, node));
    plant.signal(Signal::SIGTERM);
    let status = plant
        .wait(Duration::from_secs(2))
        .expect("exits within 2 s");
    assert!(status.success(), "exit 0: {}", plant.stderr_text());
    assert!(plant.stderr_text().contains("arm: off"));
    assert_eq!(transport::shm_files(&names), Vec::<String>::new());
}
