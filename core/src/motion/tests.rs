//! The motion planner: paths that go round obstacles, end at the goal, repeat.

use super::*;
use crate::arm::joints_from;

fn request<'a>(
    arm: &'a ArmModel,
    limits: &'a JointLimits,
    start: &'a Joints,
    goals: &'a [Pose],
    shapes: &'a Shapes,
) -> Request<'a> {
    Request {
        arm,
        limits,
        start,
        goals,
        shapes,
    }
}

fn setup() -> (ArmModel, JointLimits) {
    (
        ArmModel::paper(),
        JointLimits::uniform(6, -2.9, 2.9, 2.0).expect("limits"),
    )
}

#[test]
fn a_path_goes_round_a_wall_between_the_arm_and_the_goal() {
    let (arm, limits) = setup();
    let start = joints_from(&[1.2, 0.2, 0.2, 0.2, 0.2, 0.2]).expect("q");
    // A goal on the other side, and a wall of discs across the straight swing.
    let goal = Pose::new(450.0, -300.0, -0.5);
    let centres: Vec<Point> = (0..3)
        .map(|k| Point::new(500.0 + 45.0 * k as f64, 150.0))
        .collect();
    let radii = vec![20.0; centres.len()];
    let shapes = Shapes::swept(&centres, &centres, &radii);
    let mut p = MotionPlanner::new(MotionParams::default());
    let path = p
        .plan(&request(&arm, &limits, &start, &[goal], &shapes), 7)
        .expect("a path");
    let w = path.waypoints();
    assert_eq!(w[0], start);
    let end = arm.pose(&w[w.len() - 1]);
    assert!((end.xy() - goal.xy()).norm() < ik::POSITION_TOL_MM + 1e-9);
    let q = rrt::Query {
        arm: &arm,
        limits: &limits,
        shapes: &shapes,
        params: p.params(),
    };
    for e in w.windows(2) {
        assert!(
            q.edge_free(&e[0], &e[1]),
            "a segment of the path is not clear"
        );
    }
    // The straight joint-space move would hit the wall: the path goes round.
    assert!(
        !q.edge_free(&start, &w[w.len() - 1]),
        "the wall is not in the way"
    );
    assert!(w.len() > 2);
    assert!(p.still_clear(&arm, &limits, &path, &start, &shapes));
    // Same inputs, same path.
    let again = MotionPlanner::new(MotionParams::default())
        .plan(&request(&arm, &limits, &start, &[goal], &shapes), 7)
        .expect("a path");
    assert_eq!(again.waypoints(), path.waypoints());
}

#[test]
fn unreachable_or_blocked_goals_are_refused_by_name() {
    let (arm, limits) = setup();
    let start = joints_from(&[1.2, 0.2, 0.2, 0.2, 0.2, 0.2]).expect("q");
    let mut p = MotionPlanner::new(MotionParams::default());
    let none = Shapes::default();
    let far = Pose::new(5000.0, 0.0, 0.0);
    assert_eq!(
        p.plan(&request(&arm, &limits, &start, &[far], &none), 1),
        Err(MotionError::NoGoalConfiguration { index: 0 })
    );
    // An obstacle on the arm itself.
    let f = arm.frames(&start);
    let (a, b) = f.link(2);
    let on = [(a + b) / 2.0];
    let blocked = Shapes::swept(&on, &on, &[10.0]);
    assert_eq!(
        p.plan(
            &request(
                &arm,
                &limits,
                &start,
                &[Pose::new(300.0, 300.0, 0.0)],
                &blocked
            ),
            1
        ),
        Err(MotionError::StartBlocked)
    );
}
