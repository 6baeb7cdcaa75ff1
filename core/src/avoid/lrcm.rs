//! The local rotation coordinate method (eqs. 23-28).
//!
//! For the obstacle `B` nearest to the end-effector `O_6` inside `R_safe`:
//! - the planned step `(dx, dy)` is written in a local frame whose `X_B` axis is the
//!   step's own direction, `phi_o = atan2(dy, dx)` (eq. 27 with atan2: the text's
//!   arccos mirrors steps with `dy < 0`). The step is `(dx_B, 0)` there,
//!   `dx_B = |(dx, dy)|` (eq. 23). The paper draws `X_B` along `O_6 A`; the two
//!   agree when the step heads for the target, and eq. 27 is what fixes the frame.
//! - a sideways step `dy_B = (-1)^tau K_B dx_B [cos(pi (d_B - d_min)/(R_safe - d_min)) + 1]^2`
//!   is added (eq. 23), the ratio clamped to `[0, 1]`, and bounded:
//!   `|dy_B| <= lrcm_max_ratio dx_B` (at `d_min` eq. 23 gives `4 K_B = 20`).
//! - `tau` (eq. 25, [`LrcmSide::Shorter`]): `u = A - O_6`, `w = B - O_6`,
//!   `tau = 1` (go right, clockwise) when `(u x w)_z >= 0`. The obstacle on the
//!   left goes round on the right and vice versa: away from it, the shorter way.
//!   An obstacle exactly on the line goes round on the right (the `>=` of eq. 25);
//!   once the step has turned right the obstacle is on the left, so the choice
//!   holds. [`LrcmSide::Paper`] is eq. 24.
//! - the step is rotated back, `(dx, dy) := R_o(phi_o) (dx_B, dy_B)` (eqs. 26, 28).
//!
//! Our additions, all documented on [`Deflection`]:
//! - **Not on the way.** With `lrcm_ahead_only` the step is deflected only when the
//!   obstacle's projection on `u` lies in `(0, |u|)`: behind the end-effector the
//!   forward step already moves away from it; beyond the target the end-effector
//!   stops before it. Deflecting there would only pull the end-effector off the
//!   target (near the target it would spiral in slowly).
//! - **Push-out inside `d_min`.** If `d_B < d_min` (a moving obstacle caught up, or
//!   the previous tick overshot), the step's outward radial component is raised to
//!   at least `dx_B`: the end-effector leaves the `d_min` disc at least as fast as
//!   it was going to move. A zero step stays zero (LRCM reshapes motion; it does not
//!   create it).
//! - **Several obstacles.** Only the nearest inside `R_safe` is used (as the paper
//!   says); summing sideways steps of obstacles on both sides would cancel and
//!   drive between them. The null space still sees all of them.

use super::{AvoidParams, LrcmSide, cos_ramp, cross};
use crate::types::*;

/// Steps shorter than this (mm) are treated as zero: no direction to rotate.
const TINY_STEP_MM: f64 = 1e-12;
/// Distances shorter than this (mm) count as coincident points.
const TINY_DIST_MM: f64 = 1e-9;

/// What [`deflect_info`] did, for logs and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deflection {
    /// The step to use, mm (x, y). Equal to the input when nothing was done.
    pub step: Point,
    /// Index in `obstacles` of the obstacle avoided (nearest inside `r_safe`), if any.
    pub obstacle: Option<usize>,
    /// Distance `d_B` from the end-effector to that obstacle's centre, mm
    /// (infinite when none).
    pub distance: f64,
    /// The signed ratio `dy_B / dx_B` applied (positive: to the left of the step,
    /// counter-clockwise), after the bound; 0 when not deflected.
    pub ratio: f64,
    /// Whether the obstacle was on the way (see `lrcm_ahead_only`) and the step was
    /// deflected.
    pub deflected: bool,
    /// Whether the push-out inside `d_min` changed the step.
    pub pushed: bool,
}

/// Deflects the planned end-effector step `dx` (mm, x and y) around the obstacle
/// nearest to the end-effector `ee` inside `r_safe`, heading to `target` (the point
/// `A` being tracked). Returns `dx` unchanged when no obstacle is within `r_safe`.
/// A non-finite `dx` gives a zero step. See [`deflect_info`].
pub fn deflect(
    dx: Point,
    ee: Point,
    target: Point,
    obstacles: &[Obstacle],
    p: &AvoidParams,
) -> Point {
    deflect_info(dx, ee, target, obstacles, p).step
}

