//! The constrained method: its step meets every constraint, equals the DLS step in
//! free space, and pushes links away from obstacles that come at them.

use super::*;
use crate::arm::{ArmModel, JointLimits, joints_from};
use crate::avoid::AvoidParams;
use crate::dls::{Dls, DlsParams};
use crate::sim::clearance;
use proptest::prelude::*;

struct Arm {
    model: ArmModel,
    limits: JointLimits,
    dls: DlsParams,
    avoid: AvoidParams,
}

fn arm() -> Arm {
    Arm {
        model: ArmModel::paper(),
        limits: JointLimits::uniform(6, -2.9, 2.9, 2.0).expect("limits"),
        dls: DlsParams::default(),
        avoid: AvoidParams::default(),
    }
}

fn step<'a>(
    a: &'a Arm,
    frames: &'a crate::arm::Frames,
    j: &'a Jacobian,
    q: &'a Joints,
    obstacles: &'a [Obstacle],
    dt: f64,
) -> Step<'a> {
    Step {
        model: &a.model,
        frames,
        jacobian: j,
        q,
        limits: &a.limits,
        dls: &a.dls,
        avoid: &a.avoid,
        obstacles,
        dt,
    }
}

/// The middle of link `k` and its unit normal (the link's direction turned +90°).
fn middle_and_normal(f: &crate::arm::Frames, k: usize) -> (Point, Point) {
    let (s, e) = f.link(k);
    let t = (e - s).normalize();
    ((s + e) / 2.0, Point::new(-t.y, t.x))
}

fn q0() -> Joints {
    joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("joints")
}

#[test]
fn in_free_space_the_step_is_the_dls_step() {
    let a = arm();
    let q = q0();
    let f = a.model.frames(&q);
    let j = a.model.jacobian(&f);
    let dx = Pose::new(0.2, -0.1, 0.0005);
    let mut m = Constrained::new(ConstrainedParams::default());
    let out = m.track(&step(&a, &f, &j, &q, &[], 0.001), dx);
    let want = q + Dls::new(&j, &a.dls).solve(&dx);
    assert!(
        (out.command - want).norm() < 1e-9,
        "{:?}",
        out.command - want
    );
    assert_eq!((out.pairs, out.active_pairs, out.relaxed), (0, 0, false));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn the_step_meets_every_constraint_and_keeps_the_stopping_distance(
        qs in proptest::collection::vec(-2.0f64..2.0, 6),
        gx in -900.0f64..900.0, gy in -900.0f64..900.0,
        obs in proptest::collection::vec((-900.0f64..900.0, -900.0f64..900.0, 5.0f64..40.0, -20.0f64..20.0, -20.0f64..20.0), 1..8),
    ) {
        let a = arm();
        let q = joints_from(&qs).expect("joints");
        let f = a.model.frames(&q);
        let j = a.model.jacobian(&f);
        let p = ConstrainedParams::default();
        let obstacles: Vec<Obstacle> = obs
            .iter()
            .map(|&(x, y, r, vx, vy)| Obstacle { centre: Point::new(x, y), radius: r, velocity: Point::new(vx, vy) })
            .filter(|o| clearance(&f, std::slice::from_ref(o)) > p.stop_distance_mm)
            .collect();
        let dt = 0.001;
        let pose = f.pose();
        let dx = Pose::new(gx - pose.x, gy - pose.y, 0.0) * 0.4 * dt;
        let mut m = Constrained::new(p);
        let out = m.track(&step(&a, &f, &j, &q, &obstacles, dt), dx);
        prop_assert!(out.command.iter().all(|v| v.is_finite()));
        let qd = (out.command - q) / dt;
        for i in 0..6 {
            prop_assert!(out.command[i] >= a.limits.min[i] && out.command[i] <= a.limits.max[i]);
            prop_assert!(qd[i].abs() <= a.limits.max_velocity[i] + 1e-9);
        }
        if !out.relaxed {
            // Each damper, to first order: n^T J_p qd >= bound.
            for pair in m.pairs().iter().filter(|p| p.distance_mm < ConstrainedParams::default().influence_mm) {
                let rate: f64 = (0..6).map(|i| pair.row[i] * qd[i]).sum();
                prop_assert!(rate >= pair.bound - 1e-6 * (1.0 + pair.bound.abs()),
                    "pair link {} obstacle {}: {rate} < {}", pair.link, pair.obstacle, pair.bound);
            }
            // And really: after the step (and the obstacles' own motion over it) no
            // pair starting outside d_s ends inside it by more than second order.
            let moved: Vec<Obstacle> = obstacles
                .iter()
                .map(|o| Obstacle { centre: o.centre + o.velocity * dt, ..*o })
                .collect();
            let after = clearance(&a.model.frames(&out.command), &moved);
            prop_assert!(after >= p.stop_distance_mm - 0.05, "clearance after the step {after}");
        }
    }
}

