use super::*;
use proptest::prelude::*;
use pursuit_interface::RejectReason;
use pursuit_interface::daemon_to_plant::COMMAND_HOLD;
use pursuit_interface::plant_to_daemon::{
    JOINT_STATE_COMMAND_REFUSED, JOINT_STATE_HOLDING_REQUESTED, JOINT_STATE_HOLDING_WATCHDOG,
    JOINT_STATE_POSITION_CLAMPED, JOINT_STATE_VELOCITY_CLAMPED,
};

const MS: u64 = 1_000_000;
const T0: u64 = 10_000 * MS;
const DT: f64 = 0.001;

fn params(lag_ms: f64, delay_ms: f64) -> ArmParams {
    let cfg = ArmConfig {
        rate_hz: 1000.0,
        watchdog_ms: 10.0,
        lag_time_constant_ms: lag_ms,
        transport_delay_ms: delay_ms,
    };
    let mut p = ArmParams {
        name: "test arm".into(),
        joint_count: 3,
        lengths_mm: [100.0; MAX_JOINTS],
        initial_rad: [0.0; MAX_JOINTS],
        min_rad: [0.0; MAX_JOINTS],
        max_rad: [0.0; MAX_JOINTS],
        max_velocity_rad_s: [0.0; MAX_JOINTS],
        watchdog_ns: 10 * MS,
        lag_time_constant_s: cfg.lag_time_constant_ms / 1000.0,
        transport_delay_ns: (delay_ms * 1e6) as u64,
        delay_slots: (delay_ms * cfg.rate_hz / 1000.0).ceil() as usize + 2,
        validation: ValidationParams::default(),
    };
    for i in 0..3 {
        p.initial_rad[i] = 0.1 * i as f64;
        p.min_rad[i] = -2.9;
        p.max_rad[i] = 2.9;
        p.max_velocity_rad_s[i] = 2.0;
    }
    p.check().expect("test params are valid");
    p
}

fn cmd(seq: u64, stamp: u64, pos: [f64; 3]) -> JointCommand {
    let mut c = JointCommand {
        header: Header::new(42, seq, stamp),
        joint_count: 3,
        ..JointCommand::default()
    };
    c.position_rad[..3].copy_from_slice(&pos);
    c
}

/// Runs `ticks` periods of 1 ms from `start`, offering `pos` each tick (sequence from
/// `seq0`); returns the time after the last tick and the next sequence.
fn drive(arm: &mut ArmSim, start: u64, seq0: u64, ticks: u64, pos: [f64; 3]) -> (u64, u64) {
    let mut now = start;
    for k in 0..ticks {
        arm.offer(now, &cmd(seq0 + k, now, pos))
            .expect("valid command");
        arm.step(now, DT);
        now += MS;
    }
    (now, seq0 + ticks)
}

#[test]
fn starts_at_the_initial_angles_holding_without_counting() {
    let mut arm = ArmSim::new(params(0.0, 0.0));
    arm.step(T0, DT);
    assert_eq!(arm.position()[..3], [0.0, 0.1, 0.2]);
    assert_eq!(arm.velocity()[..3], [0.0; 3]);
    assert_eq!(arm.flags(), JOINT_STATE_HOLDING_WATCHDOG);
    assert_eq!(arm.counters().watchdog_holds, 0);
    let s = arm.state(Header::new(1, 7, T0));
    assert_eq!(s.joint_count, 3);
    assert_eq!(s.last_command_sequence, 0);
    assert_eq!(s.position_max_rad[..3], [2.9; 3]);
    assert_eq!(s.position_max_rad[3], 0.0, "unused entries stay 0");
    s.validate(T0, &ValidationParams::default(), Some(3))
        .expect("the daemon accepts our state");
}

#[test]
fn ideal_arm_reaches_a_permitted_target_within_the_step() {
    let mut arm = ArmSim::new(params(0.0, 0.0));
    let target = [0.001, 0.1 - 0.0015, 0.2];
    arm.offer(T0, &cmd(1, T0, target)).expect("valid");
    arm.step(T0, DT);
    for i in 0..3 {
        assert!((arm.position()[i] - target[i]).abs() < 1e-15, "joint {i}");
    }
    assert!((arm.velocity()[0] - 1.0).abs() < 1e-9);
    assert!((arm.velocity()[1] + 1.5).abs() < 1e-9);
    let s = arm.state(Header::new(1, 1, T0));
    assert_eq!((s.last_command_sequence, s.last_command_stamp_ns), (1, T0));
    assert_eq!(s.flags, 0);
}