/// [`deflect`], also saying what was done.
pub fn deflect_info(
    dx: Point,
    ee: Point,
    target: Point,
    obstacles: &[Obstacle],
    p: &AvoidParams,
) -> Deflection {
    let mut out = Deflection {
        step: dx,
        obstacle: None,
        distance: f64::INFINITY,
        ratio: 0.0,
        deflected: false,
        pushed: false,
    };
    if !(dx.x.is_finite() && dx.y.is_finite()) {
        out.step = Point::zeros();
        return out;
    }
    // The nearest obstacle inside the safe area.
    let mut best: Option<(usize, f64)> = None;
    for (i, o) in obstacles.iter().enumerate() {
        let d = (ee - o.centre).norm();
        if d.is_finite() && d < p.r_safe && best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
        }
    }
    let Some((i, d_b)) = best else {
        return out;
    };
    out.obstacle = Some(i);
    out.distance = d_b;

    // Eqs. 23, 27: the local frame along the step.
    let dx_b = dx.norm();
    if dx_b <= TINY_STEP_MM {
        return out;
    }
    let fwd = dx / dx_b; // (cos phi_o, sin phi_o)
    let left = Point::new(-fwd.y, fwd.x); // Y_B axis

    let w = obstacles[i].centre - ee;
    let u_raw = target - ee;
    let u_len = u_raw.norm();
    // Without a usable direction to the target, the step stands in for it.
    let (u, u_len) = if u_len.is_finite() && u_len > TINY_DIST_MM {
        (u_raw / u_len, u_len)
    } else {
        (fwd, f64::INFINITY)
    };
    let along = w.dot(&u);
    let on_the_way = !p.lrcm_ahead_only || (along > 0.0 && along < u_len);

    // Eq. 24 / 25: tau = 1 gives (-1)^tau = -1, to the right.
    let sign = match p.lrcm_side {
        LrcmSide::Shorter => {
            if cross(u, w) >= 0.0 {
                -1.0
            } else {
                1.0
            }
        }
        LrcmSide::Paper => {
            if target.x - ee.x > 0.0 {
                -1.0
            } else {
                1.0
            }
        }
    };

    let mut step = dx;
    if on_the_way {
        // Eq. 23 with the bound.
        let ramp = cos_ramp(d_b, p.d_min, p.r_safe);
        let max_ratio = if p.lrcm_max_ratio.is_finite() {
            p.lrcm_max_ratio.max(0.0)
        } else {
            0.0
        };
        let ratio = (p.k_b.abs() * ramp * ramp).min(max_ratio);
        let ratio = if ratio.is_finite() { ratio } else { 0.0 };
        let dy_b = sign * ratio * dx_b;
        // Eqs. 26, 28: back to the world frame.
        step = fwd * dx_b + left * dy_b;
        out.ratio = sign * ratio;
        out.deflected = ratio > 0.0;
    }

    // Push-out inside d_min.
    if d_b < p.d_min {
        let outward = if d_b > TINY_DIST_MM {
            -w / d_b
        } else {
            left * sign
        };
        let radial = step.dot(&outward);
        if radial < dx_b {
            step += outward * (dx_b - radial);
            out.pushed = true;
        }
    }
    out.step = step;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn obstacle(x: f64, y: f64) -> Obstacle {
        Obstacle::still(Point::new(x, y), 15.0)
    }

    #[test]
    fn no_obstacle_in_the_safe_area_leaves_the_step_alone() {
        let p = AvoidParams::default();
        let dx = Point::new(1.0, 0.5);
        let ee = Point::new(0.0, 0.0);
        let target = Point::new(100.0, 50.0);
        assert_eq!(deflect(dx, ee, target, &[], &p), dx);
        let far = [obstacle(50.0, 25.0 + p.r_safe)];
        let d = deflect_info(dx, ee, target, &far, &p);
        assert_eq!(d.step, dx);
        assert_eq!(d.obstacle, None);
    }

    #[test]
    fn obstacle_ahead_deflects_sideways_keeping_the_forward_step() {
        let p = AvoidParams::default();
        let dx = Point::new(2.0, 0.0);
        let ee = Point::zeros();
        let target = Point::new(300.0, 0.0);
        // Slightly left of the line: go right (negative y), the shorter way.
        for (d_b, expected_ratio) in [(70.0, None), (60.0, None), (40.0, Some(4.0))] {
            let obs = [obstacle(d_b, 1.0)];
            let r = deflect_info(dx, ee, target, &obs, &p);
            assert!(r.deflected && !r.pushed);
            assert!((r.step.x - 2.0).abs() < 1e-12, "forward kept: {:?}", r.step);
            assert!(r.step.y < 0.0, "to the right: {:?}", r.step);
            let d = (Point::new(d_b, 1.0)).norm();
            let ramp = cos_ramp(d, p.d_min, p.r_safe);
            let unbounded = p.k_b * ramp * ramp;
            let want = expected_ratio.unwrap_or(unbounded.min(p.lrcm_max_ratio));
            assert!((-r.step.y / 2.0 - want).abs() < 1e-9, "ratio at {d_b}");
            assert!(-r.step.y <= p.lrcm_max_ratio * 2.0 + 1e-12, "bounded");
        }
        // The ratio grows as the obstacle gets nearer (eq. 23 is monotone).
        let r70 = deflect_info(dx, ee, target, &[obstacle(70.0, 1.0)], &p).ratio;
        let r60 = deflect_info(dx, ee, target, &[obstacle(60.0, 1.0)], &p).ratio;
        assert!(r60.abs() > r70.abs() && r70.abs() > 0.0);
    }

    #[test]
    fn the_direction_is_the_shorter_way_round_in_any_orientation() {
        let p = AvoidParams::default();
        for k in 0..12 {
            let a = k as f64 * std::f64::consts::FRAC_PI_6 + 0.1;
            let dir = Point::new(a.cos(), a.sin());
            let left = Point::new(-dir.y, dir.x);
            let ee = Point::new(10.0, -20.0);
            let target = ee + dir * 200.0;
            for side in [1.0, -1.0] {
                let obs = [obstacle_at(ee + dir * 50.0 + left * (side * 8.0))];
                let step = deflect(dir * 1.5, ee, target, &obs, &p);
                // Sideways component has the opposite sign of the obstacle's offset.
                assert!(step.dot(&left) * side < -1.0, "a={a} side={side}: {step:?}");
                assert!((step.dot(&dir) - 1.5).abs() < 1e-9);
                // Paper rule (eq. 24) depends on the world x only.
                let pp = AvoidParams {
                    lrcm_side: LrcmSide::Paper,
                    ..p
                };
                let s2 = deflect(dir * 1.5, ee, target, &obs, &pp);
                let expected = if dir.x > 0.0 { -1.0 } else { 1.0 };
                assert!(s2.dot(&left) * expected > 1.0, "paper a={a}");
            }
        }
    }

    fn obstacle_at(c: Point) -> Obstacle {
        Obstacle::still(c, 15.0)
    }

    #[test]
    fn obstacle_on_the_line_goes_round_on_the_right_and_keeps_that_side() {
        let p = AvoidParams::default();
        let obs = [obstacle(50.0, 0.0)];
        let target = Point::new(300.0, 0.0);
        let s = deflect(Point::new(1.0, 0.0), Point::zeros(), target, &obs, &p);
        assert!(s.y < -1.0);
        // After the step the obstacle is on the left: still to the right.
        let s2 = deflect(Point::new(1.0, 0.0), s, target, &obs, &p);
        assert!(s2.y < 0.0);
    }

    #[test]
    fn obstacle_behind_or_beyond_the_target_is_not_on_the_way() {
        let p = AvoidParams::default();
        let dx = Point::new(1.0, 0.0);
        let behind = [obstacle(-40.0, 5.0)];
        let r = deflect_info(dx, Point::zeros(), Point::new(300.0, 0.0), &behind, &p);
        assert_eq!(r.obstacle, Some(0));
        assert!(!r.deflected && r.step == dx);
        let beyond = [obstacle(60.0, 5.0)];
        let r = deflect_info(dx, Point::zeros(), Point::new(20.0, 0.0), &beyond, &p);
        assert!(!r.deflected && r.step == dx);
        // The literal reading deflects both.
        let lit = AvoidParams {
            lrcm_ahead_only: false,
            ..p
        };
        let r = deflect_info(dx, Point::zeros(), Point::new(300.0, 0.0), &behind, &lit);
        assert!(r.deflected && r.step.y.abs() > 0.0);
    }

    #[test]
    fn inside_d_min_the_step_pushes_out() {
        let p = AvoidParams::default();
        let dx = Point::new(1.0, 0.0);
        let c = Point::new(20.0, 2.0);
        let r = deflect_info(
            dx,
            Point::zeros(),
            Point::new(300.0, 0.0),
            &[obstacle_at(c)],
            &p,
        );
        assert!(r.pushed);
        let outward = -c / c.norm();
        assert!(r.step.dot(&outward) >= 1.0 - 1e-12, "{:?}", r.step);
        // A step already leaving straight out is not changed by the push-out.
        let back = outward;
        let r = deflect_info(back, Point::zeros(), back * 300.0, &[obstacle_at(c)], &p);
        assert!((r.step - back).norm() < 1e-12 && !r.deflected);
        // End-effector exactly at the centre: finite, pushes to the chosen side.
        let r = deflect_info(
            dx,
            Point::zeros(),
            Point::new(300.0, 0.0),
            &[obstacle(0.0, 0.0)],
            &p,
        );
        assert!(r.step.iter().all(|v| v.is_finite()) && r.step.norm() > 1.0);
    }

    #[test]
    fn degenerate_inputs_stay_finite() {
        let p = AvoidParams::default();
        let obs = [obstacle(10.0, 0.0)];
        let z = Point::zeros();
        assert_eq!(deflect(z, z, Point::new(5.0, 0.0), &obs, &p), z);
        // Target at the end-effector: the step stands in for the direction.
        let s = deflect(Point::new(1.0, 0.0), z, z, &obs, &p);
        assert!(s.iter().all(|v| v.is_finite()));
        let nan = Point::new(f64::NAN, 0.0);
        assert_eq!(deflect(nan, z, Point::new(5.0, 0.0), &obs, &p), z);
    }

    #[test]
    fn nearest_obstacle_is_the_one_avoided() {
        let p = AvoidParams::default();
        let obs = [obstacle(60.0, -3.0), obstacle(45.0, 3.0)];
        let r = deflect_info(
            Point::new(1.0, 0.0),
            Point::zeros(),
            Point::new(300.0, 0.0),
            &obs,
            &p,
        );
        assert_eq!(r.obstacle, Some(1));
        assert!(r.step.y < 0.0, "away from the nearer (left) one");
    }

    proptest! {
        #[test]
        fn finite_inputs_give_finite_bounded_steps(
            dx in -50.0..50.0f64, dy in -50.0..50.0f64,
            ex in -500.0..500.0f64, ey in -500.0..500.0f64,
            tx in -500.0..500.0f64, ty in -500.0..500.0f64,
            ox in -100.0..100.0f64, oy in -100.0..100.0f64,
            ahead in any::<bool>(),
        ) {
            let p = AvoidParams { lrcm_ahead_only: ahead, ..AvoidParams::default() };
            let ee = Point::new(ex, ey);
            let obs = [Obstacle::still(ee + Point::new(ox, oy), 10.0)];
            let step = Point::new(dx, dy);
            let r = deflect_info(step, ee, Point::new(tx, ty), &obs, &p);
            prop_assert!(r.step.iter().all(|v| v.is_finite()));
            let len = step.norm();
            if !r.pushed {
                // Forward component kept, sideways bounded.
                if len > 1e-9 {
                    let f = step / len;
                    prop_assert!((r.step.dot(&f) - len).abs() < 1e-9 * (1.0 + len));
                    let side = r.step.dot(&Point::new(-f.y, f.x)).abs();
                    prop_assert!(side <= p.lrcm_max_ratio * len + 1e-9);
                }
            } else {
                let outward = (ee - obs[0].centre).normalize();
                prop_assert!(r.step.dot(&outward) >= len - 1e-9 * (1.0 + len));
            }
            // Never more than the bounded rotation plus the push-out can make.
            prop_assert!(r.step.norm() <= (2.0 + (1.0 + p.lrcm_max_ratio.powi(2)).sqrt()) * len + 1e-9);
        }
    }
}
