//! The polygon that limits one candidate path: its convexity (eq. 21) and the
//! feasibility criterion (eq. 22).

use super::candidate::{Candidate, Influence};
use super::params::{NonConvexPolicy, POLYGON_CAPACITY, PlannerParams};
use crate::geometry;
use crate::types::*;

/// [`evaluate_uncertain`] with every vertex certain.
#[cfg(test)]
pub(super) fn evaluate(
    poly: &[Point],
    oa_mm: f64,
    reach_mm: f64,
    params: &PlannerParams,
) -> Candidate {
    evaluate_uncertain(poly, &[], oa_mm, reach_mm, params)
}

/// Evaluates the polygon `poly` (`O, A', ...`, at most [`POLYGON_CAPACITY`]
/// vertices) limiting one path: a [`Candidate`] with its polygon's fields set (the
/// path's own, `path`, `via`, `via_point` and `length_mm`, are the caller's).
/// `oa_mm` is `|OA'|`, `reach_mm` is `sum l_p`;
/// `radii` (as long as `poly`, or empty: all certain) the 1-sigma radius of each
/// vertex's predicted position, mm.
///
/// Eq. 22: `F_j = L_j - |OA'| - sum l_p + delta + k sigma_F`, feasible when
/// `F_j < 0`; `k` is [`PlannerParams::uncertainty_sigmas`] and `sigma_F` the
/// standard deviation of `L_j - |OA'|` from the radii ([`f_sigma`]).
pub(super) fn evaluate_uncertain(
    poly: &[Point],
    radii: &[f64],
    oa_mm: f64,
    reach_mm: f64,
    params: &PlannerParams,
) -> Candidate {
    let n = poly.len();
    if n < 3 {
        // No obstacle in the polygon: `EMPTY`'s polygon fields (convex, too few
        // vertices, no perimeter, no widening), and feasible.
        return Candidate {
            polygon_len: n,
            feasible: true,
            ..Candidate::EMPTY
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
    let widening_mm = if perimeter.is_some() && params.uncertainty_sigmas > 0.0 {
        params.uncertainty_sigmas * f_sigma(poly, radii, convex)
    } else {
        0.0
    };
    let feasibility = perimeter.map(|l| l - oa_mm - reach_mm + params.delta_mm + widening_mm); // eq. 22
    Candidate {
        polygon_len: n,
        convexity_mm2,
        convex,
        influence,
        perimeter_mm: perimeter,
        feasibility_mm: feasibility,
        feasible: feasibility.is_none_or(|f| f < 0.0),
        widening_mm,
        ..Candidate::EMPTY
    }
}

/// Standard deviation of `L_j - |OA'|` when each vertex `v` of `poly` is off by
/// an isotropic error of per-axis standard deviation `radii[v]` (independent):
/// `sqrt(sum_v |grad_v|^2 r_v^2)`. For a convex polygon the gradient is exact:
/// the unit vectors from both neighbours to the vertex, and for `A'` (vertex 1)
/// also minus the unit vector from `O` (the `|OA'|` term). For a hull perimeter
/// the bounds: moving a vertex by `d` changes the hull's perimeter by at most
/// `2 d`, and `|OA'|` by at most `d`.
fn f_sigma(poly: &[Point], radii: &[f64], convex: bool) -> f64 {
    let n = poly.len();
    if radii.len() != n {
        return 0.0;
    }
    let unit = |a: Point, b: Point| {
        let d = a - b;
        let l = d.norm();
        if l > 0.0 { d / l } else { Point::zeros() }
    };
    let mut var = 0.0;
    for (v, &r) in radii.iter().enumerate() {
        if r == 0.0 {
            continue;
        }
        let g2 = if convex {
            let (prev, next) = (poly[(v + n - 1) % n], poly[(v + 1) % n]);
            let mut g = unit(poly[v], prev) + unit(poly[v], next);
            if v == 1 {
                g -= unit(poly[1], poly[0]);
            }
            g.norm_squared()
        } else if v == 1 {
            9.0
        } else {
            4.0
        };
        var += g2 * r * r;
    }
    var.sqrt()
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
    fn uncertain_vertices_widen_the_safety_distance_by_the_spread_of_f() {
        let p = PlannerParams {
            uncertainty_sigmas: 1.0,
            ..PlannerParams::default()
        };
        // O, A', B': B' 150 mm out from the middle of OA'.
        let tri = [pt(0.0, 0.0), pt(400.0, 0.0), pt(200.0, 150.0)];
        let certain = evaluate_uncertain(&tri, &[0.0; 3], 400.0, 900.0, &p);
        assert_eq!(certain.widening_mm, 0.0);
        assert_eq!(certain, evaluate(&tri, 400.0, 900.0, &p));
        // B' uncertain: F = |A'B'| + |B'O| - ..., gradient = sum of the two unit
        // vectors into B', |g| = 2 cos(half the angle at B').
        let e = evaluate_uncertain(&tri, &[0.0, 0.0, 10.0], 400.0, 900.0, &p);
        let half = (200f64).atan2(150.0);
        assert!(
            (e.widening_mm - 10.0 * 2.0 * half.cos()).abs() < 1e-9,
            "{e:?}"
        );
        let f0 = certain.feasibility_mm.expect("limits");
        assert!((e.feasibility_mm.expect("limits") - f0 - e.widening_mm).abs() < 1e-9);
        // A' uncertain: only the edge to B' remains (the |OA'| term cancels OA').
        let e = evaluate_uncertain(&tri, &[0.0, 4.0, 0.0], 400.0, 900.0, &p);
        assert!((e.widening_mm - 4.0).abs() < 1e-9, "{e:?}");
        // Twice the sigmas, twice the widening; none at 0.
        let two = PlannerParams {
            uncertainty_sigmas: 2.0,
            ..p
        };
        let e2 = evaluate_uncertain(&tri, &[0.0, 4.0, 0.0], 400.0, 900.0, &two);
        assert!((e2.widening_mm - 8.0).abs() < 1e-9);
        let off = PlannerParams {
            uncertainty_sigmas: 0.0,
            ..p
        };
        assert_eq!(
            evaluate_uncertain(&tri, &[0.0, 4.0, 9.0], 400.0, 900.0, &off),
            certain
        );
        // A path feasible when certain turns infeasible when uncertain enough.
        let tight = [pt(0.0, 0.0), pt(400.0, 0.0), pt(200.0, 250.0)];
        let sure = evaluate(&tight, 400.0, 900.0, &p);
        assert!(sure.feasible, "{sure:?}");
        let unsure = evaluate_uncertain(&tight, &[0.0, 30.0, 30.0], 400.0, 900.0, &p);
        assert!(!unsure.feasible, "{unsure:?}");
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
