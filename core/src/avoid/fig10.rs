//! Closed-loop evidence for Fig. 10 (test only): a small tracking loop with the
//! common method, LRCM or the potential field for the end-effector, and the null
//! space for the arms, on the paper's arm from Fig. 10's initial pose.
//!
//! Per tick (dt = 1 ms): `e = X_obj - X`, `dX = mu (dt / 0.01) e + v_obj dt`
//! (mu = 0.048, the common method with feedforward); LRCM replaces the x, y of
//! `dX` by [`lrcm::deflect`], APF adds [`apf::repulsion`] `* dt`; then
//! `dTheta = J* dX + (I - J* J) gradient dt`, scaled down as a whole so no joint
//! exceeds 2 rad/s.

use super::{AvoidParams, EeAvoidance, apf, lrcm, nullspace};
use crate::arm::{ArmModel, joints_from};
use crate::dls::{Dls, DlsParams};
use crate::types::*;

/// How the object moves (the scenario files' `line` and `circle` models).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Motion {
    /// `start + velocity t`, mm and mm/s.
    Line { start: Point, velocity: Point },
    /// `centre + radius (cos(phase + omega t), sin(..))`, mm, rad/s, rad.
    Circle {
        centre: Point,
        radius: f64,
        omega: f64,
        phase: f64,
    },
}

impl Motion {
    /// Position (mm) and velocity (mm/s) at `t`.
    pub fn at(&self, t: f64) -> (Point, Point) {
        match *self {
            Motion::Line { start, velocity } => (start + velocity * t, velocity),
            Motion::Circle {
                centre,
                radius,
                omega,
                phase,
            } => {
                let a = phase + omega * t;
                let (s, c) = a.sin_cos();
                (
                    centre + Point::new(c, s) * radius,
                    Point::new(-s, c) * (radius * omega),
                )
            }
        }
    }
}

/// Object and obstacle of one Fig. 10 run (the obstacle on a straight line).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub object: Motion,
    pub object_attitude: f64,
    pub obstacle_centre: Point,
    pub obstacle_radius: f64,
    pub obstacle_velocity: Point,
    pub duration: f64,
}

/// How joint speeds are limited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum SpeedLimit {
    /// Scale the whole joint step (keeps the end-effector direction).
    Scale,
    /// Clamp each joint on its own (as `JointLimits::clamp_step` does).
    PerJoint,
}

/// What one run measured.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outcome {
    /// First time the position error fell under 2 mm, s.
    pub reached_at: Option<f64>,
    /// Position error at the end, mm.
    pub final_error: f64,
    /// Smallest position error over the run, mm.
    pub min_error: f64,
    /// Smallest end-effector to obstacle-centre distance, mm.
    pub min_ee_distance: f64,
    /// Smallest link-segment to centre distance minus the radius, mm (< 0: touching).
    pub min_link_clearance: f64,
    /// Link of that smallest clearance (1-based).
    pub worst_link: usize,
    /// When that smallest clearance happened, s.
    pub worst_at: f64,
}

pub(crate) const DT: f64 = 1e-3;
const MU: f64 = 0.048;
const PAPER_PERIOD: f64 = 0.01;
const MAX_JOINT_SPEED: f64 = 2.0;
const REACHED_MM: f64 = 2.0;

pub(crate) fn initial_joints() -> Joints {
    joints_from(&[0.9, 0.2, 0.8, 0.5, 0.5, 0.5]).expect("six joints")
}

fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

