//! Plane geometry: point in polygon (Hormann & Agathos 2001, used by eq. 11),
//! orientation, convexity (eq. 21), perimeter, convex hull, distances.
//!
//! Polygons are slices of vertices, closed implicitly (the last vertex joins the
//! first). They may be self-intersecting. Coordinates are mm, so areas and cross
//! products are mm^2. Nothing here allocates.

use crate::types::Point;
use thiserror::Error;

/// Why a geometry routine refused its arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum GeometryError {
    /// The output buffer given to [`convex_hull`] is shorter than `points + 1`.
    #[error("convex hull of {points} points needs an output buffer of {needed}, got {got}")]
    HullBufferTooSmall {
        points: usize,
        needed: usize,
        got: usize,
    },
}

/// Where a point lies relative to a (possibly self-intersecting) polygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// Exactly on an edge or a vertex (the winding number is not defined there).
    Boundary,
    /// Off the boundary, with this winding number (positive for counter-clockwise
    /// loops around the point).
    Winding(i32),
}

/// `a x b`, the z component of the 3-D cross product, mm^2.
#[inline]
pub fn cross(a: Point, b: Point) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Locates `r` with the winding-number algorithm of Hormann & Agathos, "The point
/// in polygon problem for arbitrary polygons" (2001), Algorithm 7, including its
/// boundary tests.
///
/// A ray from `r` towards `+x` is crossed by the edges; crossings are counted with
/// the half-open rule `(P_i.y < r.y) != (P_{i+1}.y < r.y)`, upward crossings right
/// of `r` count +1, downward ones -1. Edges with one end on each side of `r.x` are
/// decided by the sign of the determinant (which side of the edge `r` is on). The
/// comparisons are exact: a point is [`Location::Boundary`] only if it lies exactly
/// on a vertex, on a horizontal edge, or the determinant is exactly 0.
///
/// An empty polygon gives `Winding(0)`; a one-vertex polygon is `Boundary` only at
/// that vertex.
pub fn locate(r: Point, poly: &[Point]) -> Location {
    let n = poly.len();
    let mut w = 0i32;
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        if q.y == r.y {
            if q.x == r.x {
                return Location::Boundary; // on a vertex
            }
            if p.y == r.y && ((q.x > r.x) == (p.x < r.x)) {
                return Location::Boundary; // on a horizontal edge
            }
        }
        if (p.y < r.y) != (q.y < r.y) {
            let up = q.y > p.y;
            let step = if up { 1 } else { -1 };
            if p.x >= r.x {
                if q.x > r.x {
                    w += step; // both ends right of r: a full crossing
                } else {
                    let det = (p.x - r.x) * (q.y - r.y) - (q.x - r.x) * (p.y - r.y);
                    if det == 0.0 {
                        return Location::Boundary;
                    }
                    if (det > 0.0) == up {
                        w += step;
                    }
                }
            } else if q.x > r.x {
                let det = (p.x - r.x) * (q.y - r.y) - (q.x - r.x) * (p.y - r.y);
                if det == 0.0 {
                    return Location::Boundary;
                }
                if (det > 0.0) == up {
                    w += step;
                }
            }
        }
    }
    Location::Winding(w)
}

/// Winding number of `poly` around `p` (Hormann & Agathos 2001; see [`locate`]).
///
/// **Boundary:** on the boundary the winding number is undefined; this returns 0
/// there. Use [`locate`] to tell a boundary point from an outside one.
pub fn winding_number(p: Point, poly: &[Point]) -> i32 {
    match locate(p, poly) {
        Location::Boundary => 0,
        Location::Winding(w) => w,
    }
}

/// Point in polygon with the nonzero rule (eq. 11): inside when the winding number
/// is not 0, so the overlap of a self-intersecting polygon (winding 2) is inside.
///
/// **Boundary:** points exactly on an edge or vertex count as inside (the polygon is
/// a closed set). In the planner this errs on the side of considering an obstacle.
pub fn point_in_polygon(p: Point, poly: &[Point]) -> bool {
    match locate(p, poly) {
        Location::Boundary => true,
        Location::Winding(w) => w != 0,
    }
}

