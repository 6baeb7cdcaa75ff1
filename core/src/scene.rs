//! Scene motion models (object and obstacles) and seeded sensor noise.
//!
//! Every model is a pure function of time `t` (s, from the start of the run); none
//! allocates when evaluated. Configuration (TOML, see [`crate::scenario`]) builds
//! them once.

use crate::types::{MAX_OBSTACLES, Obstacle, Point, Pose};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// A path in the plane as a function of time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Motion {
    /// Stands still at `at_mm`.
    Static {
        /// Position, mm.
        at_mm: [f64; 2],
    },
    /// Straight line at constant velocity.
    Line {
        /// Position at t = 0, mm.
        start_mm: [f64; 2],
        /// Velocity, mm/s.
        velocity_mm_s: [f64; 2],
    },
    /// Uniform circular motion.
    Circle(Orbit),
    /// `x(t) = sum x_k t^k`, `y(t) = sum y_k t^k` (up to 6 coefficients each).
    Polynomial {
        /// Coefficients of x, mm/s^k, lowest order first.
        x: Vec<f64>,
        /// Coefficients of y, mm/s^k, lowest order first.
        y: Vec<f64>,
    },
    /// Back and forth along an arc (Simulation 1).
    BackAndForth(Swing),
    /// Piecewise-linear path through waypoints at constant speed; stops at the last
    /// one unless `looped`.
    Waypoints {
        /// The waypoints, mm (at least 2).
        points_mm: Vec<[f64; 2]>,
        /// Speed along the path, mm/s.
        speed_mm_s: f64,
        /// Start again from the first point after the last.
        #[serde(default)]
        looped: bool,
    },
}

/// Uniform circular motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    /// Centre, mm.
    pub centre_mm: [f64; 2],
    /// Radius, mm.
    pub radius_mm: f64,
    /// Angular speed, rad/s (positive: counter-clockwise).
    pub angular_speed_rad_s: f64,
    /// Angle at t = 0, rad.
    pub phase_rad: f64,
}

impl Orbit {
    fn validate(&self) -> Result<(), ModelError> {
        finite("centre_mm", &self.centre_mm)?;
        finite("angular_speed_rad_s", &[self.angular_speed_rad_s])?;
        finite("phase_rad", &[self.phase_rad])?;
        positive("radius_mm", self.radius_mm)
    }

    fn position(&self, t: f64) -> Point {
        let a = self.phase_rad + self.angular_speed_rad_s * t;
        p(&self.centre_mm) + self.radius_mm * Point::new(a.cos(), a.sin())
    }
}

/// A swing back and forth along an arc (Simulation 1): the angle
/// `a(t) = centre_angle + amplitude sin(omega t + phase)` on a circle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Swing {
    /// Centre of the arc, mm.
    pub centre_mm: [f64; 2],
    /// Radius of the arc, mm.
    pub radius_mm: f64,
    /// Mid angle of the arc, rad.
    pub centre_angle_rad: f64,
    /// Half the angular extent of the arc, rad.
    pub amplitude_rad: f64,
    /// Angular frequency of the swing, rad/s.
    pub omega_rad_s: f64,
    /// Phase, rad.
    pub phase_rad: f64,
}

impl Swing {
    fn validate(&self) -> Result<(), ModelError> {
        finite("centre_mm", &self.centre_mm)?;
        finite(
            "centre_angle_rad",
            &[
                self.centre_angle_rad,
                self.amplitude_rad,
                self.omega_rad_s,
                self.phase_rad,
            ],
        )?;
        positive("radius_mm", self.radius_mm)
    }

    fn position(&self, t: f64) -> Point {
        let a = self.centre_angle_rad
            + self.amplitude_rad * (self.omega_rad_s * t + self.phase_rad).sin();
        p(&self.centre_mm) + self.radius_mm * Point::new(a.cos(), a.sin())
    }
}

/// Why a motion or attitude model was refused (`what` names the offending field).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}: {reason}")]
pub struct ModelError {
    /// The field, e.g. `radius_mm`.
    pub what: &'static str,
    /// What is wrong with it.
    pub reason: String,
}

fn finite(what: &'static str, v: &[f64]) -> Result<(), ModelError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(ModelError {
            what,
            reason: format!("element {i} is {}, must be finite", v[i]),
        }),
        None => Ok(()),
    }
}