pub(crate) fn run(
    layout: &Layout,
    method: EeAvoidance,
    p: &AvoidParams,
    limit: SpeedLimit,
) -> Outcome {
    let arm = ArmModel::paper();
    let dls_p = DlsParams::default();
    let mut q = initial_joints();
    let steps = (layout.duration / DT).round() as usize;
    let mut out = Outcome {
        reached_at: None,
        final_error: f64::INFINITY,
        min_error: f64::INFINITY,
        min_ee_distance: f64::INFINITY,
        min_link_clearance: f64::INFINITY,
        worst_link: 0,
        worst_at: 0.0,
    };
    for i in 0..steps {
        let t = i as f64 * DT;
        let (a, v_obj) = layout.object.at(t);
        let obs = [Obstacle {
            centre: layout.obstacle_centre + layout.obstacle_velocity * t,
            radius: layout.obstacle_radius,
            velocity: layout.obstacle_velocity,
        }];
        let f = arm.frames(&q);
        let x = f.pose();
        let ee = f.end_effector();
        let e = Pose::new(
            a.x - x.x,
            a.y - x.y,
            wrap_angle(layout.object_attitude - x.z),
        );
        let ff = v_obj * DT;
        let mut dx = e * (MU * DT / PAPER_PERIOD) + Pose::new(ff.x, ff.y, 0.0);
        let xy = Point::new(dx.x, dx.y);
        let xy = match method {
            EeAvoidance::Lrcm => lrcm::deflect(xy, ee, a, &obs, p),
            EeAvoidance::Apf => xy + apf::repulsion(ee, &obs, p) * DT,
            EeAvoidance::Off => xy,
        };
        dx.x = xy.x;
        dx.y = xy.y;
        let dls = Dls::new(&arm.jacobian(&f), &dls_p);
        let mut dq =
            dls.solve(&dx) + dls.project_null(&(nullspace::gradient(&arm, &f, &obs, p) * DT));
        let vmax = MAX_JOINT_SPEED * DT;
        match limit {
            SpeedLimit::Scale => {
                let m = dq.amax();
                if m > vmax {
                    dq *= vmax / m;
                }
            }
            SpeedLimit::PerJoint => {
                for v in dq.iter_mut() {
                    *v = v.clamp(-vmax, vmax);
                }
            }
        }
        q += dq;

        // Measure the new state against the world at t + dt.
        let t1 = t + DT;
        let (a1, _) = layout.object.at(t1);
        let c1 = layout.obstacle_centre + layout.obstacle_velocity * t1;
        let f1 = arm.frames(&q);
        let ee1 = f1.end_effector();
        out.min_ee_distance = out.min_ee_distance.min((ee1 - c1).norm());
        for k in 1..=arm.joints() {
            let (s0, s1) = f1.link(k);
            let c = segment_distance(c1, s0, s1) - layout.obstacle_radius;
            if c < out.min_link_clearance {
                out.min_link_clearance = c;
                out.worst_link = k;
                out.worst_at = t1;
            }
        }
        let err = (a1 - ee1).norm();
        out.final_error = err;
        out.min_error = out.min_error.min(err);
        if out.reached_at.is_none() && err < REACHED_MM {
            out.reached_at = Some(t1);
        }
    }
    out
}

/// The paper's arm's end-effector at Fig. 10's initial pose, mm.
pub(crate) fn initial_end_effector() -> Point {
    ArmModel::paper().frames(&initial_joints()).end_effector()
}

/// Direction from the initial end-effector to the obstacle: 30 deg, so that the
/// arm (base at the origin, lower right) stays on one side of the obstacle.
fn approach() -> (Point, Point) {
    let th = 30f64.to_radians();
    let dir = Point::new(th.cos(), th.sin());
    (dir, Point::new(-dir.y, dir.x))
}

/// Obstacle radius, mm (touching: a link segment closer than this to the centre).
pub(crate) const OBSTACLE_RADIUS: f64 = 15.0;
/// Table 4's obstacle speed, mm/s.
pub(crate) const OBSTACLE_SPEED: f64 = 8.0;
/// Table 4's object speed, mm/s.
pub(crate) const OBJECT_SPEED: f64 = 63.0;