/// Signed area (shoelace), mm^2: positive when the vertices run counter-clockwise.
/// For a self-intersecting polygon it is the sum of the regions' areas weighted by
/// their winding numbers (a symmetric bowtie gives 0). Fewer than 3 vertices: 0.
pub fn signed_area(poly: &[Point]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    // Relative to the first vertex: the same value, less cancellation far from 0.
    let o = poly[0];
    let mut s = 0.0;
    for i in 1..n - 1 {
        s += cross(poly[i] - o, poly[i + 1] - o);
    }
    0.5 * s
}

/// Perimeter of the closed polygon, mm (a 2-vertex polygon is traversed there and
/// back; fewer than 2 vertices: 0).
pub fn perimeter(poly: &[Point]) -> f64 {
    let n = poly.len();
    if n < 2 {
        return 0.0;
    }
    (0..n).map(|i| (poly[(i + 1) % n] - poly[i]).norm()).sum()
}

/// Orientation sign used by eq. 21: +1 for counter-clockwise (or zero) area, -1 for
/// clockwise.
fn orientation(poly: &[Point]) -> f64 {
    if signed_area(poly) < 0.0 { -1.0 } else { 1.0 }
}

/// Eq. 21: `P = sum_k min(b_k x b_{k+1}, 0)`, mm^2, with `b_k = V_{k+1} - V_k` the
/// edges taken cyclically, after orienting the polygon counter-clockwise by the
/// sign of its area (READING.md: with clockwise vertices a convex polygon would give
/// a negative sum). 0 for a convex polygon in either orientation, negative when a
/// vertex is reflex. Fewer than 3 vertices: 0.
///
/// Eq. 21 is a local test: a star polygon whose turns all go the same way (the
/// pentagram) also gives 0. [`is_convex`] adds the global check.
pub fn convexity(poly: &[Point]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let s = orientation(poly);
    let mut p = 0.0;
    for k in 0..n {
        let b0 = poly[(k + 1) % n] - poly[k];
        let b1 = poly[(k + 2) % n] - poly[(k + 1) % n];
        p += (s * cross(b0, b1)).min(0.0);
    }
    p
}

/// Whether the polygon is convex: eq. 21 gives `P >= -tol_mm2` **and** the edges
/// turn once around (total turning `2 pi`, which rules out star polygons such as
/// the pentagram whose turns are all convex). Zero-length edges are skipped.
///
/// Degenerate cases: fewer than 3 vertices, or `|area| <= tol_mm2` (all vertices
/// nearly collinear), count as convex when eq. 21 passes: such a polygon is a
/// segment traversed there and back, and its convex hull is itself.
/// `tol_mm2` is in mm^2; `1e-3` suits mm-scale coordinates.
pub fn is_convex(poly: &[Point], tol_mm2: f64) -> bool {
    let n = poly.len();
    if n < 3 {
        return true;
    }
    if convexity(poly) < -tol_mm2 {
        return false;
    }
    let area = signed_area(poly);
    if area.abs() <= tol_mm2 {
        return true;
    }
    let s = if area < 0.0 { -1.0 } else { 1.0 };
    // Total turning of the non-zero edges, counter-clockwise positive.
    let edge = |k: usize| poly[(k + 1) % n] - poly[k];
    let Some(last) = (0..n).rev().map(edge).find(|e| e.norm_squared() > 0.0) else {
        return true;
    };
    let mut prev = last;
    let mut total = 0.0;
    for k in 0..n {
        let e = edge(k);
        if e.norm_squared() == 0.0 {
            continue;
        }
        total += (s * cross(prev, e)).atan2(prev.dot(&e));
        prev = e;
    }
    (total - std::f64::consts::TAU).abs() < std::f64::consts::PI
}