impl Motion {
    /// Checks every number is finite and every size sensible.
    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            Motion::Static { at_mm } => finite("at_mm", at_mm),
            Motion::Line {
                start_mm,
                velocity_mm_s,
            } => {
                finite("start_mm", start_mm)?;
                finite("velocity_mm_s", velocity_mm_s)
            }
            Motion::Circle(orbit) => orbit.validate(),
            Motion::Polynomial { x, y } => {
                for (what, c) in [("x", x), ("y", y)] {
                    if c.is_empty() || c.len() > 6 {
                        return Err(ModelError {
                            what,
                            reason: format!("needs 1 to 6 coefficients, got {}", c.len()),
                        });
                    }
                    finite(what, c)?;
                }
                Ok(())
            }
            Motion::BackAndForth(swing) => swing.validate(),
            Motion::Waypoints {
                points_mm,
                speed_mm_s,
                ..
            } => {
                if points_mm.len() < 2 {
                    return Err(ModelError {
                        what: "points_mm",
                        reason: format!("needs at least 2 points, got {}", points_mm.len()),
                    });
                }
                for p in points_mm {
                    finite("points_mm", p)?;
                }
                positive("speed_mm_s", *speed_mm_s)
            }
        }
    }

    /// Position at time `t`, mm.
    pub fn position(&self, t: f64) -> Point {
        match self {
            Motion::Static { at_mm } => p(at_mm),
            Motion::Line {
                start_mm,
                velocity_mm_s,
            } => p(start_mm) + p(velocity_mm_s) * t,
            Motion::Circle(orbit) => orbit.position(t),
            Motion::Polynomial { x, y } => Point::new(poly(x, t), poly(y, t)),
            Motion::BackAndForth(swing) => swing.position(t),
            Motion::Waypoints {
                points_mm,
                speed_mm_s,
                looped,
            } => waypoint_position(points_mm, *speed_mm_s, *looped, t),
        }
    }

    /// Velocity at time `t`, mm/s (central difference of [`Motion::position`], 0.1 ms).
    pub fn velocity(&self, t: f64) -> Point {
        let h = 1e-4;
        (self.position(t + h) - self.position(t - h)) / (2.0 * h)
    }
}

fn positive(what: &'static str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ModelError {
            what,
            reason: format!("is {v}, must be finite and > 0"),
        })
    }
}

fn p(a: &[f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

fn poly(c: &[f64], t: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, k| acc * t + k)
}

fn waypoint_position(points: &[[f64; 2]], speed: f64, looped: bool, t: f64) -> Point {
    let n = points.len();
    let segs = if looped { n } else { n - 1 };
    let total: f64 = (0..segs)
        .map(|i| (p(&points[(i + 1) % n]) - p(&points[i])).norm())
        .sum();
    if total <= 0.0 {
        return p(&points[0]);
    }
    let mut s = (speed * t.max(0.0)).max(0.0);
    if looped {
        s %= total;
    } else if s >= total {
        return p(&points[n - 1]);
    }
    for i in 0..segs {
        let a = p(&points[i]);
        let b = p(&points[(i + 1) % n]);
        let l = (b - a).norm();
        if s <= l && l > 0.0 {
            return a + (b - a) * (s / l);
        }
        s -= l;
    }
    p(&points[n - 1])
}

/// The object's attitude `Psi_obj(t)`, rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Attitude {
    /// Constant attitude.
    Constant {
        /// rad.
        psi_rad: f64,
    },
    /// `offset + amplitude sin(omega (t + t0))` (Simulation 1: 2.07 + 0.7 sin(2 (t + 0.95))).
    Sine {
        /// rad.
        offset_rad: f64,
        /// rad.
        amplitude_rad: f64,
        /// rad/s.
        omega_rad_s: f64,
        /// s.
        t0_s: f64,
    },
}

impl Attitude {
    /// Checks the numbers are finite.
    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            Attitude::Constant { psi_rad } => finite("psi_rad", &[*psi_rad]),
            Attitude::Sine {
                offset_rad,
                amplitude_rad,
                omega_rad_s,
                t0_s,
            } => finite(
                "attitude",
                &[*offset_rad, *amplitude_rad, *omega_rad_s, *t0_s],
            ),
        }
    }

    /// `Psi_obj(t)`, rad.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Attitude::Constant { psi_rad } => *psi_rad,
            Attitude::Sine {
                offset_rad,
                amplitude_rad,
                omega_rad_s,
                t0_s,
            } => offset_rad + amplitude_rad * (omega_rad_s * (t + t0_s)).sin(),
        }
    }

    /// `dPsi_obj/dt`, rad/s.
    pub fn rate(&self, t: f64) -> f64 {
        match self {
            Attitude::Constant { .. } => 0.0,
            Attitude::Sine {
                amplitude_rad,
                omega_rad_s,
                t0_s,
                ..
            } => amplitude_rad * omega_rad_s * (omega_rad_s * (t + t0_s)).cos(),
        }
    }
}

/// A moving obstacle: a disc of `radius_mm` following `motion`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleModel {
    /// Label for figures and logs (B, C, D, ...).
    #[serde(default)]
    pub name: String,
    /// Radius, mm.
    pub radius_mm: f64,
    /// How its centre moves.
    pub motion: Motion,
}

/// The object to catch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectModel {
    /// How its position moves.
    pub motion: Motion,
    /// How its attitude moves.
    pub attitude: Attitude,
}

/// Object and obstacles: the true scene as a function of time.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The object.
    pub object: ObjectModel,
    /// The obstacles (at most [`MAX_OBSTACLES`]).
    pub obstacles: Vec<ObstacleModel>,
}

impl Scene {
    /// True object pose at `t`.
    pub fn object_pose(&self, t: f64) -> Pose {
        let p = self.object.motion.position(t);
        Pose::new(p.x, p.y, self.object.attitude.at(t))
    }

