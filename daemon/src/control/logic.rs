//! The control tick's decisions, without I/O: validation of what came in, the
//! plant-loss watchdog, observation staleness, the plan hand-over, the guidance step,
//! clamping to the plant's limits, and the command to publish. Allocation-free and
//! lock-free after construction (atomics and a wait-free ring only), so
//! [`super::ControlLoop::tick`] stays so too.
//!
//! Order of calls per tick, through the same [`Driver`] as the offline simulator
//! (`pursuit_core::sim::run`): new observation -> `driver.observe`; a new plan from
//! the planner thread -> `driver.offer`; `driver.hand_over(t)`; `driver.set_hold`;
//! `driver.tick(t, &q, dt)`.
//!
//! Faults (issue 4):
//! - **Plant lost** (no joint state with a stamp younger than `plant_timeout_ns`):
//!   phase `holding`, `set_hold(true)`, and **no command is published** while lost
//!   (the plant's own command watchdog then holds it still). The joint-state sequence
//!   tracker forgets the old source, so a restarted plant with the same `source_id`
//!   is accepted. When a plant returns, the **first command equals its reported
//!   position exactly** (zero velocity, no controller step); the control law was
//!   reset by `set_hold(false)`, so motion restarts from there without a jump.
//! - **Observations stale** (no object observation younger than
//!   `observation_stale_ns`): `set_hold(true)`, phase `holding`, commands carry the
//!   `HOLD` flag at the measured position; resumes when observations return.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use pursuit_core::Joints;
use pursuit_core::pipeline::{self, Driver, Guidance, PathChoice, PlanOutcome};
use pursuit_interface::daemon_to_client::{
    NO_OBSTACLE_ID, STATUS_PLANT_CONNECTED, STATUS_SCENE_CONNECTED,
};
use pursuit_interface::daemon_to_plant::COMMAND_HOLD;
use pursuit_interface::reject::REJECT_COUNTER_SLOTS;
use pursuit_interface::{
    Header, InterfaceError, JointCommand, JointLimit, JointState, MAX_JOINTS,
    MAX_OBSERVED_OBSTACLES, Observation, Phase, Rejection, SequenceTracker, Topic, ValidJointState,
    ValidObservation, ValidationParams,
};

use super::in_flight::InFlight;
use crate::scenario::to_core_observation;
use crate::shared::{Event, EventSink, IoFailure, Shared};

/// `TickRecord::flags` bit: a plant is connected.
pub const TICK_PLANT_CONNECTED: u32 = 1 << 0;
/// `TickRecord::flags` bit: observations are fresh.
pub const TICK_SCENE_FRESH: u32 = 1 << 1;
/// `TickRecord::flags` bit: a safe hold is in force (stale observations or request).
pub const TICK_HOLD: u32 = 1 << 2;
/// `TickRecord::flags` bit: a new valid joint state was taken.
pub const TICK_NEW_STATE: u32 = 1 << 3;
/// `TickRecord::flags` bit: a new valid observation was taken.
pub const TICK_NEW_OBSERVATION: u32 = 1 << 4;
/// `TickRecord::flags` bit: the command was cut by the plant's limits.
pub const TICK_CLAMPED: u32 = 1 << 5;
/// `TickRecord::flags` bit: first command after a plant (re)connected.
pub const TICK_RESUMED: u32 = 1 << 6;
/// `TickRecord::flags` bit: a command was published.
pub const TICK_COMMAND: u32 = 1 << 7;

/// Fixed parameters of the control side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlParams {
    /// Joints of the arm model; a plant must report the same count.
    pub joints: usize,
    /// Nominal control period, s (the `dt` of every guidance step: a late tick does
    /// not command a bigger step).
    pub dt_s: f64,
    /// Plant-loss watchdog, ns.
    pub plant_timeout_ns: u64,
    /// Observation-staleness budget, ns.
    pub observation_stale_ns: u64,
    /// Acceptance ranges for incoming messages.
    pub validation: ValidationParams,
    /// `source_id` of the commands (the daemon's pid).
    pub source_id: u32,
    /// When the daemon started, monotonic ns: echoes of older commands (a previous
    /// daemon's) are not round trips of ours.
    pub started_ns: u64,
}