#[test]
fn the_damper_pushes_a_link_away_from_an_obstacle_that_comes_at_it() {
    let a = arm();
    let q = q0();
    let f = a.model.frames(&q);
    let j = a.model.jacobian(&f);
    let (mid, out_dir) = middle_and_normal(&f, 3);
    let p = ConstrainedParams::default();
    // 8 mm from the link's surface, coming straight at it at 20 mm/s.
    let o = Obstacle {
        centre: mid + out_dir * (15.0 + 8.0),
        radius: 15.0,
        velocity: -out_dir * 20.0,
    };
    let dt = 0.001;
    let mut m = Constrained::new(p);
    let out = m.hold(&step(&a, &f, &j, &q, &[o], dt), &q);
    let qd = (out.command - q) / dt;
    let pair = m.pairs()[0];
    assert_eq!((pair.link, pair.obstacle), (3, 0));
    let rate: f64 = (0..6).map(|i| pair.row[i] * qd[i]).sum();
    // The distance may shrink at most at xi (d - d_s) / (d_i - d_s) relative to the
    // obstacle: the link itself moves away at no less than 20 - 200 * 3 / 55 mm/s.
    let away = rate;
    let must =
        20.0 - p.approach_mm_s * (8.0 - p.stop_distance_mm) / (p.influence_mm - p.stop_distance_mm);
    assert!(
        away >= must - 1e-6,
        "link moves away at {away} mm/s, must {must}"
    );
    assert!(away > 0.0);
    // Still (the same obstacle at rest): the arm only eases away (the comfort
    // wish), and with the wish off it stays where it is.
    let still = Obstacle {
        velocity: Point::zeros(),
        ..o
    };
    let out = m.hold(&step(&a, &f, &j, &q, &[still], dt), &q);
    let before = clearance(&f, &[still]);
    assert!(clearance(&a.model.frames(&out.command), &[still]) >= before);
    let mut calm = Constrained::new(ConstrainedParams {
        comfort_weight: 0.0,
        ..p
    });
    let out = calm.hold(&step(&a, &f, &j, &q, &[still], dt), &q);
    assert!((out.command - q).norm() < 1e-12);
}

