//! Complex linear least squares over a basis of at most [`MAX_BASIS`] functions.
//!
//! A planar path is a complex signal `z = x + i y`. Every motion model of
//! [`super::models`] is linear in complex coefficients once its turn rate is
//! fixed: `z(s) = sum_j c_j phi_j(s)`. Fitting `x` and `y` as one complex signal
//! keeps every model equivariant under rotations and translations of the plane.
//!
//! With isotropic noise (i.i.d. `N(0, sigma^2)` per axis) the estimation error of
//! the coefficients is circular, with `E[(c^ - c)(c^ - c)^H] = 2 sigma^2 G^-1`, so
//! the prediction error at `s` is isotropic with per-axis variance
//! `sigma^2 phi(s)^T G^-1 conj(phi(s))` ([`Solution::leverage`]).
//!
//! The normal matrix of a basis holds those of its leading sub-bases in its
//! leading blocks, and so does its Cholesky factor: one pass over the points
//! fits `1, s` (constant velocity), `1, s, s^2`, ... up to `s^4` at once
//! ([`Normal::solve`] takes the number of leading functions). Nothing allocates.
//!
//! The residual sum is `z^H z - |L^-1 b|^2`, exact in arithmetic but carrying
//! rounding of a few `eps z^H z`: callers treat smaller residuals as zero.

use nalgebra::Complex;

/// A complex number.
pub type C = Complex<f64>;
/// Most basis functions of one fit.
pub const MAX_BASIS: usize = 5;
/// Basis function values at one abscissa.
pub type Basis = [C; MAX_BASIS];

/// The normal equations `G c = b` accumulated over points (`G_ij = sum conj(phi_i)
/// phi_j`, `b_i = sum conj(phi_i) z`), lower triangle only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normal {
    p: usize,
    g: [[C; MAX_BASIS]; MAX_BASIS],
    b: [C; MAX_BASIS],
    zz: f64,
    count: usize,
}

/// A solved fit: coefficients, Cholesky factor of `G`, residual sum of squares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// Number of basis functions used.
    pub p: usize,
    /// Coefficients `c_0 .. c_{p-1}`.
    pub c: [C; MAX_BASIS],
    l: [[C; MAX_BASIS]; MAX_BASIS],
    /// Residual sum of squares over both axes, mm^2.
    pub rss: f64,
    /// Points fitted.
    pub count: usize,
}

impl Normal {
    /// Empty normal equations for `p` (at most [`MAX_BASIS`]) basis functions.
    pub fn new(p: usize) -> Self {
        let zero = C::new(0.0, 0.0);
        Self {
            p: p.min(MAX_BASIS),
            g: [[zero; MAX_BASIS]; MAX_BASIS],
            b: [zero; MAX_BASIS],
            zz: 0.0,
            count: 0,
        }
    }

    /// Adds the point `z` with basis values `phi`.
    #[inline]
    pub fn add(&mut self, phi: &Basis, z: C) {
        for i in 0..self.p {
            let ci = phi[i].conj();
            self.b[i] += ci * z;
            for j in 0..=i {
                self.g[i][j] += ci * phi[j];
            }
        }
        self.zz += z.norm_sqr();
        self.count += 1;
    }

    /// Normal equations from sums accumulated elsewhere: `g` the lower triangle
    /// of `G` (`g[i][j] = sum conj(phi_i) phi_j`, `j <= i < p`), `b`, `z^H z` and
    /// the point count.
    pub fn from_sums(
        p: usize,
        g: [[C; MAX_BASIS]; MAX_BASIS],
        b: [C; MAX_BASIS],
        zz: f64,
        count: usize,
    ) -> Self {
        Self {
            p: p.min(MAX_BASIS),
            g,
            b,
            zz,
            count,
        }
    }

