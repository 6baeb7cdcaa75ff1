//! What the motion planner keeps the arm away from: each obstacle as a capsule,
//! the disc swept from where it is now to where it is predicted to be (the segment
//! `a b`, radius `r`), so a planned path stays clear of the obstacle over the time
//! it takes to follow it.

use crate::arm::{ArmModel, Frames};
use crate::types::*;

/// An obstacle swept along a segment, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// Where the obstacle's centre is now.
    pub a: Point,
    /// Where it is predicted to be.
    pub b: Point,
    /// Its radius, mm.
    pub r: f64,
}

/// The capsules of one planning step (at most [`MAX_OBSTACLES`]).
#[derive(Debug, Clone, Copy)]
pub struct Shapes {
    caps: [Capsule; MAX_OBSTACLES],
    n: usize,
}

impl Default for Shapes {
    fn default() -> Self {
        Self {
            caps: [Capsule {
                a: Point::zeros(),
                b: Point::zeros(),
                r: 0.0,
            }; MAX_OBSTACLES],
            n: 0,
        }
    }
}

impl Shapes {
    /// Capsules from `now[j]` to `later[j]` with radii `radii[j]`; non-finite ones
    /// are left out.
    pub fn swept(now: &[Point], later: &[Point], radii: &[f64]) -> Self {
        let mut s = Self::default();
        for ((a, b), r) in now.iter().zip(later).zip(radii) {
            let ok = a.iter().chain(b.iter()).all(|v| v.is_finite()) && r.is_finite();
            if ok && s.n < MAX_OBSTACLES {
                s.caps[s.n] = Capsule {
                    a: *a,
                    b: *b,
                    r: *r,
                };
                s.n += 1;
            }
        }
        s
    }

    /// The capsules.
    pub fn as_slice(&self) -> &[Capsule] {
        &self.caps[..self.n]
    }

    /// Smallest distance between any link of the arm at `frames` and any capsule's
    /// surface, mm (infinite without capsules).
    pub fn clearance(&self, frames: &Frames) -> f64 {
        let mut best = f64::INFINITY;
        for k in 1..=frames.links() {
            let (p, q) = frames.link(k);
            for c in self.as_slice() {
                best = best.min(segment_distance(p, q, c.a, c.b) - c.r);
            }
        }
        best
    }

    /// [`Shapes::clearance`] of the arm `arm` at `q`.
    pub fn clearance_at(&self, arm: &ArmModel, q: &Joints) -> f64 {
        self.clearance(&arm.frames(q))
    }
}

/// Distance between the segments `p q` and `a b`, mm (0 when they cross).
pub fn segment_distance(p: Point, q: Point, a: Point, b: Point) -> f64 {
    if segments_cross(p, q, a, b) {
        return 0.0;
    }
    use crate::geometry::segment_point_distance as d;
    d(p, q, a).min(d(p, q, b)).min(d(a, b, p)).min(d(a, b, q))
}

fn segments_cross(p: Point, q: Point, a: Point, b: Point) -> bool {
    let side = |o: Point, u: Point, v: Point| (u - o).x * (v - o).y - (u - o).y * (v - o).x;
    let (d1, d2) = (side(a, b, p), side(a, b, q));
    let (d3, d4) = (side(p, q, a), side(p, q, b));
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn segment_distances() {
        // Crossing.
        assert_eq!(
            segment_distance(pt(0.0, 0.0), pt(2.0, 2.0), pt(0.0, 2.0), pt(2.0, 0.0)),
            0.0
        );
        // Parallel, 1 apart.
        let d = segment_distance(pt(0.0, 0.0), pt(2.0, 0.0), pt(0.0, 1.0), pt(2.0, 1.0));
        assert!((d - 1.0).abs() < 1e-12);
        // End to end.
        let d = segment_distance(pt(0.0, 0.0), pt(1.0, 0.0), pt(4.0, 4.0), pt(5.0, 5.0));
        assert!((d - 5.0).abs() < 1e-12);
        // A point capsule is a disc.
        let d = segment_distance(pt(0.0, 0.0), pt(10.0, 0.0), pt(5.0, 3.0), pt(5.0, 3.0));
        assert!((d - 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_capsule_covers_the_path_of_its_obstacle() {
        let arm = ArmModel::new(&[100.0, 100.0, 100.0]).expect("arm");
        let q = Joints::zeros(); // along x, to (300, 0)
        // A disc that is clear of the arm now but crosses it later.
        let now = [pt(150.0, 100.0)];
        let s0 = Shapes::swept(&now, &now, &[20.0]);
        assert!((s0.clearance_at(&arm, &q) - 80.0).abs() < 1e-9);
        let s1 = Shapes::swept(&now, &[pt(150.0, -100.0)], &[20.0]);
        assert!(s1.clearance_at(&arm, &q) < 0.0);
    }
}
