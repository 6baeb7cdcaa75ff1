//! Regression (issue 10): a link held between two obstacles that close on each
//! other went through one of them. The velocity dampers see each obstacle alone:
//! they let the arm reach through a gap that is closing, and once the gap is
//! narrower than the link can leave sideways the pairs cannot all be met and the
//! relaxed solve lets the link in (suite-2-0064: link 6 between obstacles E and B,
//! 9.7 mm deep; suite-3-0069: link 4 between C and E, 13.2 mm deep). The
//! constrained method now sees the gap ahead of time and threads the arm back out
//! through it (`avoid/constrained/gaps.rs`).
//!
//! Each scene is run as `pursuit suite` runs it, with the gap wish on (no contact)
//! and off (`gap_warn_s = 0`: the contact comes back), so the test fails if the
//! wish stops working or if the scene stops being one that needs it.

use pursuit_core::scenario::Scenario;
use pursuit_core::scenegen::{Distribution, generate};
use pursuit_core::sim;

/// Ticks with a link inside an obstacle, and the least clearance, mm.
fn contacts(mut scenario: Scenario, gaps: bool) -> (usize, f64) {
    if !gaps {
        scenario.controller.constrained.gap_warn_s = 0.0;
    }
    let mut cfg = scenario.sim_config(0.001).expect("sim config");
    cfg.record_every = 100;
    let r = sim::run(&cfg).expect("runs");
    (r.collision_ticks, r.min_clearance_mm)
}

fn check(seed: u64, index: u64) {
    let g = generate(&Distribution::default(), seed, index);
    let name = g.scenario.name.clone();
    let (without, depth) = contacts(g.scenario.clone(), false);
    assert!(
        without > 0,
        "{name} no longer touches an obstacle without the gap wish (min clearance \
         {depth:.1} mm): pick another scene for this test"
    );
    let (with, clearance) = contacts(g.scenario, true);
    assert_eq!(
        with, 0,
        "{name}: {with} ticks in contact with the gap wish (min clearance {clearance:.1} mm)"
    );
    assert!(clearance > 0.0, "{name}: min clearance {clearance} mm");
}

#[test]
fn a_link_in_a_closing_gap_is_threaded_out_suite_2_0064() {
    check(2, 64);
}

#[test]
fn a_link_in_a_closing_gap_is_threaded_out_suite_3_0069() {
    check(3, 69);
}
