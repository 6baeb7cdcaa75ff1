//! Regression (CI run on ec63ce0, `tests/run_simulate.rs`): when the daemon's period
//! and the plant's fell in phase, suite-1-0006 grasped 0.5 to 1.2 s later in the run
//! than offline, in about one run in three. A tick that fell just before the plant's
//! step saw the state of the step before, while its previous command was already
//! applied; "measured position + one step" then commanded where the arm already was,
//! and the plant's next step got no new command. Several per cent of the steps were
//! lost (the plant accepted 8618 commands in 9310 steps; a run half a period out of
//! phase, 8731 in 8814). Now the daemon adds the steps of the commands the plant's
//! echo has not reached (`control/in_flight.rs`).
//!
//! Here an ideal plant (each step reaches the newest command, at most one
//! speed-limited step) and the control logic run on a 1 ms grid; on the in-phase
//! grid each tick falls before or after the plant's step at random. The arm must go
//! where it goes when every tick sees the state of the step just taken.

use std::sync::Arc;

use pursuit_interface::{
    Header, JointCommand, JointState, MAX_JOINTS, Observation, ValidationParams,
};
use pursuitd::control::{ControlLogic, ControlParams, TickInput};
use pursuitd::scenario::{Algorithm, ideal_observation, load_scenario};
use pursuitd::shared::{Shared, event_channel};

const MS: u64 = 1_000_000;
const T0: u64 = 100_000 * MS;
const JOINTS: usize = 6;
/// The plant's speed limit, rad/s: twice the arm model's (fig12: 2 rad/s), so a
/// step can take up one that had no command; that is the motion to be kept. (At the
/// limit it cannot: a step without a command is then lost to any controller.)
const VMAX: f64 = 4.0;
/// Ticks run: the observation phase (50 ms) and most of the approach.
const TICKS: u64 = 1500;

/// The ideal plant: position, echo, state sequence.
struct Plant {
    q: [f64; MAX_JOINTS],
    applied: Option<JointCommand>,
    pending: Option<JointCommand>,
    seq: u64,
    state: JointState,
    /// Steps that had no new command to apply.
    idle_steps: u64,
}

impl Plant {
    fn new(q0: &[f64]) -> Self {
        let mut q = [0.0; MAX_JOINTS];
        q[..JOINTS].copy_from_slice(q0);
        let mut p = Self {
            q,
            applied: None,
            pending: None,
            seq: 0,
            state: JointState::default(),
            idle_steps: 0,
        };
        p.publish(T0);
        p
    }

    /// One step at `now`: the newest command received is applied, then the state
    /// is published.
    fn step(&mut self, now: u64) {
        match self.pending.take() {
            Some(c) => {
                for i in 0..JOINTS {
                    let d = (c.position_rad[i] - self.q[i]).clamp(-VMAX * 1e-3, VMAX * 1e-3);
                    self.q[i] += d;
                }
                self.applied = Some(c);
            }
            None => self.idle_steps += 1,
        }
        self.publish(now);
    }

    fn publish(&mut self, now: u64) {
        self.seq += 1;
        let mut m = JointState {
            header: Header::new(5, self.seq, now),
            joint_count: JOINTS as u32,
            ..JointState::default()
        };
        if let Some(c) = &self.applied {
            m.last_command_sequence = c.header.sequence;
            m.last_command_stamp_ns = c.header.stamp_ns;
        }
        for i in 0..JOINTS {
            m.position_rad[i] = self.q[i];
            m.position_min_rad[i] = -2.9;
            m.position_max_rad[i] = 2.9;
            m.velocity_max_rad_s[i] = VMAX;
        }
        self.state = m;
    }
}

/// Runs the logic against the plant; `early(k)`: tick `k` falls 0.1 ms before the
/// plant's step `k` (else 0.1 ms after). Returns the joint positions every tick and
/// the plant's idle steps once tracking began.
fn run(early: impl Fn(u64) -> bool) -> (Vec<[f64; MAX_JOINTS]>, u64) {
    let mut s = load_scenario("fig12", &[]).expect("fig12");
    s.planner.prediction = false;
    s.planner.observe_s = 0.05;
    let alg = Algorithm::from_scenario(&s, 0.001).expect("algorithm");
    let (tx, _rx) = event_channel();
    let params = ControlParams {
        joints: JOINTS,
        dt_s: 0.001,
        plant_timeout_ns: 5 * MS,
        observation_stale_ns: 200 * MS,
        validation: ValidationParams::default(),
        source_id: 77,
        started_ns: T0 - MS,
    };
    let mut logic = ControlLogic::new(params, alg.guidance(), Arc::new(Shared::default()), tx);
    let scene = s.scene();
    let mut plant = Plant::new(&s.arm.initial_rad);
    let mut obs_seq = 0;
    let mut trace = Vec::new();
    let mut idle_before_tracking = 0;
    for k in 1..=TICKS {
        let step_at = T0 + k * MS;
        let early = early(k);
        if !early {
            plant.step(step_at);
        }
        let now = if early {
            step_at - MS / 10
        } else {
            step_at + MS / 10
        };
        let obs: Option<Observation> = (k % 20 == 1).then(|| {
            obs_seq += 1;
            let t = (now - T0) as f64 * 1e-9;
            ideal_observation(&scene, t, Header::new(9, obs_seq, now), 100)
        });
        let state = plant.state;
        let out = logic.step(&TickInput {
            now_ns: now,
            state: Some(&state),
            observation: obs.as_ref(),
            plan: None,
            hold_requested: false,
        });
        if let Some(c) = out.command {
            plant.pending = Some(c);
        }
        if early {
            plant.step(step_at);
        }
        if k == 60 {
            idle_before_tracking = plant.idle_steps;
        }
        trace.push(plant.q);
    }
    (trace, plant.idle_steps - idle_before_tracking)
}

/// A fixed pseudo-random choice of ticks (xorshift), one in ten.
fn coin(seed: u64) -> impl Fn(u64) -> bool {
    move |k| {
        let mut x = seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x % 10 == 0
    }
}

#[test]
fn an_in_phase_plant_moves_the_arm_as_a_synchronous_one_does() {
    let (sync, _) = run(|_| false);
    let moved = (0..JOINTS)
        .map(|i| (sync[sync.len() - 1][i] - sync[0][i]).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.3, "the arm moved {moved} rad: nothing to compare");
    for seed in [1, 2, 3] {
        let (phase, idle) = run(coin(seed));
        // Steps with no new command happen (two ticks fell in one plant period);
        // what matters is that no motion is lost with them.
        assert!(
            idle > 50,
            "seed {seed}: only {idle} idle steps: the grid is not in phase"
        );
        let worst = sync
            .iter()
            .zip(&phase)
            .map(|(a, b)| (0..JOINTS).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        assert!(
            worst < 0.01,
            "seed {seed}: the in-phase arm was up to {worst:.4} rad from the synchronous one ({idle} idle steps)"
        );
    }
}
