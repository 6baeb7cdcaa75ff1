//! Simulation 4.2 (Fig. 10), rerun through `pursuit reproduce avoidance`'s own code.

use pursuit_client::reproduction::avoidance;

const D_MIN_MM: f64 = 30.0;

#[test]
fn lrcm_goes_round_and_the_potential_field_gets_stuck() {
    let rows = avoidance::rows().expect("avoidance rows");
    let find = |m: &str, o: &str| {
        rows.iter()
            .find(|r| r.method == m && r.obstacle == o)
            .unwrap_or_else(|| panic!("row {m} {o}"))
    };
    for o in ["static", "moving"] {
        let r = &find("lrcm", o).result;
        assert!(
            r.t_reach_s.is_some(),
            "LRCM reaches the object past the {o} obstacle"
        );
        assert!(
            r.min_ee_obstacle_mm >= D_MIN_MM,
            "{o}: end-effector came within {} mm of a centre",
            r.min_ee_obstacle_mm
        );
        assert!(
            r.min_clearance_mm > 0.0,
            "{o}: a link touched an obstacle (clearance {} mm)",
            r.min_clearance_mm
        );
        assert_eq!(r.collision_ticks, 0);
    }
    let apf = &find("apf", "static").result;
    assert!(
        apf.t_reach_s.is_none(),
        "the potential field should stay stuck in the static case (reached at {:?})",
        apf.t_reach_s
    );
}
