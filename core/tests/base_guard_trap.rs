//! Regression (issue 10): link 1 was trapped by an obstacle crossing near the base.
//! In `fast_obstacles` scene 39 of seed 1 obstacle C comes at the arm while it
//! observes and pushes link 1 ahead of it; by 2.5 s no motion of joint 1 could keep
//! link 1 clear any more (README "When the way closed"), and at 9.95 s C went
//! 29.8 mm into it. The guard for link 1 (`avoid/constrained/base_guard.rs`) sees
//! the trap closing over a 10 s horizon and turns joint 1 back while it can.
//!
//! The scene is run as `pursuit suite` runs it, with the guard on (no contact) and
//! off (`base_guard_s = 0`: the contact comes back), so the test fails if the guard
//! stops working or if the scene stops being one that needs it.

use pursuit_core::scenario::Scenario;
use pursuit_core::scenegen::{Distribution, generate};
use pursuit_core::sim;

/// Ticks with a link inside an obstacle, the least clearance (mm), and the
/// guard's escapes as the run reports them.
fn contacts(mut scenario: Scenario, guard: bool) -> (usize, f64, u64) {
    if !guard {
        scenario.controller.constrained.base_guard_s = 0.0;
    }
    let mut cfg = scenario.sim_config(0.001).expect("sim config");
    cfg.record_every = 100;
    let r = sim::run(&cfg).expect("runs");
    (r.collision_ticks, r.min_clearance_mm, r.guard_escapes)
}

#[test]
fn link_1_turns_back_out_of_a_closing_trap_fast_obstacles_1_0039() {
    let text = include_str!("../../config/distributions/fast_obstacles.toml");
    let d: Distribution = toml::from_str(text).expect("the distribution parses");
    let g = generate(&d, 1, 39);
    let (without, depth, escapes) = contacts(g.scenario.clone(), false);
    assert_eq!(escapes, 0, "no guard, yet {escapes} escapes reported");
    assert!(
        without > 0,
        "fast_obstacles-1-0039 no longer touches an obstacle without the guard (min \
         clearance {depth:.1} mm): pick another scene for this test"
    );
    let (with, clearance, escapes) = contacts(g.scenario, true);
    assert!(escapes >= 1, "no escape reported, yet no contact");
    assert_eq!(
        with, 0,
        "{with} ticks in contact with the guard (min clearance {clearance:.1} mm)"
    );
    assert!(clearance > 0.0, "min clearance {clearance} mm");
}
