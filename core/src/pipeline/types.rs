//! The pipeline's parameters and the values its two halves hand each other
//! (observations in, a plan outcome out).

use super::retreat::RetreatParams;
use crate::motion::{MotionParams, MotionPath};
use crate::planner::PlannerParams;
use crate::predict::PredictParams;
use crate::tracker::TrackerParams;
use crate::types::*;

/// The daemon's phases (DESIGN.md "Phases").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    /// No plant or no scene yet.
    #[default]
    Waiting,
    /// Collecting history; the arm holds.
    Observing,
    /// A path is chosen and being followed.
    Tracking,
    /// The end-effector holds the object within the grasp tolerances.
    Grasped,
    /// Safe hold after a fault (lost plant, stale observations).
    Holding,
}

impl Phase {
    /// The name used in status output.
    pub fn name(&self) -> &'static str {
        match self {
            Phase::Waiting => "waiting",
            Phase::Observing => "observing",
            Phase::Tracking => "tracking",
            Phase::Grasped => "grasped",
            Phase::Holding => "holding",
        }
    }
}

/// When the object counts as grasped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspTolerance {
    /// Position error, mm. Typical: 2.
    pub position_mm: f64,
    /// Attitude error, rad. Typical: 0.02.
    pub attitude_rad: f64,
}

impl Default for GraspTolerance {
    fn default() -> Self {
        Self {
            position_mm: 2.0,
            attitude_rad: 0.02,
        }
    }
}

/// Parameters of the synthetic algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipelineParams {
    /// The per-tick controller.
    pub tracker: TrackerParams,
    /// Observe, predict and plan before tracking (Fig. 12 c-f). Off: track the object
    /// directly from the first observation along C1 (Fig. 12 a, b).
    pub prediction: bool,
    /// Observation phase length, s (the arm holds). Fig. 12: 6.
    pub observe_s: f64,
    /// Points of history the predictor gets (resampled evenly over the history). Fig. 9: 40.
    pub history_points: usize,
    /// Points predicted; the last one is the grasp point A'. Fig. 9: 20.
    pub predicted_points: usize,
    /// Prediction (filter and mode).
    pub predict: PredictParams,
    /// Path choice.
    pub planner: PlannerParams,
    /// Grasp tolerances.
    pub grasp: GraspTolerance,
    /// Along a via path, switch from the via obstacle to the object when the
    /// end-effector is this close to the via point (the obstacle's centre with the
    /// paper's method, the point beside it with the constrained one), mm. Paper: the
    /// edge of the safe area, `R_safe` (80).
    pub via_release_mm: f64,
    /// With a method that avoids by constraints, the via point is this far outside
    /// the via obstacle's surface, on the far side from the direct line, mm.
    /// Typical: 40.
    pub via_offset_mm: f64,
    /// Re-planning while tracking.
    pub replan: ReplanParams,
    /// A tick counts as blocked after the constraints held the end-effector back
    /// for this long, s. Typical: 0.3.
    pub blocked_after_s: f64,
    /// In a hold, the arm keeps clear of obstacles seen within this long; older
    /// estimates are not trusted and the arm holds still, s. Typical: 0.25.
    pub obstacles_fresh_s: f64,
    /// Backing out when blocked (with a method that avoids while holding).
    pub retreat: RetreatParams,
    /// Swinging round the base towards a goal at another bearing (see
    /// [`ApproachParams`]).
    pub approach: ApproachParams,
    /// Motion planning in joint space (with a method that avoids while holding).
    pub motion: MotionParams,
}

/// Approach along an arc round the base (ours). A goal at a bearing far from the
/// end-effector's (seen from the base) is not approached in a straight line, which
/// runs the end-effector past the base and folds a short arm into its joint
/// limits; the goal of the tick becomes a point ahead on the spiral from the
/// end-effector to the goal (a carrot), the way round that the base joint's limits
/// allow, with the attitude turned along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachParams {
    /// On or off (off: straight at the goal, as in the paper).
    pub enabled: bool,
    /// Goals less than this far round from the end-effector's bearing are
    /// approached straight, rad. Typical: 2.
    pub straight_within_rad: f64,
    /// How far ahead along the arc the carrot is, mm. Typical: 150.
    pub lead_mm: f64,
}

impl Default for ApproachParams {
    fn default() -> Self {
        Self {
            enabled: true,
            straight_within_rad: 2.0,
            lead_mm: 150.0,
        }
    }
}

impl Default for PipelineParams {
    fn default() -> Self {
        Self {
            tracker: TrackerParams::default(),
            prediction: true,
            observe_s: 6.0,
            history_points: 40,
            predicted_points: 20,
            predict: PredictParams::default(),
            planner: PlannerParams::default(),
            grasp: GraspTolerance::default(),
            via_release_mm: 80.0,
            via_offset_mm: 40.0,
            replan: ReplanParams {
                enabled: false,
                ..ReplanParams::default()
            },
            blocked_after_s: 0.3,
            obstacles_fresh_s: 0.25,
            retreat: RetreatParams::default(),
            approach: ApproachParams {
                enabled: false,
                ..ApproachParams::default()
            },
            motion: MotionParams {
                enabled: false,
                ..MotionParams::default()
            },
        }
    }
}

