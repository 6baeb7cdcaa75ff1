//! Planner tests: the paper's Fig. 5 situation, edge cases, errors, invariants.

use super::*;
use crate::arm::{ArmModel, joints_from};
use proptest::prelude::*;

fn pt(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

/// Table 2's initial pose on the 6 x 150 mm arm: it curls up and to the left,
/// `O_6` at about (65, 560).
fn paper_arm() -> ([Point; 7], f64) {
    let arm = ArmModel::paper();
    let q = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("six joints");
    let frames = arm.frames(&q);
    let mut j = [Point::zeros(); 7];
    j.copy_from_slice(frames.points());
    (j, arm.reach())
}

/// Fig. 5 by hand. `A` is left of the arm, `B, C, D` between the arm and the line
/// `OA`, `E` right of the arm (outside `S`). At grasp, `A' = (-350, 250)` and `B', C',
/// D'` lie in the sweep wedge (angles about 33, -14, -26 deg from A', the wedge runs
/// from 37 deg clockwise to -36 deg); `E'` lands inside the wedge too, so wrongly
/// counting `E` would change the polygons.
struct Fig5 {
    joints: [Point; 7],
    reach: f64,
    a: Point,
    a_grasp: Point,
    now: [Point; 4],
    at_grasp: [Point; 4],
}

fn fig5() -> Fig5 {
    let (joints, reach) = paper_arm();
    Fig5 {
        joints,
        reach,
        a: pt(-250.0, 350.0),
        a_grasp: pt(-350.0, 250.0),
        now: [
            pt(100.0, 400.0),
            pt(150.0, 250.0),
            pt(50.0, 100.0),
            pt(450.0, 200.0),
        ],
        at_grasp: [
            pt(-40.0, 450.0),
            pt(10.0, 160.0),
            pt(20.0, 70.0),
            pt(-100.0, 300.0),
        ],
    }
}

impl Fig5 {
    fn input(&self) -> PlanInput<'_> {
        PlanInput {
            joints: &self.joints,
            reach_mm: self.reach,
            object_now: self.a,
            grasp_point: self.a_grasp,
            obstacles_now: &self.now,
            obstacles_at_grasp: &self.at_grasp,
        }
    }
}

/// Eq. 22 computed independently: the polygon's perimeter summed edge by edge.
fn eq22(vertices: &[Point], oa: f64, reach: f64, delta: f64) -> f64 {
    let n = vertices.len();
    let l: f64 = (0..n)
        .map(|i| (vertices[(i + 1) % n] - vertices[i]).norm())
        .sum();
    l - oa - reach + delta
}

#[test]
fn fig5_picks_c2() {
    let s = fig5();
    let params = PlannerParams::default();
    let plan = plan(&s.input(), &params).expect("valid input");
    assert_eq!(plan.inside_s(), &[true, true, true, false]);
    assert_eq!(plan.sweep_order(), &[0, 1, 2]);
    let c = plan.candidates();
    assert_eq!(c.len(), 4);
    let names: Vec<String> = c.iter().map(|c| c.path.to_string()).collect();
    assert_eq!(names, ["C1", "C2", "C3", "C4"]);
    assert_eq!(
        c.iter().map(|c| c.via).collect::<Vec<_>>(),
        [None, Some(0), Some(1), Some(2)]
    );

    // The paper's polygons OA'B'C'D', OA'C'D', OA'D' are convex; C4 has none.
    let [b, cc, d, _] = s.at_grasp;
    let (o, a) = (s.joints[0], s.a_grasp);
    let oa = (a - o).norm();
    let polys: [&[Point]; 3] = [&[o, a, b, cc, d], &[o, a, cc, d], &[o, a, d]];
    for (cand, poly) in c.iter().zip(polys) {
        assert_eq!(cand.polygon_len, poly.len());
        assert!(cand.convex, "{} should be convex", cand.path);
        assert_eq!(cand.influence, Influence::Polygon);
        let f = eq22(poly, oa, s.reach, params.delta_mm);
        let got = cand
            .feasibility_mm
            .expect("a convex polygon limits the path");
        assert!((got - f).abs() < 1e-9, "{}: {got} vs {f}", cand.path);
        assert_eq!(cand.feasible, f < 0.0);
    }
    assert_eq!(c[3].influence, Influence::TooFewVertices);

    // C1 is the shortest but infeasible; C2 < C3 < C4 are feasible.
    assert!(!c[0].feasible);
    assert!(c[1].feasible && c[2].feasible && c[3].feasible);
    assert!(c[0].length_mm < c[1].length_mm);
    assert!(c[1].length_mm < c[2].length_mm && c[2].length_mm < c[3].length_mm);
    let tip = s.joints[6];
    assert!((c[1].length_mm - ((b - tip).norm() + (a - b).norm())).abs() < 1e-9);
    assert!((c[0].length_mm - (a - tip).norm()).abs() < 1e-9);

    let chosen = plan.chosen().expect("C2 is feasible");
    assert_eq!(chosen.path, PathId(2));
    assert_eq!(chosen.via, Some(0));
    assert_eq!(chosen.via_point, Some(b));
}

