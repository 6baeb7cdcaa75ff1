//! The control tick's decisions without I/O: watchdogs, resume without a jump,
//! staleness, rejections, limits, plan hand-over.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use pursuit_core::pipeline::{PathChoice, PlanOutcome};
use pursuit_core::scenario::Scenario;
use pursuit_core::{Point, scene::Scene};
use pursuit_interface::daemon_to_plant::COMMAND_HOLD;
use pursuit_interface::{
    Header, JointCommand, JointState, Observation, Phase, RejectReason, Topic, ValidationParams,
};

use super::*;
use crate::scenario::{Algorithm, load_scenario};
use crate::shared::{Event, Shared, event_channel};

const T0: u64 = 100_000_000_000; // 100 s of uptime
const MS: u64 = 1_000_000;
const VMAX: f64 = 2.0;

struct Rig {
    logic: ControlLogic,
    shared: Arc<Shared>,
    events: rtrb::Consumer<Event>,
    scene: Scene,
    q: [f64; 12],
    now: u64,
    state_seq: u64,
    obs_seq: u64,
    source: u32,
    vmax: f64,
}

fn scenario(prediction: bool, observe_s: f64) -> Scenario {
    let mut s = load_scenario("fig12", &[]).expect("fig12");
    s.planner.prediction = prediction;
    s.planner.observe_s = observe_s;
    s
}

impl Rig {
    fn new(s: &Scenario) -> Self {
        let alg = Algorithm::from_scenario(s, 0.001).expect("algorithm");
        let shared = Arc::new(Shared::default());
        let (tx, rx) = event_channel();
        let params = ControlParams {
            joints: 6,
            dt_s: 0.001,
            plant_timeout_ns: 5 * MS,
            observation_stale_ns: 200 * MS,
            validation: ValidationParams::default(),
            source_id: 77,
            started_ns: T0,
        };
        let mut q = [0.0; 12];
        q[..6].copy_from_slice(&s.arm.initial_rad);
        Self {
            logic: ControlLogic::new(params, alg.guidance(), shared.clone(), tx),
            shared,
            events: rx,
            scene: s.scene(),
            q,
            now: T0,
            state_seq: 0,
            obs_seq: 0,
            source: 1,
            vmax: VMAX,
        }
    }

    fn state(&mut self) -> JointState {
        self.state_seq += 1;
        let mut m = JointState {
            header: Header::new(self.source, self.state_seq, self.now),
            joint_count: 6,
            ..JointState::default()
        };
        for i in 0..6 {
            m.position_rad[i] = self.q[i];
            m.position_min_rad[i] = -2.9;
            m.position_max_rad[i] = 2.9;
            m.velocity_max_rad_s[i] = self.vmax;
        }
        m
    }

    fn observation(&mut self) -> Observation {
        self.obs_seq += 1;
        let t = (self.now - T0) as f64 * 1e-9;
        let header = Header::new(9, self.obs_seq, self.now);
        crate::scenario::ideal_observation(&self.scene, t, header, 100)
    }

    /// One 1 ms tick; the ideal plant reaches each command (as in the simulator).
    fn tick(&mut self, with_state: bool, with_obs: bool, plan: Option<PlanOutcome>) -> StepOutput {
        self.now += MS;
        let st = with_state.then(|| self.state());
        let ob = with_obs.then(|| self.observation());
        let out = self.logic.step(&TickInput {
            now_ns: self.now,
            state: st.as_ref(),
            observation: ob.as_ref(),
            plan,
            hold_requested: false,
        });
        if let Some(c) = out.command {
            if c.flags & COMMAND_HOLD == 0 {
                self.q[..6].copy_from_slice(&c.position_rad[..6]);
            }
        }
        out
    }

    /// Ticks with state every tick and observations every 20 ms.
    fn run(&mut self, ticks: usize) -> Vec<JointCommand> {
        let mut cmds = Vec::new();
        for k in 0..ticks {
            let obs = (self.now / MS) % 20 == 0 || k == 0;
            if let Some(c) = self.tick(true, obs, None).command {
                cmds.push(c);
            }
        }
        cmds
    }

    fn events(&mut self) -> Vec<Event> {
        let mut v = Vec::new();
        while let Ok(e) = self.events.pop() {
            v.push(e);
        }
        v
    }
}