/// What came in for one tick.
#[derive(Debug, Clone, Copy)]
pub struct TickInput<'a> {
    /// Monotonic time after receiving, ns.
    pub now_ns: u64,
    /// Newest joint state, not yet validated.
    pub state: Option<&'a JointState>,
    /// Newest observation, not yet validated.
    pub observation: Option<&'a Observation>,
    /// A plan published by the planner since the last tick.
    pub plan: Option<PlanOutcome>,
    /// A client asked for a safe hold.
    pub hold_requested: bool,
}

/// What the tick decided.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepOutput {
    /// The command to publish (stamped `now_ns`; restamp right before sending).
    pub command: Option<JointCommand>,
    /// Age of the object observation the command was computed with, ns.
    pub obs_age_ns: Option<u64>,
    /// Stamp of an observation this command is the first to use, ns.
    pub new_obs_stamp_ns: Option<u64>,
    /// Command-to-state round trip measured from a new echo, ns.
    pub cmd_to_state_ns: Option<u64>,
    /// `TICK_*` bits.
    pub flags: u32,
}

#[derive(Debug, Clone, Copy)]
struct PlantView {
    q: Joints,
    limits: [JointLimit; MAX_JOINTS],
    stamp_ns: u64,
    source_id: u32,
    /// Sequence of the last command of ours the state reflects (its echo); `None`
    /// when it echoes none of ours.
    applied: Option<u64>,
}

fn wire_phase(p: pipeline::Phase) -> Phase {
    match p {
        pipeline::Phase::Waiting => Phase::Waiting,
        pipeline::Phase::Observing => Phase::Observing,
        pipeline::Phase::Tracking => Phase::Tracking,
        pipeline::Phase::Grasped => Phase::Grasped,
        pipeline::Phase::Holding => Phase::Holding,
    }
}

const TOPICS: usize = 2;

fn topic_slot(t: Topic) -> usize {
    match t {
        Topic::JointState => 0,
        _ => 1,
    }
}

/// The plant link as the control side sees it (its joint states' freshness).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PlantLink {
    /// No plant seen yet: no command, phase `waiting`.
    Never,
    /// Fresh joint states; `resume`: the next command is the first since the plant
    /// (re)connected, exactly at its reported position.
    Connected {
        /// The next command is a resume.
        resume: bool,
    },
    /// Was connected, no fresh state now: hold, no command, phase `holding`.
    Lost,
}

impl PlantLink {
    fn connected(self) -> bool {
        matches!(self, PlantLink::Connected { .. })
    }
}

/// The scene link (the object observations' freshness).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SceneLink {
    /// No object observed yet.
    Never,
    /// Observed, and not stale.
    Live,
    /// Older than `observation_stale_ns`: hold at the measured position.
    Stale,
}

/// The control side's state machine around [`Guidance`].
#[derive(Debug)]
pub struct ControlLogic {
    p: ControlParams,
    driver: Driver,
    shared: Arc<Shared>,
    events: EventSink,
    state_seq: SequenceTracker,
    obs_seq: SequenceTracker,
    plant: Option<PlantView>,
    plant_link: PlantLink,
    last_echo_seq: u64,
    /// Commands the plant's newest state does not reflect yet.
    in_flight: InFlight,
    last_obs_stamp: Option<u64>,
    last_object_stamp: Option<u64>,
    scene_link: SceneLink,
    pending_obs_stamp: Option<u64>,
    /// Plans reported so far (the first plus every path change).
    plans_reported: u64,
    obstacle_ids: [u32; MAX_OBSERVED_OBSTACLES],
    obs_buf: pipeline::Observation,
    command_seq: u64,
    phase: Phase,
    reported: [[bool; REJECT_COUNTER_SLOTS]; TOPICS],
}

