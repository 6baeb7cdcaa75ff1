//! Regression (issue 10): the motion planner re-planned (the goal had moved, the
//! path was no longer clear, or the arm was blocked on it), but the guidance kept
//! following the first motion path it was given: a plan that kept the way in force
//! handed over only its grasp point, and a new motion path reached the arm only
//! with a change of way. On suite-1-0031 (8 joints, the object behind the base) the
//! arm followed its first 18-configuration path, was blocked on it and wandered for
//! 14 s, 650 mm from the object at the end; suite-1-0047 and -0085 likewise. A kept
//! way now takes each plan's motion path too (`pipeline/guidance.rs`,
//! `offer_plan`): grasped at 12.27, 10.46 and 9.22 s.
//!
//! Each scene is run as `pursuit suite --seed 1` runs it.

use pursuit_core::scenegen::{Distribution, generate};
use pursuit_core::sim;

#[test]
fn the_newest_motion_path_is_followed_suite_1_0031_0047_0085() {
    for index in [31, 47, 85] {
        let g = generate(&Distribution::default(), 1, index);
        let name = g.scenario.name.clone();
        let mut cfg = g.scenario.sim_config(0.001).expect("sim config");
        cfg.record_every = 100;
        let r = sim::run(&cfg).expect("runs");
        assert!(
            r.grasped,
            "{name}: not grasped, final error {:.1} mm",
            r.final_position_error_mm
        );
        assert_eq!(r.collision_ticks, 0, "{name}: contact");
        assert!(r.min_clearance_mm > 0.0, "{name}: {}", r.min_clearance_mm);
    }
}
