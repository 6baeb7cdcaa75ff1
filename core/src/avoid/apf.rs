//! The artificial potential field baseline (eq. 32).

use super::AvoidParams;
use crate::types::*;

/// Sum over obstacles within `r_safe` of the repulsive force of eq. 32 at the
/// end-effector `ee`, along the obstacle's radial direction.
pub fn repulsion(ee: Point, obstacles: &[Obstacle], p: &AvoidParams) -> Point {
    let _ = (ee, obstacles, p);
    todo!("eq. 32")
}