impl ControlLogic {
    /// The control side for `guidance` (built from the scenario) with `params`.
    pub fn new(
        params: ControlParams,
        guidance: Guidance,
        shared: Arc<Shared>,
        events: EventSink,
    ) -> Self {
        Self {
            p: params,
            driver: Driver::new(guidance),
            shared,
            events,
            state_seq: SequenceTracker::new(),
            obs_seq: SequenceTracker::new(),
            plant: None,
            plant_link: PlantLink::Never,
            last_echo_seq: 0,
            in_flight: InFlight::new(),
            last_obs_stamp: None,
            last_object_stamp: None,
            scene_link: SceneLink::Never,
            pending_obs_stamp: None,
            plans_reported: 0,
            obstacle_ids: [0; MAX_OBSERVED_OBSTACLES],
            obs_buf: pipeline::Observation::empty(0.0),
            command_seq: 0,
            phase: Phase::Waiting,
            reported: [[false; REJECT_COUNTER_SLOTS]; TOPICS],
        }
    }

    /// The phase after the last tick.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Whether a plant is connected.
    pub fn plant_connected(&self) -> bool {
        self.plant_link.connected()
    }

    /// The guidance (phase machine, plan in force).
    pub fn guidance(&self) -> &Guidance {
        self.driver.guidance()
    }

    /// Sequence number of the last command built.
    pub fn command_sequence(&self) -> u64 {
        self.command_seq
    }

    fn reject(&mut self, topic: Topic, r: Rejection) {
        let reason = r.reason();
        self.shared.count_rejection(reason);
        let seen = &mut self.reported[topic_slot(topic)][reason.index()];
        if !*seen {
            *seen = true;
            self.events.push(
                &self.shared,
                Event::Rejected {
                    topic,
                    rejection: r,
                },
            );
        }
    }

    /// Reports a failed receive or send (the I/O happens in the caller).
    pub fn io_error(&mut self, e: &InterfaceError) {
        let ev = match e {
            InterfaceError::Send { topic, source } => Event::Io {
                topic: *topic,
                failure: IoFailure::Send(*source),
            },
            InterfaceError::Receive { topic, source } => Event::Io {
                topic: *topic,
                failure: IoFailure::Receive(*source),
            },
            // Set-up errors never happen in a tick.
            _ => return,
        };
        self.events.push(&self.shared, ev);
    }

    fn accept_state(&mut self, v: &ValidJointState) -> Option<u64> {
        let mut q = Joints::zeros();
        for i in 0..v.joint_count.min(MAX_JOINTS) {
            q[i] = v.position_rad[i];
        }
        let ours = |e: &pursuit_interface::CommandEcho| {
            e.sequence <= self.command_seq && e.stamp_ns >= self.p.started_ns
        };
        let applied = v.last_command.filter(ours).map(|e| e.sequence);
        self.plant = Some(PlantView {
            q,
            limits: v.limits,
            stamp_ns: v.header.stamp_ns,
            source_id: v.header.source_id,
            applied,
        });
        let echo = v.last_command?;
        if echo.sequence == self.last_echo_seq {
            return None;
        }
        self.last_echo_seq = echo.sequence;
        let ours = ours(&echo);
        (ours && v.header.stamp_ns >= echo.stamp_ns).then(|| v.header.stamp_ns - echo.stamp_ns)
    }

    fn accept_observation(&mut self, v: &ValidObservation) {
        let stamp = v.header.stamp_ns;
        to_core_observation(v, &mut self.obs_buf);
        for (id, o) in self
            .obstacle_ids
            .iter_mut()
            .zip(&v.obstacles[..v.obstacle_count])
        {
            *id = o.id;
        }
        self.driver.observe(&self.obs_buf);
        self.last_obs_stamp = Some(stamp);
        if self.obs_buf.object.is_some() {
            self.last_object_stamp = Some(stamp);
            self.pending_obs_stamp = Some(stamp);
            if self.scene_link == SceneLink::Never {
                self.scene_link = SceneLink::Live;
                self.events.push(
                    &self.shared,
                    Event::SceneConnected {
                        source_id: v.header.source_id,
                    },
                );
            }
        }
    }

