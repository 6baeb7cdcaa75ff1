//! The common method (eq. 5): `dX_r = mu (X_obj - X)`, `mu = K Delta T`.

use crate::types::Pose;

/// Parameters of the common method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommonParams {
    /// Gain per paper iteration, dimensionless. Simulation 1: 0.048.
    pub mu: f64,
    /// The paper's iteration period `Delta T`, s. Typical: 0.01.
    pub iteration_period_s: f64,
}

impl Default for CommonParams {
    fn default() -> Self {
        Self {
            mu: 0.048,
            iteration_period_s: 0.01,
        }
    }
}

impl CommonParams {
    /// `dX_r` for a tick of `dt` s.
    pub fn step(&self, error: &Pose, dt: f64) -> Pose {
        let _ = (error, dt);
        todo!("eq. 5")
    }
}
