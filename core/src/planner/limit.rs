//! The polygon that limits one candidate path: its convexity (eq. 21) and the
//! feasibility criterion (eq. 22).

use super::{NonConvexPolicy, POLYGON_CAPACITY, PlannerParams};
use crate::geometry;
use crate::types::*;

/// How a candidate's polygon was used in eq. 22.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Influence {
    /// The polygon is convex (eq. 21): `L_j` is its perimeter.
    Polygon,
    /// The polygon is not convex and [`NonConvexPolicy::ConvexHull`] applies: `L_j`
    /// is the perimeter of its convex hull.
    ConvexHull,
    /// Fewer than 3 vertices (`O`, `A'` and no obstacle): no influence, feasible.
    TooFewVertices,
    /// The polygon is not convex and [`NonConvexPolicy::NoInfluence`] applies: no
    /// influence, feasible.
    NonConvexIgnored,
}

impl Influence {
    /// Whether eq. 22 was evaluated (the polygon limits the path).
    pub fn limits(self) -> bool {
        matches!(self, Self::Polygon | Self::ConvexHull)
    }
}

/// Eqs. 21-22 for one polygon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Evaluation {
    pub polygon_len: usize,
    pub convexity_mm2: f64,
    pub convex: bool,
    pub influence: Influence,
    pub perimeter_mm: Option<f64>,
    pub feasibility_mm: Option<f64>,
    pub feasible: bool,
}

/// Evaluates the polygon `poly` (`O, A', ...`, at most [`POLYGON_CAPACITY`]
/// vertices) limiting one path. `oa_mm` is `|OA'|`, `reach_mm` is `sum l_p`.
///
/// Eq. 22: `F_j = L_j - |OA'| - sum l_p + delta`, feasible when `F_j < 0`.
pub(super) fn evaluate(
    poly: &[Point],
    oa_mm: f64,
    reach_mm: f64,
    params: &PlannerParams,
) -> Evaluation {
    let n = poly.len();
    if n < 3 {
        return Evaluation {
            polygon_len: n,
            convexity_mm2: 0.0,
            convex: true,
            influence: Influence::TooFewVertices,
            perimeter_mm: None,
            feasibility_mm: None,
            feasible: true,
        };
    }
    let convexity_mm2 = geometry::convexity(poly); // eq. 21
    let convex = geometry::is_convex(poly, params.convexity_tol_mm2);
    let (influence, perimeter) = if convex {
        (Influence::Polygon, Some(geometry::perimeter(poly)))
    } else {
        match params.non_convex {
            NonConvexPolicy::ConvexHull => (Influence::ConvexHull, Some(hull_perimeter(poly))),
            NonConvexPolicy::NoInfluence => (Influence::NonConvexIgnored, None),
        }
    };
    let feasibility = perimeter.map(|l| l - oa_mm - reach_mm + params.delta_mm); // eq. 22
    Evaluation {
        polygon_len: n,
        convexity_mm2,
        convex,
        influence,
        perimeter_mm: perimeter,
        feasibility_mm: feasibility,
        feasible: feasibility.is_none_or(|f| f < 0.0),
    }
}

/// Perimeter of the convex hull of `poly`, mm, computed in stack buffers.
fn hull_perimeter(poly: &[Point]) -> f64 {
    let mut work = [Point::zeros(); POLYGON_CAPACITY];
    let mut hull = [Point::zeros(); POLYGON_CAPACITY + 1];
    let work = &mut work[..poly.len()];
    work.copy_from_slice(poly);
    let count = geometry::convex_hull(work, &mut hull)
        .expect("the hull buffer holds POLYGON_CAPACITY + 1 >= poly.len() + 1 points");
    geometry::perimeter(&hull[..count])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn convex_triangle_uses_its_perimeter() {
        let p = PlannerParams::default();
        let tri = [pt(0.0, 0.0), pt(400.0, 0.0), pt(200.0, 150.0)];
        let e = evaluate(&tri, 400.0, 900.0, &p);
        assert_eq!(e.influence, Influence::Polygon);
        let l = 400.0 + 2.0 * 250.0;
        assert!((e.perimeter_mm.expect("limits") - l).abs() < 1e-9);
        let f = l - 400.0 - 900.0 + p.delta_mm;
        assert!((e.feasibility_mm.expect("limits") - f).abs() < 1e-9);
        assert_eq!(e.feasible, f < 0.0);
        // A longer detour (taller triangle) becomes infeasible.
        let tall = [pt(0.0, 0.0), pt(400.0, 0.0), pt(200.0, 600.0)];
        let e = evaluate(&tall, 400.0, 900.0, &p);
        assert!(!e.feasible);
        assert!(e.feasibility_mm.expect("limits") >= 0.0);
    }

    #[test]
    fn non_convex_policies() {
        // O, A', then a vertex pulled inwards: reflex.
        let poly = [
            pt(0.0, 0.0),
            pt(400.0, 0.0),
            pt(300.0, 300.0),
            pt(200.0, 100.0),
            pt(100.0, 300.0),
        ];
        let hull = PlannerParams::default();
        let e = evaluate(&poly, 400.0, 900.0, &hull);
        assert!(!e.convex);
        assert!(e.convexity_mm2 < 0.0);
        assert_eq!(e.influence, Influence::ConvexHull);
        let l = 400.0 + 2.0 * (100f64.powi(2) + 300f64.powi(2)).sqrt() + 200.0;
        assert!((e.perimeter_mm.expect("hull") - l).abs() < 1e-9);
        assert!(e.perimeter_mm.expect("hull") < geometry::perimeter(&poly));
        let ignore = PlannerParams {
            non_convex: NonConvexPolicy::NoInfluence,
            ..PlannerParams::default()
        };
        let e = evaluate(&poly, 400.0, 900.0, &ignore);
        assert_eq!(e.influence, Influence::NonConvexIgnored);
        assert!(e.feasible && e.feasibility_mm.is_none());
    }

    #[test]
    fn two_vertices_have_no_influence() {
        let e = evaluate(
            &[pt(0.0, 0.0), pt(400.0, 0.0)],
            400.0,
            900.0,
            &PlannerParams::default(),
        );
        assert_eq!(e.influence, Influence::TooFewVertices);
        assert!(e.feasible);
        assert!(!e.influence.limits());
    }
}
