//! What an avoidance method gets for one tick and what it makes of it.

use super::AvoidParams;
use crate::arm::{ArmModel, Frames, JointLimits};
use crate::dls::DlsParams;
use crate::types::{Jacobian, Joints, Obstacle};

/// What a method needs for one tick. Everything in the controller's model; `dt` in s.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// The arm's kinematics (critical points, point Jacobians).
    pub model: &'a ArmModel,
    /// Its frames at `q`.
    pub frames: &'a Frames,
    /// The task Jacobian at `q` (from the Jacobian model).
    pub jacobian: &'a Jacobian,
    /// Measured joints, rad.
    pub q: &'a Joints,
    /// Joint limits.
    pub limits: &'a JointLimits,
    /// DLS parameters (attitude scale, damping).
    pub dls: &'a DlsParams,
    /// Avoidance parameters shared by the methods (Table 4).
    pub avoid: &'a AvoidParams,
    /// The obstacles (estimated centres, radii, velocities).
    pub obstacles: &'a [Obstacle],
    /// Tick length, s.
    pub dt: f64,
}

/// What a method made of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodOutput {
    /// The joint command, rad (within the limits, finite).
    pub command: Joints,
    /// A limit (or a joint bound of the QP) cut the step.
    pub clamped: bool,
    /// DLS damping used, mm^2 (0 when none).
    pub lambda: f64,
    /// The constraints hold the end-effector back from the asked motion this tick.
    pub blocked_now: bool,
    /// Pair constraints active at the solution.
    pub active_pairs: usize,
    /// Pairs constrained.
    pub pairs: usize,
    /// The pairs could not all be met and were relaxed.
    pub relaxed: bool,
    /// The guard for link 1 turned joint 1 out of a closing way this tick
    /// (`constrained::base_guard`; always false for the paper's method).
    pub escaping: bool,
}

impl MethodOutput {
    /// A tick that commands `command` and reports nothing else.
    pub fn hold(command: Joints) -> Self {
        Self {
            command,
            clamped: false,
            lambda: 0.0,
            blocked_now: false,
            active_pairs: 0,
            pairs: 0,
            relaxed: false,
            escaping: false,
        }
    }
}
