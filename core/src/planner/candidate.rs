//! One candidate path (Fig. 6) and how its limiting polygon entered eq. 22; the
//! polygon's fields are filled by `limit.rs`, the path's by the planner.

use crate::types::*;
use std::fmt;

/// How a candidate's polygon was used in eq. 22.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Influence {
    /// The polygon is convex (eq. 21): `L_j` is its perimeter.
    Polygon,
    /// The polygon is not convex and `NonConvexPolicy::ConvexHull` applies: `L_j`
    /// is the perimeter of its convex hull.
    ConvexHull,
    /// Fewer than 3 vertices (`O`, `A'` and no obstacle): no influence, feasible.
    TooFewVertices,
    /// The polygon is not convex and `NonConvexPolicy::NoInfluence` applies: no
    /// influence, feasible.
    NonConvexIgnored,
}

impl Influence {
    /// Whether eq. 22 was evaluated (the polygon limits the path).
    pub fn limits(self) -> bool {
        matches!(self, Self::Polygon | Self::ConvexHull)
    }
}

/// A candidate path's number, `1` for `C1` (direct), `k + 1` for the path via the
/// `k`-th swept obstacle. Displays as `C1`, `C2`, ...
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PathId(pub usize);

impl fmt::Display for PathId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "C{}", self.0)
    }
}

/// One candidate path and its feasibility.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// `C1`, `C2`, ...
    pub path: PathId,
    /// Index into the input obstacles of the via point (`None` for `C1`).
    pub via: Option<usize>,
    /// Via point `B'` (predicted), mm; `None` for `C1`.
    pub via_point: Option<Point>,
    /// Vertices of the limiting polygon (`O`, `A'` and the later swept obstacles).
    pub polygon_len: usize,
    /// Eq. 21's `P_j` of the polygon oriented counter-clockwise, mm^2 (0: convex).
    pub convexity_mm2: f64,
    /// Whether the polygon is convex (eq. 21 plus turning check; true below 3
    /// vertices).
    pub convex: bool,
    /// How the polygon entered eq. 22.
    pub influence: Influence,
    /// `L_j`, the perimeter used in eq. 22 (the polygon's or its hull's), mm; `None`
    /// when the polygon has no influence.
    pub perimeter_mm: Option<f64>,
    /// `F_j` of eq. 22, mm; `None` when the polygon has no influence.
    pub feasibility_mm: Option<f64>,
    /// `F_j < 0`, or no influence.
    pub feasible: bool,
    /// How much the predictions' uncertainty added to `delta` in `F_j`, mm.
    pub widening_mm: f64,
    /// Path length `|O_n B'| + |B' A'|` (`|O_n A'|` for `C1`), mm.
    pub length_mm: f64,
}

impl Candidate {
    pub(super) const EMPTY: Self = Self {
        path: PathId(0),
        via: None,
        via_point: None,
        polygon_len: 0,
        convexity_mm2: 0.0,
        convex: true,
        influence: Influence::TooFewVertices,
        perimeter_mm: None,
        feasibility_mm: None,
        feasible: false,
        widening_mm: 0.0,
        length_mm: 0.0,
    };
}