    fn watch_plant(&mut self, now: u64) {
        let age = self.plant.map(|p| now.saturating_sub(p.stamp_ns));
        let fresh = age.is_some_and(|a| a <= self.p.plant_timeout_ns);
        if self.plant_link.connected() && !fresh {
            self.plant_link = PlantLink::Lost;
            self.in_flight.clear();
            self.shared.plant_losses.fetch_add(1, Ordering::Relaxed);
            self.state_seq.reset();
            self.events.push(
                &self.shared,
                Event::PlantLost {
                    age_ns: age.unwrap_or(0),
                    timeout_ns: self.p.plant_timeout_ns,
                },
            );
        } else if !self.plant_link.connected() && fresh {
            if let Some(p) = self.plant {
                let returned = self.plant_link == PlantLink::Lost;
                self.plant_link = PlantLink::Connected { resume: true };
                self.in_flight.clear();
                let mut position = [0.0; MAX_JOINTS];
                for (i, x) in position.iter_mut().enumerate().take(self.p.joints) {
                    *x = p.q[i];
                }
                self.events.push(
                    &self.shared,
                    Event::PlantConnected {
                        source_id: p.source_id,
                        returned,
                        joints: self.p.joints,
                        position,
                    },
                );
            }
        }
    }

    fn watch_scene(&mut self, now: u64) {
        let budget = self.p.observation_stale_ns;
        let age = self.last_object_stamp.map(|s| now.saturating_sub(s));
        let fresh = age.is_some_and(|a| a <= budget);
        if self.scene_link == SceneLink::Live && !fresh {
            self.scene_link = SceneLink::Stale;
            self.shared.scene_losses.fetch_add(1, Ordering::Relaxed);
            self.obs_seq.reset();
            self.events.push(
                &self.shared,
                Event::SceneStale {
                    age_ns: age.unwrap_or(0),
                    budget_ns: budget,
                },
            );
        } else if self.scene_link == SceneLink::Stale && fresh {
            self.scene_link = SceneLink::Live;
            let source_id = self.obs_seq.last().map_or(0, |(s, _)| s);
            self.events
                .push(&self.shared, Event::SceneResumed { source_id });
        }
    }

    /// Publishes the path in force when it is new (the first plan, or a path
    /// change), and the blocked state and the guard's escapes every tick.
    fn report_plan(&mut self) {
        let s = &self.shared;
        let g = self.driver.guidance();
        s.blocked.store(g.is_blocked(), Ordering::Relaxed);
        s.blocked_ns
            .store((g.blocked_s() * 1e9) as u64, Ordering::Relaxed);
        s.guard_escapes.store(g.escapes(), Ordering::Relaxed);
        s.guard_escape_ns
            .store((g.escaping_s() * 1e9) as u64, Ordering::Relaxed);
        let changes = g.path_changes();
        let Some(plan) = g.plan().copied() else {
            return;
        };
        if self.plans_reported > changes {
            return;
        }
        self.plans_reported = changes + 1;
        let (path, obstacle_id) = match plan.choice {
            PathChoice::Direct => (1, NO_OBSTACLE_ID),
            PathChoice::Via { path, obstacle } => (
                path.min(u32::MAX as usize) as u32,
                self.obstacle_ids
                    .get(obstacle)
                    .copied()
                    .unwrap_or(NO_OBSTACLE_ID),
            ),
        };
        let s = &self.shared;
        s.path.store(path, Ordering::Relaxed);
        s.path_obstacle_id.store(obstacle_id, Ordering::Relaxed);
        s.plan_accepted.store(true, Ordering::Relaxed);
        s.path_changes.store(changes, Ordering::Relaxed);
        self.events.push(
            &self.shared,
            Event::PlanAccepted {
                changes,
                path,
                obstacle_id,
                feasible: plan.feasible,
                grasp_point: [plan.grasp_point.x, plan.grasp_point.y],
            },
        );
    }

    /// Clamps `pos`/`vel` to the plant's reported limits: velocity to its speed
    /// limit, position to one speed-limited step from `from` (where the arm will be
    /// when it applies the command) and to its position limits.
    fn clamp_to_plant(
        &self,
        plant: &PlantView,
        from: &Joints,
        pos: &Joints,
        vel: &Joints,
    ) -> ([f64; MAX_JOINTS], [f64; MAX_JOINTS], bool) {
        let mut p = [0.0; MAX_JOINTS];
        let mut v = [0.0; MAX_JOINTS];
        let mut clamped = false;
        for i in 0..self.p.joints.min(MAX_JOINTS) {
            let l = plant.limits[i];
            let vmax = l.max_velocity_rad_s;
            let step = vmax * self.p.dt_s * (1.0 + 1e-9);
            v[i] = vel[i].clamp(-vmax, vmax);
            p[i] = pos[i]
                .clamp(from[i] - step, from[i] + step)
                .clamp(l.min_rad, l.max_rad);
            clamped |= v[i] != vel[i] || p[i] != pos[i];
        }
        (p, v, clamped)
    }

