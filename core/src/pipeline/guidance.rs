//! Control side of the synthetic algorithm: phases, estimates, goal, tick.
//!
//! - **Phases.** `waiting` (no object seen) -> `observing` (the history fills; the
//!   arm holds its posture) -> `tracking` (a plan is in force) -> `grasped`;
//!   `holding` while the adapter reports a fault or a hold request. `grasped` is
//!   latched: the first tick the end-effector is within the grasp tolerances of the
//!   object (not on a via leg) the gripper is taken to close, and from then on the
//!   object is held and moves with the hand. The phase stays `grasped` for the rest
//!   of the run (a hold shows `holding` while it lasts, then `grasped` again) and the
//!   arm keeps following the object's estimate.
//! - **Holding clear.** While observing or holding, a method that avoids while
//!   holding ([`crate::avoid::Method::avoids_while_holding`]) keeps the arm at its
//!   hold posture but moves it out of the way of an obstacle that comes at it, and
//!   back; obstacle estimates older than `obstacles_fresh_s` are not trusted and the
//!   arm holds still.
//! - **Goal.** On a via path, first a via point, then the object. With the paper's
//!   method the via point is the via obstacle's centre (LRCM turns the end-effector
//!   round it); with a method that avoids by constraints it is a point
//!   `via_offset_mm` outside the obstacle's surface, on its far side from the direct
//!   line (fixed when the path is taken), so the end-effector goes round it instead
//!   of pressing on it.
//! - **Blocked.** The method reports each tick whether the constraints hold the
//!   end-effector back; `blocked_after_s` of it in a row is *blocked*, reported and
//!   timed.
//! - **Re-planning** ([`ReplanParams`]): every plan is offered
//!   ([`Guidance::offer_plan`]). The path in force is kept while the plans find it
//!   feasible and the arm is not stalled; after `infeasible_plans` plans in a row
//!   without it, or `stall_s` blocked, the best other feasible path is taken, no
//!   sooner than `min_dwell_s` after the last change. Changes are counted. A kept
//!   path takes each plan's grasp point and motion path: the motion planner
//!   re-plans when the goal moves, the path stops being clear or the arm is
//!   blocked, and the guidance follows what it planned last (a new path from its
//!   configuration nearest the arm).

use super::follow::{FollowStep, follow_step};
use super::retreat::Retreat;
use super::types::far_side;
use super::{Observation, PathChoice, Phase, PipelineParams, PlanOutcome};
use crate::arm::{ArmModel, JointLimits};
use crate::estimate::TrackEstimator;
use crate::tracker::{Goal, TickOutput, Tracker};
use crate::types::*;

/// What one guidance tick produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceOutput {
    /// Joint command, rad (finite, within limits).
    pub command: Joints,
    /// Commanded joint velocity, rad/s.
    pub velocity: Joints,
    /// Phase after this tick.
    pub phase: Phase,
    /// End-effector pose in the controller's model, before the step.
    pub pose: Pose,
    /// Estimated object pose minus `pose` (zero when no object is known).
    pub object_error: Pose,
    /// The goal was the via point (first leg of a `C_k`, k >= 2).
    pub via_leg: bool,
    /// A limit cut the step.
    pub clamped: bool,
    /// The constraints have held the end-effector back for `blocked_after_s`.
    pub blocked: bool,
    /// The avoidance constraints could not all be met this tick and were relaxed.
    pub relaxed: bool,
    /// The arm moved clear of an obstacle while holding (observing or holding).
    pub evading: bool,
    /// The arm is backing out to a posture with room after being blocked.
    pub retreating: bool,
    /// The guard for link 1 turned joint 1 out of a closing way this tick.
    pub escaping: bool,
}

/// Phase machine and per-tick goal. Allocation-free.
#[derive(Debug, Clone)]
pub struct Guidance {
    params: PipelineParams,
    tracker: Tracker,
    phase: Phase,
    object: TrackEstimator,
    obstacles: [TrackEstimator; MAX_OBSTACLES],
    radii: [f64; MAX_OBSTACLES],
    count: usize,
    current: [Obstacle; MAX_OBSTACLES],
    plan: Option<PlanOutcome>,
    via_done: bool,
    via_side: Point,
    last_ee: Point,
    observe_start: Option<f64>,
    held: bool,
    home: Option<Joints>,
    blocked_for_s: f64,
    blocked_total_s: f64,
    escaping: bool,
    escapes: u64,
    escaping_total_s: f64,
    infeasible_streak: usize,
    last_change_t: f64,
    path_changes: u64,
    retreat: Retreat,
    retreating: bool,
    follow_id: u64,
    follow_next: usize,
    follow_done: bool,
    /// Latched at the first grasp (see the module doc).
    grasped: bool,
}