fn max_step(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    (0..6).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

#[test]
fn waits_without_a_plant_and_commands_nothing() {
    let mut r = Rig::new(&scenario(false, 6.0));
    for _ in 0..50 {
        let out = r.tick(false, true, None);
        assert!(out.command.is_none());
    }
    assert_eq!(r.logic.phase(), Phase::Waiting);
    assert_eq!(r.shared.plant_losses.load(Ordering::Relaxed), 0);
}

#[test]
fn first_command_equals_the_plant_position_then_tracks_within_limits() {
    let mut r = Rig::new(&scenario(false, 6.0));
    let q0 = r.q;
    let first = r.tick(true, true, None);
    let c = first.command.expect("a plant is there");
    assert_eq!(
        c.position_rad, q0,
        "first command is exactly the plant's position"
    );
    assert!(first.flags & TICK_RESUMED != 0);
    assert_eq!(c.header.sequence, 1);
    let cmds = r.run(800);
    assert_eq!(r.logic.phase(), Phase::Tracking);
    let mut prev = q0;
    for c in &cmds {
        for i in 0..6 {
            assert!(c.position_rad[i].is_finite() && c.position_rad[i].abs() <= 2.9);
            assert!(c.velocity_rad_s[i].abs() <= VMAX);
        }
        assert!(max_step(&c.position_rad, &prev) <= VMAX * 0.001 * (1.0 + 1e-6));
        prev = c.position_rad;
    }
    assert!(max_step(&prev, &q0) > 0.01, "the arm moved");
    let seqs: Vec<u64> = cmds.iter().map(|c| c.header.sequence).collect();
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1));
}

#[test]
fn plant_loss_holds_commands_nothing_and_resumes_at_the_reported_position() {
    let mut r = Rig::new(&scenario(false, 6.0));
    r.run(600);
    assert_eq!(r.logic.phase(), Phase::Tracking);
    r.events();
    // The plant goes silent: lost after the 5 ms watchdog, nothing commanded.
    let mut lost_after = None;
    for k in 1..=40u64 {
        let out = r.tick(false, k % 20 == 0, None);
        if !r.logic.plant_connected() && lost_after.is_none() {
            lost_after = Some(k);
        }
        if lost_after.is_some() {
            assert!(
                out.command.is_none(),
                "tick {k}: commanded while the plant is lost"
            );
        }
    }
    let k = lost_after.expect("plant declared lost");
    assert!(
        (5..=7).contains(&k),
        "lost after {k} ms with a 5 ms watchdog"
    );
    assert_eq!(r.logic.phase(), Phase::Holding);
    assert_eq!(r.shared.plant_losses.load(Ordering::Relaxed), 1);
    let ev = r.events();
    assert!(
        ev.iter().any(|e| matches!(e, Event::PlantLost { .. })),
        "{ev:?}"
    );
    assert!(ev.iter().any(|e| matches!(
        e,
        Event::PhaseChanged {
            to: Phase::Holding,
            ..
        }
    )));
    // A new plant process (new source id, sequence restarting) elsewhere.
    r.source = 2;
    r.state_seq = 0;
    for i in 0..6 {
        r.q[i] += 0.05 * (i as f64 + 1.0);
    }
    let reported = r.q;
    let out = r.tick(true, false, None);
    let c = out.command.expect("commands again");
    assert_eq!(
        c.position_rad, reported,
        "first command equals the reported position"
    );
    assert!(c.velocity_rad_s.iter().all(|&v| v == 0.0));
    assert!(out.flags & TICK_RESUMED != 0);
    let next = r.tick(true, false, None).command.expect("tracking again");
    assert!(
        max_step(&next.position_rad, &reported) <= VMAX * 0.001 * (1.0 + 1e-6),
        "no jump after the resume"
    );
    r.run(20);
    assert_eq!(r.logic.phase(), Phase::Tracking);
    let ev = r.events();
    assert!(ev.iter().any(|e| matches!(
        e,
        Event::PlantConnected {
            returned: true,
            source_id: 2,
            ..
        }
    )));
}

#[test]
fn a_restarted_plant_with_the_same_source_id_is_accepted_after_the_loss() {
    let mut r = Rig::new(&scenario(false, 6.0));
    r.run(100);
    for _ in 0..10 {
        r.tick(false, false, None);
    }
    assert!(!r.logic.plant_connected());
    r.state_seq = 0; // same source id, sequence restarts
    let out = r.tick(true, false, None);
    assert!(out.command.is_some() && r.logic.plant_connected());
    assert_eq!(
        r.shared.rejected[RejectReason::SequenceNotIncreasing.index()].load(Ordering::Relaxed),
        0
    );
}

