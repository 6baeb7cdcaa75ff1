//! The local rotation coordinate method (eqs. 23-28).

use super::AvoidParams;
use crate::types::*;

/// Deflects the planned end-effector step `dx` (mm, x and y) around the obstacle
/// nearest to the end-effector `ee` inside `r_safe`, heading to `target` (the point
/// `A` being tracked). Returns `dx` unchanged when no obstacle is within `r_safe`.
pub fn deflect(
    dx: Point,
    ee: Point,
    target: Point,
    obstacles: &[Obstacle],
    p: &AvoidParams,
) -> Point {
    let _ = (dx, ee, target, obstacles, p);
    todo!("eqs. 23-28")
}
