//! Regression (issue 12, item 6): about 20 s after the grasp the phase went back from
//! `grasped` to `tracking`. fig12's object keeps moving; once the end-effector lags it
//! by more than five grasp tolerances the guidance left `grasped`, so a daemon left
//! running reported a grasp, then tracking, then perhaps a grasp again.
//!
//! What `grasped` means (README, "Phases"): the first tick the end-effector is within
//! the grasp tolerances of the object (not on a via leg) the gripper closes; from
//! then on the object is held and moves with the hand, so the phase stays `grasped`
//! for the rest of the run (a hold shows `holding` while it lasts, then `grasped`
//! again). The arm keeps following the object's estimate.

use pursuit_core::pipeline::Phase;
use pursuit_core::scenario::{Scenario, builtin};
use pursuit_core::sim;

#[test]
fn grasped_holds_for_the_rest_of_a_long_run() {
    let text = builtin::text("fig12").expect("fig12 is built in");
    let scenario = Scenario::from_toml(text).expect("fig12 parses");
    let mut cfg = scenario.sim_config(0.001).expect("sim config");
    cfg.duration_s = 60.0;
    cfg.stop_at_grasp = false;
    cfg.record_every = 10;
    let r = sim::run(&cfg).expect("runs");
    let first = r
        .samples
        .iter()
        .position(|s| s.phase == Phase::Grasped)
        .expect("fig12 is grasped");
    let t_grasp = r.samples[first].t;
    assert!(t_grasp < 20.0, "grasped at {t_grasp} s");
    let later: Vec<_> = r.samples[first..]
        .iter()
        .filter(|s| s.phase != Phase::Grasped)
        .map(|s| (s.t, s.phase))
        .collect();
    assert!(
        later.is_empty(),
        "grasped at {t_grasp:.2} s, then left it: first {:?} of {} samples",
        later.first(),
        later.len()
    );
    let last = r.samples.last().expect("samples");
    assert!(last.t >= 59.0, "ran to the end: {} s", last.t);
}