    /// True object velocity at `t` (mm/s, mm/s, rad/s).
    pub fn object_velocity(&self, t: f64) -> Pose {
        let v = self.object.motion.velocity(t);
        Pose::new(v.x, v.y, self.object.attitude.rate(t))
    }

    /// True obstacles at `t` into `out`; returns how many.
    pub fn obstacles_at(&self, t: f64, out: &mut [Obstacle; MAX_OBSTACLES]) -> usize {
        let n = self.obstacles.len().min(MAX_OBSTACLES);
        for (o, m) in out.iter_mut().zip(&self.obstacles[..n]) {
            *o = Obstacle {
                centre: m.motion.position(t),
                radius: m.radius_mm,
                velocity: m.motion.velocity(t),
            };
        }
        n
    }
}

/// A seeded source of Gaussian sensor noise. Same seed, same numbers, on every
/// machine (ChaCha8 is portable).
#[derive(Debug, Clone)]
pub struct Noise {
    rng: ChaCha8Rng,
}

impl Noise {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One draw from N(0, sigma^2).
    pub fn gaussian(&mut self, sigma: f64) -> f64 {
        let z: f64 = StandardNormal.sample(&mut self.rng);
        sigma * z
    }

    /// An i.i.d. N(0, sigma^2) offset per axis, mm.
    pub fn point(&mut self, sigma: f64) -> Point {
        let x = self.gaussian(sigma);
        Point::new(x, self.gaussian(sigma))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_reproducible_and_has_the_asked_spread() {
        let mut a = Noise::new(7);
        let mut b = Noise::new(7);
        let xs: Vec<f64> = (0..20000).map(|_| a.gaussian(2.0)).collect();
        let ys: Vec<f64> = (0..20000).map(|_| b.gaussian(2.0)).collect();
        assert_eq!(xs, ys);
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!((var.sqrt() - 2.0).abs() < 0.05, "sd {}", var.sqrt());
        let mut c = Noise::new(8);
        assert_ne!(xs[0], c.gaussian(2.0));
    }

    #[test]
    fn motions_follow_their_definitions() {
        let line = Motion::Line {
            start_mm: [1.0, 2.0],
            velocity_mm_s: [3.0, -4.0],
        };
        assert!((line.position(2.0) - Point::new(7.0, -6.0)).norm() < 1e-12);
        assert!((line.velocity(1.0) - Point::new(3.0, -4.0)).norm() < 1e-6);
        let c = Motion::Circle(Orbit {
            centre_mm: [0.0, 0.0],
            radius_mm: 100.0,
            angular_speed_rad_s: 0.5,
            phase_rad: 0.0,
        });
        assert!((c.position(1.0).norm() - 100.0).abs() < 1e-9);
        assert!((c.velocity(1.0).norm() - 50.0).abs() < 1e-4);
        let poly = Motion::Polynomial {
            x: vec![1.0, 0.0, 2.0],
            y: vec![0.0, 1.0],
        };
        assert!((poly.position(3.0) - Point::new(19.0, 3.0)).norm() < 1e-12);
        let w = Motion::Waypoints {
            points_mm: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]],
            speed_mm_s: 5.0,
            looped: false,
        };
        assert!((w.position(3.0) - Point::new(10.0, 5.0)).norm() < 1e-12);
        assert!((w.position(100.0) - Point::new(10.0, 10.0)).norm() < 1e-12);
        let b = Motion::BackAndForth(Swing {
            centre_mm: [0.0, 0.0],
            radius_mm: 50.0,
            centre_angle_rad: 0.0,
            amplitude_rad: 0.5,
            omega_rad_s: 2.0,
            phase_rad: 0.0,
        });
        assert!((b.position(0.0) - Point::new(50.0, 0.0)).norm() < 1e-12);
        let a = Attitude::Sine {
            offset_rad: 2.07,
            amplitude_rad: 0.7,
            omega_rad_s: 2.0,
            t0_s: 0.95,
        };
        assert!((a.at(0.0) - (2.07 + 0.7 * (1.9f64).sin())).abs() < 1e-12);
        let h = 1e-6;
        assert!(((a.at(1.0 + h) - a.at(1.0 - h)) / (2.0 * h) - a.rate(1.0)).abs() < 1e-6);
    }

    #[test]
    fn bad_models_are_refused_naming_the_field() {
        let bad = Motion::Circle(Orbit {
            centre_mm: [0.0, 0.0],
            radius_mm: -1.0,
            angular_speed_rad_s: 1.0,
            phase_rad: 0.0,
        });
        assert_eq!(bad.validate().map_err(|e| e.what), Err("radius_mm"));
        let nan = Motion::Line {
            start_mm: [f64::NAN, 0.0],
            velocity_mm_s: [0.0, 0.0],
        };
        assert_eq!(nan.validate().map_err(|e| e.what), Err("start_mm"));
        let few = Motion::Waypoints {
            points_mm: vec![[0.0, 0.0]],
            speed_mm_s: 1.0,
            looped: false,
        };
        assert!(few.validate().is_err());
    }
}
