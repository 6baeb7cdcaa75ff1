//! Simulation 4.4 (Fig. 12), rerun through `pursuit reproduce synthetic`'s own code.

use pursuit_client::reproduction::synthetic;

#[test]
fn prediction_and_planning_grasp_where_the_direct_path_fails() {
    let rows = synthetic::rows().expect("synthetic rows");
    let with = rows
        .iter()
        .find(|r| r.prediction)
        .expect("row with prediction");
    let without = rows
        .iter()
        .find(|r| !r.prediction)
        .expect("row without prediction");

    let r = &with.result;
    let t = r.t_grasp_s.expect("grasped with prediction");
    assert!(
        t <= 10.0,
        "grasped at {t} s, the paper almost grasps at 9 s"
    );
    assert!(
        r.min_clearance_mm > 0.0,
        "a link touched an obstacle (clearance {} mm)",
        r.min_clearance_mm
    );
    assert_eq!(r.collision_ticks, 0);
    let path = synthetic::path_name(r).expect("a path is reported");
    assert_ne!(path, "C1", "the direct path is the one that fails");

    let d = &without.result;
    assert!(with.config.pipeline.prediction && !without.config.pipeline.prediction);
    assert!(without.config.duration_s >= 20.0);
    assert!(
        !d.grasped,
        "without prediction the object should not be grasped within 20 s (grasped at {:?})",
        d.t_grasp_s
    );
    assert_eq!(synthetic::path_name(d).as_deref(), Some("C1"));
}

#[test]
fn same_seed_same_bytes() {
    let a = synthetic::rows().expect("rows");
    let b = synthetic::rows().expect("rows");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(
            format!("{:?}", x.result.samples),
            format!("{:?}", y.result.samples)
        );
        assert_eq!(
            x.result.t_grasp_s.map(f64::to_bits),
            y.result.t_grasp_s.map(f64::to_bits)
        );
    }
}