/// Convex hull by Andrew's monotone chain, without allocation.
///
/// `points` is sorted (by x, then y) and de-duplicated **in place**: after the call
/// its order is changed. The hull is written to `hull[..count]` counter-clockwise,
/// starting at the lowest-x (then lowest-y) point, without collinear points;
/// `count` is returned. Fewer than 3 distinct points give those points (0, 1 or 2).
/// `hull` must hold at least `points.len() + 1` points (the chain needs one spare).
/// Inputs should be finite; non-finite ones give an unspecified (but memory-safe)
/// result.
pub fn convex_hull(points: &mut [Point], hull: &mut [Point]) -> Result<usize, GeometryError> {
    let needed = points.len() + 1;
    if hull.len() < needed {
        return Err(GeometryError::HullBufferTooSmall {
            points: points.len(),
            needed,
            got: hull.len(),
        });
    }
    points.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    // De-duplicate exact repeats in place.
    let mut m = 0;
    for i in 0..points.len() {
        if m == 0 || points[i] != points[m - 1] {
            points[m] = points[i];
            m += 1;
        }
    }
    let pts = &points[..m];
    if m < 3 {
        hull[..m].copy_from_slice(pts);
        return Ok(m);
    }
    let turn = |o: Point, a: Point, b: Point| cross(a - o, b - o);
    let mut k = 0;
    for &p in pts {
        while k >= 2 && turn(hull[k - 2], hull[k - 1], p) <= 0.0 {
            k -= 1;
        }
        hull[k] = p;
        k += 1;
    }
    let lower = k + 1;
    for &p in pts[..m - 1].iter().rev() {
        while k >= lower && turn(hull[k - 2], hull[k - 1], p) <= 0.0 {
            k -= 1;
        }
        hull[k] = p;
        k += 1;
    }
    Ok(k - 1) // the last point repeats the first
}

/// Distance from `p` to the segment `a b`, mm (to `a` if the segment is a point).
pub fn segment_point_distance(a: Point, b: Point, p: Point) -> f64 {
    (p - nearest_on_segment(a, b, p).1).norm()
}