    fn command(
        &mut self,
        now: u64,
        flags: u32,
        p: [f64; MAX_JOINTS],
        v: [f64; MAX_JOINTS],
    ) -> JointCommand {
        self.command_seq += 1;
        JointCommand {
            header: Header::new(self.p.source_id, self.command_seq, now),
            joint_count: self.p.joints as u32,
            flags,
            position_rad: p,
            velocity_rad_s: v,
        }
    }

    /// Validates one received joint state and takes it if valid (counts it if not).
    /// Call it for every sample drained in a tick, oldest first: with two publishers
    /// on the service, keeping only the newest sample would let a bad one hide the
    /// plant's good one.
    pub fn offer_state(&mut self, now: u64, msg: &JointState, out: &mut StepOutput) {
        let vp = self.p.validation;
        let checked = msg
            .validate(now, &vp, Some(self.p.joints))
            .and_then(|v| self.state_seq.accept(&v.header).map(|_| v));
        match checked {
            Ok(v) => {
                if let Some(rt) = self.accept_state(&v) {
                    out.cmd_to_state_ns = Some(rt);
                }
                out.flags |= TICK_NEW_STATE;
            }
            Err(r) => self.reject(Topic::JointState, r),
        }
    }

    /// Validates one received observation and takes it if valid (counts it if not).
    /// Call it for every sample drained in a tick, oldest first.
    pub fn offer_observation(&mut self, now: u64, msg: &Observation, out: &mut StepOutput) {
        let vp = self.p.validation;
        let checked = msg
            .validate(now, &vp)
            .and_then(|v| self.obs_seq.accept(&v.header).map(|_| v));
        match checked {
            Ok(v) => {
                self.accept_observation(&v);
                out.flags |= TICK_NEW_OBSERVATION;
            }
            Err(r) => self.reject(Topic::Observation, r),
        }
    }

    /// One control tick's decisions: offers `input.state` and `input.observation`
    /// (if any), then [`decide`](Self::decide). Test support: the daemon's loop offers
    /// each sample as it takes it.
    #[cfg(any(test, feature = "test-support"))]
    pub fn step(&mut self, input: &TickInput<'_>) -> StepOutput {
        let mut out = StepOutput::default();
        if let Some(msg) = input.state {
            self.offer_state(input.now_ns, msg, &mut out);
        }
        if let Some(msg) = input.observation {
            self.offer_observation(input.now_ns, msg, &mut out);
        }
        self.decide(input, out)
    }

