//! The paper's avoidance (section 3.2), as `pursuit reproduce` runs it: the
//! end-effector step already shaped by LRCM or the potential field (eqs. 23-28, 32;
//! done by the tracker for every method), our last-link turn-away, the DLS step
//! (eq. 4), the null-space push of the arms (eqs. 29-30), the joint limits (clamped
//! per joint, eq. 6) and our contact guard.
//!
//! Avoidance here is a weighted wish: the null space and the turn-away push links
//! away, and the guard halves a step that would bring a link within
//! [`PaperParams::contact_margin_mm`] of an obstacle, closer than it is. An obstacle
//! that drives at a still or a blocked arm is not avoided; see
//! [`super::constrained`] for the method that makes it a constraint.

use super::{MethodOutput, Step, last_link, nullspace};
use crate::dls::Dls;
use crate::types::*;

/// Parameters of the paper's method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperParams {
    /// Null-space avoidance for the arms (eq. 29) on or off.
    pub null_space: bool,
    /// Contact guard (ours, not the paper's): a step that would bring a link within
    /// this distance of an obstacle's surface, closer than it is now, is halved
    /// until it does not (at most [`GUARD_HALVINGS`] times, then the arm holds), mm.
    /// Negative turns it off. Typical: 3.
    pub contact_margin_mm: f64,
}

impl Default for PaperParams {
    fn default() -> Self {
        Self {
            null_space: true,
            contact_margin_mm: 3.0,
        }
    }
}

/// Halvings of a step the contact guard tries before it holds.
pub const GUARD_HALVINGS: usize = 5;
/// Below this fraction of the planned step the contact guard holds instead.
pub const GUARD_MIN_SCALE: f64 = 0.06;

/// The paper's method (stateless).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Paper {
    params: PaperParams,
}

impl Paper {
    /// The method with `params`.
    pub fn new(params: PaperParams) -> Self {
        Self { params }
    }

    /// One tracking step for the shaped task step `dx` (mm, mm, rad per tick);
    /// `turn_last_link` adds the last link's turn-away to its attitude step.
    pub fn track(&self, s: &Step<'_>, turn_last_link: bool, mut dx: Pose) -> MethodOutput {
        let (q, dt, obstacles, avoid) = (s.q, s.dt, s.obstacles, s.avoid);
        if turn_last_link {
            dx.z += last_link::attitude_rate(s.frames, obstacles, avoid) * dt;
        }
        let dls = Dls::new(s.jacobian, s.dls);
        let mut dq = dls.solve(&dx);
        if self.params.null_space && !obstacles.is_empty() {
            let g = nullspace::gradient(s.model, s.frames, obstacles, avoid) * dt;
            dq += dls.project_null(&g);
        }
        let (mut command, mut clamped) = s.limits.clamp_step(q, &dq, dt);
        if self.params.contact_margin_mm >= 0.0 && !obstacles.is_empty() {
            let margin = self.params.contact_margin_mm;
            let now = link_clearances(s.frames, obstacles);
            // No point of the arm moves further than sum |dq_i| * reach in a step:
            // obstacles farther than that from every link cannot be reached, and
            // then the step needs no check at all.
            let reach = s.model.reach();
            let may_touch = |cmd: &Joints| {
                let travel = (cmd - q).abs().sum() * reach;
                now[..obstacles.len().min(MAX_OBSTACLES)]
                    .iter()
                    .any(|c| c - travel < margin)
            };
            let mut scale = 1.0;
            for _ in 0..GUARD_HALVINGS {
                if !may_touch(&command) {
                    break;
                }
                let next = link_clearances(&s.model.frames(&command), obstacles);
                if !guard_violated(&now, &next, obstacles.len(), margin) {
                    break;
                }
                scale *= 0.5;
                clamped = true;
                command = if scale < GUARD_MIN_SCALE {
                    s.limits.clamp_step(q, &Joints::zeros(), 0.0).0
                } else {
                    s.limits.clamp_step(q, &(dq * scale), dt).0
                };
            }
        }
        MethodOutput {
            command,
            clamped,
            lambda: dls.lambda(),
            ..MethodOutput::hold(command)
        }
    }
}

/// Per obstacle, the smallest distance from any link to its surface, mm.
fn link_clearances(frames: &crate::arm::Frames, obstacles: &[Obstacle]) -> [f64; MAX_OBSTACLES] {
    let mut out = [f64::INFINITY; MAX_OBSTACLES];
    for (slot, o) in out.iter_mut().zip(obstacles) {
        for k in 1..=frames.links() {
            let (a, b) = frames.link(k);
            *slot = slot.min(crate::geometry::segment_point_distance(a, b, o.centre) - o.radius);
        }
    }
    out
}

/// A step violates the contact guard when it brings some link within `margin` of
/// an obstacle's surface and closer than before.
fn guard_violated(
    now: &[f64; MAX_OBSTACLES],
    next: &[f64; MAX_OBSTACLES],
    n: usize,
    margin: f64,
) -> bool {
    (0..n.min(MAX_OBSTACLES)).any(|j| next[j] < margin && next[j] < now[j])
}
