//! The synthetic algorithm of Fig. 8 as two pure state machines, one per thread:
//!
//! - [`ScenePlanner`] (planner side, slower): keeps the observation history of the
//!   object and obstacles, predicts their paths (eqs. 12-20), divides regions and
//!   chooses the path (eqs. 11, 21-22, Fig. 6). Its output is a [`PlanOutcome`].
//! - [`Guidance`] (control side, every tick): the phase machine
//!   (`waiting -> observing -> tracking -> grasped`), short-window estimates of the
//!   bodies, the goal of this tick (the via obstacle first, then the object), and
//!   the [`crate::tracker::Tracker`] step. Allocation-free.
//!
//! The offline simulator ([`crate::sim`]) and the daemon run these same two types;
//! only who calls them, and on which thread, differs.

mod guidance;
mod planning;

pub use guidance::{Guidance, GuidanceOutput};
pub use planning::ScenePlanner;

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
    /// end-effector is this close to the obstacle's centre, mm. Paper: the edge of the
    /// safe area, `R_safe` (80).
    pub via_release_mm: f64,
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
}