#[test]
fn stale_observations_hold_with_the_hold_flag_and_resume() {
    let mut r = Rig::new(&scenario(false, 6.0));
    r.run(500);
    assert_eq!(r.logic.phase(), Phase::Tracking);
    let mut stale_at = None;
    for k in 1..=300u64 {
        let out = r.tick(true, false, None);
        let c = out.command.expect("the plant is there");
        if r.logic.phase() == Phase::Holding && stale_at.is_none() {
            stale_at = Some(k);
        }
        if stale_at.is_some() {
            assert!(c.flags & COMMAND_HOLD != 0, "hold flag while stale");
            assert!(c.velocity_rad_s.iter().all(|&v| v == 0.0));
        }
    }
    let k = stale_at.expect("went stale");
    assert!(
        (180..=202).contains(&k),
        "stale after {k} ms, budget 200 ms"
    );
    assert_eq!(r.shared.scene_losses.load(Ordering::Relaxed), 1);
    r.run(60);
    assert_eq!(
        r.logic.phase(),
        Phase::Tracking,
        "resumed with observations"
    );
}

#[test]
fn rejections_are_counted_by_reason_and_reported_once_per_kind() {
    let mut r = Rig::new(&scenario(false, 6.0));
    r.run(10);
    r.events();
    for _ in 0..3 {
        r.now += MS;
        let mut bad = r.state();
        bad.position_rad[2] = f64::NAN;
        r.logic.step(&TickInput {
            now_ns: r.now,
            state: Some(&bad),
            observation: None,
            plan: None,
            hold_requested: false,
        });
    }
    r.now += MS;
    let mut old = r.state();
    old.header.sequence = 1;
    let mut wrong = r.observation();
    wrong.header.protocol_version = 9;
    r.logic.step(&TickInput {
        now_ns: r.now,
        state: Some(&old),
        observation: Some(&wrong),
        plan: None,
        hold_requested: false,
    });
    let counts = r.shared.rejected_counts();
    assert_eq!(counts[RejectReason::NotFinite.index()], 3);
    assert_eq!(counts[RejectReason::SequenceNotIncreasing.index()], 1);
    assert_eq!(counts[RejectReason::ProtocolVersion.index()], 1);
    let rejected: Vec<(Topic, RejectReason)> = r
        .events()
        .iter()
        .filter_map(|e| match e {
            Event::Rejected { topic, rejection } => Some((*topic, rejection.reason())),
            _ => None,
        })
        .collect();
    assert_eq!(
        rejected,
        vec![
            (Topic::JointState, RejectReason::NotFinite),
            (Topic::JointState, RejectReason::SequenceNotIncreasing),
            (Topic::Observation, RejectReason::ProtocolVersion),
        ]
    );
}

#[test]
fn commands_respect_tighter_plant_limits() {
    let mut r = Rig::new(&scenario(false, 6.0));
    r.vmax = 0.3;
    let mut prev = r.q;
    for c in r.run(600) {
        for i in 0..6 {
            assert!(c.velocity_rad_s[i].abs() <= 0.3);
        }
        assert!(max_step(&c.position_rad, &prev) <= 0.3 * 0.001 * (1.0 + 1e-6));
        prev = c.position_rad;
    }
}

#[test]
fn a_plan_is_taken_only_when_the_observation_phase_is_over() {
    let mut r = Rig::new(&scenario(true, 0.3));
    let plan = PlanOutcome::only(
        0.0,
        PathChoice::Via {
            path: 2,
            obstacle: 1,
        },
        Point::new(300.0, 300.0),
    );
    r.tick(true, true, Some(plan));
    r.run(200);
    assert_eq!(r.logic.phase(), Phase::Observing);
    assert!(r.logic.guidance().plan().is_none(), "held until observe_s");
    r.run(150);
    assert_eq!(
        r.logic.guidance().plan().map(|p| p.choice),
        Some(plan.choice)
    );
    assert_eq!(r.logic.phase(), Phase::Tracking);
    assert_eq!(r.shared.path.load(Ordering::Relaxed), 2);
    assert_eq!(r.shared.path_obstacle_id.load(Ordering::Relaxed), 101);
    assert!(r.shared.plan_accepted.load(Ordering::Relaxed));
}

#[test]
fn final_hold_is_a_hold_at_the_last_position() {
    let mut r = Rig::new(&scenario(false, 6.0));
    assert!(r.logic.final_hold(T0).is_none(), "no plant, no command");
    r.run(50);
    let q = r.q; // what the next state reports
    r.tick(true, false, None);
    let c = r.logic.final_hold(r.now).expect("a plant was seen");
    assert_eq!(c.flags, COMMAND_HOLD);
    assert_eq!(c.position_rad[..6], q[..6]);
    assert_eq!(c.header.sequence, r.logic.command_sequence());
}
