//! The random scene distribution of `pursuit suite`: pure and seeded, so scene `i`
//! of seed `s` is the same scene on every machine, whatever else is drawn.
//!
//! Every key of [`Distribution`] is documented with its unit, and the whole
//! distribution, key by key, in `config/scenarios/README.md` ("Random scenes").
//!
//! A draw is a whole scene (arm, start pose, object, obstacles). It is **excluded**
//! and drawn again only when no controller could solve it, and each exclusion is
//! named and counted ([`Exclusion`]):
//! - an obstacle overlapping a link of the arm at t = 0;
//! - an obstacle whose path sweeps over the fixed base (its surface comes within
//!   [`Distribution::base_margin_mm`] of the base, where no link can move away);
//! - an object that passes through an obstacle (its centre inside the disc);
//! - a scene in which no motion of joint 1 keeps link 1, which only turns about
//!   the base, clear of the obstacles (one circling the base within its reach, or
//!   one that drives it into a joint limit): [`base_link_trapped`], exact in that
//!   one dimension. The rest of the arm is left to the controller.
//!
//! "Within reach for the whole scene" is part of the distribution, not an
//! exclusion: the object's path is drawn inside an annulus of the reach, and its
//! attitude so that the wrist (the base of the last link) stays reachable by the
//! other links all along; a path or attitude that fails is drawn again.

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::arm::{ArmModel, joints_from};
use crate::geometry::segment_point_distance;
use crate::scenario::{
    ArmSection, ControllerSection, GraspSection, PlannerSection, Scenario, SensorSection,
};
use crate::scene::{Attitude, Motion, ObjectModel, ObstacleModel, Orbit};
use crate::types::Point;

mod distribution;
mod trapped;
pub use distribution::{Distribution, DistributionError};
pub use trapped::{base_link_clear_way_until, base_link_trapped};

/// Why a draw was excluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Exclusion {
    /// An obstacle overlaps a link of the arm at t = 0.
    ObstacleOverlapsArm,
    /// An obstacle's path sweeps over the fixed base.
    ObstacleOverBase,
    /// The object passes through an obstacle.
    ObjectThroughObstacle,
    /// No motion of joint 1 (within its limits and speed limit) keeps link 1 clear
    /// of the obstacles for the whole scene ([`base_link_trapped`]).
    BaseLinkTrapped,
}

impl Exclusion {
    /// Every exclusion, in report order.
    pub const ALL: [Exclusion; 4] = [
        Exclusion::ObstacleOverlapsArm,
        Exclusion::ObstacleOverBase,
        Exclusion::ObjectThroughObstacle,
        Exclusion::BaseLinkTrapped,
    ];

    /// snake_case name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Exclusion::ObstacleOverlapsArm => "obstacle_overlaps_arm",
            Exclusion::ObstacleOverBase => "obstacle_over_base",
            Exclusion::ObjectThroughObstacle => "object_through_obstacle",
            Exclusion::BaseLinkTrapped => "base_link_trapped",
        }
    }
}

/// Excluded draws by reason (indexed like [`Exclusion::ALL`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExclusionCounts(pub [usize; 4]);

impl ExclusionCounts {
    /// Counts one.
    pub fn add(&mut self, e: Exclusion) {
        self.0[e as usize] += 1;
    }
    /// The count of one reason.
    pub fn of(&self, e: Exclusion) -> usize {
        self.0[e as usize]
    }
    /// All excluded draws.
    pub fn total(&self) -> usize {
        self.0.iter().sum()
    }
    /// Adds another's counts.
    pub fn merge(&mut self, o: &ExclusionCounts) {
        for (a, b) in self.0.iter_mut().zip(o.0) {
            *a += b;
        }
    }
}

/// One generated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// The scene as a scenario (write it with [`Scenario::to_toml`]).
    pub scenario: Scenario,
    /// Draws excluded before this one, by reason.
    pub excluded: ExclusionCounts,
    /// The scene still fails an exclusion after [`Distribution::max_draws`] draws.
    pub gave_up: bool,
}

/// Time step of the exclusion and reach checks, s.
pub const CHECK_STEP_S: f64 = 0.01;

/// Scene `index` of `seed`: the same on every machine, independent of the others.
pub fn generate(d: &Distribution, seed: u64, index: u64) -> Generated {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let mut excluded = ExclusionCounts::default();
    let mut last = None;
    for _ in 0..d.max_draws.max(1) {
        let s = draw(d, &mut rng, seed, index);
        match exclusion(&s, d) {
            None => {
                return Generated {
                    scenario: s,
                    excluded,
                    gave_up: false,
                };
            }
            Some(e) => excluded.add(e),
        }
        last = Some(s);
    }
    Generated {
        scenario: last.unwrap_or_else(|| draw(d, &mut rng, seed, index)),
        excluded,
        gave_up: true,
    }
}