/// The Fig. 10 layout used as evidence ("orbit"): the obstacle B 150 mm from the
/// end-effector along 30 deg; the object circles B at 45 mm, clockwise, at
/// 63 mm/s, starting on B's far side (15 deg past the line, so the straight line
/// from the end-effector to the object crosses the obstacle, 9 mm from its
/// centre); constant attitude 1.75 rad. `moving`: B moves at 8 mm/s along
/// 120 deg (the object still circles B's starting point). 2.5 s.
///
/// The object stays 45 mm from B, inside its safe area, so the potential field's
/// push keeps the end-effector off it; LRCM reaches it and keeps out of `d_min`.
pub(crate) fn orbit(moving: bool) -> Layout {
    let (dir, left) = approach();
    let b = initial_end_effector() + dir * 150.0;
    let radius = 45.0;
    Layout {
        object: Motion::Circle {
            centre: b,
            radius,
            omega: -OBJECT_SPEED / radius,
            phase: 45f64.to_radians(),
        },
        object_attitude: 1.75,
        obstacle_centre: b,
        obstacle_radius: OBSTACLE_RADIUS,
        obstacle_velocity: if moving {
            left * OBSTACLE_SPEED
        } else {
            Point::zeros()
        },
        duration: 2.5,
    }
}

/// The straight-line layout ("line"): the object starts 300 mm from the
/// end-effector along 30 deg and moves away along that line at 63 mm/s; the
/// obstacle sits on the line 150 mm out, 5 mm to its left; attitude 2.09 rad;
/// `moving`: the obstacle moves at 8 mm/s along 120 deg. 3 s.
pub(crate) fn line(moving: bool) -> Layout {
    let (dir, left) = approach();
    let ee0 = initial_end_effector();
    Layout {
        object: Motion::Line {
            start: ee0 + dir * 300.0,
            velocity: dir * OBJECT_SPEED,
        },
        object_attitude: 2.09,
        obstacle_centre: ee0 + dir * 150.0 + left * 5.0,
        obstacle_radius: OBSTACLE_RADIUS,
        obstacle_velocity: if moving {
            left * OBSTACLE_SPEED
        } else {
            Point::zeros()
        },
        duration: 3.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lrcm_succeeds(o: &Outcome, p: &AvoidParams, what: &str) {
        assert!(
            o.reached_at.is_some(),
            "{what}: LRCM never within 2 mm: {o:?}"
        );
        assert!(
            o.min_ee_distance >= p.d_min,
            "{what}: end-effector inside d_min: {o:?}"
        );
        assert!(o.min_link_clearance > 0.0, "{what}: a link touches: {o:?}");
    }

    #[test]
    fn fig10_orbit_lrcm_reaches_past_static_and_moving_obstacles() {
        let p = AvoidParams::default();
        for moving in [false, true] {
            for limit in [SpeedLimit::Scale, SpeedLimit::PerJoint] {
                let o = run(&orbit(moving), EeAvoidance::Lrcm, &p, limit);
                lrcm_succeeds(&o, &p, &format!("orbit moving={moving} {limit:?}"));
                assert!(o.reached_at.is_some_and(|t| t < 2.0), "{o:?}");
            }
        }
    }

    #[test]
    fn fig10_orbit_potential_field_never_reaches_in_the_static_case() {
        let p = AvoidParams::default();
        let o = run(&orbit(false), EeAvoidance::Apf, &p, SpeedLimit::Scale);
        assert!(o.reached_at.is_none(), "{o:?}");
        // It stays several mm off: eq. 32 at 45 mm is 48 mm/s against 4.8 /s e.
        assert!(o.min_error > 4.0, "{o:?}");
        // Without any avoidance the end-effector cuts inside d_min: LRCM is needed.
        let off = run(&orbit(false), EeAvoidance::Off, &p, SpeedLimit::Scale);
        assert!(off.min_ee_distance < p.d_min, "{off:?}");
    }

    #[test]
    fn fig10_line_lrcm_goes_round_and_the_field_only_escapes_its_saddle_inside_d_min() {
        let p = AvoidParams::default();
        for moving in [false, true] {
            let o = run(&line(moving), EeAvoidance::Lrcm, &p, SpeedLimit::Scale);
            lrcm_succeeds(&o, &p, &format!("line moving={moving}"));
            // The potential field's minimum behind a disc is a saddle: it slides
            // round, but only after pressing the end-effector well inside d_min.
            let a = run(&line(moving), EeAvoidance::Apf, &p, SpeedLimit::Scale);
            assert!(a.min_ee_distance < p.d_min, "{a:?}");
        }
    }

    #[test]
    fn literal_lrcm_near_the_target_misses_it() {
        // With the paper's literal reading (deflect for any obstacle in the safe
        // area) the end-effector keeps being pushed sideways next to an object that
        // sits 45 mm from the obstacle: the "on the way" gate is what lets it reach.
        let p = AvoidParams {
            lrcm_ahead_only: false,
            ..AvoidParams::default()
        };
        let o = run(&orbit(true), EeAvoidance::Lrcm, &p, SpeedLimit::Scale);
        assert!(o.reached_at.is_none(), "{o:?}");
    }

    #[test]
    fn null_space_pushes_links_away_while_the_end_effector_holds() {
        let arm = ArmModel::paper();
        let p = AvoidParams::default();
        for link in 1..=5 {
            let mut q = initial_joints();
            let f0 = arm.frames(&q);
            let x0 = f0.pose();
            let (a, b) = f0.link(link);
            let t = (b - a).normalize();
            let c = (a + b) / 2.0 + Point::new(-t.y, t.x) * 35.0;
            let obs = [Obstacle::still(c, OBSTACLE_RADIUS)];
            let clearance = |q: &Joints| {
                let f = arm.frames(q);
                (1..=arm.joints())
                    .map(|k| {
                        let (s0, s1) = f.link(k);
                        segment_distance(c, s0, s1)
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let c0 = clearance(&q);
            let mut drift: f64 = 0.0;
            for _ in 0..1000 {
                let f = arm.frames(&q);
                let x = f.pose();
                let e = Pose::new(x0.x - x.x, x0.y - x.y, wrap_angle(x0.z - x.z));
                let dls = Dls::new(&arm.jacobian(&f), &DlsParams::default());
                let g = nullspace::gradient(&arm, &f, &obs, &p) * DT;
                let dq = dls.solve(&(e * (MU * DT / PAPER_PERIOD))) + dls.project_null(&g);
                assert!(
                    dq.amax() < MAX_JOINT_SPEED * DT,
                    "link {link}: {}",
                    dq.amax() / DT
                );
                q += dq;
                let x1 = arm.pose(&q);
                drift = drift.max(Point::new(x1.x - x0.x, x1.y - x0.y).norm());
            }
            let c1 = clearance(&q);
            assert!(c1 > c0 + 3.0, "link {link}: clearance {c0} -> {c1}");
            assert!(drift < 0.05, "link {link}: end-effector drifted {drift} mm");
        }
    }

    /// Prints the measured table for the report:
    /// `cargo test -p pursuit-core --release fig10_table -- --ignored --nocapture`.
    #[test]
    #[ignore = "prints the Fig. 10 table"]
    fn fig10_table() {
        let p = AvoidParams::default();
        println!(
            "layout | obstacle | method | reached (s) | min error (mm) | min EE-centre (mm) | min link clearance (mm, link)"
        );
        for (name, make) in [("orbit", orbit as fn(bool) -> Layout), ("line", line)] {
            for moving in [false, true] {
                let l = make(moving);
                if !moving {
                    let (a0, _) = l.object.at(0.0);
                    println!(
                        "{name}: object {:?} at t=0, {:?}; obstacle {:?} r {} v {:?}; attitude {}; {} s",
                        a0,
                        l.object,
                        l.obstacle_centre,
                        l.obstacle_radius,
                        l.obstacle_velocity,
                        l.object_attitude,
                        l.duration
                    );
                } else {
                    println!("{name} moving: obstacle v {:?}", l.obstacle_velocity);
                }
                for m in [EeAvoidance::Lrcm, EeAvoidance::Apf, EeAvoidance::Off] {
                    let o = run(&l, m, &p, SpeedLimit::Scale);
                    println!(
                        "{name} | {} | {m:?} | {} | {:.2} | {:.1} | {:.1} (link {} at {:.2} s)",
                        if moving { "moving" } else { "static" },
                        o.reached_at
                            .map_or("never".to_string(), |t| format!("{t:.3}")),
                        o.min_error,
                        o.min_ee_distance,
                        o.min_link_clearance,
                        o.worst_link,
                        o.worst_at
                    );
                }
            }
        }
    }
}
