//! Backing out when stuck (ours). A blocked arm that "slides along the
//! constraints" stays wedged among the obstacles that block it, and a gap it is
//! wedged in can close on it. So the guidance remembers postures the arm passed
//! through with room around it, and when the arm has been blocked for
//! [`RetreatParams::after_s`] it goes back to the newest of them that still has room
//! now (checked against the obstacles' current estimates and where they will be
//! [`RetreatParams::lookahead_s`] later), keeping clear on the way (the avoidance
//! method's hold step), for at most [`RetreatParams::max_s`]. Then it tracks again
//! (with re-planning on, the stall has also asked for another path).
//!
//! Allocation-free: a fixed ring of postures.

use crate::arm::{ArmModel, clearance};
use crate::types::*;

/// Postures remembered.
pub const RING: usize = 32;

/// When and where the arm backs out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RetreatParams {
    /// Back out at all (a method that avoids while holding is needed too).
    pub enabled: bool,
    /// Back out after the arm has been blocked this long, s. Typical: 1.
    pub after_s: f64,
    /// A posture is remembered when every link is this far from every obstacle's
    /// surface, mm. Typical: 40.
    pub clear_mm: f64,
    /// One posture remembered per this long, s. Typical: 0.25.
    pub sample_s: f64,
    /// A remembered posture must also have room where the obstacles will be this
    /// much later (their estimated velocities), s. Typical: 1.
    pub lookahead_s: f64,
    /// Give up backing out after this long, s. Typical: 2.
    pub max_s: f64,
    /// The posture counts as reached when no joint is farther than this, rad.
    /// Typical: 0.05.
    pub reached_rad: f64,
}

impl Default for RetreatParams {
    fn default() -> Self {
        Self {
            enabled: true,
            after_s: 1.0,
            clear_mm: 40.0,
            sample_s: 0.25,
            lookahead_s: 1.0,
            max_s: 2.0,
            reached_rad: 0.05,
        }
    }
}

/// The remembered postures and the retreat in progress.
#[derive(Debug, Clone)]
pub struct Retreat {
    params: RetreatParams,
    ring: [Joints; RING],
    len: usize,
    head: usize,
    next_sample_t: f64,
    target: Option<(Joints, f64)>,
    retreats: u64,
}

impl Retreat {
    /// Nothing remembered.
    pub fn new(params: RetreatParams) -> Self {
        Self {
            params,
            ring: [Joints::zeros(); RING],
            len: 0,
            head: 0,
            next_sample_t: f64::NEG_INFINITY,
            target: None,
            retreats: 0,
        }
    }

    /// Forgets the postures and any retreat (a new plan, a hold).
    pub fn clear(&mut self) {
        self.len = 0;
        self.head = 0;
        self.target = None;
    }

    /// Retreats started so far.
    pub fn count(&self) -> u64 {
        self.retreats
    }

    /// The posture being backed out to at `t`, if a retreat is in progress and the
    /// arm at `q` has not reached it.
    pub fn active(&mut self, t: f64, q: &Joints) -> Option<Joints> {
        let (target, until) = self.target?;
        let reached = (target - q).abs().max() <= self.params.reached_rad;
        if reached || t > until {
            self.target = None;
            self.next_sample_t = t;
            return None;
        }
        Some(target)
    }

    /// After a tracking tick at `t`: remembers `q` when it has room, and starts a
    /// retreat when the arm has been blocked for `after_s`. Returns whether it
    /// started one.
    pub fn after_tick(
        &mut self,
        t: f64,
        q: &Joints,
        blocked_for_s: f64,
        arm: &ArmModel,
        obstacles: &[Obstacle],
    ) -> bool {
        let p = self.params;
        if !p.enabled {
            return false;
        }
        if t >= self.next_sample_t && clearance(&arm.frames(q), obstacles) >= p.clear_mm {
            self.ring[self.head] = *q;
            self.head = (self.head + 1) % RING;
            self.len = (self.len + 1).min(RING);
            self.next_sample_t = t + p.sample_s;
        }
        if blocked_for_s < p.after_s || self.target.is_some() {
            return false;
        }
        let mut ahead = [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES];
        let n = obstacles.len().min(MAX_OBSTACLES);
        for (a, o) in ahead.iter_mut().zip(&obstacles[..n]) {
            *a = Obstacle {
                centre: o.centre + o.velocity * p.lookahead_s,
                ..*o
            };
        }
        for k in 1..=self.len {
            let cand = self.ring[(self.head + RING - k) % RING];
            let f = arm.frames(&cand);
            if clearance(&f, obstacles) >= p.clear_mm && clearance(&f, &ahead[..n]) >= p.clear_mm {
                self.target = Some((cand, t + p.max_s));
                self.retreats += 1;
                return true;
            }
        }
        false
    }
}