    /// The rest of a tick after the samples were offered (`input.state` and
    /// `input.observation` are ignored here): watchdogs, plan, guidance, command.
    pub fn decide(&mut self, input: &TickInput<'_>, mut out: StepOutput) -> StepOutput {
        let now = input.now_ns;
        let t = now as f64 * 1e-9;
        self.watch_plant(now);
        self.watch_scene(now);

        if let Some(plan) = input.plan {
            self.driver.offer(plan);
        }
        // Held until the observation phase is over; then every new plan is offered
        // (the guidance keeps its path unless the plans find it infeasible or the
        // arm stalls, with hysteresis).
        self.driver.hand_over(t);

        let scene_stale = self.scene_link == SceneLink::Stale;
        let fault_hold = input.hold_requested || scene_stale;
        self.driver
            .set_hold(fault_hold || self.plant_link == PlantLink::Lost);

        let phase = match (self.plant_link, self.plant) {
            (PlantLink::Connected { resume }, Some(plant)) => {
                let hold_flag = if fault_hold { COMMAND_HOLD } else { 0 };
                if resume {
                    // First command after a (re)connection: exactly where the plant is.
                    self.plant_link = PlantLink::Connected { resume: false };
                    let mut p = [0.0; MAX_JOINTS];
                    for i in 0..self.p.joints.min(MAX_JOINTS) {
                        p[i] = plant.q[i];
                    }
                    out.command = Some(self.command(now, hold_flag, p, [0.0; MAX_JOINTS]));
                    out.flags |= TICK_RESUMED;
                    if fault_hold {
                        Phase::Holding
                    } else {
                        wire_phase(self.driver.guidance().phase())
                    }
                } else {
                    // Where the arm will be once it has applied the commands still in
                    // flight (in_flight.rs): the measured position when the state
                    // reflects the last command, as it does offline.
                    let q = self.in_flight.predict(
                        &plant.q,
                        plant.applied,
                        now,
                        self.p.plant_timeout_ns,
                    );
                    let g = self.driver.tick(t, &q, self.p.dt_s);
                    let usable = g.command.iter().all(|x| x.is_finite())
                        && g.velocity.iter().all(|x| x.is_finite());
                    let (pos, vel) = if scene_stale {
                        // Nothing fresh to avoid or to follow: stand still where the
                        // arm is (a client's hold with a fresh scene still lets the
                        // constraints move the arm out of an obstacle's way).
                        (q, Joints::zeros())
                    } else if usable {
                        (g.command, g.velocity)
                    } else {
                        self.events.push(&self.shared, Event::UnusableCommand);
                        (q, Joints::zeros())
                    };
                    let (p, v, clamped) = self.clamp_to_plant(&plant, &q, &pos, &vel);
                    if clamped {
                        out.flags |= TICK_CLAMPED;
                    }
                    let cmd = self.command(now, hold_flag, p, v);
                    let mut step = Joints::zeros();
                    for i in 0..self.p.joints.min(MAX_JOINTS) {
                        step[i] = p[i] - q[i];
                    }
                    self.in_flight.sent(cmd.header.sequence, now, step);
                    out.command = Some(cmd);
                    out.obs_age_ns = self.last_object_stamp.map(|s| now.saturating_sub(s));
                    self.report_plan();
                    wire_phase(g.phase)
                }
            }
            _ if self.plant_link != PlantLink::Never => Phase::Holding,
            _ => Phase::Waiting,
        };
        if out.command.is_some() {
            out.flags |= TICK_COMMAND;
            out.new_obs_stamp_ns = self.pending_obs_stamp.take();
        }

        if phase != self.phase {
            self.events.push(
                &self.shared,
                Event::PhaseChanged {
                    from: self.phase,
                    to: phase,
                },
            );
            self.phase = phase;
            // Release: the event above is in the ring before the change is seen.
            self.shared.phase.store(phase as u32, Ordering::Release);
            self.shared
                .phase_transitions
                .fetch_add(1, Ordering::Relaxed);
        }
        let scene_fresh = self
            .last_obs_stamp
            .is_some_and(|s| now.saturating_sub(s) <= self.p.observation_stale_ns);
        let mut conn = 0;
        if self.plant_link.connected() {
            conn |= STATUS_PLANT_CONNECTED;
            out.flags |= TICK_PLANT_CONNECTED;
        }
        if scene_fresh {
            conn |= STATUS_SCENE_CONNECTED;
        }
        if !scene_stale && self.last_object_stamp.is_some() {
            out.flags |= TICK_SCENE_FRESH;
        }
        if fault_hold {
            out.flags |= TICK_HOLD;
        }
        // Release: the events of this tick are in the ring before the flags are seen.
        self.shared.connection_flags.store(conn, Ordering::Release);
        out
    }

    /// The last command on stop: `HOLD` at the last reported position, if a plant was
    /// ever seen.
    pub fn final_hold(&mut self, now_ns: u64) -> Option<JointCommand> {
        let plant = self.plant?;
        let mut p = [0.0; MAX_JOINTS];
        for i in 0..self.p.joints.min(MAX_JOINTS) {
            p[i] = plant.q[i];
        }
        Some(self.command(now_ns, COMMAND_HOLD, p, [0.0; MAX_JOINTS]))
    }
}
