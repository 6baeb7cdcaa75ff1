//! The artificial potential field baseline (eq. 32).
//!
//! `F = k_r (1/d - 1/R_safe) (1/d^2) dd/dx` for `d <= R_safe`, 0 beyond, with
//! `dd/dx = (x - B)/d` the unit radial direction away from the obstacle centre `B`.
//!
//! **Units.** We read `F` as a velocity of the end-effector, mm/s, so `k_r` is in
//! mm^3 * mm/s; with Table 4's `k_r = 1e7` that is 0 at 80 mm, 30 mm/s at 50 mm,
//! 231 mm/s at `d_min` = 30 mm, 937 mm/s at 20 mm: the scale of the tracking speeds
//! (the common method moves at `mu / Delta T = 4.8 /s` times the error, 480 mm/s at
//! 100 mm). The caller adds `repulsion(..) * dt` (mm) to the x, y of the step.
//!
//! **Bounded.** Eq. 32 grows as `1/d^3`; each obstacle's term and the sum are capped
//! at [`AvoidParams::apf_max_speed`], and `d` is floored at 1e-3 mm in the
//! magnitude. At `d = 0` the direction is undefined and that obstacle contributes 0.
//! Several obstacles add (the usual superposition of potentials).

use super::AvoidParams;
use crate::types::*;

/// Floor on the distance in the magnitude of eq. 32, mm.
const D_FLOOR_MM: f64 = 1e-3;

/// Sum over obstacles within `r_safe` of the repulsive force of eq. 32 at the
/// end-effector `ee`, along each obstacle's radial direction, mm/s, capped at
/// `apf_max_speed`.
pub fn repulsion(ee: Point, obstacles: &[Obstacle], p: &AvoidParams) -> Point {
    let cap = if p.apf_max_speed.is_nan() {
        0.0
    } else {
        p.apf_max_speed.max(0.0)
    };
    let mut f = Point::zeros();
    for o in obstacles {
        let r = ee - o.centre;
        let d = r.norm();
        if !d.is_finite() || d <= 0.0 || d > p.r_safe {
            continue;
        }
        let de = d.max(D_FLOOR_MM);
        let mag = (p.k_r * (1.0 / de - 1.0 / p.r_safe) / (de * de)).min(cap);
        if mag.is_finite() && mag > 0.0 {
            f += r / d * mag;
        }
    }
    let len = f.norm();
    if len > cap && len.is_finite() {
        f *= cap / len;
    }
    if f.x.is_finite() && f.y.is_finite() {
        f
    } else {
        Point::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn repulsion_points_away_and_follows_eq_32() {
        let p = AvoidParams::default();
        let b = Point::new(10.0, -5.0);
        for (d, a) in [(20.0, 0.3), (30.0, 2.0), (50.0, -1.0), (79.0, 4.0)] {
            let dir = Point::new(f64::cos(a), f64::sin(a));
            let ee = b + dir * d;
            let f = repulsion(ee, &[Obstacle::still(b, 15.0)], &p);
            let want = p.k_r * (1.0 / d - 1.0 / p.r_safe) / (d * d);
            assert!(
                (f.norm() - want.min(p.apf_max_speed)).abs() < 1e-9 * want,
                "at {d}"
            );
            assert!((f.normalize() - dir).norm() < 1e-12, "radial at {d}");
        }
        // Table 4's k_r gives sensible speeds (mm/s).
        let at = |d: f64| repulsion(b + Point::new(d, 0.0), &[Obstacle::still(b, 15.0)], &p).norm();
        assert!((at(30.0) - 231.0).abs() < 1.0);
        assert!((at(50.0) - 30.0).abs() < 0.1);
        // Monotone: nearer pushes harder.
        assert!(at(25.0) > at(30.0) && at(30.0) > at(60.0) && at(60.0) > 0.0);
    }

    #[test]
    fn repulsion_vanishes_beyond_r_safe_and_is_continuous_there() {
        let p = AvoidParams::default();
        let b = Point::zeros();
        let o = [Obstacle::still(b, 15.0)];
        assert_eq!(
            repulsion(Point::new(p.r_safe + 1e-9, 0.0), &o, &p),
            Point::zeros()
        );
        assert_eq!(repulsion(Point::new(0.0, 300.0), &o, &p), Point::zeros());
        assert!(repulsion(Point::new(p.r_safe - 1e-6, 0.0), &o, &p).norm() < 1e-5);
    }

    #[test]
    fn repulsion_is_finite_and_capped_near_and_at_the_centre() {
        let p = AvoidParams::default();
        let o = [Obstacle::still(Point::zeros(), 15.0)];
        assert_eq!(repulsion(Point::zeros(), &o, &p), Point::zeros());
        // So small that the norm underflows to 0: treated as coincident.
        assert_eq!(repulsion(Point::new(1e-200, 0.0), &o, &p), Point::zeros());
        let f = repulsion(Point::new(1e-6, 0.0), &o, &p);
        assert!((f.norm() - p.apf_max_speed).abs() < 1e-9 && f.x > 0.0);
        // Two obstacles either side cancel; summed otherwise.
        let two = [
            Obstacle::still(Point::new(-40.0, 0.0), 15.0),
            Obstacle::still(Point::new(40.0, 0.0), 15.0),
        ];
        assert!(repulsion(Point::zeros(), &two, &p).norm() < 1e-9);
    }

    proptest! {
        #[test]
        fn finite_inputs_give_finite_capped_forces(
            ex in -200.0..200.0f64, ey in -200.0..200.0f64,
            ox in -200.0..200.0f64, oy in -200.0..200.0f64,
            k_r in 0.0..1e12f64,
        ) {
            let p = AvoidParams { k_r, ..AvoidParams::default() };
            let f = repulsion(Point::new(ex, ey), &[Obstacle::still(Point::new(ox, oy), 5.0)], &p);
            prop_assert!(f.iter().all(|v| v.is_finite()));
            prop_assert!(f.norm() <= p.apf_max_speed * (1.0 + 1e-12));
            // Away from the obstacle.
            prop_assert!(f.dot(&(Point::new(ex - ox, ey - oy))) >= 0.0);
        }
    }
}
