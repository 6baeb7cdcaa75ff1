//! Obstacle avoidance: LRCM for the end-effector (eqs. 23-28), the null space of
//! the DLS solution for the arms (eqs. 29-30), and the artificial potential field
//! baseline (eq. 32). Distances are to obstacle centres, mm.
//!
//! How a tick uses them (units):
//! - [`lrcm::deflect`] takes and returns an end-effector step, mm per tick (only its
//!   x and y; the attitude step is untouched).
//! - [`apf::repulsion`] returns a velocity, mm/s: the caller adds
//!   `repulsion(..) * dt` to the x, y of the step.
//! - [`nullspace::gradient`] returns a joint velocity, rad/s: the caller adds
//!   `dls.project_null(&(gradient(..) * dt))` to `dls.solve(&dx)`.
//!
//! All three allocate nothing and return finite numbers for finite inputs (also
//! for `d = 0`, coincident points and zero steps; see each function).

pub mod apf;
pub mod constrained;
pub mod last_link;
pub mod lrcm;
pub mod nullspace;
pub mod paper;
mod params;
mod step;

#[cfg(test)]
mod fig10;

use crate::types::{Joints, Pose};
pub use constrained::{Constrained, ConstrainedParams};
pub use paper::{Paper, PaperParams};
pub use params::{AvoidParams, EeAvoidance, LrcmSide};
pub(crate) use params::{cos_ramp, cross};
pub use step::{MethodOutput, Step};

/// How the arm keeps off the obstacles: one of the registered methods, with its
/// parameters (the scenario's `controller.avoidance`).
///
/// **Adding a method:** write its module (a state struct with `new(params)`,
/// `track` and `hold`, like [`constrained`]), then add one variant here and in
/// [`Avoider`] and one arm in each `match` of this file. Nothing else changes: the
/// tracker, the guidance, the simulator and the daemon call [`Avoider`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// The paper's: LRCM / potential field for the end-effector, the null space for
    /// the arms, the contact guard ([`paper`]).
    Paper(PaperParams),
    /// Ours: every near link-obstacle pair and the joint limits as constraints of a
    /// per-tick QP ([`constrained`]).
    Constrained(ConstrainedParams),
}

impl Default for Method {
    fn default() -> Self {
        Method::Constrained(ConstrainedParams::default())
    }
}

impl Method {
    /// The name used in scenario files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Paper(_) => "paper",
            Method::Constrained(_) => "constrained",
        }
    }

    /// Whether the method moves the arm out of the way while it holds (observation
    /// phase, hold).
    pub fn avoids_while_holding(&self) -> bool {
        match self {
            Method::Paper(_) => false,
            Method::Constrained(_) => true,
        }
    }
}

/// A method with its state: statically dispatched, allocation-free per tick.
#[derive(Debug, Clone)]
pub enum Avoider {
    /// [`Method::Paper`].
    Paper(Paper),
    /// [`Method::Constrained`].
    Constrained(Box<Constrained>),
}

impl Avoider {
    /// The state of `method` (built once; the constrained method's QP storage is
    /// boxed here, never per tick).
    pub fn new(method: Method) -> Self {
        match method {
            Method::Paper(p) => Avoider::Paper(Paper::new(p)),
            Method::Constrained(p) => Avoider::Constrained(Box::new(Constrained::new(p))),
        }
    }

    /// One tracking step for the shaped task step `dx` (mm, mm, rad per tick).
    /// `turn_last_link`: the end-effector shaping is on (the paper's method adds the
    /// last link's turn-away then).
    pub fn track(&mut self, s: &Step<'_>, turn_last_link: bool, dx: Pose) -> MethodOutput {
        match self {
            Avoider::Paper(m) => m.track(s, turn_last_link, dx),
            Avoider::Constrained(m) => m.track(s, dx),
        }
    }

    /// One step towards the posture `target` at `speed` rad/s (the largest joint's),
    /// for a method that avoids while holding; the paper's method holds still.
    pub fn follow(&mut self, s: &Step<'_>, target: &Joints, speed: f64) -> MethodOutput {
        match self {
            Avoider::Paper(_) => {
                MethodOutput::hold(s.limits.clamp_step(s.q, &Joints::zeros(), 0.0).0)
            }
            Avoider::Constrained(m) => m.follow(s, target, speed),
        }
    }

    /// One step that holds `home`: the paper's method holds still at `q`; the
    /// constrained method moves out of an obstacle's way and returns to `home`.
    pub fn hold(&mut self, s: &Step<'_>, home: &Joints) -> MethodOutput {
        match self {
            Avoider::Paper(_) => {
                MethodOutput::hold(s.limits.clamp_step(s.q, &Joints::zeros(), 0.0).0)
            }
            Avoider::Constrained(m) => m.hold(s, home),
        }
    }
}
