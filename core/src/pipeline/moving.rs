//! The planner side's motion plan ([`crate::motion`]): after the path choice, a
//! joint-space path to the grasp point (via the via point beside the via obstacle
//! for a `C_k`, k >= 2), around the obstacles swept from where they are to where
//! they are predicted to be at the grasp. Kept while it stays clear and its goal
//! stays put; planned anew when the choice changes, the goal moves, the remaining
//! path is no longer clear, or the arm is blocked.

use super::{PathChoice, PipelineParams, PlanOutcome};
use crate::arm::{ArmModel, JointLimits};
use crate::motion::{MotionPath, MotionPlanner, Shapes};
use crate::types::*;

/// The motion side of a [`super::ScenePlanner`].
#[derive(Debug, Clone)]
pub(super) struct Moving {
    params: PipelineParams,
    planner: Box<MotionPlanner>,
    arm: Option<(ArmModel, JointLimits)>,
    radii: [f64; MAX_OBSTACLES],
    psi: f64,
    last: Option<(MotionPath, PathChoice)>,
    last_t: f64,
    failures: u64,
    /// Failed plans since the last one found (varies the seed of the next try).
    failed_in_a_row: u64,
}

/// The motion planner's seed, plus the failures in a row since the last path found.
/// Not the plan's time: the real-time daemon plans at other instants than the
/// offline loop (6.02 s instead of 6.00 s), and a seed from the time gave the two
/// a different random tree, so a different path and a grasp seconds apart, for
/// inputs that differ by a few millimetres. With one seed, nearby inputs draw the
/// same samples and mostly grow the same tree.
const SEED: u64 = 0x5EED;

impl Moving {
    pub(super) fn new(params: PipelineParams) -> Self {
        Self {
            params,
            planner: Box::new(MotionPlanner::new(params.motion)),
            arm: None,
            radii: [0.0; MAX_OBSTACLES],
            psi: 0.0,
            last: None,
            last_t: f64::NEG_INFINITY,
            failures: 0,
            failed_in_a_row: 0,
        }
    }

    pub(super) fn set_arm(&mut self, arm: ArmModel, limits: JointLimits) {
        self.arm = Some((arm, limits));
    }

    pub(super) fn failures(&self) -> u64 {
        self.failures
    }

    /// Remembers the radii and the object's attitude of an observation.
    pub(super) fn observe(&mut self, object_psi: f64, obstacles: &[Obstacle]) {
        self.psi = object_psi;
        for (r, o) in self.radii.iter_mut().zip(obstacles) {
            *r = o.radius;
        }
    }

    /// The motion path for `plan` from `q`, given the obstacles now and at the
    /// grasp; `None` when motion planning is off, the arm is unknown, or no path
    /// was found.
    pub(super) fn plan(
        &mut self,
        q: &Joints,
        blocked: bool,
        plan: &PlanOutcome,
        now: &[Point],
        at_grasp: &[Point],
    ) -> Option<MotionPath> {
        if !self.params.motion.enabled {
            return None;
        }
        let (arm, limits) = self.arm?;
        // Between checks the path in force stands (and a failed plan is not tried
        // again); a changed choice is planned at once.
        if plan.t - self.last_t < self.params.motion.replan_every_s {
            match &self.last {
                Some((p, c)) if c.same_way(&plan.choice) => return Some(*p),
                None => return None,
                Some(_) => {}
            }
        }
        self.last_t = plan.t;
        let n = now.len().min(MAX_OBSTACLES);
        let shapes = Shapes::swept(&now[..n], &at_grasp[..n], &self.radii[..n]);
        let grasp = Pose::new(plan.grasp_point.x, plan.grasp_point.y, self.psi);
        if let Some((last, choice)) = &self.last {
            let keep = !blocked
                && choice.same_way(&plan.choice)
                && (last.goal.xy() - grasp.xy()).norm() <= self.params.motion.replan_goal_mm
                && self.planner.still_clear(&arm, &limits, last, q, &shapes);
            if keep {
                return Some(*last);
            }
        }
        let mut goals = [grasp; 2];
        let mut k = 0;
        if let PathChoice::Via { obstacle, .. } = plan.choice
            && obstacle < n
        {
            let b = (now[obstacle] + at_grasp[obstacle]) / 2.0;
            let ee = arm.pose(q).xy();
            let line = plan.grasp_point - ee;
            let normal = Point::new(-line.y, line.x);
            if normal.norm() > 1e-9 {
                let side = if normal.dot(&(b - ee)) >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                let w = b + normal / normal.norm()
                    * side
                    * (self.radii[obstacle] + self.params.via_offset_mm);
                goals[0] = Pose::new(w.x, w.y, self.psi);
                k = 1;
            }
        }
        goals[k] = grasp;
        let seed = SEED.wrapping_add(self.failed_in_a_row);
        let found = self
            .planner
            .plan(&arm, &limits, q, &goals[..=k], &shapes, seed)
            .or_else(|_| {
                // The arm already inside a swept obstacle: plan against where the
                // obstacles are now only (the constraints keep it off them).
                let still = Shapes::swept(&now[..n], &now[..n], &self.radii[..n]);
                self.planner
                    .plan(&arm, &limits, q, &goals[..=k], &still, seed)
            });
        match found {
            Ok(p) => {
                self.last = Some((p, plan.choice));
                self.failed_in_a_row = 0;
                Some(p)
            }
            Err(_) => {
                self.failures += 1;
                self.failed_in_a_row += 1;
                self.last = None;
                None
            }
        }
    }
}
