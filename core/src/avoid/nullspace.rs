//! Null-space avoidance for the arms (eqs. 29-30).
//!
//! `dTheta = J* dX + (I - J* J) sum_j k(d_j) k_j grad H_j` (eq. 29; the text's
//! `(I - J*)` is a typo). For each obstacle `j`:
//! - `c*`: the critical point (Fig. 7a, five per link) nearest to its centre,
//!   `d_j` the distance, `n_j = (c* - B_j) / d_j` the unit normal from the
//!   obstacle to `c*`;
//! - `grad H_j = J_c*^T n_j`, the joint direction that moves `c*` straight away
//!   (`n_j . J_c* grad H_j = |J_c*^T n_j|^2 >= 0`);
//! - `k(d_j)` from eq. 30, `k_j` = [`AvoidParams::null_gain`].
//!
//! **Which critical points.** The primary task fixes the whole pose
//! `(x, y, Psi)` of the last link, so every point of the last link, and its base
//! `O_{n-1}` (the 5th point of link `n-1`), is fixed in the null space:
//! their gradient lies in the row space of `J` and the projection removes it.
//! Letting such a point be `c*` would waste the obstacle's term, so they are left
//! out of the search: the last link and the end-effector are LRCM's job (and the
//! attitude's). The other `5 (n - 1) - 1` points are searched.
//!
//! **Units.** The result is a joint velocity, rad/s: `J_c^T n` is in mm (lever
//! arms) and `k_j` in (rad/s)/mm. The caller projects `gradient * dt` (rad per
//! tick) with [`crate::dls::Dls::project_null`] and adds it to the DLS step.
//!
//! **Degenerate cases.** An obstacle centre on a critical point (`d_j = 0`) has no
//! normal: the link's left normal is used. Non-finite obstacles are skipped.

use super::{AvoidParams, cos_ramp};
use crate::arm::{ArmModel, CriticalPoint, Frames};
use crate::types::*;

/// Eq. 30's weight `k(d)`: 2 inside `d_min`, `cos(pi (d - d_min)/(R_safe - d_min)) + 1`
/// between, 0 beyond `r_safe`. Continuous, in `[0, 2]`; 0 for a non-finite `d`.
pub fn weight(d: f64, d_min: f64, r_safe: f64) -> f64 {
    cos_ramp(d, d_min, r_safe)
}

/// Whether the null space can move critical point `index` (in the order of
/// [`ArmModel::critical_points`]) of an `n`-link arm: not on the last link, not the
/// last link's base `O_{n-1}`.
pub fn movable_in_null_space(index: usize, n: usize) -> bool {
    let last_of_link_n_minus_1 = (n.saturating_sub(1)) * CRITICAL_POINTS_PER_LINK;
    index + 1 < last_of_link_n_minus_1
}

