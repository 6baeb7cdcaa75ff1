//! Regression (issue 12, item 6): the scenario check allowed 64 obstacles while the
//! IPC observation carries 32, so a scenario with 33 to 64 obstacles passed the check
//! and then failed in the scene (`sim-plant`) at start. One limit now,
//! `MAX_OBSTACLES` = 32, stated once in core and pinned equal to the wire's
//! `MAX_OBSERVED_OBSTACLES` by compile-time assertions in `pursuitd` and `sim-plant`.

use pursuit_core::MAX_OBSTACLES;
use pursuit_core::scenario::{Scenario, builtin};

fn fig12_with(obstacles: usize) -> Scenario {
    let text = builtin::text("fig12").expect("fig12 is built in");
    let mut s = Scenario::from_toml(text).expect("fig12 parses");
    let o = s.obstacles[0].clone();
    s.obstacles = vec![o; obstacles];
    s
}

#[test]
fn the_scenario_check_allows_what_the_wire_carries_and_no_more() {
    assert_eq!(MAX_OBSTACLES, 32, "the documented limit");
    assert!(fig12_with(MAX_OBSTACLES).validate().is_ok());
    for n in [MAX_OBSTACLES + 1, 64] {
        let e = fig12_with(n)
            .validate()
            .expect_err("more obstacles than an Observation carries")
            .to_string();
        assert!(e.contains("obstacles"), "names the key: {e}");
        assert!(
            e.contains(&format!("{n} obstacles, at most 32")),
            "gives the limit: {e}"
        );
    }
}
