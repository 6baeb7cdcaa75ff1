//! Task-space control laws that produce the relative step `dX_r` of eq. 2-5:
//! the common method (eq. 5) and the virtual controller (eqs. 7-10).
//!
//! Both laws are defined per paper iteration of period `Delta T`
//! (`iteration_period_s`). A tick of length `dt` scales them so that the closed-loop
//! behaviour in seconds does not depend on the tick rate (see each law).

#[cfg(test)]
mod closed_loop_tests;
pub mod common;
pub mod virtual_controller;

pub use common::CommonParams;
pub use virtual_controller::{VirtualController, VirtualParams, VirtualTerms};

use crate::types::Pose;

/// Which law computes the relative step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlLaw {
    /// Eq. 5: `dX_r = mu (X_obj - X)`.
    Common(CommonParams),
    /// Eqs. 7-10: the adaptive PD-like virtual controller.
    Virtual(VirtualParams),
}

/// A control law with its state (the virtual controller's integral and memory).
#[derive(Debug, Clone)]
pub struct TaskController {
    law: ControlLaw,
    virt: VirtualController,
}

impl TaskController {
    /// A controller for `law`, state zeroed.
    pub fn new(law: ControlLaw) -> Self {
        let vp = match law {
            ControlLaw::Virtual(p) => p,
            ControlLaw::Common(_) => VirtualParams::default(),
        };
        Self {
            law,
            virt: VirtualController::new(vp),
        }
    }

    /// The law in use.
    pub fn law(&self) -> &ControlLaw {
        &self.law
    }

    /// Forgets integral and history (e.g. after a hold).
    pub fn reset(&mut self) {
        self.virt.reset();
    }

    /// The relative task step for one tick of `dt` seconds: `dX_r` (common) or
    /// `dX_v` (virtual). `error = X_obj - X` (mm, mm, rad; attitude already wrapped),
    /// `v_obj` the object's speed in mm/s.
    pub fn step(&mut self, error: &Pose, v_obj: f64, dt: f64) -> Pose {
        match &self.law {
            ControlLaw::Common(p) => p.step(error, dt),
            ControlLaw::Virtual(_) => self.virt.step(error, v_obj, dt),
        }
    }
}