#[test]
fn an_obstacle_driving_through_the_still_arm_is_let_past_and_the_arm_comes_back() {
    let a = arm();
    let home = q0();
    let f = a.model.frames(&home);
    let (mid, n) = middle_and_normal(&f, 4);
    let mut m = Constrained::new(ConstrainedParams::default());
    let dt = 0.001;
    let mut q = home;
    let mut min_cl = f64::INFINITY;
    // From 150 mm on one side to 150 mm on the other side of link 4, at 20 mm/s.
    for k in 0..30_000 {
        let time = k as f64 * dt;
        let o = Obstacle {
            centre: mid + n * (150.0 - 20.0 * time),
            radius: 20.0,
            velocity: -n * 20.0,
        };
        let fr = a.model.frames(&q);
        let j = a.model.jacobian(&fr);
        let out = m.hold(&step(&a, &fr, &j, &q, &[o], dt), &home);
        assert!(!out.relaxed, "relaxed at {time} s");
        q = out.command;
        min_cl = min_cl.min(clearance(&a.model.frames(&q), &[o]));
    }
    assert!(min_cl > 0.0, "touched: clearance {min_cl}");
    assert!(
        min_cl > ConstrainedParams::default().stop_distance_mm - 0.5,
        "{min_cl}"
    );
    // Long past (the obstacle is 450 mm beyond the link), the arm is home again.
    assert!((q - home).norm() < 1e-3, "not back: {:?}", q - home);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// A link pinched between two obstacles, one of them coming at it: the pairs
    /// cannot all be met. The step is still a solution (not a hold), and no pair
    /// gives more than the most that standing still would give (the least common
    /// give is no more than that of any step the joint limits allow, and standing
    /// still is one). (One QP that weighed the slack 1e6 times the task reported
    /// such problems infeasible and the arm held still: suite-2-0170, -0186.)
    #[test]
    fn a_pinched_link_gives_no_more_than_standing_still_and_moves(
        q in proptest::collection::vec(-2.0..2.0f64, 6),
        link in 2usize..=6,
        gap in 0.0..6.0f64,
        speed in 30.0..150.0f64,
        dx in -0.3..0.3f64,
        dy in -0.3..0.3f64,
    ) {
        let a = arm();
        let q = joints_from(&q).expect("joints");
        let f = a.model.frames(&q);
        let j = a.model.jacobian(&f);
        let (s, e) = f.link(link);
        prop_assume!((e - s).norm() > 50.0);
        let (mid, n) = middle_and_normal(&f, link);
        let r = 20.0;
        let obstacles = [
            Obstacle { centre: mid + n * (r + gap), radius: r, velocity: -n * speed },
            Obstacle { centre: mid - n * (r + gap), radius: r, velocity: Point::zeros() },
        ];
        let dt = 0.001;
        let p = ConstrainedParams::default();
        let mut m = Constrained::new(p);
        let out = m.track(&step(&a, &f, &j, &q, &obstacles, dt), Pose::new(dx, dy, 0.0));
        prop_assert!(out.relaxed, "the pinch is infeasible");
        let qd = (out.command - q) / dt;
        prop_assert!(qd.norm() > 1e-6, "held still: {qd:?}");
        // Each pair's shortfall along its unit row, rad/s, moving and standing still.
        let (mut moving, mut still) = (0.0f64, 0.0f64);
        for pair in m.pairs().iter().filter(|c| c.distance_mm < p.influence_mm) {
            let norm = pair.row[..6].iter().map(|v| v * v).sum::<f64>().sqrt();
            let rate: f64 = (0..6).map(|i| pair.row[i] * qd[i]).sum();
            moving = moving.max((pair.bound - rate) / norm);
            still = still.max(pair.bound / norm);
        }
        prop_assert!(moving <= still + 1e-9, "gives {moving} rad/s, standing still {still}");
        prop_assert!(moving > 0.0, "nothing given where nothing fits: {moving}");
    }
}

/// Two obstacles of radius 25 mm either side of link `k`'s middle, `gap_mm` apart
/// at the surfaces, each moving towards the other (`closing` > 0) or away at
/// `closing` mm/s; with the middle and the normal.
fn gap_around_link(
    q: &Joints,
    k: usize,
    gap_mm: f64,
    closing: f64,
) -> ([Obstacle; 2], Point, Point) {
    let (mid, n) = middle_and_normal(&arm().model.frames(q), k);
    let r = 25.0;
    let off = r + gap_mm / 2.0;
    let o = |sign: f64| Obstacle {
        centre: mid + n * (sign * off),
        radius: r,
        velocity: n * (-sign * closing),
    };
    ([o(1.0), o(-1.0)], mid, n)
}