impl Guidance {
    /// Guidance for an arm with kinematics `model`, Jacobian model `jacobian_model`
    /// (see [`Tracker::new`]) and `limits`.
    pub fn new(
        params: PipelineParams,
        model: ArmModel,
        jacobian_model: ArmModel,
        limits: JointLimits,
    ) -> Self {
        Self {
            tracker: Tracker::new(model, jacobian_model, limits, params.tracker),
            params,
            phase: Phase::Waiting,
            object: TrackEstimator::default(),
            obstacles: [TrackEstimator::default(); MAX_OBSTACLES],
            radii: [0.0; MAX_OBSTACLES],
            count: 0,
            current: [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES],
            plan: None,
            via_done: false,
            via_side: Point::zeros(),
            last_ee: Point::zeros(),
            observe_start: None,
            held: false,
            home: None,
            blocked_for_s: 0.0,
            blocked_total_s: 0.0,
            escaping: false,
            escapes: 0,
            escaping_total_s: 0.0,
            infeasible_streak: 0,
            last_change_t: f64::NEG_INFINITY,
            path_changes: 0,
            retreat: Retreat::new(params.retreat),
            retreating: false,
            follow_id: 0,
            follow_next: 0,
            follow_done: true,
            grasped: false,
        }
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The plan in force.
    pub fn plan(&self) -> Option<&PlanOutcome> {
        self.plan.as_ref()
    }

    /// The per-tick controller.
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Times the path in force was changed for another.
    pub fn path_changes(&self) -> u64 {
        self.path_changes
    }

    /// Time spent blocked so far, s.
    pub fn blocked_s(&self) -> f64 {
        self.blocked_total_s
    }

    /// Whether the constraints have held the arm back for `blocked_after_s` now.
    pub fn is_blocked(&self) -> bool {
        self.blocked_for_s >= self.params.blocked_after_s
    }

    /// Escapes of the guard for link 1 so far (ticks on which one began).
    pub fn escapes(&self) -> u64 {
        self.escapes
    }

    /// Time the guard for link 1 spent turning joint 1 out of a closing way, s.
    pub fn escaping_s(&self) -> f64 {
        self.escaping_total_s
    }

    /// Times the arm backed out after being blocked.
    pub fn retreats(&self) -> u64 {
        self.retreat.count()
    }

    /// Takes a new observation (call once per observation, not per tick).
    pub fn observe(&mut self, obs: &Observation) {
        if let Some(p) = obs.object {
            self.object.push(obs.t, p);
        }
        if obs.count != self.count {
            for e in &mut self.obstacles {
                e.clear();
            }
            self.count = obs.count.min(MAX_OBSTACLES);
        }
        for (j, o) in obs.obstacles().iter().enumerate() {
            self.obstacles[j].push(obs.t, Pose::new(o.centre.x, o.centre.y, 0.0));
            self.radii[j] = o.radius;
        }
    }

    /// Hands over a plan from the planner side at time `t` (s). The first plan is
    /// taken; later ones are weighed against the path in force when re-planning is
    /// on (see the module documentation), else ignored.
    pub fn set_plan(&mut self, plan: PlanOutcome) {
        let t = plan.t;
        self.offer_plan(plan, t);
    }

    /// [`Guidance::set_plan`] at time `t`.
    pub fn offer_plan(&mut self, plan: PlanOutcome, t: f64) {
        let Some(current) = self.plan else {
            self.adopt(plan, plan.choice, t);
            return;
        };
        let r = self.params.replan;
        if !r.enabled {
            return;
        }
        let way = self.way_in_force(&current);
        if plan.allows(&way) {
            self.infeasible_streak = 0;
        } else {
            self.infeasible_streak += 1;
        }
        let stalled = self.blocked_for_s >= r.stall_s;
        let infeasible = self.infeasible_streak >= r.infeasible_plans;
        if !(stalled || infeasible) || t - self.last_change_t < r.min_dwell_s {
            // Keep the path; follow the newest prediction of the grasp point and the
            // planner's newest motion path (the one it keeps while it stays clear,
            // one made anew, or none when it found none).
            if let Some(p) = &mut self.plan {
                p.grasp_point = plan.grasp_point;
                p.motion = plan.motion;
            }
            return;
        }
        if let Some(next) = plan.ranked().iter().find(|c| !c.same_way(&way)) {
            self.adopt(plan, *next, t);
            self.path_changes += 1;
        }
    }

    /// The way the arm is going: the plan's, or direct once past the via point.
    fn way_in_force(&self, plan: &PlanOutcome) -> PathChoice {
        if self.via_done {
            PathChoice::Direct
        } else {
            plan.choice
        }
    }

    fn adopt(&mut self, plan: PlanOutcome, choice: PathChoice, t: f64) {
        self.plan = Some(PlanOutcome { choice, ..plan });
        self.via_done = false;
        self.infeasible_streak = 0;
        self.blocked_for_s = 0.0;
        self.last_change_t = t;
        self.via_side = Point::zeros();
        if let PathChoice::Via { obstacle, .. } = choice
            && let Some((b, _)) = self.obstacles.get(obstacle).and_then(|e| e.at(t))
        {
            // The far side from the line between the end-effector and the grasp
            // point: fixed now, so the via point does not flip as the arm moves.
            if let Some(side) = far_side(self.last_ee, plan.grasp_point, b.xy()) {
                self.via_side = side;
            }
        }
        if self.plan.is_some() && self.phase == Phase::Tracking {
            self.tracker.reset();
        }
    }

    /// Whether the planner should deliver a plan now: the observation phase is over
    /// and either no plan is in force or re-planning is on.
    pub fn wants_plan(&self, t: f64) -> bool {
        (self.plan.is_none() || self.params.replan.enabled)
            && self.params.prediction
            && self
                .observe_start
                .is_some_and(|s| t - s >= self.params.observe_s)
    }

    /// Enters or leaves the safe hold (a fault seen by the adapter: lost plant,
    /// stale observations). Leaving it resets the control law, so motion restarts
    /// from the measured position without a jump.
    pub fn set_hold(&mut self, hold: bool) {
        if hold != self.held {
            self.held = hold;
            self.home = None;
            self.tracker.reset();
        }
    }

    /// Current obstacle estimates at `t`.
    fn obstacles_at(&mut self, t: f64) -> usize {
        let mut n = 0;
        for j in 0..self.count {
            if let Some((p, v)) = self.obstacles[j].at(t) {
                self.current[n] = Obstacle {
                    centre: p.xy(),
                    radius: self.radii[j],
                    velocity: v.xy(),
                };
                n += 1;
            }
        }
        n
    }

    /// Whether every obstacle estimate has an observation within `obstacles_fresh_s`.
    fn obstacles_fresh(&self, t: f64) -> bool {
        let fresh = self.params.obstacles_fresh_s;
        self.obstacles[..self.count]
            .iter()
            .all(|e| e.last_time().is_some_and(|l| t - l <= fresh))
    }

    /// A holding tick: still, or clear of the obstacles (see the module doc).
    fn hold_tick(
        &mut self,
        t: f64,
        q: &Joints,
        dt: f64,
        phase: Phase,
        err: Pose,
    ) -> GuidanceOutput {
        let pose = self.tracker.model().pose(q);
        let home = *self.home.get_or_insert(*q);
        let avoid = self.params.tracker.method.avoids_while_holding()
            && self.count > 0
            && self.obstacles_fresh(t);
        let (command, velocity, out) = if avoid {
            let n = self.obstacles_at(t);
            let out = self.tracker.keep_clear(q, &home, &self.current[..n], dt);
            (out.command, out.velocity, Some(out))
        } else {
            (self.tracker.hold(q), Joints::zeros(), None)
        };
        self.phase = phase;
        GuidanceOutput {
            command,
            velocity,
            phase,
            pose,
            object_error: err,
            via_leg: false,
            clamped: out.is_some_and(|o| o.clamped()),
            blocked: false,
            relaxed: out.is_some_and(|o| o.method.relaxed),
            evading: out.is_some_and(|o| (o.command - home).abs().max() > 1e-6),
            retreating: false,
            escaping: out.is_some_and(|o| o.method.escaping),
        }
    }

    /// One tick at time `t` (s, same clock as the observations) from measured
    /// joints `q`, lasting `dt` s.
    pub fn tick(&mut self, t: f64, q: &Joints, dt: f64) -> GuidanceOutput {
        let out = self.step(t, q, dt);
        if out.escaping {
            self.escapes += u64::from(!self.escaping);
            self.escaping_total_s += dt;
        }
        self.escaping = out.escaping;
        out
    }

    /// [`Guidance::tick`] before the guard's accounting.
    fn step(&mut self, t: f64, q: &Joints, dt: f64) -> GuidanceOutput {
        let pose = self.tracker.model().pose(q);
        self.last_ee = pose.xy();
        let Some((obj, obj_v)) = self.object.at(t) else {
            let phase = if self.held {
                Phase::Holding
            } else {
                Phase::Waiting
            };
            return self.hold_tick(t, q, dt, phase, Pose::zeros());
        };
        let mut object_error = obj - pose;
        object_error.z = wrap_angle(object_error.z);
        if self.held {
            return self.hold_tick(t, q, dt, Phase::Holding, object_error);
        }
        match self.phase {
            Phase::Waiting | Phase::Holding | Phase::Observing => {
                if !self.params.prediction {
                    if self.plan.is_none() {
                        self.plan = Some(PlanOutcome::only(t, PathChoice::Direct, obj.xy()));
                    }
                    self.phase = Phase::Tracking;
                } else if self.plan.is_some() {
                    self.phase = Phase::Tracking;
                } else {
                    self.observe_start.get_or_insert(t);
                    return self.hold_tick(t, q, dt, Phase::Observing, object_error);
                }
                self.home = None;
            }
            Phase::Tracking | Phase::Grasped => {}
        }
        if self.grasped {
            self.phase = Phase::Grasped;
        }

        let n = self.obstacles_at(t);
        let backs_out = self.params.tracker.method.avoids_while_holding();
        if backs_out {
            match self.retreat.active(t, q) {
                Some(target) => {
                    self.retreating = true;
                    let out = self.tracker.keep_clear(q, &target, &self.current[..n], dt);
                    return GuidanceOutput {
                        command: out.command,
                        velocity: out.velocity,
                        phase: self.phase,
                        pose,
                        object_error,
                        via_leg: false,
                        clamped: out.clamped(),
                        blocked: true,
                        relaxed: out.method.relaxed,
                        evading: false,
                        retreating: true,
                        escaping: out.method.escaping,
                    };
                }
                None if self.retreating => {
                    // Back out done: track afresh.
                    self.retreating = false;
                    self.blocked_for_s = 0.0;
                    self.tracker.reset();
                }
                None => {}
            }
        }
        if backs_out
            && self.params.motion.enabled
            && let Some(out) = self.follow_path(t, q, &pose, &obj, n, dt)
        {
            return GuidanceOutput {
                object_error,
                ..out
            };
        }
        let (goal, via_leg) = self.goal(t, q, &pose, obj, obj_v);
        let out = self.tracker.tick(q, &goal, &self.current[..n], dt);
        self.account_blocked(&out, dt);
        if backs_out {
            let model = *self.tracker.model();
            self.retreat
                .after_tick(t, q, self.blocked_for_s, &model, &self.current[..n]);
        }
        let g = &self.params.grasp;
        if !via_leg
            && object_error.xy().norm() < g.position_mm
            && object_error.z.abs() < g.attitude_rad
        {
            self.grasped = true;
            self.phase = Phase::Grasped;
        }
        GuidanceOutput {
            command: out.command,
            velocity: out.velocity,
            phase: self.phase,
            pose,
            object_error,
            via_leg,
            clamped: out.clamped(),
            blocked: self.blocked_for_s >= self.params.blocked_after_s,
            relaxed: out.method.relaxed,
            evading: false,
            retreating: false,
            escaping: out.method.escaping,
        }
    }

    /// A tick along the plan's motion path, if it has one not yet followed to its
    /// end: towards its next configuration, until the end-effector is within
    /// `handover_mm` of the object (or the path ends); then the plane's tracking
    /// takes over (and a via path's via point counts as passed).
    fn follow_path(
        &mut self,
        t: f64,
        q: &Joints,
        pose: &Pose,
        obj: &Pose,
        n: usize,
        dt: f64,
    ) -> Option<GuidanceOutput> {
        let m = self.plan.and_then(|p| p.motion)?;
        let w = m.waypoints();
        if w.is_empty() {
            return None;
        }
        if m.id != self.follow_id {
            self.follow_id = m.id;
            self.follow_done = false;
            let nearest = (0..w.len())
                .min_by(|&a, &b| (w[a] - q).norm().total_cmp(&(w[b] - q).norm()))
                .unwrap_or(0);
            self.follow_next = (nearest + 1).min(w.len() - 1);
        }
        if self.follow_done {
            return None;
        }
        let mp = self.params.motion;
        let FollowStep { target, at_end } =
            follow_step(w, &mut self.follow_next, q, mp.lookahead_rad, mp.pass_rad);
        let near_object = (obj.xy() - pose.xy()).norm() <= mp.handover_mm;
        if near_object || at_end {
            self.follow_done = true;
            self.via_done = true;
            self.tracker.reset();
            return None;
        }
        let out = self
            .tracker
            .follow(q, &target, mp.follow_rad_s, &self.current[..n], dt);
        self.account_blocked(&out, dt);
        let model = *self.tracker.model();
        self.retreat
            .after_tick(t, q, self.blocked_for_s, &model, &self.current[..n]);
        Some(GuidanceOutput {
            command: out.command,
            velocity: out.velocity,
            phase: self.phase,
            pose: *pose,
            object_error: Pose::zeros(),
            via_leg: true,
            clamped: out.clamped(),
            blocked: self.is_blocked(),
            relaxed: out.method.relaxed,
            evading: false,
            retreating: false,
            escaping: out.method.escaping,
        })
    }

    /// Times how long the constraints have held the arm back.
    fn account_blocked(&mut self, out: &TickOutput, dt: f64) {
        if out.method.blocked_now {
            self.blocked_for_s += dt;
            if self.blocked_for_s >= self.params.blocked_after_s {
                self.blocked_total_s += dt;
            }
        } else {
            self.blocked_for_s = 0.0;
        }
    }

    /// This tick's goal (see [`Guidance::target`]), along the arc round the base
    /// when [`super::ApproachParams`] says so.
    fn goal(&mut self, t: f64, q: &Joints, pose: &Pose, obj: Pose, obj_v: Pose) -> (Goal, bool) {
        let (goal, via) = self.target(t, pose, obj, obj_v);
        let a = self.params.approach;
        if !a.enabled {
            return (goal, via);
        }
        let lim = self.tracker.limits();
        let carrot = arc_carrot(pose, &goal.pose, q[0], (lim.min[0], lim.max[0]), &a);
        (
            carrot.map_or(goal, |pose| Goal {
                pose,
                velocity: Pose::zeros(),
            }),
            via,
        )
    }

    /// The via point while on the first leg of a via path, else the object.
    /// Returns it and whether it is the via point.
    fn target(&mut self, t: f64, pose: &Pose, obj: Pose, obj_v: Pose) -> (Goal, bool) {
        let object = Goal {
            pose: obj,
            velocity: obj_v,
        };
        let Some(PlanOutcome {
            choice: PathChoice::Via { obstacle, .. },
            ..
        }) = self.plan
        else {
            return (object, false);
        };
        if self.via_done || obstacle >= self.count {
            return (object, false);
        }
        let Some((b, bv)) = self.obstacles[obstacle].at(t) else {
            return (object, false);
        };
        let beside = self.params.tracker.method.avoids_while_holding();
        let via = if beside {
            b.xy() + self.via_side * (self.radii[obstacle] + self.params.via_offset_mm)
        } else {
            b.xy()
        };
        if (via - pose.xy()).norm() <= self.params.via_release_mm {
            self.via_done = true;
            self.tracker.reset();
            return (object, false);
        }
        (
            Goal {
                pose: Pose::new(via.x, via.y, obj.z),
                velocity: Pose::new(bv.x, bv.y, obj_v.z),
            },
            true,
        )
    }
}

/// The carrot of [`super::ApproachParams`] for an end-effector at `ee` heading for
/// `goal`, with the base joint at `q1` within `limits`; `None` when the goal is
/// within `straight_within_rad` of the end-effector's bearing.
fn arc_carrot(
    ee: &Pose,
    goal: &Pose,
    q1: f64,
    limits: (f64, f64),
    a: &super::ApproachParams,
) -> Option<Pose> {
    let (re, rg) = (ee.xy().norm(), goal.xy().norm());
    if re < 1e-6 || rg < 1e-6 {
        return None;
    }
    let (te, tg) = (ee.y.atan2(ee.x), goal.y.atan2(goal.x));
    let mut turn = wrap_angle(tg - te);
    if turn.abs() < a.straight_within_rad {
        return None;
    }
    // The base joint turns with the bearing: take the other way round when the
    // short one would run it past a limit.
    let after = q1 + turn;
    if after > limits.1 || after < limits.0 {
        turn -= turn.signum() * std::f64::consts::TAU;
    }
    let step = (a.lead_mm / re).min(turn.abs());
    let f = step / turn.abs();
    let bearing = te + turn.signum() * step;
    let r = re + (rg - re) * f;
    // The attitude keeps its angle to the bearing, turning towards the goal's.
    let rel_e = wrap_angle(ee.z - te);
    let rel_g = wrap_angle(goal.z - tg);
    let psi = bearing + rel_e + wrap_angle(rel_g - rel_e) * f;
    Some(Pose::new(r * bearing.cos(), r * bearing.sin(), psi))
}
