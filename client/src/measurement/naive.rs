//! The control tick done "the naive way", as a general-purpose linear-algebra
//! library invites: a heap `DMatrix` Jacobian, the damped pseudo-inverse through a
//! full SVD (`DMatrix::svd` + `pseudo_inverse`) and the null-space projector
//! `I - J* J` built as a dense N x N matrix. The task step (the control law, the
//! speed caps, LRCM) is the tracker's own ([`pursuit_core::tracker::task_step`]);
//! everything else (the last-link turn-away, the null-space gradient of eq. 29,
//! the joint limits and the contact guard) is the same math as
//! [`pursuit_core::tracker::Tracker::tick`], step for step, so the two give the same
//! joint step (checked in the tests to 1e-6 rad).
//!
//! The DLS step `J^T (J J^T + lambda I)^-1 dX` (eq. 4) equals
//! `V diag(s / (s^2 + lambda)) U^T dX` for the SVD `J = U S V^T`; the naive tick
//! gets it from `pseudo_inverse` by replacing each singular value `s` by
//! `(s^2 + lambda) / s` first (so `1/s` becomes `s / (s^2 + lambda)`). The adaptive
//! damping uses the SVD's smallest singular value.

use nalgebra::{DMatrix, DVector};
use pursuit_core::arm::{ArmModel, Frames, JointLimits};
use pursuit_core::avoid::{EeAvoidance, Method, PaperParams, last_link, nullspace};
use pursuit_core::control::TaskController;
use pursuit_core::geometry::segment_point_distance;
use pursuit_core::tracker::{Goal, TrackerParams, task_step};
use pursuit_core::types::*;

/// The naive tracker (see the module doc). Allocates on every tick.
#[derive(Debug, Clone)]
pub struct NaiveTracker {
    model: ArmModel,
    limits: JointLimits,
    params: TrackerParams,
    law: TaskController,
}

impl NaiveTracker {
    /// A naive tracker for `model` (used for kinematics and Jacobian alike).
    pub fn new(model: ArmModel, limits: JointLimits, params: TrackerParams) -> Self {
        Self {
            model,
            limits,
            law: TaskController::new(params.law),
            params,
        }
    }

    /// Forgets the control law's state.
    pub fn reset(&mut self) {
        self.law.reset();
    }

    /// One tick: the joint command (as `Tracker::tick(..).command`).
    pub fn tick(&mut self, q: &Joints, goal: &Goal, obstacles: &[Obstacle], dt: f64) -> Joints {
        let p = self.params;
        // The naive tick is the paper's method written the heap way.
        let pp = match p.method {
            Method::Paper(pp) => pp,
            Method::Constrained(_) => PaperParams::default(),
        };
        let frames = self.model.frames(q);
        let (mut dx, _) = task_step(&mut self.law, &p, &frames, goal, obstacles, dt);
        if !matches!(p.ee_avoidance, EeAvoidance::Off) {
            dx.z += last_link::attitude_rate(&frames, obstacles, &p.avoid) * dt;
        }

        // Eq. 1 as a heap matrix, attitude row scaled to mm (see `pursuit_core::dls`).
        let n = self.model.joints();
        let j = naive_jacobian(&frames, n, p.dls.attitude_scale_mm);
        let mut svd = j.clone().svd(true, true);
        let sigma_min = svd.singular_values.min();
        let mut lambda = p.dls.lambda_min;
        if sigma_min < p.dls.epsilon && p.dls.epsilon > 0.0 {
            let r = sigma_min / p.dls.epsilon;
            lambda += p.dls.lambda_max * (1.0 - r * r);
        }
        for s in svd.singular_values.iter_mut() {
            *s = if *s > 0.0 {
                (*s * *s + lambda) / *s
            } else {
                f64::INFINITY
            };
        }
        let j_star = svd
            .pseudo_inverse(0.0)
            .expect("U and V were computed, eps 0 is not negative");
        let dxs = DVector::from_vec(vec![dx.x, dx.y, dx.z * p.dls.attitude_scale_mm]);
        let mut dq = &j_star * dxs;
        if pp.null_space && !obstacles.is_empty() {
            let g = nullspace::gradient(&self.model, &frames, obstacles, &p.avoid) * dt;
            let g = DVector::from_iterator(n, g.iter().take(n).copied());
            let projector = DMatrix::<f64>::identity(n, n) - &j_star * &j;
            dq += projector * g;
        }
        let mut dq_fixed = Joints::zeros();
        for i in 0..n {
            dq_fixed[i] = dq[i];
        }
        let (mut command, _) = self.limits.clamp_step(q, &dq_fixed, dt);
        if pp.contact_margin_mm >= 0.0 && !obstacles.is_empty() {
            let margin = pp.contact_margin_mm;
            let now = link_clearances(&self.model.frames(q), obstacles);
            let mut scale = 1.0;
            for _ in 0..5 {
                let next = link_clearances(&self.model.frames(&command), obstacles);
                let violated = next
                    .iter()
                    .zip(&now)
                    .any(|(nx, nw)| *nx < margin && nx < nw);
                if !violated {
                    break;
                }
                scale *= 0.5;
                command = if scale < 0.06 {
                    self.limits.clamp_step(q, &Joints::zeros(), 0.0).0
                } else {
                    self.limits.clamp_step(q, &(dq_fixed * scale), dt).0
                };
            }
        }
        command
    }
}

/// The 3 x n Jacobian of eq. 1 with its attitude row multiplied by `scale`, on the heap.
fn naive_jacobian(frames: &Frames, n: usize, scale: f64) -> DMatrix<f64> {
    let e = frames.end_effector();
    DMatrix::from_fn(3, n, |r, c| {
        let o = frames.origin(c);
        match r {
            0 => -(e.y - o.y),
            1 => e.x - o.x,
            _ => scale,
        }
    })
}

/// Per obstacle, the smallest link-to-surface distance, mm (a heap vector).
fn link_clearances(frames: &Frames, obstacles: &[Obstacle]) -> Vec<f64> {
    obstacles
        .iter()
        .map(|o| {
            (1..=frames.links())
                .map(|k| {
                    let (a, b) = frames.link(k);
                    segment_point_distance(a, b, o.centre) - o.radius
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}
