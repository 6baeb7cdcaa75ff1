//! Motion planning in joint space (ours; the paper plans in the plane only): a
//! collision-free path of joint configurations from the arm's posture to one that
//! puts the end-effector at the goal, around the obstacles swept over their
//! predicted motion.
//!
//! The per-tick controller is local: it follows the task where the constraints
//! allow and slides along them where they do not, so an arm hooked round an
//! obstacle, or a goal on the far side of one, leaves it blocked. The planner side
//! (on its thread, at its rate) finds the way round instead:
//!
//! 1. **Shapes.** Each obstacle becomes a capsule from its position now to its
//!    predicted position at the grasp (`ScenePlanner`'s prediction), radius plus
//!    [`MotionParams::margin_mm`] checked against every link ([`shapes`]).
//! 2. **Goals.** For each goal pose (a via point, then the grasp point) inverse
//!    kinematics from several seeds ([`ik`]); the free solution nearest the
//!    previous configuration is kept.
//! 3. **Path.** RRT-Connect between consecutive configurations, then random
//!    shortcuts ([`rrt`]); at most [`MAX_WAYPOINTS`] configurations.
//!
//! The guidance follows the path in joint space under the same avoidance
//! constraints as every tick, and hands over to tracking the object in the plane
//! near the goal. Seeded: the same inputs give the same path.

pub mod ik;
mod params;
mod rrt;
pub mod shapes;

use crate::arm::{ArmModel, JointLimits};
use crate::types::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use params::MotionParams;
pub use rrt::MAX_NODES;
pub use shapes::{Capsule, Shapes};

/// Most configurations of a path.
pub const MAX_WAYPOINTS: usize = 24;
/// Most goals of one query (a via point and the grasp point).
pub const MAX_GOALS: usize = 2;

/// A path in joint space and the end-effector goal it leads to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionPath {
    waypoints: [Joints; MAX_WAYPOINTS],
    len: usize,
    /// The end-effector goal at its end, mm, mm, rad.
    pub goal: Pose,
    /// Counts the paths planned (the guidance starts a new one from its beginning).
    pub id: u64,
}

impl MotionPath {
    /// The configurations, start first.
    pub fn waypoints(&self) -> &[Joints] {
        &self.waypoints[..self.len]
    }

    /// The path's length in joint space (the sum of its segments' norms), rad.
    pub fn length_rad(&self) -> f64 {
        self.waypoints()
            .windows(2)
            .map(|e| (e[1] - e[0]).norm())
            .sum()
    }
}

/// Why no path was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MotionError {
    /// The arm's posture is not clear of the swept obstacles.
    #[error("the start is not clear of the swept obstacles")]
    StartBlocked,
    /// No clear inverse-kinematics solution for goal `index`.
    #[error("no clear configuration reaches goal {index}")]
    NoGoalConfiguration {
        /// Which goal.
        index: usize,
    },
    /// RRT-Connect found no path to goal `index` within its iterations.
    #[error("no path to goal {index} within the iterations")]
    NoPath {
        /// Which goal.
        index: usize,
    },
}

/// What one motion plan is asked: the arm, its limits, where it starts, the
/// end-effector goals to pass in order, and the obstacles to keep clear of.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// The arm's kinematics.
    pub arm: &'a ArmModel,
    /// Its joint limits.
    pub limits: &'a JointLimits,
    /// The configuration the path starts at, rad.
    pub start: &'a Joints,
    /// The end-effector poses to pass through, in order (the last is the goal).
    pub goals: &'a [Pose],
    /// The obstacles, swept over the plan's time.
    pub shapes: &'a Shapes,
}

/// The planner's state (trees allocated once).
#[derive(Debug, Clone)]
pub struct MotionPlanner {
    params: MotionParams,
    rrt: rrt::Rrt,
    planned: u64,
}