#[test]
fn fig5_without_safety_distance_c1_is_feasible() {
    // With no safety distance C1's detour fits in the arm: delta matters.
    let s = fig5();
    let params = PlannerParams {
        delta_mm: 0.0,
        ..PlannerParams::default()
    };
    let plan = plan(&s.input(), &params).expect("valid input");
    assert!(plan.candidates()[0].feasible);
    assert_eq!(plan.chosen().map(|c| c.path), Some(PathId(1)));
}

#[test]
fn no_obstacles_picks_c1() {
    let (joints, reach) = paper_arm();
    let input = PlanInput {
        joints: &joints,
        reach_mm: reach,
        object_now: pt(-250.0, 350.0),
        grasp_point: pt(-350.0, 250.0),
        obstacles_now: &[],
        obstacles_at_grasp: &[],
    };
    let plan = plan(&input, &PlannerParams::default()).expect("valid input");
    assert_eq!(plan.candidates().len(), 1);
    let c = plan.chosen().expect("C1 has no limiting polygon");
    assert_eq!(c.path, PathId(1));
    assert_eq!(c.via, None);
    assert_eq!(c.influence, Influence::TooFewVertices);
    assert!((c.length_mm - (input.grasp_point - joints[6]).norm()).abs() < 1e-9);
}

#[test]
fn input_order_does_not_change_the_choice() {
    let s = fig5();
    let reference = plan(&s.input(), &PlannerParams::default()).expect("valid input");
    let want = reference.chosen().expect("C2").via_point;
    for perm in [[3, 2, 1, 0], [1, 0, 3, 2], [2, 3, 0, 1], [0, 2, 1, 3]] {
        let mut t = fig5();
        t.now = perm.map(|i| s.now[i]);
        t.at_grasp = perm.map(|i| s.at_grasp[i]);
        let p = plan(&t.input(), &PlannerParams::default()).expect("valid input");
        let chosen = p.chosen().expect("C2");
        assert_eq!(chosen.via_point, want);
        assert_eq!(chosen.via.map(|i| perm[i]), Some(0));
        assert_eq!(chosen.path, PathId(2));
    }
}

#[test]
fn obstacle_beyond_the_finishing_ray_is_not_swept() {
    let mut s = fig5();
    // D' moves clockwise past ray A'O (to the south-west of O, seen from A').
    s.at_grasp[2] = pt(-100.0, -50.0);
    let p = plan(&s.input(), &PlannerParams::default()).expect("valid input");
    assert!(p.inside_s()[2]);
    assert!(!p.in_wedge()[2]);
    assert!(p.sweep_angles_rad()[2] > p.wedge_rad().expect("A' != O_6"));
    assert_eq!(p.sweep_order(), &[0, 1]);
    assert_eq!(p.candidates().len(), 3);
    assert!(p.candidates().iter().all(|c| c.via != Some(2)));
}

#[test]
fn non_convex_policy_changes_feasibility() {
    let mut s = fig5();
    // Pull D' in towards A': it falls inside the triangle O A' C', a reflex vertex
    // of OA'B'C'D' and OA'C'D' (still last in the sweep).
    s.at_grasp[2] = pt(-260.0, 208.0);
    let hull = plan(&s.input(), &PlannerParams::default()).expect("valid input");
    assert_eq!(hull.sweep_order(), &[0, 1, 2]);
    let c2 = hull.candidates()[1];
    assert!(!c2.convex && c2.convexity_mm2 < 0.0);
    assert_eq!(c2.influence, Influence::ConvexHull);
    // The hull of O A' C' D' is the triangle O A' C'.
    let (o, a, cc) = (s.joints[0], s.a_grasp, s.at_grasp[1]);
    let oa = (a - o).norm();
    let f = eq22(&[o, a, cc], oa, s.reach, 220.0);
    assert!((c2.feasibility_mm.expect("hull limits") - f).abs() < 1e-9);
    assert!(hull.candidates()[2].convex); // O A' D'

    let ignore = PlannerParams {
        non_convex: NonConvexPolicy::NoInfluence,
        ..PlannerParams::default()
    };
    let p = plan(&s.input(), &ignore).expect("valid input");
    let c1 = p.candidates()[0];
    assert!(!c1.convex);
    assert_eq!(c1.influence, Influence::NonConvexIgnored);
    assert!(c1.feasible);
    assert_eq!(p.chosen().map(|c| c.path), Some(PathId(1)));
    assert!(!hull.candidates()[0].feasible);
}

