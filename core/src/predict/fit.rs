//! Least-squares polynomials of degree 0..=2 over equally spaced abscissas
//! (eqs. 15 and 18, and the best mode's fit in time).
//!
//! The abscissas `first, first + 1, ..., first + m - 1` are mapped to
//! `s in [-1, 1]` (centre and half-range), so the normal equations stay well
//! conditioned for any `first` and `m`. With symmetric `s` the odd moments vanish
//! and the normal equations have a closed form: no matrix, no allocation.

/// A fitted polynomial `c0 + c1 s + c2 s^2` in the scaled abscissa `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly {
    /// Coefficients in `s`.
    pub c: [f64; 3],
    /// Abscissa mapped to `s = 0`.
    pub centre: f64,
    /// Abscissa units per unit of `s` (half-range, at least 1).
    pub scale: f64,
}

impl Poly {
    /// The polynomial at abscissa `t` (in the caller's units, e.g. sample index).
    pub fn eval(&self, t: f64) -> f64 {
        let s = (t - self.centre) / self.scale;
        self.c[0] + s * (self.c[1] + s * self.c[2])
    }
}

/// A fit and what a significance test on its quadratic term needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// The polynomial.
    pub poly: Poly,
    /// Degree actually fitted (`min(asked, m - 1)`).
    pub degree: usize,
    /// Residual sum of squares.
    pub rss: f64,
    /// `(G^-1)[2][2]`, G the normal matrix in `s` (variance factor of `c2`); 0
    /// below degree 2.
    pub var_c2: f64,
    /// The moments `(m, sum s^2, sum s^4)` of the normal matrix.
    moments: [f64; 3],
}

impl Fit {
    /// `phi(t)^T G^-1 phi(t)`: the variance of the fitted value at abscissa `t`
    /// in units of the noise variance (`phi = (1, s, s^2)` up to the degree).
    pub fn leverage(&self, t: f64) -> f64 {
        let [m, s2, s4] = self.moments;
        let s = (t - self.poly.centre) / self.poly.scale;
        match self.degree {
            0 => 1.0 / m,
            1 => 1.0 / m + s * s / s2,
            _ => (s4 - 2.0 * s2 * s * s + m * s.powi(4)) / (m * s4 - s2 * s2) + s * s / s2,
        }
    }
}

/// Fits `ys[k]` at abscissa `first + k` with degree `min(degree, 2, ys.len() - 1)`.
/// `None` for an empty `ys`.
pub fn fit(first: f64, ys: &[f64], degree: usize) -> Option<Fit> {
    let m = ys.len();
    if m == 0 {
        return None;
    }
    let degree = degree.min(2).min(m - 1);
    let half = (m as f64 - 1.0) / 2.0;
    let centre = first + half;
    let scale = half.max(1.0);
    let s_of = |k: usize| (k as f64 - half) / scale;
    let mf = m as f64;
    let (mut s2, mut s4, mut sy, mut ssy, mut s2y) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, &y) in ys.iter().enumerate() {
        let s = s_of(k);
        s2 += s * s;
        s4 += s * s * s * s;
        sy += y;
        ssy += s * y;
        s2y += s * s * y;
    }
    let mut c = [sy / mf, 0.0, 0.0];
    let mut var_c2 = 0.0;
    if degree >= 1 {
        c[1] = ssy / s2;
    }
    if degree >= 2 {
        // [m s2; s2 s4] [c0; c2] = [sy; s2y]
        let det = mf * s4 - s2 * s2;
        c[0] = (s4 * sy - s2 * s2y) / det;
        c[2] = (mf * s2y - s2 * sy) / det;
        var_c2 = mf / det;
    }
    let poly = Poly { c, centre, scale };
    let rss = ys
        .iter()
        .enumerate()
        .map(|(k, &y)| (y - poly.eval(first + k as f64)).powi(2))
        .sum();
    Some(Fit {
        poly,
        degree,
        rss,
        var_c2,
        moments: [mf, s2, s4],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// Samples at `t = 1, 2, ...` for the dense comparisons.
    const SAMPLES: [f64; 7] = [1.0, 3.5, 2.0, 8.0, 7.5, 4.0, 9.0];

    /// The dense design matrix of a degree-`degree` fit at `t = 1 ..= m`.
    fn design(m: usize, degree: usize) -> DMatrix<f64> {
        DMatrix::from_fn(m, degree + 1, |r, c| (1.0 + r as f64).powi(c as i32))
    }

    #[test]
    fn recovers_exact_quadratics() {
        for m in 3..12 {
            let f = |t: f64| 2.0 - 0.5 * t + 0.25 * t * t;
            let ys: Vec<f64> = (0..m).map(|k| f(7.0 + k as f64)).collect();
            let fit = fit(7.0, &ys, 2).expect("non-empty");
            assert_eq!(fit.degree, 2);
            for t in [0.0, 7.0, 30.0] {
                assert!((fit.poly.eval(t) - f(t)).abs() < 1e-9 * (1.0 + f(t).abs()));
            }
            assert!(fit.rss < 1e-18);
        }
    }

    #[test]
    fn matches_dense_least_squares() {
        let ys = SAMPLES;
        for degree in 0..=2 {
            let a = design(ys.len(), degree);
            let coef = a
                .clone()
                .svd(true, true)
                .solve(&DVector::from_column_slice(&ys), 1e-12)
                .expect("full rank");
            let fit = fit(1.0, &ys, degree).expect("non-empty");
            assert_eq!(fit.degree, degree);
            for t in [0.0f64, 3.0, 12.0] {
                let dense: f64 = (0..=degree).map(|p| coef[p] * t.powi(p as i32)).sum();
                assert!(
                    (fit.poly.eval(t) - dense).abs() < 1e-9,
                    "deg {degree} t {t}"
                );
            }
            let rss = (a * coef - DVector::from_column_slice(&ys)).norm_squared();
            assert!((fit.rss - rss).abs() < 1e-9);
        }
    }

    #[test]
    fn leverage_matches_the_dense_formula() {
        let ys = SAMPLES;
        for degree in 0..=2 {
            let a = design(ys.len(), degree);
            let g_inv = (a.transpose() * &a).try_inverse().expect("regular");
            let f = fit(1.0, &ys, degree).expect("non-empty");
            for t in [0.0f64, 4.0, 12.0] {
                let phi = DVector::from_fn(degree + 1, |c, _| t.powi(c as i32));
                let dense = (phi.transpose() * &g_inv * &phi)[(0, 0)];
                assert!(
                    (f.leverage(t) - dense).abs() < 1e-9 * dense.max(1.0),
                    "{degree} {t}"
                );
            }
        }
    }

    #[test]
    fn degree_drops_with_few_points() {
        assert_eq!(fit(0.0, &[1.0, 2.0], 2).expect("non-empty").degree, 1);
        let one = fit(5.0, &[4.0], 2).expect("non-empty");
        assert_eq!(one.degree, 0);
        assert_eq!(one.poly.eval(100.0), 4.0);
        assert!(fit(0.0, &[], 2).is_none());
    }
}
