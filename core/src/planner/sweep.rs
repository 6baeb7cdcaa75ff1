//! The clockwise sweep of ray `A'O_n` about `A'`, ending at ray `A'O` (section 3.1,
//! Fig. 5c): which obstacles it meets and in which order.

use crate::geometry::cross;
use crate::types::*;
use std::f64::consts::TAU;

/// Clockwise angle from direction `from` to direction `to`, rad, in `[0, 2 pi)`.
/// Both directions must be non-zero.
pub(super) fn cw_angle(from: Point, to: Point) -> f64 {
    let ccw = cross(from, to).atan2(from.dot(&to)); // (-pi, pi]
    if ccw > 0.0 { TAU - ccw } else { -ccw }
}

/// The sweep wedge about the grasp point `A'`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Wedge {
    /// `A'`, mm.
    pub apex: Point,
    /// Start direction `O_n - A'` (non-zero), mm.
    pub start: Point,
    /// Clockwise angle from the start ray to the finishing ray `A'O`, rad, in
    /// `[0, 2 pi)`; `2 pi` (a full turn) when `A' = O` and the finishing ray is
    /// undefined.
    pub end_rad: f64,
}

impl Wedge {
    /// The wedge for grasp point `grasp` (`A'`), end-effector `tip` (`O_n`) and base
    /// `base` (`O`). `None` when `A' = O_n` exactly (the start ray is undefined: the
    /// end-effector is already at the grasp point, nothing is swept).
    pub fn new(grasp: Point, tip: Point, base: Point) -> Option<Self> {
        let start = tip - grasp;
        if start.norm_squared() == 0.0 {
            return None;
        }
        let finish = base - grasp;
        let end_rad = if finish.norm_squared() == 0.0 {
            TAU
        } else {
            cw_angle(start, finish)
        };
        Some(Self {
            apex: grasp,
            start,
            end_rad,
        })
    }

    /// Clockwise sweep angle at which the ray meets `p`, rad, in `[0, 2 pi)`; a
    /// point exactly at the apex is met first (angle 0).
    pub fn angle(&self, p: Point) -> f64 {
        let v = p - self.apex;
        if v.norm_squared() == 0.0 {
            0.0
        } else {
            cw_angle(self.start, v)
        }
    }

    /// Whether the sweep meets a point at sweep angle `angle` (both rays included).
    pub fn contains(&self, angle: f64) -> bool {
        angle <= self.end_rad
    }
}

/// Sorts `order` (indices into `at_grasp`) into sweep order: by sweep angle, then by
/// distance from the apex, then by position, so that the order depends only on the
/// points and not on how the caller numbered them. Sorts in place, no allocation.
pub(super) fn sort_by_sweep(order: &mut [usize], angles: &[f64], at_grasp: &[Point], apex: Point) {
    order.sort_unstable_by(|&i, &j| {
        let (pi, pj) = (at_grasp[i], at_grasp[j]);
        angles[i]
            .total_cmp(&angles[j])
            .then(
                (pi - apex)
                    .norm_squared()
                    .total_cmp(&(pj - apex).norm_squared()),
            )
            .then(pi.x.total_cmp(&pj.x))
            .then(pi.y.total_cmp(&pj.y))
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn pt(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn clockwise_angles() {
        let east = pt(1.0, 0.0);
        assert!((cw_angle(east, pt(0.0, -1.0)) - FRAC_PI_2).abs() < 1e-12);
        assert!((cw_angle(east, pt(0.0, 1.0)) - 3.0 * FRAC_PI_2).abs() < 1e-12);
        assert!((cw_angle(east, pt(-1.0, 0.0)) - PI).abs() < 1e-12);
        assert_eq!(cw_angle(east, pt(2.0, 0.0)), 0.0);
    }

    #[test]
    fn wedge_contains_and_orders() {
        // Apex at the origin, tip to the north, base to the east: a quarter turn.
        let w = Wedge::new(pt(0.0, 0.0), pt(0.0, 10.0), pt(10.0, 0.0)).expect("tip != grasp");
        assert!((w.end_rad - FRAC_PI_2).abs() < 1e-12);
        assert!(w.contains(w.angle(pt(1.0, 1.0))));
        assert!(w.contains(w.angle(pt(0.0, 5.0)))); // on the start ray
        assert!(w.contains(w.angle(pt(5.0, 0.0)))); // on the finishing ray
        assert!(!w.contains(w.angle(pt(-1.0, 1.0))));
        assert!(!w.contains(w.angle(pt(1.0, -1.0))));
        let pts = [pt(3.0, 1.0), pt(1.0, 3.0), pt(2.0, 2.0), pt(1.0, 1.0)];
        let angles: [f64; 4] = core::array::from_fn(|i| w.angle(pts[i]));
        let mut order = [0, 1, 2, 3];
        sort_by_sweep(&mut order, &angles, &pts, w.apex);
        // (1,3) first, then the diagonal near before far, then (3,1).
        assert_eq!(order, [1, 3, 2, 0]);
        assert!(Wedge::new(pt(1.0, 1.0), pt(1.0, 1.0), pt(0.0, 0.0)).is_none());
        let full = Wedge::new(pt(0.0, 0.0), pt(0.0, 1.0), pt(0.0, 0.0)).expect("tip != grasp");
        assert_eq!(full.end_rad, TAU);
    }
}
