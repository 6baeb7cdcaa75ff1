//! Scene motion models and seeded sensor noise.

use crate::types::Point;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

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
}
