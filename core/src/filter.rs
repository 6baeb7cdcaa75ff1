//! The spline filter (eqs. 12-13; ISO 16610-22, open profile, no tension):
//! `(I + beta^4 Q) w = z`.
//!
//! `Q = D2^T D2`, with `D2` the `(n-2) x n` second-difference matrix (rows
//! `1, -2, 1`). For `n >= 5` its main diagonal is `1, 5, 6, ..., 6, 5, 1`, the first
//! off-diagonal `-2, -4, ..., -4, -2`, the second off-diagonal `1`; `n = 3, 4` differ
//! and are built from `D2` the same way; `n <= 2` gives `Q = 0`, so `w = z`.
//!
//! `A = I + beta^4 Q` is symmetric positive definite and pentadiagonal. It is
//! factored as `L D L^T` (unit lower `L` with two sub-diagonals) in O(n); the factor
//! depends only on `(n, beta)`, so [`SplineFilter`] keeps it and reuses it for the
//! next profile of the same length (the x and y coordinates of one path).
//!
//! A straight line passes unchanged: `D2` annihilates it, so `Q z = 0`.

use thiserror::Error;

/// `beta = 1 / (2 sin(pi dx / lambda_c))` (eq. 13).
pub fn beta(dx: f64, cutoff: f64) -> f64 {
    1.0 / (2.0 * (std::f64::consts::PI * dx / cutoff).sin())
}

/// Why the filter refused.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum FilterError {
    /// The sample interval must be positive and finite.
    #[error("sample interval must be positive and finite, got {dx_mm} mm")]
    BadSampleInterval {
        /// The interval given, mm.
        dx_mm: f64,
    },
    /// The cut-off must be finite and longer than the sample interval.
    #[error(
        "cut-off length must be finite and longer than the sample interval {dx_mm} mm, got {cutoff_mm} mm"
    )]
    BadCutoff {
        /// The interval given, mm.
        dx_mm: f64,
        /// The cut-off given, mm.
        cutoff_mm: f64,
    },
    /// More points than the buffers were sized for.
    #[error("profile has {got} points, the filter was sized for at most {max}")]
    TooManyPoints {
        /// Points given.
        got: usize,
        /// The `max_points` given to [`SplineFilter::new`].
        max: usize,
    },
    /// Input and output slices differ in length.
    #[error("input has {input} points but the output has room for {output}")]
    LengthMismatch {
        /// Input length.
        input: usize,
        /// Output length.
        output: usize,
    },
    /// An input value is NaN or infinite.
    #[error("input value at index {index} is not finite ({value})")]
    NonFinite {
        /// Index of the first bad value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The result overflowed (inputs near the limits of f64).
    #[error("filtered value at index {index} is not finite (input too large)")]
    Overflow {
        /// Index of the first bad output.
        index: usize,
    },
}

/// The three bands of `Q = D2^T D2` for `n` points: `(main, first off, second off)`,
/// entry `k` of a band being `Q[k][k]`, `Q[k+1][k]`, `Q[k+2][k]`. Writes the first
/// `n`, `n-1`, `n-2` entries of the slices (zero for `n <= 2`).
pub fn q_bands(n: usize, main: &mut [f64], off1: &mut [f64], off2: &mut [f64]) {
    main[..n].fill(0.0);
    off1[..n.saturating_sub(1)].fill(0.0);
    off2[..n.saturating_sub(2)].fill(0.0);
    // Row r of D2 has 1, -2, 1 at columns r, r+1, r+2; add its outer product.
    const C: [f64; 3] = [1.0, -2.0, 1.0];
    for r in 0..n.saturating_sub(2) {
        for a in 0..3 {
            main[r + a] += C[a] * C[a];
        }
        off1[r] += C[0] * C[1];
        off1[r + 1] += C[1] * C[2];
        off2[r] += C[0] * C[2];
    }
}

/// The spline filter with preallocated buffers: no allocation after [`SplineFilter::new`].
#[derive(Debug, Clone)]
pub struct SplineFilter {
    beta4: f64,
    max_points: usize,
    /// Length the factor below is for (`None` before the first call).
    factored_n: Option<usize>,
    /// `D` of `L D L^T`.
    d: Vec<f64>,
    /// `L[k][k-1]` at index k.
    l1: Vec<f64>,
    /// `L[k][k-2]` at index k.
    l2: Vec<f64>,
    /// Scratch for the bands of `Q`.
    q0: Vec<f64>,
    q1: Vec<f64>,
    q2: Vec<f64>,
}