/// One observation of the scene, as the algorithm needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time at the source, s.
    pub t: f64,
    /// The object's pose, if seen.
    pub object: Option<Pose>,
    /// Obstacles seen (first `count` entries).
    pub obstacles: [Obstacle; MAX_OBSTACLES],
    /// Number of obstacles seen.
    pub count: usize,
}

impl Observation {
    /// An observation with no bodies in it.
    pub fn empty(t: f64) -> Self {
        Self {
            t,
            object: None,
            obstacles: [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES],
            count: 0,
        }
    }

    /// The obstacles seen.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles[..self.count]
    }
}

/// Which path was chosen (Fig. 5d).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathChoice {
    /// `C1`: straight at the object.
    Direct,
    /// `C_k` (k >= 2): via the obstacle with this index in the observation.
    Via {
        /// Path number `k` of `C_k`.
        path: usize,
        /// Index of the via obstacle in the observation's obstacle list.
        obstacle: usize,
    },
}

impl PathChoice {
    /// `C1`, `C2`, ...
    pub fn path_number(&self) -> usize {
        match self {
            PathChoice::Direct => 1,
            PathChoice::Via { path, .. } => *path,
        }
    }
}

/// The unit normal of the line from `from` to `to` on the side of `centre` (a via
/// obstacle's): the direction a via point sits in beside the obstacle, on its far
/// side from the direct line. `None` when `from` and `to` coincide.
pub(super) fn far_side(from: Point, to: Point, centre: Point) -> Option<Point> {
    let line = to - from;
    let normal = Point::new(-line.y, line.x);
    let n = normal.norm();
    if n <= 1e-9 {
        return None;
    }
    let side = if normal.dot(&(centre - from)) >= 0.0 {
        1.0
    } else {
        -1.0
    };
    Some(normal / n * side)
}

/// Feasible paths a plan ranks (the chosen one first).
pub const MAX_RANKED: usize = 6;

impl PathChoice {
    /// Whether two choices take the same way (the same via obstacle, or both direct),
    /// whatever their path numbers (which change as the sweep changes).
    pub fn same_way(&self, other: &PathChoice) -> bool {
        match (self, other) {
            (PathChoice::Direct, PathChoice::Direct) => true,
            (PathChoice::Via { obstacle: a, .. }, PathChoice::Via { obstacle: b, .. }) => a == b,
            _ => false,
        }
    }
}

/// What the planner hands the control side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOutcome {
    /// Time of the observation the plan was made from, s.
    pub t: f64,
    /// The chosen path.
    pub choice: PathChoice,
    /// Predicted grasp point A', mm.
    pub grasp_point: Point,
    /// Whether any path was feasible (if not, `choice` is `Direct` as a fallback).
    pub feasible: bool,
    /// The feasible paths, shortest first (`ranked[0] == choice` when feasible).
    pub ranked: [PathChoice; MAX_RANKED],
    /// How many of `ranked` are set.
    pub ranked_len: usize,
    /// A joint-space path to the grasp point, if motion planning found one.
    pub motion: Option<MotionPath>,
}

impl PlanOutcome {
    /// A plan of one path, `choice`, feasible.
    pub fn only(t: f64, choice: PathChoice, grasp_point: Point) -> Self {
        let mut ranked = [PathChoice::Direct; MAX_RANKED];
        ranked[0] = choice;
        Self {
            t,
            choice,
            grasp_point,
            feasible: true,
            ranked,
            ranked_len: 1,
            motion: None,
        }
    }

    /// The feasible paths, shortest first.
    pub fn ranked(&self) -> &[PathChoice] {
        &self.ranked[..self.ranked_len]
    }

    /// Whether `c` is among the feasible paths.
    pub fn allows(&self, c: &PathChoice) -> bool {
        self.ranked().iter().any(|r| r.same_way(c))
    }
}

/// When the control side changes to another path while tracking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplanParams {
    /// Keep planning while tracking and change paths (off: the first plan is kept,
    /// as in the paper).
    pub enabled: bool,
    /// Change when this many plans in a row find the path in force infeasible.
    /// Typical: 3 (at 50 Hz, 60 ms).
    pub infeasible_plans: usize,
    /// Change when the arm has been blocked this long on the path in force, s.
    /// Typical: 1.
    pub stall_s: f64,
    /// No change sooner than this after the last, s (hysteresis). Typical: 1.5.
    pub min_dwell_s: f64,
}

impl Default for ReplanParams {
    fn default() -> Self {
        Self {
            enabled: true,
            infeasible_plans: 3,
            stall_s: 1.0,
            min_dwell_s: 1.5,
        }
    }
}
