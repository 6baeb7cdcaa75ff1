//! Closing gaps (ours): two obstacles that close on each other while the arm
//! reaches through between them. The dampers keep each link off each obstacle,
//! but only to first order: a link in a gap that closes is squeezed until the
//! pairs cannot all be met, and sliding along the link (the only way out) changes
//! no distance until its end is out. So the arm is asked, before the gap closes,
//! to thread back through it: the distal end of the first link (from the base)
//! that crosses the line between the two centres inside the gap moves back along
//! its link, towards the link's base, until it is a little past the crossing (so
//! the crossing slides out along the link, and the link turns into neither
//! obstacle; a first version pulled the end towards the gap's middle, which turned
//! a link that crossed at a slant into the obstacles). When that end is through,
//! the next link crosses and its end is pulled, and so on until the arm is out.
//!
//! A gap counts when its surfaces will be `2 d_s` apart, at their present
//! closing speed, within the time the arm beyond the crossing needs to come back
//! through at [`ConstrainedParams::gap_thread_mm_s`], plus
//! [`ConstrainedParams::gap_warn_s`]; the wish's weight grows from 0 then to
//! [`ConstrainedParams::gap_weight`] half the margin later. It is a wish (a cost
//! term), not a constraint: the dampers stay the guarantee, and the pull only keeps
//! the arm from being where they cannot hold.
//! Only obstacles already paired with a link (within the comfort distance) are
//! looked at, at most [`CANDIDATES`] of them, so the cost per tick is bounded.

use super::pairs::Pair;
use super::params::ConstrainedParams;
use crate::avoid::Step;
use crate::types::*;

/// Most gaps pulled at in one tick.
pub const MAX_GAPS: usize = 4;
/// Most obstacles looked at for gaps in one tick (the nearest paired ones).
pub const CANDIDATES: usize = 8;

/// A gap the arm reaches through, and the pull that takes it out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// The two obstacles, indices in the tick's obstacle list.
    pub obstacles: (usize, usize),
    /// The first link (1-based) that crosses between them.
    pub link: usize,
    /// The link's distal end, mm.
    pub point: Point,
    /// The velocity asked of that end, mm/s.
    pub velocity: Point,
    /// Time until the surfaces are `2 d_s` apart, s.
    pub closes_in_s: f64,
    /// The wish's weight (against the task's, per (mm/s)^2).
    pub weight: f64,
    /// The end's Jacobian, mm/rad.
    pub jacobian: PointJacobian,
}

impl Gap {
    fn empty() -> Self {
        Self {
            obstacles: (0, 0),
            link: 0,
            point: Point::new(0.0, 0.0),
            velocity: Point::new(0.0, 0.0),
            closes_in_s: 0.0,
            weight: 0.0,
            jacobian: PointJacobian::zeros(),
        }
    }
}

/// The gaps of one tick.
#[derive(Debug, Clone)]
pub(super) struct Gaps {
    gaps: [Gap; MAX_GAPS],
    len: usize,
}

impl Default for Gaps {
    fn default() -> Self {
        Self {
            gaps: [Gap::empty(); MAX_GAPS],
            len: 0,
        }
    }
}

impl Gaps {
    pub(super) fn iter(&self) -> impl Iterator<Item = &Gap> {
        self.gaps[..self.len].iter()
    }

    /// Finds the closing gaps of `s` between the obstacles of `pairs`, most urgent
    /// kept when there are more than [`MAX_GAPS`].
    pub(super) fn find(&mut self, s: &Step<'_>, pairs: &[Pair], p: &ConstrainedParams) {
        self.len = 0;
        if !(p.gap_warn_s > 0.0
            && p.gap_weight > 0.0
            && p.gap_speed_mm_s > 0.0
            && p.gap_thread_mm_s > 0.0)
        {
            return;
        }
        let mut cand = [0usize; CANDIDATES];
        let mut nc = 0;
        for pair in pairs {
            if nc < CANDIDATES && !cand[..nc].contains(&pair.obstacle) {
                cand[nc] = pair.obstacle;
                nc += 1;
            }
        }
        for i in 0..nc {
            for j in i + 1..nc {
                if let Some(g) = gap(s, cand[i], cand[j], p) {
                    self.insert(g);
                }
            }
        }
    }

    fn insert(&mut self, g: Gap) {
        if self.len < MAX_GAPS {
            self.gaps[self.len] = g;
            self.len += 1;
            return;
        }
        // Full: replace the least urgent if this one is more urgent.
        let (k, least) = self
            .gaps
            .iter()
            .enumerate()
            .map(|(k, x)| (k, x.closes_in_s))
            .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        if g.closes_in_s < least {
            self.gaps[k] = g;
        }
    }
}

/// The gap between obstacles `a` and `b`, if it closes within the warning time
/// and a link crosses it.
fn gap(s: &Step<'_>, a: usize, b: usize, p: &ConstrainedParams) -> Option<Gap> {
    let (oa, ob) = (&s.obstacles[a], &s.obstacles[b]);
    let d = ob.centre - oa.centre;
    let len = d.norm();
    if !(len > 1e-9 && len.is_finite()) {
        return None;
    }
    let e = d / len;
    let width = len - oa.radius - ob.radius;
    if width <= 0.0 {
        return None;
    }
    let closing = -e.dot(&(ob.velocity - oa.velocity));
    if !(closing > 1e-6 && closing.is_finite()) {
        return None;
    }
    let closes_in_s = ((width - 2.0 * p.stop_distance_mm) / closing).max(0.0);
    // The bridge's normal, and the first link crossing the bridge inside the gap.
    let nb = Point::new(-e.y, e.x);
    let frames = s.frames;
    let (link, end, t) = (1..=frames.links()).find_map(|k| {
        let (p0, p1) = frames.link(k);
        let (s0, s1) = (nb.dot(&(p0 - oa.centre)), nb.dot(&(p1 - oa.centre)));
        if s0 * s1 >= 0.0 && !(s0 == 0.0 && s1 != 0.0) {
            return None;
        }
        let t = s0 / (s0 - s1);
        let x = p0 + (p1 - p0) * t;
        let along = e.dot(&(x - oa.centre));
        (along > oa.radius && along < len - ob.radius).then_some((k, p1, t))
    })?;
    // The arm beyond the crossing must come back through the gap before it closes.
    let lengths = s.model.lengths();
    let beyond: f64 = (1.0 - t) * lengths[link - 1] + lengths[link..].iter().sum::<f64>();
    let warn_s = p.gap_warn_s + beyond / p.gap_thread_mm_s;
    if closes_in_s >= warn_s {
        return None;
    }
    // Back along the link, towards its base: the crossing slides out along it
    // and the link turns into neither obstacle. The end goes `gap_past_mm` past
    // the crossing (slower for the last bit: what reaches that in 0.2 s).
    let (p0, _) = frames.link(link);
    let back = p0 - end;
    let link_len = back.norm();
    if link_len <= 1e-9 {
        return None;
    }
    let to_go = (1.0 - t) * link_len + p.gap_past_mm;
    let velocity = back / link_len * p.gap_speed_mm_s.min(to_go / 0.2);
    let urgency = ((warn_s - closes_in_s) / (p.gap_warn_s / 2.0)).clamp(0.0, 1.0);
    Some(Gap {
        obstacles: (a, b),
        link,
        point: end,
        velocity,
        closes_in_s,
        weight: p.gap_weight * urgency,
        jacobian: s.model.point_jacobian(frames, link, end),
    })
}