impl SplineFilter {
    /// A filter for sample interval `dx_mm` (paper: 1 mm) and cut-off `cutoff_mm`
    /// (paper: 40 mm) for profiles of at most `max_points` points.
    pub fn new(dx_mm: f64, cutoff_mm: f64, max_points: usize) -> Result<Self, FilterError> {
        if !(dx_mm.is_finite() && dx_mm > 0.0) {
            return Err(FilterError::BadSampleInterval { dx_mm });
        }
        if !(cutoff_mm.is_finite() && cutoff_mm > dx_mm) {
            return Err(FilterError::BadCutoff { dx_mm, cutoff_mm });
        }
        let b = beta(dx_mm, cutoff_mm);
        let buf = || vec![0.0; max_points];
        Ok(Self {
            beta4: b * b * b * b,
            max_points,
            factored_n: None,
            d: buf(),
            l1: buf(),
            l2: buf(),
            q0: buf(),
            q1: buf(),
            q2: buf(),
        })
    }

    /// `beta^4` (eq. 12).
    pub fn beta4(&self) -> f64 {
        self.beta4
    }

    /// Most points one profile may have.
    pub fn max_points(&self) -> usize {
        self.max_points
    }

    /// Factors `I + beta^4 Q` for `n` points as `L D L^T` (pentadiagonal recurrence).
    fn factor(&mut self, n: usize) {
        if self.factored_n == Some(n) {
            return;
        }
        q_bands(n, &mut self.q0, &mut self.q1, &mut self.q2);
        let b4 = self.beta4;
        for k in 0..n {
            let a0 = 1.0 + b4 * self.q0[k];
            let mut dk = a0;
            let mut l2 = 0.0;
            let mut l1 = 0.0;
            if k >= 2 {
                // A[k][k-2] = l2 d[k-2]
                l2 = b4 * self.q2[k - 2] / self.d[k - 2];
                dk -= l2 * l2 * self.d[k - 2];
            }
            if k >= 1 {
                // A[k][k-1] = l1 d[k-1] + l2 d[k-2] L[k-1][k-2]
                let mut a1 = b4 * self.q1[k - 1];
                if k >= 2 {
                    a1 -= l2 * self.d[k - 2] * self.l1[k - 1];
                }
                l1 = a1 / self.d[k - 1];
                dk -= l1 * l1 * self.d[k - 1];
            }
            self.l1[k] = l1;
            self.l2[k] = l2;
            self.d[k] = dk;
        }
        self.factored_n = Some(n);
    }

