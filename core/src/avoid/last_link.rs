//! Keeping the last link off obstacles: an extension of ours, not in the paper.
//!
//! The pose task fixes both `O_n` (position) and the last link's direction
//! (attitude), so the null space of eq. 29 cannot move the last link at all, and
//! LRCM only guards the point `O_n`. Approaching an object past an obstacle, the
//! last link then sweeps through it. We give up a little attitude instead: when an
//! obstacle is within `R_safe` of the last link's critical points (excluding `O_n`
//! itself), the attitude step gets a rate that turns the link about `O_n` away from
//! the obstacle, weighted by eq. 30's `k(d)` (2 at `d_min`, 0 at `R_safe`). The
//! attitude law pulls back once the obstacle is clear.

use super::{AvoidParams, cos_ramp};
use crate::arm::Frames;
use crate::types::*;

/// The attitude rate (rad/s) that turns the last link away from the nearest
/// obstacle, or 0 when none is within `r_safe` of it.
pub fn attitude_rate(frames: &Frames, obstacles: &[Obstacle], p: &AvoidParams) -> f64 {
    let n = frames.links();
    if n == 0 || p.last_link_gain == 0.0 {
        return 0.0;
    }
    let (a, e) = frames.link(n);
    let mut best: Option<(f64, Point, Point)> = None;
    for s in 1..CRITICAL_POINTS_PER_LINK {
        let c = a + (e - a) * (s as f64 / CRITICAL_POINTS_PER_LINK as f64);
        for o in obstacles {
            let d = (c - o.centre).norm();
            if d.is_finite() && best.is_none_or(|(bd, _, _)| d < bd) {
                best = Some((d, c, o.centre));
            }
        }
    }
    let Some((d, c, b)) = best else { return 0.0 };
    let w = cos_ramp(d, p.d_min, p.r_safe);
    if w == 0.0 || d <= 0.0 {
        return 0.0;
    }
    // Turning the link by +dPsi about O_n moves c along perp(c - O_n).
    let r = c - e;
    let tangent = Point::new(-r.y, r.x);
    let away = (c - b) / d;
    let along = tangent.dot(&away);
    if along.abs() < 1e-12 {
        return 0.0;
    }
    w * p.last_link_gain * along.signum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{ArmModel, joints_from};

    #[test]
    fn turns_the_last_link_away_and_ignores_far_obstacles() {
        let arm = ArmModel::paper();
        let q = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("joints");
        let f = arm.frames(&q);
        let p = AvoidParams::default();
        let (a, e) = f.link(6);
        let mid = a + (e - a) * 0.4;
        let dir = (e - a).normalize();
        let side = Point::new(-dir.y, dir.x);
        for sign in [1.0, -1.0] {
            let ob = Obstacle::still(mid + side * (sign * 40.0), 10.0);
            let rate = attitude_rate(&f, &[ob], &p);
            assert!(rate != 0.0);
            // Finite difference: turning by rate * h about O_n increases the distance.
            let h = 1e-3 * rate;
            let r = mid - e;
            let turned =
                e + Point::new(r.x * h.cos() - r.y * h.sin(), r.x * h.sin() + r.y * h.cos());
            assert!(
                (turned - ob.centre).norm() > (mid - ob.centre).norm(),
                "side {sign}"
            );
        }
        let far = Obstacle::still(mid + side * 200.0, 10.0);
        assert_eq!(attitude_rate(&f, &[far], &p), 0.0);
        assert_eq!(attitude_rate(&f, &[], &p), 0.0);
        let off = AvoidParams {
            last_link_gain: 0.0,
            ..p
        };
        assert_eq!(
            attitude_rate(&f, &[Obstacle::still(mid + side * 40.0, 10.0)], &off),
            0.0
        );
    }
}
