//! The planner side's motion plan ([`crate::motion`]): after the path choice, a
//! joint-space path to the grasp point (straight there in joint space first; via
//! the via point beside the via obstacle of a `C_k`, k >= 2, when no straight path
//! is found), around the obstacles swept from where they are to where
//! they are predicted to be at the grasp. Kept while it stays clear and its goal
//! stays put; planned anew when the choice changes, the goal moves, the remaining
//! path is no longer clear, or the arm is blocked.

use super::types::far_side;
use super::{PathChoice, PipelineParams, PlanOutcome};
use crate::arm::{ArmModel, JointLimits};
use crate::motion::{MotionError, MotionPath, MotionPlanner, Request, Shapes};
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

/// The smallest margin a path that starts near an obstacle is planned with, mm:
/// below it the arm is left to the constraints.
const MIN_ESCAPE_MARGIN_MM: f64 = 1.0;

/// Seeds tried per motion plan (the shortest path is kept).
const TRIES: u64 = 4;
/// Tries that all failed before the rest are not tried.
const GIVE_UP_AFTER: u64 = 2;
/// Between the seeds of one plan's tries (apart from the failures' offsets).
const SEED_STRIDE: u64 = 1 << 20;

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
        // Straight to the grasp in joint space first: the joint-space planner sees
        // the links and the swept obstacles, which the plane's path choice (eq. 22)
        // does not, and a via point it must pass through only makes its path longer
        // (fig12: a 15-configuration detour via C, grasped at 10.25 s; straight, 5
        // configurations and 9.05 s). The via point is the fallback when no straight
        // path is found.
        let straight = Request {
            arm: &arm,
            limits: &limits,
            start: q,
            goals: &[grasp],
            shapes: &shapes,
        };
        let mut found = self.shortest(&straight, &now[..n]);
        if found.is_err()
            && let Some(v) = self.via_goal(&arm, q, plan, &now[..n], &at_grasp[..n])
        {
            let via = Request {
                goals: &[v, grasp],
                ..straight
            };
            found = self.shortest(&via, &now[..n]);
        }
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

    /// The via point of a via path: beside the via obstacle (midway between where it
    /// is and where it will be at the grasp), `via_offset_mm` outside its surface on
    /// the far side from the line from the end-effector to the grasp point.
    fn via_goal(
        &self,
        arm: &ArmModel,
        q: &Joints,
        plan: &PlanOutcome,
        now: &[Point],
        at_grasp: &[Point],
    ) -> Option<Pose> {
        let PathChoice::Via { obstacle, .. } = plan.choice else {
            return None;
        };
        if obstacle >= now.len().min(at_grasp.len()) {
            return None;
        }
        let b = (now[obstacle] + at_grasp[obstacle]) / 2.0;
        let side = far_side(arm.pose(q).xy(), plan.grasp_point, b)?;
        let w = b + side * (self.radii[obstacle] + self.params.via_offset_mm);
        Some(Pose::new(w.x, w.y, self.psi))
    }

    /// The shortest of [`TRIES`] seeded motion plans for `r` (see
    /// [`Moving::attempt`]); gives up after [`GIVE_UP_AFTER`] tries that all failed.
    /// Several seeds, the shortest path kept: one random tree is chaotic in its
    /// inputs (obstacle estimates a few millimetres apart grow different trees, so
    /// the run and the offline loop went different ways round), the shortest of a
    /// few much less so, and it is the better path.
    fn shortest(&mut self, r: &Request<'_>, now: &[Point]) -> Result<MotionPath, MotionError> {
        let mut found = Err(MotionError::StartBlocked);
        let mut best = f64::INFINITY;
        for try_index in 0..TRIES {
            let seed = SEED
                .wrapping_add(self.failed_in_a_row)
                .wrapping_add(try_index * SEED_STRIDE);
            match self.attempt(r, now, seed) {
                Ok(p) => {
                    let len = p.length_rad();
                    if len < best {
                        best = len;
                        found = Ok(p);
                    }
                }
                Err(e) if found.is_err() => found = Err(e),
                Err(_) => {}
            }
            // Seeds that all failed: the way is most likely shut, and each failure
            // costs every iteration; keep the planner thread's time bounded.
            if found.is_err() && try_index + 1 >= GIVE_UP_AFTER {
                break;
            }
        }
        found
    }

    /// One motion plan for `r` with `seed`: against the swept `r.shapes`, else (the
    /// arm already inside a swept obstacle) against where the obstacles are `now` only (the constraints keep it off them), and when it is
    /// nearer to one than the margin (pressed on it by the constraints), with a
    /// margin of half its clearance, so the path can start where the arm is.
    fn attempt(
        &mut self,
        r: &Request<'_>,
        now: &[Point],
        seed: u64,
    ) -> Result<MotionPath, MotionError> {
        let found = self.planner.plan(r, seed);
        if found.is_ok() {
            return found;
        }
        let n = now.len();
        let still = Shapes::swept(now, now, &self.radii[..n]);
        let r = Request {
            shapes: &still,
            ..*r
        };
        match self.planner.plan(&r, seed) {
            Err(MotionError::StartBlocked) => {
                let margin = self.planner.params().margin_mm;
                let within = margin.min(0.5 * still.clearance_at(r.arm, r.start));
                if within > MIN_ESCAPE_MARGIN_MM {
                    self.planner.plan_within(&r, seed, within)
                } else {
                    Err(MotionError::StartBlocked)
                }
            }
            other => other,
        }
    }
}