/// `sum_j k(d_j) k_j grad H_j` of eq. 29 in rad/s: the joint velocity that pushes
/// the critical point nearest to each obstacle away from it. Not yet projected:
/// pass `gradient * dt` to [`crate::dls::Dls::project_null`].
pub fn gradient(
    arm: &ArmModel,
    frames: &Frames,
    obstacles: &[Obstacle],
    p: &AvoidParams,
) -> Joints {
    let mut cps = [CriticalPoint {
        position: Point::zeros(),
        link: 0,
    }; CRITICAL_POINTS_PER_LINK * MAX_JOINTS];
    let count = arm.critical_points(frames, &mut cps);
    let n = arm.joints();
    let mut g = Joints::zeros();
    for o in obstacles {
        if !(o.centre.x.is_finite() && o.centre.y.is_finite()) {
            continue;
        }
        // Nearest by squared distance (one square root per obstacle, not per pair).
        let mut best: Option<(usize, f64)> = None;
        for (idx, c) in cps[..count].iter().enumerate() {
            if !movable_in_null_space(idx, n) {
                continue;
            }
            let d2 = (c.position - o.centre).norm_squared();
            if d2.is_finite() && best.is_none_or(|(_, bd2)| d2 < bd2) {
                best = Some((idx, d2));
            }
        }
        let Some((idx, d2)) = best else { continue };
        let d = d2.sqrt();
        let k = weight(d, p.d_min, p.r_safe);
        if k == 0.0 {
            continue;
        }
        let c = cps[idx];
        let normal = if d > 1e-9 {
            (c.position - o.centre) / d
        } else {
            let (a, b) = frames.link(c.link);
            let t = b - a;
            let len = t.norm();
            Point::new(-t.y, t.x) / len.max(1e-300)
        };
        let jc = arm.point_jacobian(frames, c.link, c.position);
        let scale = k * p.null_gain;
        if scale.is_finite() {
            g += jc.transpose() * normal * scale;
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::joints_from;
    use crate::dls::{Dls, DlsParams};
    use proptest::prelude::*;

    fn q0() -> Joints {
        joints_from(&[0.9, 0.2, 0.8, 0.5, 0.5, 0.5]).expect("six joints")
    }

    #[test]
    fn weight_follows_eq_30_and_is_continuous() {
        let (dm, rs) = (30.0, 80.0);
        assert_eq!(weight(0.0, dm, rs), 2.0);
        assert_eq!(weight(30.0, dm, rs), 2.0);
        assert!((weight(55.0, dm, rs) - 1.0).abs() < 1e-12); // cos(pi/2) + 1
        let r = (42.0 - 30.0) / 50.0;
        assert!((weight(42.0, dm, rs) - ((std::f64::consts::PI * r).cos() + 1.0)).abs() < 1e-12);
        assert_eq!(weight(80.0, dm, rs), 0.0);
        assert_eq!(weight(200.0, dm, rs), 0.0);
        assert_eq!(weight(f64::NAN, dm, rs), 0.0);
        // Continuity and monotone decrease across the whole range.
        let mut prev = weight(0.0, dm, rs);
        let h = 1e-3;
        let mut d = 0.0;
        while d < 100.0 {
            d += h;
            let w = weight(d, dm, rs);
            assert!(w <= prev + 1e-12, "monotone at {d}");
            assert!((w - prev).abs() < 1e-4, "jump at {d}: {prev} -> {w}");
            prev = w;
        }
    }

    fn nearest_movable(arm: &ArmModel, f: &Frames, b: Point) -> (CriticalPoint, usize) {
        let mut cps = [CriticalPoint {
            position: Point::zeros(),
            link: 0,
        }; CRITICAL_POINTS_PER_LINK * MAX_JOINTS];
        let n = arm.critical_points(f, &mut cps);
        let mut best = (cps[0], 0, f64::INFINITY);
        for i in 0..n {
            let d = (cps[i].position - b).norm();
            if movable_in_null_space(i, arm.joints()) && d < best.2 {
                best = (cps[i], i, d);
            }
        }
        (best.0, best.1)
    }

    #[test]
    fn movable_points_exclude_the_last_link_and_its_base() {
        // 6 links: 30 points, indices 0..=23 are links 1-5; 24 is O_5, 25.. link 6.
        assert!(movable_in_null_space(0, 6));
        assert!(movable_in_null_space(23, 6));
        assert!(!movable_in_null_space(24, 6));
        assert!(!movable_in_null_space(29, 6));
        assert!(!movable_in_null_space(14, 3));
        assert!(movable_in_null_space(8, 3));
    }

    #[test]
    fn gradient_moves_the_nearest_critical_point_away() {
        let arm = ArmModel::paper();
        let p = AvoidParams::default();
        let q = q0();
        let f = arm.frames(&q);
        // An obstacle 40 mm beside the middle of link 3.
        let (a, b) = f.link(3);
        let mid = (a + b) / 2.0;
        let t = (b - a).normalize();
        let centre = mid + Point::new(-t.y, t.x) * 40.0;
        let obs = [Obstacle::still(centre, 15.0)];
        let g = gradient(&arm, &f, &obs, &p);
        assert!(g.norm() > 0.0);
        let (cp, idx) = nearest_movable(&arm, &f, centre);
        // Finite difference of the distance along g: positive.
        let eps = 1e-6;
        let mut cps = [CriticalPoint {
            position: Point::zeros(),
            link: 0,
        }; CRITICAL_POINTS_PER_LINK * MAX_JOINTS];
        arm.critical_points(&arm.frames(&(q + g * eps)), &mut cps);
        let d0 = (cp.position - centre).norm();
        let d1 = (cps[idx].position - centre).norm();
        let rate = (d1 - d0) / eps;
        // Expected: k k_j |J_c^T n|^2.
        let n = (cp.position - centre) / d0;
        let jc = arm.point_jacobian(&f, cp.link, cp.position);
        let expected =
            weight(d0, p.d_min, p.r_safe) * p.null_gain * (jc.transpose() * n).norm_squared();
        assert!(rate > 0.0);
        assert!(
            (rate - expected).abs() < 1e-3 * expected,
            "{rate} vs {expected}"
        );
        // Joints past the nearest point's link do not move.
        for i in cp.link..MAX_JOINTS {
            assert_eq!(g[i], 0.0);
        }
    }

    #[test]
    fn projected_gradient_leaves_the_end_effector_still_to_first_order() {
        // P = I - J* J is symmetric positive semi-definite, so the projected motion
        // still moves c* away (rate n^T J_c P J_c^T n k k_j >= 0) while O_6 and Psi
        // stay still to first order. Checked by finite differences on links 1-5.
        let arm = ArmModel::paper();
        let p = AvoidParams::default();
        let q = q0();
        let f = arm.frames(&q);
        let dls = Dls::new(
            &arm.jacobian(&f),
            &DlsParams {
                lambda_min: 1e-6,
                ..DlsParams::default()
            },
        );
        let eps = 1e-4;
        for link in 1..=5 {
            for side in [40.0, -40.0] {
                let (a, b) = f.link(link);
                let t = (b - a).normalize();
                let centre = (a + b) / 2.0 + Point::new(-t.y, t.x) * side;
                let obs = [Obstacle::still(centre, 15.0)];
                let g = gradient(&arm, &f, &obs, &p);
                let pg = dls.project_null(&g);
                let moved = arm.pose(&(q + pg * eps)) - arm.pose(&q);
                let unprojected = arm.pose(&(q + g * eps)) - arm.pose(&q);
                assert!(
                    moved.norm() < 1e-3 * unprojected.norm(),
                    "link {link}: {moved:?} vs {unprojected:?}"
                );
                let (cp, idx) = nearest_movable(&arm, &f, centre);
                let mut cps = [CriticalPoint {
                    position: Point::zeros(),
                    link: 0,
                }; CRITICAL_POINTS_PER_LINK * MAX_JOINTS];
                arm.critical_points(&arm.frames(&(q + pg * eps)), &mut cps);
                let rate =
                    ((cps[idx].position - centre).norm() - (cp.position - centre).norm()) / eps;
                assert!(
                    rate > 0.0,
                    "link {link} side {side}: c* approaches at {rate}"
                );
            }
        }
    }

    #[test]
    fn far_obstacles_give_zero_and_several_obstacles_add() {
        let arm = ArmModel::paper();
        let p = AvoidParams::default();
        let f = arm.frames(&q0());
        let far = [Obstacle::still(Point::new(2000.0, 0.0), 15.0)];
        assert_eq!(gradient(&arm, &f, &far, &p), Joints::zeros());
        let (a1, b1) = f.link(2);
        let (a2, b2) = f.link(4);
        let o1 = Obstacle::still((a1 + b1) / 2.0 + Point::new(30.0, 20.0), 10.0);
        let o2 = Obstacle::still((a2 + b2) / 2.0 + Point::new(-20.0, -30.0), 10.0);
        let sum = gradient(&arm, &f, &[o1], &p) + gradient(&arm, &f, &[o2], &p);
        assert!((gradient(&arm, &f, &[o1, o2], &p) - sum).norm() < 1e-12);
        // An obstacle near only the end-effector (the last link) is not the null space's.
        let e = f.end_effector();
        let (a6, b6) = f.link(6);
        let out = (b6 - a6).normalize();
        let near_ee = [Obstacle::still(e + out * 40.0, 10.0)];
        let g = gradient(&arm, &f, &near_ee, &p);
        // Its nearest movable point (on link 5 or before) is beyond r_safe: weight 0.
        assert_eq!(g, Joints::zeros());
    }

    #[test]
    fn obstacle_on_a_critical_point_stays_finite() {
        let arm = ArmModel::paper();
        let p = AvoidParams::default();
        let f = arm.frames(&q0());
        let (a, b) = f.link(2);
        let on = [Obstacle::still(a + (b - a) * 0.4, 10.0)];
        let g = gradient(&arm, &f, &on, &p);
        assert!(g.iter().all(|v| v.is_finite()) && g.norm() > 0.0);
    }

    proptest! {
        #[test]
        fn finite_inputs_give_finite_gradients(
            q in proptest::array::uniform6(-3.2..3.2f64),
            ox in -900.0..900.0f64, oy in -900.0..900.0f64,
        ) {
            let arm = ArmModel::paper();
            let p = AvoidParams::default();
            let f = arm.frames(&joints_from(&q).expect("six"));
            let g = gradient(&arm, &f, &[Obstacle::still(Point::new(ox, oy), 10.0)], &p);
            prop_assert!(g.iter().all(|v| v.is_finite()));
            // Bounded: 2 k_j * (lever arm <= reach) * sqrt(n).
            prop_assert!(g.norm() <= 2.0 * p.null_gain * arm.reach() * 6f64.sqrt() + 1e-12);
        }
    }
}