    /// Points added.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The least-squares fit with the first `p` basis functions (`p <=` the count
    /// given to [`Normal::new`]). `None` when `G` is singular to working
    /// precision (too few points, or basis functions that coincide on them).
    pub fn solve(&self, p: usize) -> Option<Solution> {
        if p == 0 || p > self.p || self.count < p {
            return None;
        }
        let zero = C::new(0.0, 0.0);
        let mut l = [[zero; MAX_BASIS]; MAX_BASIS];
        for j in 0..p {
            let mut d = self.g[j][j].re;
            for k in 0..j {
                d -= l[j][k].norm_sqr();
            }
            // A pivot lost to rounding: the basis is degenerate on these points.
            if d.is_nan() || d <= 1e-12 * self.g[j][j].re.abs().max(f64::MIN_POSITIVE) {
                return None;
            }
            let ljj = d.sqrt();
            l[j][j] = C::new(ljj, 0.0);
            for i in j + 1..p {
                let mut v = self.g[i][j];
                for k in 0..j {
                    v -= l[i][k] * l[j][k].conj();
                }
                l[i][j] = v / ljj;
            }
        }
        // L y = b, then L^H c = y.
        let mut y = [zero; MAX_BASIS];
        for i in 0..p {
            let mut v = self.b[i];
            for k in 0..i {
                v -= l[i][k] * y[k];
            }
            y[i] = v / l[i][i].re;
        }
        let mut c = [zero; MAX_BASIS];
        for i in (0..p).rev() {
            let mut v = y[i];
            for k in i + 1..p {
                v -= l[k][i].conj() * c[k];
            }
            c[i] = v / l[i][i].re;
        }
        // RSS = z^H z - Re(c^H b) = z^H z - |y|^2.
        let explained: f64 = y[..p].iter().map(|v| v.norm_sqr()).sum();
        let rss = (self.zz - explained).max(0.0);
        Some(Solution {
            p,
            c,
            l,
            rss,
            count: self.count,
        })
    }
}

impl Solution {
    /// The fitted value at basis values `phi`.
    #[inline]
    pub fn eval(&self, phi: &Basis) -> C {
        let mut z = C::new(0.0, 0.0);
        for j in 0..self.p {
            z += self.c[j] * phi[j];
        }
        z
    }

    /// `phi^T G^-1 conj(phi)`: the per-axis variance of the fitted value at `phi`
    /// in units of the per-axis noise variance.
    pub fn leverage(&self, phi: &Basis) -> f64 {
        let zero = C::new(0.0, 0.0);
        let mut u = [zero; MAX_BASIS];
        let mut sum = 0.0;
        for i in 0..self.p {
            let mut v = phi[i].conj();
            for k in 0..i {
                v -= self.l[i][k] * u[k];
            }
            u[i] = v / self.l[i][i].re;
            sum += u[i].norm_sqr();
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn real(v: f64) -> C {
        C::new(v, 0.0)
    }

    fn poly_basis(s: f64) -> Basis {
        [
            real(1.0),
            real(s),
            real(s * s),
            real(s * s * s),
            real(s.powi(4)),
        ]
    }

    #[test]
    fn recovers_a_complex_cubic_and_its_leading_fits() {
        let truth = [
            C::new(1.0, -2.0),
            C::new(0.5, 3.0),
            C::new(-1.5, 0.25),
            C::new(0.1, 0.2),
        ];
        let mut n = Normal::new(4);
        for k in 0..9 {
            let s = (k as f64 - 4.0) / 4.0;
            let phi = poly_basis(s);
            let z: C = (0..4).map(|j| truth[j] * phi[j]).sum();
            n.add(&phi, z);
        }
        let fit = n.solve(4).expect("regular");
        for j in 0..4 {
            assert!((fit.c[j] - truth[j]).norm() < 1e-12, "{j}");
        }
        // Zero up to the rounding of z^H z - |y|^2.
        assert!(fit.rss < 1e-13 * n.zz);
        // The quadratic and the line leave the cubic term as residual.
        let q = n.solve(3).expect("regular");
        let l = n.solve(2).expect("regular");
        assert!(q.rss > 1e-4 && l.rss > q.rss);
    }

    #[test]
    fn leverage_matches_the_sample_variance_of_a_line() {
        // Line through m points at s_k: var(fit at s) / sigma^2 = 1/m + s^2 / sum s_k^2.
        let mut n = Normal::new(2);
        let pts: Vec<f64> = (0..7).map(|k| (k as f64 - 3.0) / 3.0).collect();
        for &s in &pts {
            n.add(&poly_basis(s), real(0.0));
        }
        let fit = n.solve(2).expect("regular");
        let s2: f64 = pts.iter().map(|s| s * s).sum();
        for s in [0.0, 1.0, 2.5] {
            let want = 1.0 / 7.0 + s * s / s2;
            assert!((fit.leverage(&poly_basis(s)) - want).abs() < 1e-12);
        }
    }

    #[test]
    fn too_few_points_or_repeated_abscissas_are_singular() {
        let mut n = Normal::new(3);
        n.add(&poly_basis(0.0), real(1.0));
        n.add(&poly_basis(1.0), real(2.0));
        assert!(n.solve(3).is_none());
        assert!(n.solve(2).is_some());
        let mut same = Normal::new(2);
        for _ in 0..5 {
            same.add(&poly_basis(0.5), real(1.0));
        }
        assert!(same.solve(2).is_none());
        assert!(same.solve(1).is_some());
    }
}