#[test]
fn grasp_out_of_reach_chooses_nothing() {
    let mut s = fig5();
    s.a_grasp = pt(-1000.0, 100.0);
    let p = plan(&s.input(), &PlannerParams::default()).expect("valid input");
    match p.choice() {
        Err(NoChoice::GraspOutOfReach {
            distance_mm,
            reach_mm,
        }) => {
            assert!((distance_mm - s.a_grasp.norm()).abs() < 1e-9);
            assert_eq!(reach_mm, 900.0);
        }
        other => panic!("expected out of reach, got {other:?}"),
    }
    let unchecked = PlannerParams {
        check_reach: false,
        ..PlannerParams::default()
    };
    assert!(
        plan(&s.input(), &unchecked)
            .expect("valid")
            .chosen()
            .is_some()
    );
}

#[test]
fn end_effector_at_grasp_sweeps_nothing() {
    let mut s = fig5();
    s.a_grasp = s.joints[6];
    let p = plan(&s.input(), &PlannerParams::default()).expect("valid input");
    assert_eq!(p.wedge_rad(), None);
    assert!(p.sweep_order().is_empty());
    let c = p.chosen().expect("C1");
    assert_eq!(c.path, PathId(1));
    assert_eq!(c.length_mm, 0.0);
}

#[test]
fn invalid_inputs_are_refused_with_numbers() {
    let s = fig5();
    let p = PlannerParams::default();
    let mut bad = s.input();
    bad.joints = &s.joints[..1];
    assert_eq!(
        plan(&bad, &p),
        Err(PlanError::JointPoints {
            got: 1,
            min: 2,
            max: MAX_JOINTS + 1
        })
    );
    let mut bad = s.input();
    bad.obstacles_at_grasp = &s.at_grasp[..3];
    assert_eq!(
        plan(&bad, &p),
        Err(PlanError::ObstacleCountMismatch {
            now: 4,
            at_grasp: 3
        })
    );
    let many = [pt(0.0, 0.0); MAX_OBSTACLES + 1];
    let mut bad = s.input();
    bad.obstacles_now = &many;
    bad.obstacles_at_grasp = &many;
    assert_eq!(
        plan(&bad, &p),
        Err(PlanError::TooManyObstacles {
            got: MAX_OBSTACLES + 1,
            max: MAX_OBSTACLES
        })
    );
    let mut nan = s.at_grasp;
    nan[2].y = f64::NAN;
    let mut bad = s.input();
    bad.obstacles_at_grasp = &nan;
    assert!(matches!(
        plan(&bad, &p),
        Err(PlanError::NonFinitePoint {
            field: "obstacles_at_grasp",
            index: 2,
            ..
        })
    ));
    let mut bad = s.input();
    bad.grasp_point = pt(f64::INFINITY, 0.0);
    assert!(matches!(
        plan(&bad, &p),
        Err(PlanError::NonFinitePoint {
            field: "grasp_point",
            index: 0,
            ..
        })
    ));
    let mut bad = s.input();
    bad.reach_mm = -1.0;
    assert_eq!(plan(&bad, &p), Err(PlanError::Reach { reach_mm: -1.0 }));
    let bad_delta = PlannerParams {
        delta_mm: f64::NAN,
        ..p
    };
    assert!(matches!(
        plan(&s.input(), &bad_delta),
        Err(PlanError::Parameter {
            name: "delta_mm",
            ..
        })
    ));
}