#[test]
fn speed_limit_caps_every_step() {
    let mut arm = ArmSim::new(params(0.0, 0.0));
    let (_, _) = drive(&mut arm, T0, 1, 100, [1.0, 0.1, -1.0]);
    // 100 steps of at most 2 rad/s * 1 ms = 0.2 rad.
    assert!(
        (arm.position()[0] - 0.2).abs() < 1e-12,
        "{}",
        arm.position()[0]
    );
    assert!((arm.position()[2] - 0.0).abs() < 1e-12);
    assert!((arm.velocity()[0] - 2.0).abs() < 1e-9);
    assert!((arm.velocity()[2] + 2.0).abs() < 1e-9);
    assert_eq!(arm.position()[1], 0.1);
}

#[test]
fn lag_is_the_exact_first_order_response() {
    let tau = 0.02;
    let mut arm = ArmSim::new(params(tau * 1000.0, 0.0));
    // A step small enough that the speed limit never bites.
    let target = [0.01, 0.1, 0.2];
    let (_, _) = drive(&mut arm, T0, 1, 1, target);
    let want = 0.01 * (1.0 - (-DT / tau).exp());
    assert!((arm.position()[0] - want).abs() < 1e-15);
    let (_, _) = drive(&mut arm, T0 + MS, 2, 59, target);
    let want = 0.01 * (1.0 - (-0.06 / tau).exp());
    assert!((arm.position()[0] - want).abs() < 1e-12, "after 3 tau");
}

#[test]
fn lag_with_feedforward_follows_a_ramp_without_steady_state_error() {
    let tau = 0.02;
    let speed = 0.5; // rad/s, below the limit
    let run = |feedforward: bool| {
        let mut arm = ArmSim::new(params(tau * 1000.0, 0.0));
        let mut now = T0;
        for k in 0..400u64 {
            let t = k as f64 * DT;
            let mut c = cmd(k + 1, now, [speed * t, 0.1, 0.2]);
            if feedforward {
                c.velocity_rad_s[0] = speed;
            }
            arm.offer(now, &c).expect("valid");
            arm.step(now, DT);
            now += MS;
        }
        // The target of the last command is speed * 0.399.
        speed * 0.399 - arm.position()[0]
    };
    let lag_without = run(false);
    let lag_with = run(true);
    // Without feedforward a first-order lag trails a ramp by about v tau (10 mrad),
    // plus up to one step of discretisation.
    assert!(
        (lag_without - speed * tau).abs() < speed * DT + 1e-4,
        "{lag_without}"
    );
    assert!(lag_with.abs() < 1e-3, "{lag_with}");
}

#[test]
fn transport_delay_applies_commands_after_the_delay() {
    let mut arm = ArmSim::new(params(0.0, 5.0));
    assert_eq!(arm.params().delay_slots, 7);
    let target = [0.001, 0.1, 0.2];
    let mut now = T0;
    for k in 0..10u64 {
        arm.offer(now, &cmd(k + 1, now, target)).expect("valid");
        arm.step(now, DT);
        let s = arm.state(Header::new(1, k + 1, now));
        if k < 5 {
            assert_eq!(arm.position()[0], 0.0, "tick {k}: not yet applied");
            assert_eq!(s.last_command_sequence, 0);
        } else {
            // The command received at tick k - 5 is the one applied now.
            assert_eq!(s.last_command_sequence, k + 1 - 5, "tick {k}");
            assert!((arm.position()[0] - 0.001).abs() < 1e-15);
        }
        now += MS;
    }
    assert_eq!(arm.counters().delay_overflows, 0);
}

