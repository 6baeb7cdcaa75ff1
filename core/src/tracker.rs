//! One control tick (the tracking part of Fig. 8): task-space law, feedforward,
//! end-effector avoidance, DLS, null-space avoidance, joint limits.
//!
//! ```text
//! e      = X_goal - X                         (attitude wrapped)
//! dX     = law(e, |v_goal|, dt) + v_goal dt   (eqs. 2-5 or 7-10)
//! dX_xy  = LRCM(dX_xy)  or  dX_xy + F_apf dt  (eqs. 23-28 / 32)
//! dTheta = J* dX + (I - J* J) g dt            (eqs. 4, 29-30)
//! Theta  = clamp(Theta + dTheta)              (eq. 6, joint and speed limits)
//! ```
//!
//! [`Tracker::tick`] allocates nothing and reads no clock: `dt` comes in.

use crate::arm::{ArmModel, JointLimits};
use crate::avoid::{AvoidParams, EeAvoidance, apf, lrcm, nullspace};
use crate::control::{ControlLaw, TaskController};
use crate::dls::{Dls, DlsParams};
use crate::types::*;

/// Everything that shapes a tick, with the paper's values by default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerParams {
    /// Task-space law (default: the virtual controller, Table 5).
    pub law: ControlLaw,
    /// Damped least squares.
    pub dls: DlsParams,
    /// Avoidance parameters (Table 4).
    pub avoid: AvoidParams,
    /// End-effector avoidance method.
    pub ee_avoidance: EeAvoidance,
    /// Null-space avoidance for the arms (eq. 29) on or off.
    pub null_space: bool,
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self {
            law: ControlLaw::Virtual(crate::control::VirtualParams::table5()),
            dls: DlsParams::default(),
            avoid: AvoidParams::default(),
            ee_avoidance: EeAvoidance::Lrcm,
            null_space: true,
        }
    }
}

/// Where the end-effector should go this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Target pose `X_obj` (mm, mm, rad).
    pub pose: Pose,
    /// Target velocity (mm/s, mm/s, rad/s): the feedforward `dX_obj / dt`.
    pub velocity: Pose,
}

/// What one tick computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// Joint command, rad (within limits, finite).
    pub command: Joints,
    /// Commanded joint velocity `(command - q) / dt`, rad/s.
    pub velocity: Joints,
    /// End-effector pose before the step (controller's model).
    pub pose: Pose,
    /// `X_goal - X` before the step.
    pub error: Pose,
    /// Whether a joint or speed limit cut the step.
    pub clamped: bool,
    /// DLS damping used, mm^2.
    pub lambda: f64,
}

/// The per-tick controller: a pure struct; the daemon's adapter owns ports and safety.
#[derive(Debug, Clone)]
pub struct Tracker {
    model: ArmModel,
    limits: JointLimits,
    params: TrackerParams,
    law: TaskController,
}

impl Tracker {
    /// A tracker for an arm `model` (the controller's link lengths) and its limits.
    pub fn new(model: ArmModel, limits: JointLimits, params: TrackerParams) -> Self {
        Self {
            model,
            limits,
            law: TaskController::new(params.law),
            params,
        }
    }

    /// The controller's arm model.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The joint limits in force.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The parameters in force.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// Forgets the control law's state (after a hold, or a new goal).
    pub fn reset(&mut self) {
        self.law.reset();
    }

    /// A command that holds `q` (clamped into the limits).
    pub fn hold(&self, q: &Joints) -> Joints {
        self.limits.clamp_step(q, &Joints::zeros(), 0.0).0
    }

    /// One tick from measured joints `q` towards `goal`, avoiding `obstacles`.
    pub fn tick(&mut self, q: &Joints, goal: &Goal, obstacles: &[Obstacle], dt: f64) -> TickOutput {
        let frames = self.model.frames(q);
        let pose = frames.pose();
        let mut error = goal.pose - pose;
        error.z = wrap_angle(error.z);
        let speed = goal.velocity.xy().norm();
        let mut dx = self.law.step(&error, speed, dt) + goal.velocity * dt;

        let ee = frames.end_effector();
        match self.params.ee_avoidance {
            EeAvoidance::Lrcm => {
                let d = lrcm::deflect(dx.xy(), ee, goal.pose.xy(), obstacles, &self.params.avoid);
                dx.x = d.x;
                dx.y = d.y;
            }
            EeAvoidance::Apf => {
                let f = apf::repulsion(ee, obstacles, &self.params.avoid) * dt;
                dx.x += f.x;
                dx.y += f.y;
            }
            EeAvoidance::Off => {}
        }

        let j = self.model.jacobian(&frames);
        let dls = Dls::new(&j, &self.params.dls);
        let mut dq = dls.solve(&dx);
        if self.params.null_space && !obstacles.is_empty() {
            let g = nullspace::gradient(&self.model, &frames, obstacles, &self.params.avoid) * dt;
            dq += dls.project_null(&g);
        }
        let (command, clamped) = self.limits.clamp_step(q, &dq, dt);
        let velocity = if dt > 0.0 {
            (command - q) / dt
        } else {
            Joints::zeros()
        };
        TickOutput {
            command,
            velocity,
            pose,
            error,
            clamped,
            lambda: dls.lambda(),
        }
    }
}