#[test]
fn the_most_obstacles_plan_fast() {
    // MAX_OBSTACLES (32 since the one obstacle limit) spread over the arm's side of
    // the line OA: most (more than half) are swept.
    let (joints, reach) = paper_arm();
    let now: [Point; MAX_OBSTACLES] = core::array::from_fn(|i| {
        let t = i as f64 / MAX_OBSTACLES as f64;
        pt(40.0 + 200.0 * t, 80.0 + 350.0 * t)
    });
    let at_grasp: [Point; MAX_OBSTACLES] = core::array::from_fn(|i| {
        let a = 0.6 - 1.1 * i as f64 / MAX_OBSTACLES as f64;
        pt(-350.0, 250.0) + (200.0 + (i % 7) as f64 * 30.0) * pt(a.cos(), a.sin())
    });
    let input = PlanInput {
        joints: &joints,
        reach_mm: reach,
        object_now: pt(-250.0, 350.0),
        grasp_point: pt(-350.0, 250.0),
        obstacles_now: &now,
        obstacles_at_grasp: &at_grasp,
    };
    let params = PlannerParams::default();
    let mut out = Plan::new();
    plan_into(&input, &params, &mut out).expect("valid input");
    assert!(
        out.sweep_order().len() > MAX_OBSTACLES / 2,
        "{}",
        out.sweep_order().len()
    );
    let runs = 200;
    let start = std::time::Instant::now();
    for _ in 0..runs {
        plan_into(&input, &params, &mut out).expect("valid input");
    }
    let per_call = start.elapsed().as_secs_f64() / runs as f64;
    // Unoptimised builds are ~50x slower (and the machine is shared): the 1 ms
    // budget is for release; the debug bound only catches a blow-up.
    let budget = if cfg!(debug_assertions) { 100e-3 } else { 1e-3 };
    assert!(per_call < budget, "{per_call} s per plan");
    eprintln!(
        "plan with {} obstacles ({} swept): {:.1} us",
        MAX_OBSTACLES,
        out.sweep_order().len(),
        per_call * 1e6
    );
}

fn arb_point(r: f64) -> impl Strategy<Value = Point> {
    (-r..r, -r..r).prop_map(|(x, y)| pt(x, y))
}

/// A random obstacle: `(joint, t, free, at_grasp)`. When `joint < 7` its current
/// centre is `O_joint + t (A - O_joint)` (on a chord of `S`, usually inside it),
/// otherwise `free`.
type ObstacleSpec = (usize, f64, Point, Point);

fn arb_scene() -> impl Strategy<Value = (Vec<f64>, Point, Point, Vec<ObstacleSpec>)> {
    (
        prop::collection::vec(-3.2..3.2f64, 6),
        arb_point(800.0),
        arb_point(800.0),
        prop::collection::vec(
            (0..10usize, 0.0..1.0f64, arb_point(900.0), arb_point(900.0)),
            0..24,
        ),
    )
}

/// Current and predicted centres of the specs, for the arm points `joints` and
/// the object `a`.
fn obstacles(specs: &[ObstacleSpec], joints: &[Point], a: Point) -> (Vec<Point>, Vec<Point>) {
    specs
        .iter()
        .map(|&(k, t, free, at_grasp)| {
            let now = joints.get(k).map_or(free, |&o| o + t * (a - o));
            (now, at_grasp)
        })
        .unzip()
}

