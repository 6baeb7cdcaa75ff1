//! A family of test paths beyond the paper's three (Fig. 9): the motions a real
//! scene has (people, conveyors, other robots), each a function of the sample
//! index `j` in mm, sized like the paper's curves (3 to 13 mm per sample, the
//! window of 40 samples turning up to about 4 rad).
//!
//! The random smooth curves come from a seeded generator ([`Curve::Random`]):
//! speed and turn rate are each a constant plus three sinusoids of random
//! amplitude, period (60 to 240 samples) and phase, integrated in time, so the
//! same seed gives the same path on every machine.

use crate::types::Point;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};

/// A test path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Curve {
    /// Archimedean spiral widening at a constant angular rate, counter-clockwise.
    SpiralOut,
    /// Archimedean spiral narrowing, clockwise.
    SpiralIn,
    /// Lissajous figure, frequencies 2 : 3, slow (about a radian of each phase
    /// over the 60 samples).
    Lissajous,
    /// Lissajous figure, frequencies 2 : 3, fast (1.8 and 2.7 rad over 60
    /// samples): no model of the set follows it far.
    LissajousFast,
    /// A sine wave along a straight axis.
    Sine,
    /// A straight line at a constant acceleration.
    Accelerating,
    /// A straight line whose speed decays exponentially (stopping, never reversing).
    Decelerating,
    /// A straight line whose speed goes smoothly from 0 to 8 mm per sample and back.
    StopAndGo,
    /// A circle of radius 150 mm, clockwise.
    CircleCw,
    /// The same circle counter-clockwise.
    CircleCcw,
    /// A random smooth curve from this seed.
    Random(u64),
}

/// The family, in table order.
pub const FAMILY: [Curve; 14] = [
    Curve::SpiralOut,
    Curve::SpiralIn,
    Curve::Lissajous,
    Curve::LissajousFast,
    Curve::Sine,
    Curve::Accelerating,
    Curve::Decelerating,
    Curve::StopAndGo,
    Curve::CircleCw,
    Curve::CircleCcw,
    Curve::Random(1),
    Curve::Random(2),
    Curve::Random(3),
    Curve::Random(4),
];

impl Curve {
    /// Row name (`spiral_out`, ..., `random_1`).
    pub fn name(self) -> String {
        match self {
            Curve::SpiralOut => "spiral_out".into(),
            Curve::SpiralIn => "spiral_in".into(),
            Curve::Lissajous => "lissajous".into(),
            Curve::LissajousFast => "lissajous_fast".into(),
            Curve::Sine => "sine".into(),
            Curve::Accelerating => "accelerating".into(),
            Curve::Decelerating => "decelerating".into(),
            Curve::StopAndGo => "stop_and_go".into(),
            Curve::CircleCw => "circle_cw".into(),
            Curve::CircleCcw => "circle_ccw".into(),
            Curve::Random(seed) => format!("random_{seed}"),
        }
    }

    /// The points at samples `0 .. n`, mm.
    pub fn points(self, n: usize) -> Vec<Point> {
        if let Curve::Random(seed) = self {
            return random_curve(seed, n);
        }
        (0..n).map(|j| self.closed_form(j as f64)).collect()
    }

    fn closed_form(self, j: f64) -> Point {
        let polar = |r: f64, a: f64| Point::new(r * a.cos(), r * a.sin());
        let along = |s: f64, heading: f64| Point::new(s * heading.cos(), s * heading.sin());
        match self {
            Curve::SpiralOut => polar(150.0 + 2.0 * j, 0.02 * j),
            Curve::SpiralIn => polar(280.0 - 2.0 * j, -0.025 * j),
            Curve::Lissajous => {
                Point::new(300.0 * (0.02 * j).sin(), 200.0 * (0.03 * j + 0.5).sin())
            }
            Curve::LissajousFast => {
                Point::new(250.0 * (0.03 * j).sin(), 150.0 * (0.045 * j + 0.5).sin())
            }
            Curve::Sine => Point::new(5.0 * j, 50.0 * (0.04 * j).sin()),
            Curve::Accelerating => along(1.0 * j + 0.06 * j * j, 0.4),
            Curve::Decelerating => along(10.0 * 30.0 * (1.0 - (-j / 30.0).exp()), 2.0),
            Curve::StopAndGo => {
                let period = 50.0;
                along(4.0 * (j - period / TAU * (TAU * j / period).sin()), -0.3)
            }
            Curve::CircleCw => polar(150.0, PI / 2.0 - 0.04 * j),
            Curve::CircleCcw => polar(150.0, PI / 2.0 + 0.04 * j),
            // `points` integrates the random curves once for all samples.
            Curve::Random(seed) => random_curve(seed, j as usize + 1)
                .last()
                .copied()
                .unwrap_or_else(Point::zeros),
        }
    }
}

/// Speed and turn rate from seeded sinusoids, integrated with 16 midpoint
/// steps per sample.
fn random_curve(seed: u64, n: usize) -> Vec<Point> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5EED_0000 + seed);
    let mut wave = |mean: f64, amplitude: f64| {
        let v: [(f64, f64, f64); 3] = core::array::from_fn(|_| {
            (
                rng.random_range(-amplitude..amplitude),
                TAU / rng.random_range(60.0..240.0),
                rng.random_range(0.0..TAU),
            )
        });
        move |j: f64| mean + v.iter().map(|(a, f, p)| a * (f * j + p).sin()).sum::<f64>()
    };
    let speed = wave(5.0, 0.6); // mm per sample, 3.2 to 6.8
    let turn = wave(0.0, 0.008); // rad per sample, at most 0.024
    let mut heading = rng.random_range(0.0..TAU);
    let mut p = Point::zeros();
    let mut out = Vec::with_capacity(n);
    const SUB: usize = 16;
    for j in 0..n {
        out.push(p);
        for k in 0..SUB {
            let t = j as f64 + (k as f64 + 0.5) / SUB as f64;
            let h = heading + turn(t) / (2.0 * SUB as f64);
            p += Point::new(h.cos(), h.sin()) * (speed(t) / SUB as f64);
            heading += turn(t) / SUB as f64;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_are_smooth_and_sized_like_the_papers() {
        for c in FAMILY {
            let p = c.points(60);
            assert_eq!(p.len(), 60);
            let steps: Vec<f64> = p.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
            let max = steps.iter().copied().fold(0.0, f64::max);
            assert!(max < 16.0 && max > 2.0, "{}: max step {max}", c.name());
            // No jumps: successive steps differ by little.
            for w in steps.windows(2) {
                assert!((w[1] - w[0]).abs() < 1.5, "{}", c.name());
            }
        }
    }

    #[test]
    fn random_curves_are_reproducible_and_differ_by_seed() {
        assert_eq!(Curve::Random(3).points(60), Curve::Random(3).points(60));
        assert_ne!(Curve::Random(3).points(60), Curve::Random(4).points(60));
    }
}
