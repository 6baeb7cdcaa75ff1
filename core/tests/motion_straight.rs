//! Regression (issue 10): on fig12 the default method grasped at 10.25 s, later
//! than the 10 s the issue asks. The plane's path choice (eq. 22) took the via path
//! C2, and the motion planner was made to pass the via point beside obstacle C in
//! joint space too: RRT-Connect then found a 15-configuration detour that swung the
//! hand out to x = 650 mm and back, and the path was dropped for C1 at 7.5 s with
//! the hand turned 2.5 rad from the grasp attitude. The joint-space planner sees the
//! links and the swept obstacles, which eq. 22 does not, so it now plans straight to
//! the grasp first and uses the via point only when no straight path is found
//! (`pipeline/moving.rs`): 5 configurations, grasped at 9.05 s.
//!
//! Offline, as `pursuit simulate` runs it (fig12 as it is built in: the default
//! method), on three sensor-noise seeds.

use pursuit_core::avoid::Method;
use pursuit_core::scenario::{Override, Scenario, builtin};
use pursuit_core::sim;

/// Grasp time, contact ticks and least clearance of fig12 with the default method.
fn run(noise_seed: u64) -> (Option<f64>, usize, f64) {
    let seed = Override::parse(&format!("sensor.seed={noise_seed}")).expect("override parses");
    let text = builtin::text("fig12").expect("fig12 is built in");
    let scenario = Scenario::from_toml_with(text, &[seed]).expect("fig12 loads");
    let mut cfg = scenario.sim_config(0.001).expect("sim config");
    assert!(
        matches!(cfg.pipeline.tracker.method, Method::Constrained(_)),
        "fig12 runs the default method (constrained)"
    );
    assert!(cfg.pipeline.motion.enabled && cfg.pipeline.replan.enabled);
    cfg.record_every = 100;
    let r = sim::run(&cfg).expect("runs");
    (r.t_grasp_s, r.collision_ticks, r.min_clearance_mm)
}

#[test]
fn fig12_is_grasped_by_10_s_with_the_default_method() {
    for seed in [1, 2, 3] {
        let (t, contacts, clearance) = run(seed);
        let t = t.unwrap_or_else(|| panic!("noise seed {seed}: fig12 not grasped"));
        assert!(
            t <= 10.0,
            "noise seed {seed}: grasped at {t:.3} s, after 10 s"
        );
        assert_eq!(
            contacts, 0,
            "noise seed {seed}: {contacts} ticks in contact"
        );
        assert!(
            clearance > 0.0,
            "noise seed {seed}: min clearance {clearance} mm"
        );
    }
}