impl MotionPlanner {
    /// A planner with `params`.
    pub fn new(params: MotionParams) -> Self {
        Self {
            params,
            rrt: rrt::Rrt::default(),
            planned: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &MotionParams {
        &self.params
    }

    /// A path for `r.arm` within `r.limits` from `r.start` through the
    /// end-effector `r.goals` in order, clear of `r.shapes`; `seed` makes it
    /// repeatable.
    pub fn plan(&mut self, r: &Request<'_>, seed: u64) -> Result<MotionPath, MotionError> {
        let margin = self.params.margin_mm;
        self.plan_within(r, seed, margin)
    }

    /// [`MotionPlanner::plan`] keeping `margin_mm` from the capsules instead of
    /// [`MotionParams::margin_mm`] (an arm already nearer than that to an obstacle
    /// can only leave by a path that starts nearer).
    pub fn plan_within(
        &mut self,
        r: &Request<'_>,
        seed: u64,
        margin_mm: f64,
    ) -> Result<MotionPath, MotionError> {
        let Request {
            arm,
            limits,
            start,
            goals,
            shapes,
        } = *r;
        let params = MotionParams {
            margin_mm,
            ..self.params
        };
        let q = rrt::Query {
            arm,
            limits,
            shapes,
            params: &params,
        };
        if !q.free(start) {
            return Err(MotionError::StartBlocked);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = MotionPath {
            waypoints: [Joints::zeros(); MAX_WAYPOINTS],
            len: 1,
            goal: goals.last().copied().unwrap_or_else(|| arm.pose(start)),
            id: 0,
        };
        out.waypoints[0] = *start;
        let mut from = *start;
        for (index, goal) in goals.iter().take(MAX_GOALS).enumerate() {
            let to = self
                .goal_configuration(&q, goal, &from, &mut rng)
                .ok_or(MotionError::NoGoalConfiguration { index })?;
            if !self.rrt.plan(&q, &from, &to, rng.random()) {
                return Err(MotionError::NoPath { index });
            }
            let path = self.rrt.path();
            // `path[0]` is `from`, already in `out`; keep the end if room is short.
            let room = MAX_WAYPOINTS - out.len;
            let rest = &path[1..];
            if rest.len() <= room {
                out.waypoints[out.len..out.len + rest.len()].copy_from_slice(rest);
                out.len += rest.len();
            } else {
                // Too long to keep whole: evenly spaced configurations, the end
                // included (the follower's constraints keep each leg safe).
                for k in 0..room {
                    let i = ((k + 1) * rest.len()).div_ceil(room) - 1;
                    out.waypoints[out.len + k] = rest[i.min(rest.len() - 1)];
                }
                out.len += room;
            }
            from = to;
        }
        self.planned += 1;
        out.id = self.planned;
        Ok(out)
    }

    /// A clear configuration at `goal`: inverse kinematics from `near`, then from
    /// random seeds; the clear solution nearest `near`.
    fn goal_configuration(
        &self,
        q: &rrt::Query<'_>,
        goal: &Pose,
        near: &Joints,
        rng: &mut ChaCha8Rng,
    ) -> Option<Joints> {
        let p = &self.params;
        let mut best: Option<(f64, Joints)> = None;
        for k in 0..p.goal_seeds.max(1) {
            let seed = if k == 0 { *near } else { q.random(rng) };
            let Some(sol) = ik::solve(
                q.arm,
                q.limits,
                goal,
                &seed,
                p.joint_margin_rad,
                p.ik_iterations,
            ) else {
                continue;
            };
            if !q.free(&sol) {
                continue;
            }
            let d = (sol - near).norm();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, sol));
            }
        }
        best.map(|(_, s)| s)
    }

    /// Whether `path`, from its configuration nearest `q` on, is still clear of
    /// `shapes`.
    pub fn still_clear(
        &self,
        arm: &ArmModel,
        limits: &JointLimits,
        path: &MotionPath,
        q: &Joints,
        shapes: &Shapes,
    ) -> bool {
        let query = rrt::Query {
            arm,
            limits,
            shapes,
            params: &self.params,
        };
        let w = path.waypoints();
        let from = (0..w.len())
            .min_by(|&a, &b| (w[a] - q).norm().total_cmp(&(w[b] - q).norm()))
            .unwrap_or(0);
        w[from..].windows(2).all(|e| query.edge_free(&e[0], &e[1]))
    }
}

#[cfg(test)]
mod tests;
