//! Null-space avoidance for the arms (eqs. 29-30).

use super::AvoidParams;
use crate::arm::{ArmModel, Frames};
use crate::types::*;

/// Eq. 30's weight `k(d)`: 2 inside `d_min`, `cos(pi (d - d_min)/(R_safe - d_min)) + 1`
/// between, 0 beyond `r_safe`.
pub fn weight(d: f64, d_min: f64, r_safe: f64) -> f64 {
    let _ = (d, d_min, r_safe);
    todo!("eq. 30")
}

/// `sum_j k(d_j) k_j grad H_j` of eq. 29: the joint-space gradient that pushes the
/// critical point nearest to each obstacle away from it. Not yet projected: pass
/// the result to [`crate::dls::Dls::project_null`].
pub fn gradient(
    arm: &ArmModel,
    frames: &Frames,
    obstacles: &[Obstacle],
    p: &AvoidParams,
) -> Joints {
    let _ = (arm, frames, obstacles, p);
    todo!("eq. 29")
}