/// The point of the segment `a b` nearest to `p`: its parameter `t` in `[0, 1]`
/// (`a + t (b - a)`) and the point itself (`a` if the segment is a point).
pub fn nearest_on_segment(a: Point, b: Point, p: Point) -> (f64, Point) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return (0.0, a);
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    (t, a + t * ab)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pt(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    fn square() -> [Point; 4] {
        [pt(0.0, 0.0), pt(10.0, 0.0), pt(10.0, 10.0), pt(0.0, 10.0)]
    }

    fn reversed<const N: usize>(mut p: [Point; N]) -> [Point; N] {
        p.reverse();
        p
    }

    /// L-shape, counter-clockwise, reflex vertex at (5, 5).
    fn l_shape() -> [Point; 6] {
        [
            pt(0.0, 0.0),
            pt(10.0, 0.0),
            pt(10.0, 5.0),
            pt(5.0, 5.0),
            pt(5.0, 10.0),
            pt(0.0, 10.0),
        ]
    }

    fn pentagram() -> [Point; 5] {
        // Every second vertex of a regular pentagon: the star {5/2}.
        core::array::from_fn(|i| {
            let a = std::f64::consts::FRAC_PI_2 + (2 * i) as f64 * std::f64::consts::TAU / 5.0;
            pt(100.0 * a.cos(), 100.0 * a.sin())
        })
    }

    #[test]
    fn square_winding_and_orientation() {
        let sq = square();
        assert_eq!(winding_number(pt(5.0, 5.0), &sq), 1);
        assert_eq!(winding_number(pt(5.0, 5.0), &reversed(sq)), -1);
        assert_eq!(winding_number(pt(15.0, 5.0), &sq), 0);
        assert_eq!(winding_number(pt(-1.0, 5.0), &sq), 0);
        assert_eq!(winding_number(pt(5.0, 11.0), &sq), 0);
        assert!(point_in_polygon(pt(5.0, 5.0), &sq));
        assert!(point_in_polygon(pt(5.0, 5.0), &reversed(sq)));
        assert!(!point_in_polygon(pt(10.5, 5.0), &sq));
        // A point level with a vertex but outside: the half-open rule must not
        // count the vertex twice.
        assert_eq!(winding_number(pt(-5.0, 10.0), &sq), 0);
        assert_eq!(winding_number(pt(-5.0, 0.0), &sq), 0);
    }

    #[test]
    fn boundary_points_are_boundary_and_inside() {
        let sq = square();
        for p in [
            pt(0.0, 0.0),   // vertex
            pt(10.0, 10.0), // vertex
            pt(5.0, 0.0),   // horizontal edge
            pt(5.0, 10.0),  // horizontal edge
            pt(10.0, 3.0),  // vertical edge
            pt(0.0, 7.0),   // vertical edge
        ] {
            assert_eq!(locate(p, &sq), Location::Boundary, "{p:?}");
            assert_eq!(winding_number(p, &sq), 0);
            assert!(point_in_polygon(p, &sq));
        }
        // Slanted edge: the determinant is exactly 0 at the midpoint.
        let tri = [pt(0.0, 0.0), pt(8.0, 0.0), pt(0.0, 8.0)];
        assert_eq!(locate(pt(4.0, 4.0), &tri), Location::Boundary);
        assert_eq!(locate(pt(4.0, 4.1), &tri), Location::Winding(0));
        assert_eq!(locate(pt(3.9, 4.0), &tri), Location::Winding(1));
    }

    #[test]
    fn triangle_and_l_shape() {
        let tri = [pt(0.0, 0.0), pt(8.0, 0.0), pt(0.0, 8.0)];
        assert!(point_in_polygon(pt(1.0, 1.0), &tri));
        assert!(!point_in_polygon(pt(5.0, 5.0), &tri));
        let l = l_shape();
        assert_eq!(winding_number(pt(2.0, 2.0), &l), 1);
        assert_eq!(winding_number(pt(8.0, 2.0), &l), 1);
        assert_eq!(winding_number(pt(2.0, 8.0), &l), 1);
        assert_eq!(winding_number(pt(8.0, 8.0), &l), 0); // the notch
        assert_eq!(winding_number(pt(8.0, 8.0), &reversed(l)), 0);
        assert_eq!(winding_number(pt(2.0, 8.0), &reversed(l)), -1);
    }

    #[test]
    fn bowtie_has_opposite_lobes() {
        // (0,0) -> (10,10) -> (10,0) -> (0,10): two triangles meeting at (5,5).
        let bow = [pt(0.0, 0.0), pt(10.0, 10.0), pt(10.0, 0.0), pt(0.0, 10.0)];
        let right = winding_number(pt(8.0, 5.0), &bow);
        let left = winding_number(pt(2.0, 5.0), &bow);
        assert_eq!(right.abs(), 1);
        assert_eq!(left, -right);
        assert!(point_in_polygon(pt(8.0, 5.0), &bow));
        assert!(point_in_polygon(pt(2.0, 5.0), &bow));
        assert!(!point_in_polygon(pt(5.0, 8.0), &bow));
        assert!(!point_in_polygon(pt(5.0, 2.0), &bow));
        assert_eq!(locate(pt(5.0, 5.0), &bow), Location::Boundary); // the crossing
        assert!(signed_area(&bow).abs() < 1e-12);
        assert!(convexity(&bow) < 0.0);
        assert!(!is_convex(&bow, 1e-9));
    }

    #[test]
    fn pentagram_centre_winds_twice() {
        let star = pentagram();
        assert!(signed_area(&star) > 0.0); // counter-clockwise
        assert_eq!(winding_number(pt(0.0, 0.0), &star), 2);
        assert_eq!(winding_number(pt(0.0, 0.0), &reversed(star)), -2);
        assert!(point_in_polygon(pt(0.0, 0.0), &star));
        // Inside the top tip (vertex at (0, 100)): winding 1.
        assert_eq!(winding_number(pt(0.0, 80.0), &star), 1);
        // Between two tips (next to the inner pentagon's vertex, outside): 0.
        assert_eq!(winding_number(pt(0.0, -60.0), &star), 0);
        // Eq. 21 alone is fooled by the star (all turns the same way) ...
        assert!(convexity(&star).abs() < 1e-9);
        // ... the turning check is not.
        assert!(!is_convex(&star, 1e-9));
        assert!(!is_convex(&reversed(star), 1e-9));
    }

    #[test]
    fn area_and_perimeter() {
        let sq = square();
        assert!((signed_area(&sq) - 100.0).abs() < 1e-12);
        assert!((signed_area(&reversed(sq)) + 100.0).abs() < 1e-12);
        assert!((perimeter(&sq) - 40.0).abs() < 1e-12);
        let l = l_shape();
        assert!((signed_area(&l) - 75.0).abs() < 1e-12);
        assert!((perimeter(&l) - 40.0).abs() < 1e-12);
        let seg = [pt(0.0, 0.0), pt(3.0, 4.0)];
        assert!((perimeter(&seg) - 10.0).abs() < 1e-12);
        assert_eq!(signed_area(&seg), 0.0);
        assert_eq!(perimeter(&seg[..1]), 0.0);
    }

    #[test]
    fn convexity_of_convex_and_concave() {
        let sq = square();
        let tri = [pt(0.0, 0.0), pt(8.0, 0.0), pt(0.0, 8.0)];
        for poly in [&sq[..], &reversed(sq)[..], &tri[..], &reversed(tri)[..]] {
            assert_eq!(convexity(poly), 0.0);
            assert!(is_convex(poly, 1e-9));
        }
        let l = l_shape();
        // One reflex vertex at (5,5): edges (-5,0) then (0,5), cross = -25.
        assert!((convexity(&l) + 25.0).abs() < 1e-12);
        assert!((convexity(&reversed(l)) + 25.0).abs() < 1e-12);
        assert!(!is_convex(&l, 1e-9));
        assert!(!is_convex(&reversed(l), 1e-9));
        // A collinear vertex does not make a polygon concave.
        let with_mid = [pt(0.0, 0.0), pt(5.0, 0.0), pt(10.0, 0.0), pt(10.0, 10.0)];
        assert!(is_convex(&with_mid, 1e-9));
        // A repeated vertex (zero-length edge) neither.
        let rep = [pt(0.0, 0.0), pt(10.0, 0.0), pt(10.0, 0.0), pt(10.0, 10.0)];
        assert!(is_convex(&rep, 1e-9));
    }

    #[test]
    fn hull_of_square_with_interior_and_collinear_points() {
        let mut pts = [
            pt(5.0, 5.0),
            pt(10.0, 10.0),
            pt(0.0, 0.0),
            pt(5.0, 0.0), // collinear on the bottom edge
            pt(10.0, 0.0),
            pt(0.0, 10.0),
            pt(3.0, 7.0),
            pt(10.0, 10.0), // duplicate
        ];
        let mut hull = [Point::zeros(); 9];
        let n = convex_hull(&mut pts, &mut hull).expect("buffer is large enough");
        assert_eq!(n, 4);
        assert_eq!(
            &hull[..4],
            &[pt(0.0, 0.0), pt(10.0, 0.0), pt(10.0, 10.0), pt(0.0, 10.0)]
        );
        assert!(signed_area(&hull[..n]) > 0.0);
        assert!((perimeter(&hull[..n]) - 40.0).abs() < 1e-12);
    }

    #[test]
    fn hull_degenerate_and_errors() {
        let mut hull = [Point::zeros(); 5];
        let mut same = [pt(1.0, 2.0); 3];
        assert_eq!(convex_hull(&mut same, &mut hull), Ok(1));
        assert_eq!(hull[0], pt(1.0, 2.0));
        let mut line = [pt(2.0, 2.0), pt(0.0, 0.0), pt(1.0, 1.0), pt(3.0, 3.0)];
        assert_eq!(convex_hull(&mut line, &mut hull), Ok(2));
        assert_eq!(&hull[..2], &[pt(0.0, 0.0), pt(3.0, 3.0)]);
        let mut none: [Point; 0] = [];
        assert_eq!(convex_hull(&mut none, &mut hull), Ok(0));
        let mut small = [Point::zeros(); 4];
        assert_eq!(
            convex_hull(&mut line, &mut small),
            Err(GeometryError::HullBufferTooSmall {
                points: 4,
                needed: 5,
                got: 4
            })
        );
    }

    #[test]
    fn hull_of_l_shape_fills_the_notch() {
        let mut pts = l_shape();
        let mut hull = [Point::zeros(); 7];
        let n = convex_hull(&mut pts, &mut hull).expect("buffer is large enough");
        assert_eq!(n, 5);
        assert!(is_convex(&hull[..n], 1e-9));
        // Every original vertex is inside or on the hull.
        for p in l_shape() {
            assert!(point_in_polygon(p, &hull[..n]));
        }
        // The notch corner (5,5) is dropped, replaced by the diagonal.
        assert!(!hull[..n].contains(&pt(5.0, 5.0)));
        let expected = perimeter(&hull[..n]);
        assert!((expected - (30.0 + 50f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn segment_distance() {
        let a = pt(0.0, 0.0);
        let b = pt(10.0, 0.0);
        assert!((segment_point_distance(a, b, pt(5.0, 3.0)) - 3.0).abs() < 1e-12);
        assert!((segment_point_distance(a, b, pt(-3.0, 4.0)) - 5.0).abs() < 1e-12);
        assert!((segment_point_distance(a, b, pt(13.0, -4.0)) - 5.0).abs() < 1e-12);
        assert!((segment_point_distance(a, a, pt(3.0, 4.0)) - 5.0).abs() < 1e-12);
        assert_eq!(segment_point_distance(a, b, pt(7.0, 0.0)), 0.0);
    }

    fn arb_point() -> impl Strategy<Value = Point> {
        (-1000.0..1000.0f64, -1000.0..1000.0f64).prop_map(|(x, y)| pt(x, y))
    }

    proptest! {
        #[test]
        fn far_point_has_winding_zero(
            poly in prop::collection::vec(arb_point(), 0..20),
            angle in 0.0..std::f64::consts::TAU,
        ) {
            // Every vertex is within 1500 mm of the origin; this point is not.
            let far = pt(5000.0 * angle.cos(), 5000.0 * angle.sin());
            prop_assert_eq!(locate(far, &poly), Location::Winding(0));
            prop_assert!(!point_in_polygon(far, &poly));
        }

        #[test]
        fn winding_matches_angle_sum(
            poly in prop::collection::vec(arb_point(), 3..12),
            p in arb_point(),
        ) {
            let n = poly.len();
            let clearance = (0..n)
                .map(|i| segment_point_distance(poly[i], poly[(i + 1) % n], p))
                .fold(f64::INFINITY, f64::min);
            prop_assume!(clearance > 1e-3);
            // Reference: total angle subtended by the edges, over 2 pi.
            let total: f64 = (0..n)
                .map(|i| {
                    let a = poly[i] - p;
                    let b = poly[(i + 1) % n] - p;
                    cross(a, b).atan2(a.dot(&b))
                })
                .sum();
            let reference = (total / std::f64::consts::TAU).round() as i32;
            prop_assert_eq!(locate(p, &poly), Location::Winding(reference));
        }

        #[test]
        fn reversing_negates_winding(
            poly in prop::collection::vec(arb_point(), 0..20),
            p in arb_point(),
        ) {
            let mut rev = poly.clone();
            rev.reverse();
            match locate(p, &poly) {
                Location::Boundary => prop_assert_eq!(locate(p, &rev), Location::Boundary),
                Location::Winding(w) => prop_assert_eq!(locate(p, &rev), Location::Winding(-w)),
            }
        }

        #[test]
        fn hull_is_convex_and_contains_the_points(
            pts in prop::collection::vec(arb_point(), 3..30),
        ) {
            let mut work = pts.clone();
            let mut hull = vec![Point::zeros(); pts.len() + 1];
            let n = convex_hull(&mut work, &mut hull).expect("buffer is large enough");
            let h = &hull[..n];
            prop_assert!(n <= pts.len());
            prop_assert!(is_convex(h, 1e-6));
            if n >= 3 {
                prop_assert!(signed_area(h) > 0.0);
                for &p in &pts {
                    let on_edge = (0..n)
                        .any(|i| segment_point_distance(h[i], h[(i + 1) % n], p) < 1e-9);
                    prop_assert!(point_in_polygon(p, h) || on_edge);
                }
                // The hull of a polygon is never longer than the polygon is.
                prop_assert!(perimeter(h) <= perimeter(&pts) + 1e-9);
            }
        }
    }
}
