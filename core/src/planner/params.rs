//! The planner's parameters and sizes, apart from `mod.rs` so that its children
//! (`limit.rs`) can name them without naming the planner.

use crate::types::*;

/// Most vertices of a limiting polygon: `O`, `A'` and every obstacle.
pub const POLYGON_CAPACITY: usize = MAX_OBSTACLES + 2;

/// What a non-convex limiting polygon means for eq. 22 (the paper only shows convex
/// ones).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NonConvexPolicy {
    /// `L_j` is the perimeter of the polygon's convex hull (the taut string around
    /// `O`, `A'` and the obstacles). An obstacle at a reflex vertex adds nothing
    /// beyond the hull, but the polygon still limits the path, so a cluster of
    /// obstacles cannot escape eq. 22 by being slightly concave. Never longer than
    /// the polygon's own perimeter.
    #[default]
    ConvexHull,
    /// A non-convex polygon has no influence: the path is feasible. The literal
    /// reading of "the convex polygons, which have influence on the paths, should
    /// be found out" (section 3.1); optimistic.
    NoInfluence,
}

/// Parameters of the planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerParams {
    /// Eq. 22's estimated safe distance `delta`, mm. Paper: 220.
    pub delta_mm: f64,
    /// Meaning of a non-convex polygon. Default: [`NonConvexPolicy::ConvexHull`].
    pub non_convex: NonConvexPolicy,
    /// Tolerance of the convexity test (eq. 21 and near-zero areas), mm^2. A vertex
    /// whose edges' cross product is above `-tol` is not reflex. Typical: 1e-3.
    pub convexity_tol_mm2: f64,
    /// Refuse to choose a path when `|OA'| > sum l_p` (the grasp point is out of
    /// the arm's reach whatever the obstacles). Default: true.
    pub check_reach: bool,
    /// Eq. 22's `delta` grows by this many standard deviations of `L_j - |OA'|`
    /// computed from the predicted positions' 1-sigma radii (`super::Uncertainty`); 0
    /// ignores them. Default: 1.
    pub uncertainty_sigmas: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            delta_mm: 220.0,
            non_convex: NonConvexPolicy::ConvexHull,
            convexity_tol_mm2: 1e-3,
            check_reach: true,
            uncertainty_sigmas: 1.0,
        }
    }
}