#[test]
fn a_closing_gap_that_a_link_crosses_pulls_the_link_back_through_it() {
    let a = arm();
    let q = q0();
    let f = a.model.frames(&q);
    let j = a.model.jacobian(&f);
    // The gap, 60 mm wide, closes at 2 x 20 mm/s: 1.25 s to 2 d_s.
    let (obs, mid, _) = gap_around_link(&q, 3, 60.0, 20.0);
    // The task asks the hand further out, along the arm.
    let out_dir = (f.end_effector() - mid).normalize();
    let dx = Pose::new(out_dir.x * 0.2, out_dir.y * 0.2, 0.0);
    let along = |c: &Joints| {
        let g = a.model.frames(c);
        (g.origin(3) - mid).dot(&(f.link(3).1 - f.link(3).0).normalize())
    };
    let before = along(&q);

    let mut m = Constrained::new(ConstrainedParams::default());
    let out = m.track(&step(&a, &f, &j, &q, &obs, 0.001), dx);
    let gaps: Vec<_> = m.gaps().copied().collect();
    assert_eq!(gaps.len(), 1, "{gaps:?}");
    assert_eq!(gaps[0].link, 3);
    assert!(
        gaps[0].closes_in_s > 1.2 && gaps[0].closes_in_s < 1.3,
        "{:?}",
        gaps[0]
    );
    assert!(gaps[0].weight > 0.0);
    let pulled = along(&out.command) - before;

    let off = ConstrainedParams {
        gap_warn_s: 0.0,
        ..ConstrainedParams::default()
    };
    let mut m = Constrained::new(off);
    let out = m.track(&step(&a, &f, &j, &q, &obs, 0.001), dx);
    assert_eq!(m.gaps().count(), 0);
    let free = along(&out.command) - before;
    // O_3 (link 3's far end) moves back towards the gap with the wish, and not
    // without it (the task takes it further out).
    assert!(
        pulled < -1e-3,
        "with the wish O_3 moved {pulled} mm along the link"
    );
    assert!(
        free > pulled + 1e-3,
        "without: {free} mm, with: {pulled} mm"
    );
}

#[test]
fn an_opening_gap_or_one_no_link_crosses_asks_nothing() {
    let a = arm();
    let q = q0();
    let f = a.model.frames(&q);
    let j = a.model.jacobian(&f);
    let dx = Pose::new(0.1, 0.0, 0.0);
    let mut m = Constrained::new(ConstrainedParams::default());
    // Opening at 2 x 20 mm/s.
    let (obs, _, n) = gap_around_link(&q, 3, 60.0, -20.0);
    m.track(&step(&a, &f, &j, &q, &obs, 0.001), dx);
    assert_eq!(m.gaps().count(), 0);
    // Closing, but both beside the link (moved 60 mm off it along the normal).
    let (mut obs, _, _) = gap_around_link(&q, 3, 60.0, 20.0);
    for o in &mut obs {
        o.centre += n * 115.0;
    }
    m.track(&step(&a, &f, &j, &q, &obs, 0.001), dx);
    assert_eq!(m.gaps().count(), 0);
}

/// Regression (suite-4-0197): when a proximal link was pinched, every pair gave
/// the pinched pair's give along its row, and the task drove a distal link, whose
/// pair the other joints could meet, 37.7 mm into its obstacle.
#[test]
fn a_pinch_lets_no_other_pair_give() {
    let a = arm();
    let q = q0();
    let f = a.model.frames(&q);
    let j = a.model.jacobian(&f);
    // Link 2 between two obstacles 5 mm off it, closing on it at 50 mm/s each:
    // the pairs cannot all be met.
    let ([upper, lower], _, _) = gap_around_link(&q, 2, 10.0, 50.0);
    // An obstacle 6 mm off the end-effector's link, coming at it at 100 mm/s.
    let (dm, dn) = middle_and_normal(&f, 6);
    let distal = Obstacle {
        centre: dm + dn * 31.0,
        radius: 25.0,
        velocity: dn * -100.0,
    };
    let obs = [upper, lower, distal];
    // The task asks the hand towards the distal obstacle.
    let dx = Pose::new(dn.x * 0.2, dn.y * 0.2, 0.0);
    let dt = 0.001;
    let mut m = Constrained::new(ConstrainedParams::default());
    let out = m.track(&step(&a, &f, &j, &q, &obs, dt), dx);
    assert!(out.relaxed, "the pinch must be infeasible: {out:?}");
    let qd = (out.command - q) / dt;
    let p = m
        .pairs()
        .iter()
        .find(|p| p.obstacle == 2 && p.link == 6)
        .expect("the distal pair");
    let rate: f64 = (0..6).map(|i| p.row[i] * qd[i]).sum();
    assert!(
        rate >= p.bound - 1e-3,
        "the distal pair gave: its distance changes at {rate} mm/s, bound {} mm/s",
        p.bound
    );
}
