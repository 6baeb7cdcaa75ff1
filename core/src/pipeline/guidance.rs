//! Control side of the synthetic algorithm: phases, estimates, goal, tick.

use super::{Observation, PathChoice, Phase, PipelineParams, PlanOutcome};
use crate::arm::{ArmModel, JointLimits};
use crate::estimate::TrackEstimator;
use crate::tracker::{Goal, Tracker};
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
    /// The goal was the via obstacle (first leg of a `C_k`, k >= 2).
    pub via_leg: bool,
    /// A limit cut the step.
    pub clamped: bool,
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
    observe_start: Option<f64>,
    held: bool,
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
            observe_start: None,
            held: false,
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

    /// Hands over a plan from the planner side. Only the first plan of a run is
    /// followed (the path is committed once tracking starts); later ones are ignored.
    pub fn set_plan(&mut self, plan: PlanOutcome) {
        if self.plan.is_none() {
            self.plan = Some(plan);
        }
    }

    /// Whether the planner should deliver a plan now (observation phase over).
    pub fn wants_plan(&self, t: f64) -> bool {
        self.plan.is_none()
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

    /// One tick at time `t` (s, same clock as the observations) from measured
    /// joints `q`, lasting `dt` s.
    pub fn tick(&mut self, t: f64, q: &Joints, dt: f64) -> GuidanceOutput {
        let pose = self.tracker.model().pose(q);
        let hold = |s: &Self, phase: Phase, err: Pose| GuidanceOutput {
            command: s.tracker.hold(q),
            velocity: Joints::zeros(),
            phase,
            pose,
            object_error: err,
            via_leg: false,
            clamped: false,
        };
        let Some((obj, obj_v)) = self.object.at(t) else {
            self.phase = if self.held {
                Phase::Holding
            } else {
                Phase::Waiting
            };
            return hold(self, self.phase, Pose::zeros());
        };
        let mut object_error = obj - pose;
        object_error.z = wrap_angle(object_error.z);
        if self.held {
            self.phase = Phase::Holding;
            return hold(self, Phase::Holding, object_error);
        }
        match self.phase {
            Phase::Waiting | Phase::Holding | Phase::Observing => {
                if !self.params.prediction {
                    self.plan.get_or_insert(PlanOutcome {
                        t,
                        choice: PathChoice::Direct,
                        grasp_point: obj.xy(),
                        feasible: true,
                    });
                    self.phase = Phase::Tracking;
                } else if self.plan.is_some() {
                    self.phase = Phase::Tracking;
                } else {
                    self.observe_start.get_or_insert(t);
                    self.phase = Phase::Observing;
                    return hold(self, Phase::Observing, object_error);
                }
            }
            Phase::Tracking | Phase::Grasped => {}
        }

        let n = self.obstacles_at(t);
        let mut goal = Goal {
            pose: obj,
            velocity: obj_v,
        };
        let mut via_leg = false;
        if let Some(PlanOutcome {
            choice: PathChoice::Via { obstacle, .. },
            ..
        }) = self.plan
        {
            if !self.via_done && obstacle < self.count {
                if let Some((b, bv)) = self.obstacles[obstacle].at(t) {
                    if (b.xy() - pose.xy()).norm() <= self.params.via_release_mm {
                        self.via_done = true;
                        self.tracker.reset();
                    } else {
                        goal = Goal {
                            pose: Pose::new(b.x, b.y, obj.z),
                            velocity: Pose::new(bv.x, bv.y, obj_v.z),
                        };
                        via_leg = true;
                    }
                }
            }
        }
        let out = self.tracker.tick(q, &goal, &self.current[..n], dt);
        let g = &self.params.grasp;
        if !via_leg
            && object_error.xy().norm() < g.position_mm
            && object_error.z.abs() < g.attitude_rad
        {
            self.phase = Phase::Grasped;
        } else if self.phase == Phase::Grasped && object_error.xy().norm() > 5.0 * g.position_mm {
            self.phase = Phase::Tracking;
        }
        GuidanceOutput {
            command: out.command,
            velocity: out.velocity,
            phase: self.phase,
            pose,
            object_error,
            via_leg,
            clamped: out.clamped,
        }
    }
}
