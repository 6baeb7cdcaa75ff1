//! `motion`: the planner thread's update with motion planning on
//! ([`ScenePlanner::plan_at`]): the path choice and a joint-space path made anew in
//! every update (the arm reported blocked and `motion.replan_every_s = 0`, so no
//! path is kept; in a run a path is kept while it stays clear, and made anew at
//! most every 0.5 s), the shortest of the motion planner's seeded tries, on the
//! scenes `pursuit suite --seed 1` runs (their arms, obstacles and start postures;
//! 1 to 8 obstacles). A plan that finds no path costs the most (every try runs out
//! of iterations), so the figures say how many found one.
//!
//! Each scene's planner gets the ground truth at 50 Hz for its observation phase,
//! then each update adds one observation and plans from the start posture.

use hdrhistogram::Histogram;
use pursuit_core::pipeline::{Observation, ScenePlanner};
use pursuit_core::scenegen::{Distribution, generate};
use pursuit_rt::clock::monotonic_ns;

use super::planner::OBSERVATION_HZ;
use super::stats::{self, Summary};

/// The suite seed whose scenes are planned.
pub const SEED: u64 = 1;

/// Motion-planning update times over suite scenes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionResult {
    /// Scenes planned.
    pub scenes: usize,
    /// Updates timed (scenes times updates each).
    pub updates: usize,
    /// Updates whose motion plan found a path.
    pub found: usize,
    /// Update time (observe + plan with a motion plan), ns.
    pub update: Summary,
}

/// The ground-truth observation of `scene` at `t`.
fn observation(scene: &pursuit_core::scene::Scene, t: f64) -> Observation {
    let mut obs = Observation::empty(t);
    obs.object = Some(scene.object_pose(t));
    obs.count = scene.obstacles_at(t, &mut obs.obstacles);
    obs
}

/// Times `updates_each` updates on each of the first `scenes` scenes of the suite.
pub fn run(scenes: usize, updates_each: usize) -> anyhow::Result<MotionResult> {
    let mut h: Histogram<u64> = stats::histogram();
    let mut found = 0;
    for index in 0..scenes {
        let g = generate(&Distribution::default(), SEED, index as u64);
        let mut cfg = g.scenario.sim_config(0.001)?;
        cfg.pipeline.motion.enabled = true;
        cfg.pipeline.motion.replan_every_s = 0.0;
        let mut planner = ScenePlanner::new(cfg.pipeline)?;
        planner.set_arm(cfg.true_arm, cfg.limits);
        let fill = (cfg.pipeline.observe_s * OBSERVATION_HZ).round() as usize;
        for k in 0..fill {
            planner.observe(&observation(&cfg.scene, k as f64 / OBSERVATION_HZ));
        }
        for k in fill..fill + updates_each {
            let obs = observation(&cfg.scene, k as f64 / OBSERVATION_HZ);
            let t0 = monotonic_ns();
            planner.observe(&obs);
            let plan = planner.plan_at(&cfg.initial, &cfg.true_arm, true);
            let t1 = monotonic_ns();
            found += usize::from(plan.is_some_and(|p| p.motion.is_some()));
            std::hint::black_box(plan);
            stats::record(&mut h, t1 - t0);
        }
    }
    Ok(MotionResult {
        scenes,
        updates: scenes * updates_each,
        found,
        update: Summary::of(&h),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_update_is_timed_and_most_find_a_path() {
        let r = run(4, 2).expect("runs");
        assert_eq!((r.scenes, r.updates), (4, 8));
        assert_eq!(r.update.count, 8);
        assert!(r.update.p50 > 0.0 && r.update.p50 <= r.update.max, "{r:?}");
        // The suite's start postures are clear of the obstacles, so the planner
        // finds a path in most of them (a scene where none exists is allowed).
        assert!(r.found >= 4 && r.found <= 8, "{r:?}");
    }
}