proptest! {
    #[test]
    fn random_scenes_choose_the_shortest_feasible(
        (q, a, a_grasp, obs) in arb_scene(),
        hull in any::<bool>(),
    ) {
        let arm = ArmModel::paper();
        let frames = arm.frames(&joints_from(&q).expect("six joints"));
        let (now, at_grasp) = obstacles(&obs, frames.points(), a);
        let input = PlanInput {
            joints: frames.points(),
            reach_mm: arm.reach(),
            object_now: a,
            grasp_point: a_grasp,
            obstacles_now: &now,
            obstacles_at_grasp: &at_grasp,
        };
        let params = PlannerParams {
            non_convex: if hull { NonConvexPolicy::ConvexHull } else { NonConvexPolicy::NoInfluence },
            ..PlannerParams::default()
        };
        let p = plan(&input, &params).expect("finite input is valid");
        let c = p.candidates();
        prop_assert_eq!(c.len(), p.sweep_order().len() + 1);
        for &i in p.sweep_order() {
            prop_assert!(p.inside_s()[i] && p.in_wedge()[i]);
        }
        for w in p.sweep_order().windows(2) {
            prop_assert!(p.sweep_angles_rad()[w[0]] <= p.sweep_angles_rad()[w[1]]);
        }
        for cand in c {
            prop_assert!(cand.length_mm.is_finite() && cand.length_mm >= 0.0);
            if let Some(f) = cand.feasibility_mm {
                prop_assert!(f.is_finite());
                prop_assert_eq!(cand.feasible, f < 0.0);
            }
        }
        // The last candidate's polygon is O A': always feasible.
        let last = c[c.len() - 1];
        prop_assert_eq!(last.influence, Influence::TooFewVertices);
        match p.choice() {
            Ok(chosen) => {
                prop_assert!(chosen.feasible);
                for cand in c.iter().filter(|c| c.feasible) {
                    prop_assert!(cand.length_mm >= chosen.length_mm);
                }
            }
            Err(NoChoice::GraspOutOfReach { distance_mm, reach_mm }) => {
                prop_assert!(distance_mm > reach_mm);
            }
            Err(e) => prop_assert!(false, "a feasible candidate always exists: {e}"),
        }
    }

    #[test]
    fn shuffled_obstacles_give_the_same_plan(
        (q, a, a_grasp, obs) in arb_scene(),
        seed in any::<u64>(),
    ) {
        let arm = ArmModel::paper();
        let frames = arm.frames(&joints_from(&q).expect("six joints"));
        let (now, at_grasp) = obstacles(&obs, frames.points(), a);
        // A seeded permutation: sort indices by a hash of (seed, index).
        let mut perm: Vec<usize> = (0..obs.len()).collect();
        perm.sort_by_key(|&i| (i as u64 ^ seed).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let now2: Vec<Point> = perm.iter().map(|&i| now[i]).collect();
        let at2: Vec<Point> = perm.iter().map(|&i| at_grasp[i]).collect();
        let mk = |n: &'_ [Point], g: &'_ [Point]| {
            let input = PlanInput {
                joints: frames.points(),
                reach_mm: arm.reach(),
                object_now: a,
                grasp_point: a_grasp,
                obstacles_now: n,
                obstacles_at_grasp: g,
            };
            plan(&input, &PlannerParams::default()).expect("finite input is valid")
        };
        let p1 = mk(&now, &at_grasp);
        let p2 = mk(&now2, &at2);
        prop_assert_eq!(p1.candidates().len(), p2.candidates().len());
        for (c1, c2) in p1.candidates().iter().zip(p2.candidates()) {
            prop_assert_eq!(c1.via_point, c2.via_point);
            prop_assert_eq!(c1.via, c2.via.map(|i| perm[i]));
            prop_assert_eq!(c1.feasibility_mm, c2.feasibility_mm);
        }
        prop_assert_eq!(p1.chosen().map(|c| c.path), p2.chosen().map(|c| c.path));
    }
}

#[test]
fn uncertain_predictions_widen_eq_22_and_bad_radii_are_refused() {
    let s = fig5();
    let sure = plan(&s.input(), &PlannerParams::default()).expect("valid input");
    assert_eq!(
        plan_uncertain(
            &s.input(),
            &Uncertainty::default(),
            &PlannerParams::default()
        ),
        Ok(sure)
    );
    let radii = [20.0; 4];
    let u = Uncertainty {
        grasp_mm: 20.0,
        obstacles_mm: &radii,
    };
    let unsure = plan_uncertain(&s.input(), &u, &PlannerParams::default()).expect("valid input");
    for (a, b) in sure.candidates().iter().zip(unsure.candidates()) {
        assert_eq!(a.path, b.path);
        if let (Some(fa), Some(fb)) = (a.feasibility_mm, b.feasibility_mm) {
            // Eq. 22 moved by exactly the widening, which is positive.
            assert!(b.widening_mm > 0.0, "{b:?}");
            assert!((fb - fa - b.widening_mm).abs() < 1e-9);
            assert!(
                !b.feasible || a.feasible,
                "uncertainty never makes a path feasible"
            );
        } else {
            assert_eq!(b.widening_mm, 0.0);
        }
    }
    let off = PlannerParams {
        uncertainty_sigmas: 0.0,
        ..PlannerParams::default()
    };
    assert_eq!(
        plan_uncertain(&s.input(), &u, &off)
            .expect("valid")
            .candidates(),
        sure.candidates()
    );
    for (grasp, list, field) in [
        (f64::NAN, &radii[..], "grasp_mm"),
        (-1.0, &radii[..], "grasp_mm"),
        (0.0, &radii[..3], "obstacles_mm"),
        (0.0, &[1.0, 1.0, f64::INFINITY, 1.0][..], "obstacles_mm"),
    ] {
        let u = Uncertainty {
            grasp_mm: grasp,
            obstacles_mm: list,
        };
        let e = plan_uncertain(&s.input(), &u, &PlannerParams::default());
        assert!(
            matches!(e, Err(PlanError::Radius { field: f, .. }) if f == field),
            "{e:?}"
        );
    }
}
