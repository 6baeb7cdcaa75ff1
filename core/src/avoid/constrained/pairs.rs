//! The link-obstacle pairs of one tick: for every link (a segment) and every
//! obstacle (a disc) whose surfaces are closer than the influence distance, the
//! nearest point of the link, the normal, and the damper's row and bound.

use super::keys::SLACK_KEY;
use super::params::{ConstrainedParams, MAX_PAIRS};
use crate::avoid::Step;
use crate::geometry::nearest_on_segment;
use crate::types::*;

/// Pair keys have this bit set (joint bounds do not).
const PAIR_BIT: u32 = 1 << 16;

/// Whether a QP key is a pair's.
pub(super) fn is_pair_key(key: u32) -> bool {
    key & PAIR_BIT != 0 && key != SLACK_KEY
}

/// One constrained link-obstacle pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// The link, 1-based.
    pub link: usize,
    /// The obstacle's index in the tick's obstacle list.
    pub obstacle: usize,
    /// Distance between the link and the obstacle's surface, mm.
    pub distance_mm: f64,
    /// The link's point nearest to the obstacle, mm.
    pub point: Point,
    /// Unit normal from the obstacle's centre to `point`.
    pub normal: Point,
    /// `n^T J_p`: the rate at which the distance grows per unit joint velocity, mm/rad.
    pub row: [f64; MAX_JOINTS],
    /// `|row|`, mm/rad: the relaxed solve gives along the unit row.
    pub row_norm: f64,
    /// The damper's bound on `row . qd`, mm/s.
    pub bound: f64,
    /// The QP key (the same pair keeps its key from tick to tick).
    pub key: u32,
}

impl Pair {
    const EMPTY: Self = Self {
        link: 0,
        obstacle: 0,
        distance_mm: 0.0,
        point: Point::new(0.0, 0.0),
        normal: Point::new(0.0, 0.0),
        row: [0.0; MAX_JOINTS],
        row_norm: 0.0,
        bound: 0.0,
        key: 0,
    };
}

/// The pairs of one tick, nearest first.
#[derive(Debug, Clone)]
pub(super) struct Pairs {
    pairs: [Pair; MAX_PAIRS],
    len: usize,
}

impl Default for Pairs {
    fn default() -> Self {
        Self {
            pairs: [Pair::EMPTY; MAX_PAIRS],
            len: 0,
        }
    }
}

impl Pairs {
    pub(super) fn as_slice(&self) -> &[Pair] {
        &self.pairs[..self.len]
    }

    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// Finds the pairs of `s` nearer than the influence or the comfort distance,
    /// keeps the `max_pairs` nearest, and fills in their rows and bounds (only those
    /// nearer than the influence distance become constraints).
    pub(super) fn find(&mut self, s: &Step<'_>, p: &ConstrainedParams) {
        self.len = 0;
        let cap = p.max_pairs.min(MAX_PAIRS);
        let frames = s.frames;
        for (j, o) in s.obstacles.iter().enumerate() {
            if !(o.centre.x.is_finite() && o.centre.y.is_finite() && o.radius.is_finite()) {
                continue;
            }
            for k in 1..=frames.links() {
                let (a, b) = frames.link(k);
                let (t, point) = nearest_on_segment(a, b, o.centre);
                // The base of link k > 1 is the end of link k - 1, which is at least
                // as near: that pair covers it. The base of link 1 is fixed: no
                // joint can move it, so no constraint helps there.
                if t == 0.0 {
                    continue;
                }
                let centre_dist = (point - o.centre).norm();
                let d = centre_dist - o.radius;
                if d.is_nan() || d >= p.influence_mm.max(p.comfort_mm) {
                    continue;
                }
                self.insert(
                    cap,
                    Pair {
                        link: k,
                        obstacle: j,
                        distance_mm: d,
                        point,
                        normal: if centre_dist > 1e-9 {
                            (point - o.centre) / centre_dist
                        } else {
                            let e = (b - a).normalize();
                            Point::new(-e.y, e.x)
                        },
                        key: PAIR_BIT | ((j as u32) << 4) | k as u32,
                        ..Pair::EMPTY
                    },
                );
            }
        }
        let band = (p.influence_mm - p.stop_distance_mm).max(1e-9);
        for pair in &mut self.pairs[..self.len] {
            let o = &s.obstacles[pair.obstacle];
            let jp = s.model.point_jacobian(frames, pair.link, pair.point);
            for i in 0..MAX_JOINTS {
                pair.row[i] = pair.normal.x * jp[(0, i)] + pair.normal.y * jp[(1, i)];
            }
            // Columns past the link are 0: the same as the norm over the arm's joints.
            pair.row_norm = pair.row.iter().map(|v| v * v).sum::<f64>().sqrt();
            // d_dot = n . (J_p qd - u) >= -xi (d - d_s) / (d_i - d_s).
            let u = if o.velocity.x.is_finite() && o.velocity.y.is_finite() {
                o.velocity
            } else {
                Point::zeros()
            };
            pair.bound = pair.normal.dot(&u)
                - p.approach_mm_s * (pair.distance_mm - p.stop_distance_mm) / band;
        }
    }

    /// Inserts `pair` by distance, keeping at most `cap`.
    fn insert(&mut self, cap: usize, pair: Pair) {
        let mut i = self.len;
        if i == cap {
            if pair.distance_mm >= self.pairs[cap - 1].distance_mm {
                return;
            }
            i = cap - 1;
        } else {
            self.len += 1;
        }
        while i > 0 && self.pairs[i - 1].distance_mm > pair.distance_mm {
            self.pairs[i] = self.pairs[i - 1];
            i -= 1;
        }
        self.pairs[i] = pair;
    }
}
