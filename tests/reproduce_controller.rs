//! Simulation 1 (Fig. 3), Fig. 11 and Simulation 2 (Fig. 4), rerun through
//! `pursuit reproduce controller` / `jacobian-error`'s own code.

use pursuit_client::reproduction::{controller, jacobian};

#[test]
fn virtual_controller_reaches_1mm_at_least_30_percent_sooner() {
    let rows = controller::rows().expect("controller rows");
    assert_eq!(rows.len(), 8, "3 speeds + back-and-forth, 2 methods each");
    for pair in rows.chunks(2) {
        let (c, v) = (&pair[0], &pair[1]);
        assert_eq!((c.method, v.method), ("common", "virtual"));
        assert_eq!(c.speed_mm_s, v.speed_mm_s);
        let tc = c
            .result
            .t_1mm_s
            .unwrap_or_else(|| panic!("common never reached 1 mm at {:?}", c.speed_mm_s));
        let tv = v
            .result
            .t_1mm_s
            .unwrap_or_else(|| panic!("virtual never reached 1 mm at {:?}", v.speed_mm_s));
        assert!(
            tv <= 0.7 * tc,
            "speed {:?}: virtual {tv} s vs common {tc} s",
            c.speed_mm_s
        );
        for r in [c, v] {
            assert!(
                r.result.final_position_error_mm < 1.0,
                "{} {:?}: final error {}",
                r.method,
                r.speed_mm_s,
                r.result.final_position_error_mm
            );
            assert_eq!(r.result.collision_ticks, 0);
        }
    }
}

#[test]
fn tracking_converges_with_a_wrong_jacobian() {
    let rows = jacobian::rows().expect("jacobian rows");
    let (exact, perturbed) = (&rows[0].1, &rows[1].1);
    assert_eq!((rows[0].0, rows[1].0), ("exact", "perturbed"));
    for r in [exact, perturbed] {
        assert!(
            r.final_position_error_mm < 1.0,
            "final position error {}",
            r.final_position_error_mm
        );
        assert!(
            r.final_attitude_error_rad < 0.01,
            "final attitude error {}",
            r.final_attitude_error_rad
        );
        assert!(r.t_1mm_s.is_some(), "reaches 1 mm and stays");
    }
    // The paper: the stable position error with J^ is slightly larger.
    assert!(perturbed.final_position_error_mm >= exact.final_position_error_mm);
}
