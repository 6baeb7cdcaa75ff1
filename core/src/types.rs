//! Shared fixed-size types. Everything is stack-allocated; arms with fewer than
//! [`MAX_JOINTS`] joints leave the trailing entries at zero.

use nalgebra::{SMatrix, SVector, Vector2, Vector3};

/// Most joints an arm may have.
pub const MAX_JOINTS: usize = 12;
/// Fewest joints an arm may have (a planar arm needs 3 for position + attitude).
pub const MIN_JOINTS: usize = 3;
/// Critical points per link (Fig. 7a: five per arm).
pub const CRITICAL_POINTS_PER_LINK: usize = 5;
/// Most obstacles a scene may have and the algorithm tracks at once: the one limit.
/// The scenario check refuses more; the IPC `Observation` and `GroundTruth` carry
/// exactly this many (`pursuit_interface::MAX_OBSERVED_OBSTACLES`, pinned equal by
/// compile-time assertions in `pursuitd` and `sim-plant`).
pub const MAX_OBSTACLES: usize = 32;

/// A point in the plane, mm.
pub type Point = Vector2<f64>;
/// End-effector or object pose `(x mm, y mm, Psi rad)` (the paper's `X`).
pub type Pose = Vector3<f64>;
/// Joint vector, rad (entries past the arm's joint count are zero).
pub type Joints = SVector<f64, MAX_JOINTS>;
/// The 3 x N task Jacobian (columns past the joint count are zero).
pub type Jacobian = SMatrix<f64, 3, MAX_JOINTS>;
/// The 2 x N Jacobian of a point on the arm (critical point).
pub type PointJacobian = SMatrix<f64, 2, MAX_JOINTS>;

/// A circular obstacle as the algorithm sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Centre, mm.
    pub centre: Point,
    /// Radius, mm.
    pub radius: f64,
    /// Velocity of the centre, mm/s (zero if unknown).
    pub velocity: Point,
}

impl Obstacle {
    /// A still obstacle.
    pub fn still(centre: Point, radius: f64) -> Self {
        Self {
            centre,
            radius,
            velocity: Point::zeros(),
        }
    }
}

/// Wraps an angle to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r <= -std::f64::consts::PI {
        r += two_pi;
    } else if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_range() {
        for k in -20..20 {
            let a = k as f64 * 0.7;
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI - 1e-12 && w <= std::f64::consts::PI + 1e-12);
            assert!(
                ((a - w) / std::f64::consts::TAU).round() * std::f64::consts::TAU - (a - w) < 1e-9
            );
        }
    }
}