#[test]
fn targets_and_feedforward_beyond_the_limits_are_clamped_and_counted() {
    let mut arm = ArmSim::new(params(0.0, 0.0));
    let mut c = cmd(1, T0, [3.5, 0.1, 0.2]);
    arm.offer(T0, &c)
        .expect("valid: within the interface's 4 pi");
    arm.step(T0, DT);
    assert_eq!(arm.flags(), JOINT_STATE_POSITION_CLAMPED);
    assert_eq!(arm.counters().position_clamped, 1);
    let (_, _) = drive(&mut arm, T0 + MS, 2, 3000, [3.5, 0.1, 0.2]);
    assert_eq!(arm.position()[0], 2.9, "stops at the limit");
    c = cmd(5000, T0 + 3002 * MS, [0.0, 0.1, 0.2]);
    c.velocity_rad_s[1] = 9.0;
    arm.offer(T0 + 3002 * MS, &c).expect("valid");
    arm.step(T0 + 3002 * MS, DT);
    assert_eq!(arm.flags(), JOINT_STATE_VELOCITY_CLAMPED);
    assert_eq!(arm.counters().velocity_clamped, 1);
}

#[test]
fn nan_wrong_version_and_old_sequences_are_refused_and_the_previous_command_holds() {
    let mut arm = ArmSim::new(params(0.0, 0.0));
    let (mut now, seq) = drive(&mut arm, T0, 1, 1, [0.5, 0.1, 0.2]);
    let before = arm.position()[0];
    let mut bad = cmd(seq, now, [f64::NAN, 0.1, 0.2]);
    let e = arm.offer(now, &bad).expect_err("NaN");
    assert_eq!(e.reason(), RejectReason::NotFinite);
    arm.step(now, DT);
    assert_eq!(arm.flags(), JOINT_STATE_COMMAND_REFUSED);
    assert!(
        arm.position()[0] > before,
        "still moving towards the old target"
    );
    now += MS;
    bad = cmd(seq, now, [f64::INFINITY, 0.1, 0.2]);
    assert_eq!(
        arm.offer(now, &bad).map_err(|e| e.reason()),
        Err(RejectReason::NotFinite)
    );
    bad = cmd(seq, now, [0.0, 0.1, 0.2]);
    bad.header.protocol_version = pursuit_interface::PROTOCOL_VERSION + 1;
    assert_eq!(
        arm.offer(now, &bad).map_err(|e| e.reason()),
        Err(RejectReason::ProtocolVersion)
    );
    let old = cmd(1, now, [0.0, 0.1, 0.2]);
    assert_eq!(
        arm.offer(now, &old).map_err(|e| e.reason()),
        Err(RejectReason::SequenceNotIncreasing)
    );
    let c = arm.counters();
    assert_eq!(c.refused, 4);
    assert_eq!(c.refused_by_reason[RejectReason::NotFinite as usize], 2);
    assert_eq!(arm.state(Header::new(1, 1, now)).commands_refused, 4);
    // A valid command clears the flag.
    arm.offer(now, &cmd(seq, now, [0.5, 0.1, 0.2]))
        .expect("valid");
    arm.step(now, DT);
    assert_eq!(arm.flags() & JOINT_STATE_COMMAND_REFUSED, 0);
}

#[test]
fn watchdog_holds_when_commands_stop_and_resumes_on_fresh_ones() {
    let mut arm = ArmSim::new(params(0.0, 0.0));
    let (mut now, seq) = drive(&mut arm, T0, 1, 50, [1.0, 0.1, 0.2]);
    let last_stamp = now - MS;
    assert!(arm.velocity()[0] > 1.9);
    // Commands stop: still moving up to the watchdog, holding after it.
    let mut held_at = None;
    while now < last_stamp + 30 * MS {
        arm.step(now, DT);
        if arm.flags() & JOINT_STATE_HOLDING_WATCHDOG != 0 && held_at.is_none() {
            held_at = Some(now);
            assert_eq!(arm.velocity()[..3], [0.0; 3]);
        }
        now += MS;
    }
    let held_at = held_at.expect("the watchdog fired");
    assert_eq!(held_at - last_stamp, 11 * MS, "first step past 10 ms");
    assert_eq!(arm.counters().watchdog_holds, 1);
    let q = arm.position()[0];
    arm.step(now, DT);
    assert_eq!(arm.position()[0], q, "holding");
    // A stale command (stamped 20 ms ago) does not resume.
    arm.offer(now, &cmd(seq, now - 20 * MS, [1.0, 0.1, 0.2]))
        .expect("valid, but stale for the watchdog");
    arm.step(now, DT);
    assert_ne!(arm.flags() & JOINT_STATE_HOLDING_WATCHDOG, 0);
    // A fresh one does.
    now += MS;
    arm.offer(now, &cmd(seq + 1, now, [1.0, 0.1, 0.2]))
        .expect("valid");
    arm.step(now, DT);
    assert_eq!(arm.flags() & JOINT_STATE_HOLDING_WATCHDOG, 0);
    assert!(arm.position()[0] > q);
    assert_eq!(arm.counters().watchdog_holds, 1, "one hold, counted once");
}

