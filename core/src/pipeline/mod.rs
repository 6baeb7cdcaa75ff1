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
//! The offline simulator ([`crate::sim`]) and the daemon run these same two types,
//! the guidance through one [`Driver`] (observe, offer, hand over, hold, tick);
//! only who calls them, and on which thread, differs.

mod driver;
mod follow;
mod guidance;
mod moving;
mod planning;
pub mod retreat;
mod types;

pub use driver::Driver;
pub use guidance::{Guidance, GuidanceOutput};
pub use planning::ScenePlanner;
pub use retreat::RetreatParams;
pub use types::{
    ApproachParams, GraspTolerance, MAX_RANKED, Observation, PathChoice, Phase, PipelineParams,
    PlanOutcome, ReplanParams,
};
