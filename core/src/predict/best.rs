//! Our own predictor: a least-squares polynomial in time over the recent raw
//! observations, quadratic only when the data support it.
//!
//! **Why.** The literal method differentiates the spline-filtered path twice
//! (steps, then turning angles) and extrapolates a quadratic in the angle. The
//! filter's natural end conditions (eq. 12, `Q`'s first and last rows) pull the
//! filtered path straight near its ends, exactly where the extrapolation starts,
//! so a path whose curvature or speed changes (the combined curve) is predicted
//! with the curvature flattened and then mis-extrapolated (mean SSI about 0.46
//! against the paper's 0.80). Differencing noisy points also amplifies noise.
//!
//! **What.** Fit `x(t)` and `y(t)` separately by ordinary least squares over the
//! last `best_window` observations, `t` the sample index, and evaluate the fits at
//! the future samples. This models constant acceleration; a constant-velocity line
//! and the paper's combined curve (quadratic in `t`) are fitted exactly, and a
//! circular arc shorter than about a radian is close to quadratic over the window
//! and the horizon. There is no end effect: least squares weighs the last point
//! like the others, and the fit is unbiased for polynomial paths.
//!
//! **Degree.** A quadratic extrapolates noise several times more than a line
//! (at 20 samples past a 40-sample window the standard deviation is about 2.1
//! sigma against 0.56 sigma). So the quadratic is kept only when its term is
//! significant: `T = (c2x^2 + c2y^2) / (s^2 var(c2))`, `s^2` the residual variance
//! pooled over both axes (isotropic noise), is chi-square with 2 degrees of
//! freedom when the path has no acceleration; the quadratic is kept when `T`
//! exceeds `best_quadratic_threshold` (default 9.21, a 1 % false alarm rate). The
//! statistic is invariant under rotation and translation of the plane, so the
//! prediction is too. Fewer than 4 points leave no residual degree of freedom and
//! use a line; 2 points give the line through them.
//!
//! It never divides by a data-dependent quantity except `s^2` (a zero gives an
//! infinite or NaN `T`, which selects the quadratic only when its term is non-zero);
//! repeated points give a constant prediction.

use super::fit::fit;
use crate::types::Point;

/// Fewest observations: two points give a line.
pub const MIN_POINTS: usize = 2;

/// Predicts `out.len()` points after the window `(xs, ys)` (`xs.len() >= 2`).
/// Non-finite results (overflow) are left for the caller to detect.
pub fn extrapolate(xs: &[f64], ys: &[f64], quadratic_threshold: f64, out: &mut [Point]) {
    let m = xs.len();
    debug_assert!(m >= MIN_POINTS && ys.len() == m);
    let degree = if m >= 4 && keep_quadratic(xs, ys, quadratic_threshold) {
        2
    } else {
        1
    };
    let (Some(fx), Some(fy)) = (fit(0.0, xs, degree), fit(0.0, ys, degree)) else {
        return;
    };
    for (j, o) in out.iter_mut().enumerate() {
        let t = (m + j) as f64;
        *o = Point::new(fx.poly.eval(t), fy.poly.eval(t));
    }
}

/// The significance test on the quadratic term (module doc).
fn keep_quadratic(xs: &[f64], ys: &[f64], threshold: f64) -> bool {
    let (Some(fx), Some(fy)) = (fit(0.0, xs, 2), fit(0.0, ys, 2)) else {
        return false;
    };
    let dof = 2.0 * (xs.len() as f64 - 3.0);
    let s2 = (fx.rss + fy.rss) / dof;
    let t = (fx.poly.c[2].powi(2) + fy.poly.c[2].powi(2)) / (s2 * fx.var_c2);
    // NaN (0/0: an exact line) compares false: linear.
    t >= threshold
}