#[test]
fn hold_command_holds_at_zero_velocity() {
    let mut arm = ArmSim::new(params(0.0, 0.0));
    let (now, seq) = drive(&mut arm, T0, 1, 10, [1.0, 0.1, 0.2]);
    let mut c = cmd(seq, now, [f64::NAN, 0.0, 0.0]);
    c.flags = COMMAND_HOLD;
    arm.offer(now, &c).expect("a hold ignores its targets");
    let q = arm.position()[0];
    arm.step(now, DT);
    assert_eq!(arm.flags(), JOINT_STATE_HOLDING_REQUESTED);
    assert_eq!(arm.position()[0], q);
    assert_eq!(arm.velocity()[0], 0.0);
    assert_eq!(arm.state(Header::default()).last_command_sequence, seq);
}

#[test]
fn watchdog_drops_commands_still_in_the_delay_line() {
    let mut arm = ArmSim::new(params(0.0, 5.0));
    let (mut now, seq) = drive(&mut arm, T0, 1, 20, [1.0, 0.1, 0.2]);
    while now < T0 + 40 * MS {
        arm.step(now, DT);
        now += MS;
    }
    let q = arm.position()[0];
    // Resume: the new command waits its 5 ms; nothing older comes out first.
    for k in 0..5u64 {
        arm.offer(now, &cmd(seq + k, now, [-1.0, 0.1, 0.2]))
            .expect("valid");
        arm.step(now, DT);
        assert_eq!(arm.position()[0], q, "tick {k}");
        now += MS;
    }
    arm.offer(now, &cmd(seq + 5, now, [-1.0, 0.1, 0.2]))
        .expect("valid");
    arm.step(now, DT);
    assert!(arm.position()[0] < q, "the first new command moves it back");
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        -20.0..20.0f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
    ]
}

proptest! {
    #[test]
    fn any_commands_keep_the_arm_finite_within_limits(
        cmds in proptest::collection::vec(
            (proptest::array::uniform3(any_f64()), proptest::array::uniform3(any_f64()),
             0u32..4, 0u64..3, 0.0..0.01f64),
            1..200),
        lag in prop_oneof![Just(0.0), 0.1..50.0f64],
        delay in prop_oneof![Just(0.0), 0.0..10.0f64],
    ) {
        let p = params(lag, delay);
        let mut arm = ArmSim::new(p.clone());
        let mut now = T0;
        for (k, (pos, vel, flags, skip, dt)) in cmds.iter().enumerate() {
            if *skip != 0 {
                let mut c = cmd(k as u64 + 1, now, *pos);
                c.velocity_rad_s[..3].copy_from_slice(vel);
                c.flags = *flags;
                let _ = arm.offer(now, &c);
            }
            arm.step(now, *dt);
            for i in 0..3 {
                let q = arm.position()[i];
                prop_assert!(q.is_finite() && q >= p.min_rad[i] && q <= p.max_rad[i]);
                let v = arm.velocity()[i];
                prop_assert!(v.is_finite() && v.abs() <= p.max_velocity_rad_s[i] * (1.0 + 1e-9));
            }
            let s = arm.state(Header::new(1, k as u64 + 1, now));
            prop_assert!(s.validate(now, &ValidationParams::default(), Some(3)).is_ok());
            now += (*dt * 1e9) as u64;
        }
    }
}