    /// Filters the profile `z` into `w` (same length), eq. 12.
    pub fn apply(&mut self, z: &[f64], w: &mut [f64]) -> Result<(), FilterError> {
        let n = z.len();
        if n != w.len() {
            return Err(FilterError::LengthMismatch {
                input: n,
                output: w.len(),
            });
        }
        if n > self.max_points {
            return Err(FilterError::TooManyPoints {
                got: n,
                max: self.max_points,
            });
        }
        if let Some((index, &value)) = z.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FilterError::NonFinite { index, value });
        }
        self.factor(n);
        // L y = z (y stored in w).
        for k in 0..n {
            let mut v = z[k];
            if k >= 1 {
                v -= self.l1[k] * w[k - 1];
            }
            if k >= 2 {
                v -= self.l2[k] * w[k - 2];
            }
            w[k] = v;
        }
        // D
        for k in 0..n {
            w[k] /= self.d[k];
        }
        // L^T w = y
        for k in (0..n).rev() {
            let mut v = w[k];
            if k + 1 < n {
                v -= self.l1[k + 1] * w[k + 1];
            }
            if k + 2 < n {
                v -= self.l2[k + 2] * w[k + 2];
            }
            w[k] = v;
        }
        if let Some(index) = w.iter().position(|v| !v.is_finite()) {
            return Err(FilterError::Overflow { index });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn d2(n: usize) -> DMatrix<f64> {
        let rows = n.saturating_sub(2);
        let mut m = DMatrix::zeros(rows, n);
        for r in 0..rows {
            m[(r, r)] = 1.0;
            m[(r, r + 1)] = -2.0;
            m[(r, r + 2)] = 1.0;
        }
        m
    }

    fn dense_filter(z: &[f64], beta4: f64) -> DVector<f64> {
        let n = z.len();
        let d = d2(n);
        let a = DMatrix::identity(n, n) + (d.transpose() * d) * beta4;
        a.lu()
            .solve(&DVector::from_column_slice(z))
            .expect("I + b Q is SPD")
    }

    fn wiggly(n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| {
                let t = k as f64;
                3.0 * (0.37 * t).sin() + 0.02 * t * t - 5.0 + (1.7 * t).cos()
            })
            .collect()
    }

    #[test]
    fn beta4_matches_reading() {
        let b = beta(1.0, 40.0);
        assert!((b.powi(4) - 1649.33).abs() < 0.01, "{}", b.powi(4));
    }

    #[test]
    fn q_bands_match_d2t_d2() {
        for n in 0..9 {
            let mut q0 = vec![0.0; n];
            let mut q1 = vec![0.0; n];
            let mut q2 = vec![0.0; n];
            q_bands(n, &mut q0, &mut q1, &mut q2);
            let d = d2(n);
            let q = d.transpose() * d;
            for i in 0..n {
                for j in 0..n {
                    let band = match i.abs_diff(j) {
                        0 => q0[i],
                        1 => q1[i.min(j)],
                        2 => q2[i.min(j)],
                        _ => 0.0,
                    };
                    assert_eq!(band, q[(i, j)], "n {n} ({i},{j})");
                }
            }
        }
    }

    #[test]
    fn q_diagonals_as_reading_says() {
        let n = 8;
        let (mut q0, mut q1, mut q2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        q_bands(n, &mut q0, &mut q1, &mut q2);
        assert_eq!(q0, [1.0, 5.0, 6.0, 6.0, 6.0, 6.0, 5.0, 1.0]);
        assert_eq!(&q1[..n - 1], [-2.0, -4.0, -4.0, -4.0, -4.0, -4.0, -2.0]);
        assert!(q2[..n - 2].iter().all(|&v| v == 1.0));
    }

    #[test]
    fn matches_dense_solve() {
        let mut f = SplineFilter::new(1.0, 40.0, 64).expect("valid");
        for n in [1, 2, 3, 4, 5, 6, 17, 40, 64] {
            let z = wiggly(n);
            let mut w = vec![0.0; n];
            f.apply(&z, &mut w).expect("filters");
            let dense = dense_filter(&z, f.beta4());
            for k in 0..n {
                assert!(
                    (w[k] - dense[k]).abs() < 1e-8 * (1.0 + dense[k].abs()),
                    "n {n} k {k}: {} vs {}",
                    w[k],
                    dense[k]
                );
            }
        }
    }

    #[test]
    fn short_profiles_pass_unchanged() {
        let mut f = SplineFilter::new(1.0, 40.0, 4).expect("valid");
        let mut w = [0.0; 2];
        f.apply(&[3.0, -7.0], &mut w).expect("filters");
        assert_eq!(w, [3.0, -7.0]);
    }

    #[test]
    fn straight_line_passes_unchanged() {
        let mut f = SplineFilter::new(1.0, 40.0, 100).expect("valid");
        for n in [3, 4, 5, 40, 100] {
            let z: Vec<f64> = (0..n).map(|k| 12.5 - 3.25 * k as f64).collect();
            let mut w = vec![0.0; n];
            f.apply(&z, &mut w).expect("filters");
            for k in 0..n {
                assert!((w[k] - z[k]).abs() < 1e-9, "n {n} k {k}");
            }
        }
    }

    #[test]
    fn factor_is_reused_and_refreshed() {
        let mut f = SplineFilter::new(1.0, 20.0, 50).expect("valid");
        let (a, b) = (wiggly(30), wiggly(50));
        let mut wa = vec![0.0; 30];
        let mut wb = vec![0.0; 50];
        f.apply(&a, &mut wa).expect("filters");
        f.apply(&b, &mut wb).expect("filters");
        let mut wa2 = vec![0.0; 30];
        f.apply(&a, &mut wa2).expect("filters");
        assert_eq!(wa, wa2);
        let dense = dense_filter(&b, f.beta4());
        assert!((wb[49] - dense[49]).abs() < 1e-8);
    }

    #[test]
    fn smooths_noise() {
        let mut f = SplineFilter::new(1.0, 40.0, 200).expect("valid");
        let z: Vec<f64> = (0..200)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let mut w = vec![0.0; 200];
        f.apply(&z, &mut w).expect("filters");
        assert!(w[20..180].iter().all(|v| v.abs() < 1e-2));
    }

    #[test]
    fn errors_carry_numbers() {
        assert_eq!(
            SplineFilter::new(0.0, 40.0, 3).err(),
            Some(FilterError::BadSampleInterval { dx_mm: 0.0 })
        );
        assert!(matches!(
            SplineFilter::new(1.0, 1.0, 3),
            Err(FilterError::BadCutoff { .. })
        ));
        let mut f = SplineFilter::new(1.0, 40.0, 3).expect("valid");
        let mut w = [0.0; 4];
        assert_eq!(
            f.apply(&[0.0; 4], &mut w),
            Err(FilterError::TooManyPoints { got: 4, max: 3 })
        );
        assert_eq!(
            f.apply(&[0.0; 3], &mut w),
            Err(FilterError::LengthMismatch {
                input: 3,
                output: 4
            })
        );
        let mut w3 = [0.0; 3];
        assert!(matches!(
            f.apply(&[0.0, f64::NAN, 1.0], &mut w3),
            Err(FilterError::NonFinite { index: 1, .. })
        ));
    }
}