/// The first exclusion a scene falls under, if any.
pub fn exclusion(s: &Scenario, d: &Distribution) -> Option<Exclusion> {
    let arm = ArmModel::new(&s.arm.lengths_mm).ok()?;
    let frames = arm.frames(&joints_from(&s.arm.initial_rad).ok()?);
    for o in &s.obstacles {
        let c = o.motion.position(0.0);
        let touches = (1..=frames.links()).any(|k| {
            let (a, b) = frames.link(k);
            segment_point_distance(a, b, c) <= o.radius_mm
        });
        if touches {
            return Some(Exclusion::ObstacleOverlapsArm);
        }
    }
    let steps = (s.duration_s / CHECK_STEP_S).ceil() as usize;
    for k in 0..=steps {
        let t = (k as f64 * CHECK_STEP_S).min(s.duration_s);
        let x = s.object.motion.position(t);
        for o in &s.obstacles {
            let c = o.motion.position(t);
            if c.norm() < o.radius_mm + d.base_margin_mm {
                return Some(Exclusion::ObstacleOverBase);
            }
            if (x - c).norm() < o.radius_mm {
                return Some(Exclusion::ObjectThroughObstacle);
            }
        }
    }
    if base_link_trapped(s) {
        return Some(Exclusion::BaseLinkTrapped);
    }
    None
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

fn symmetric(rng: &mut ChaCha8Rng, x: f64) -> f64 {
    uniform(rng, (-x, x))
}

fn unit(a: f64) -> Point {
    Point::new(a.cos(), a.sin())
}

/// A point uniform over the annulus `[r0, r1]` (by area).
fn in_annulus(rng: &mut ChaCha8Rng, r0: f64, r1: f64) -> Point {
    let r = (uniform(rng, (r0 * r0, r1 * r1))).sqrt();
    unit(rng.random_range(0.0..TAU)) * r
}

fn arr(p: Point) -> [f64; 2] {
    [round3(p.x), round3(p.y)]
}

/// Rounds to 0.001 so the written scenario file reads back as the same numbers.
fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn draw(d: &Distribution, rng: &mut ChaCha8Rng, seed: u64, index: u64) -> Scenario {
    let n = d.joint_counts[rng.random_range(0..d.joint_counts.len().max(1))];
    let reach = uniform(rng, d.reach_mm);
    let shares: Vec<f64> = (0..n)
        .map(|_| 1.0 + symmetric(rng, d.link_spread))
        .collect();
    let total: f64 = shares.iter().sum();
    let lengths: Vec<f64> = shares.iter().map(|s| round3(reach * s / total)).collect();
    let reach: f64 = lengths.iter().sum();
    let mut initial = vec![round3(symmetric(rng, d.start_base_rad))];
    initial.extend((1..n).map(|_| round3(symmetric(rng, d.start_joint_rad))));
    let arm = ArmModel::new(&lengths).expect("drawn lengths are positive");
    let q = joints_from(&initial).expect("drawn joints");
    let ee0 = arm.frames(&q).end_effector();

    let object = draw_object(d, rng, &lengths, reach);
    let ref_t = d.in_the_way_at_s.min(d.duration_s);
    let obj_ref = object.motion.position(ref_t);
    let k = rng.random_range(d.obstacle_count.0..=d.obstacle_count.1.max(d.obstacle_count.0));
    let obstacles = (0..k)
        .map(|j| {
            let r = round3(uniform(rng, d.obstacle_radius_mm));
            let at = if rng.random_bool(d.in_the_way_fraction.clamp(0.0, 1.0)) {
                let f = rng.random_range(0.2..0.8);
                let along = obj_ref - ee0;
                let side = Point::new(-along.y, along.x) / along.norm().max(1e-9);
                ee0 + along * f + side * symmetric(rng, d.in_the_way_offset_mm)
            } else {
                in_annulus(rng, 0.0, 1.1 * reach)
            };
            ObstacleModel {
                name: obstacle_name(j),
                radius_mm: r,
                motion: draw_obstacle_motion(d, rng, at, ref_t),
            }
        })
        .collect();

    Scenario {
        name: format!("suite-{seed}-{index:04}"),
        description: format!(
            "pursuit suite: scene {index} of seed {seed} ({n} joints, {k} obstacles)"
        ),
        duration_s: d.duration_s,
        arm: ArmSection {
            lengths_mm: lengths,
            model_lengths_mm: None,
            initial_rad: initial,
            joint_min_rad: -d.joint_limit_rad,
            joint_max_rad: d.joint_limit_rad,
            max_velocity_rad_s: d.max_velocity_rad_s,
        },
        object,
        obstacles,
        sensor: SensorSection {
            seed: seed.wrapping_mul(1_000_003).wrapping_add(index),
            ..SensorSection::default()
        },
        controller: ControllerSection::default(),
        planner: PlannerSection::default(),
        grasp: GraspSection::default(),
    }
}

fn obstacle_name(j: usize) -> String {
    // B, C, D, ... as in the paper (A is the object).
    let letters = b"BCDEFGHIJKLMNOPQRSTUVWXYZ";
    match letters.get(j) {
        Some(c) => (*c as char).to_string(),
        None => format!("O{j}"),
    }
}

/// The object's path and attitude, within reach for the whole scene.
fn draw_object(d: &Distribution, rng: &mut ChaCha8Rng, lengths: &[f64], reach: f64) -> ObjectModel {
    let (r0, r1) = (d.object_annulus.0 * reach, d.object_annulus.1 * reach);
    let last = lengths[lengths.len() - 1];
    let wrist_max = d.wrist_reach_fraction * (reach - last);
    let others_max = lengths[..lengths.len() - 1]
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let wrist_min = (2.0 * others_max - (reach - last)).max(0.0) + 0.05 * reach;
    let steps = (d.duration_s / CHECK_STEP_S).ceil() as usize;
    let times = || (0..=steps).map(|k| (k as f64 * CHECK_STEP_S).min(d.duration_s));
    for _ in 0..d.max_draws.max(1) {
        let speed = uniform(rng, d.object_speed_mm_s);
        let motion = match rng.random_range(0..3) {
            0 => {
                let p0 = in_annulus(rng, r0, r1);
                let v = unit(rng.random_range(0.0..TAU)) * speed;
                Motion::Line {
                    start_mm: arr(p0),
                    velocity_mm_s: arr(v),
                }
            }
            1 => {
                let rho = rng.random_range(60.0..200.0_f64.min(0.5 * (r1 - r0)).max(61.0));
                let centre = in_annulus(rng, 0.0, r1);
                let w = speed / rho * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                Motion::Circle(Orbit {
                    centre_mm: arr(centre),
                    radius_mm: round3(rho),
                    angular_speed_rad_s: (w * 1e6).round() / 1e6,
                    phase_rad: round3(rng.random_range(0.0..TAU)),
                })
            }
            _ => {
                let m = rng.random_range(3..=5);
                Motion::Waypoints {
                    points_mm: (0..m).map(|_| arr(in_annulus(rng, r0, r1))).collect(),
                    speed_mm_s: round3(speed),
                    looped: false,
                }
            }
        };
        if !times().all(|t| {
            let r = motion.position(t).norm();
            r >= r0 && r <= r1
        }) {
            continue;
        }
        let mid = motion.position(0.5 * d.duration_s);
        for _ in 0..20 {
            let psi = round3(mid.y.atan2(mid.x) + symmetric(rng, d.attitude_spread_rad));
            let back = unit(psi) * last;
            let ok = times().all(|t| {
                let w = (motion.position(t) - back).norm();
                w <= wrist_max && w >= wrist_min
            });
            if ok {
                return ObjectModel {
                    motion,
                    attitude: Attitude::Constant {
                        psi_rad: crate::types::wrap_angle(psi),
                    },
                };
            }
        }
    }
    // A distribution whose annulus admits no path: a still object, pointing outwards.
    let at = Point::new(0.5 * (r0 + r1), 0.0);
    ObjectModel {
        motion: Motion::Static { at_mm: arr(at) },
        attitude: Attitude::Constant { psi_rad: 0.0 },
    }
}

/// A static or moving obstacle that is at `at` at time `ref_t`.
fn draw_obstacle_motion(d: &Distribution, rng: &mut ChaCha8Rng, at: Point, ref_t: f64) -> Motion {
    let speed = uniform(rng, d.obstacle_speed_mm_s);
    match rng.random_range(0..4) {
        0 => Motion::Static { at_mm: arr(at) },
        1 => {
            let v = unit(rng.random_range(0.0..TAU)) * speed;
            Motion::Line {
                start_mm: arr(at - v * ref_t),
                velocity_mm_s: arr(v),
            }
        }
        2 => {
            let rho: f64 = rng.random_range(30.0..150.0);
            let w = speed / rho * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let w = (w * 1e6).round() / 1e6;
            let a_ref = rng.random_range(0.0..TAU);
            let phase = round3(a_ref - w * ref_t);
            let a_ref = phase + w * ref_t;
            Motion::Circle(Orbit {
                centre_mm: arr(at - unit(a_ref) * rho),
                radius_mm: round3(rho),
                angular_speed_rad_s: w,
                phase_rad: phase,
            })
        }
        _ => {
            let m = rng.random_range(2..=4);
            let mut pts: Vec<Point> = vec![Point::zeros()];
            for _ in 1..m {
                let step = unit(rng.random_range(0.0..TAU)) * rng.random_range(50.0..250.0);
                pts.push(pts[pts.len() - 1] + step);
            }
            let speed = round3(speed);
            let raw = Motion::Waypoints {
                points_mm: pts.iter().map(|p| [p.x, p.y]).collect(),
                speed_mm_s: speed,
                looped: true,
            };
            let shift = at - raw.position(ref_t);
            Motion::Waypoints {
                points_mm: pts.iter().map(|p| arr(p + shift)).collect(),
                speed_mm_s: speed,
                looped: true,
            }
        }
    }
}

#[cfg(test)]
mod tests;
