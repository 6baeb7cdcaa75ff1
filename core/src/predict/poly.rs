//! The `poly` predictor (formerly `best`): a least-squares polynomial in time
//! over the recent raw observations, quadratic only when the data support it.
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
//! last [`PolyParams::window`] observations, `t` the sample index, and evaluate
//! the fits at the future samples. This models constant acceleration; a
//! constant-velocity line and the paper's combined curve (quadratic in `t`) are
//! fitted exactly, and a circular arc shorter than about a radian is close to
//! quadratic over the window and the horizon. There is no end effect: least
//! squares weighs the last point like the others, and the fit is unbiased for
//! polynomial paths.
//!
//! **Degree.** A quadratic extrapolates noise several times more than a line
//! (at 20 samples past a 40-sample window the standard deviation is about 2.1
//! sigma against 0.56 sigma). So the quadratic is kept only when its term is
//! significant: `T = (c2x^2 + c2y^2) / (s^2 var(c2))`, `s^2` the residual variance
//! pooled over both axes (isotropic noise), is chi-square with 2 degrees of
//! freedom when the path has no acceleration; the quadratic is kept when `T`
//! exceeds [`PolyParams::quadratic_threshold`] (default 9.21, a 1 % false alarm
//! rate). The statistic is invariant under rotation and translation of the
//! plane, so the prediction is too. Fewer than 4 points leave no residual degree
//! of freedom and use a line; 2 points give the line through them.
//!
//! **Radius.** `s * sqrt(leverage(t))`: the standard deviation per axis of the
//! fitted polynomial at `t` if the polynomial is right (no allowance for a wrong
//! degree; the `multi` mode has one). NaN with no residual degree of freedom.
//!
//! It never divides by a data-dependent quantity except `s^2` (a zero gives an
//! infinite or NaN `T`, which selects the quadratic only when its term is non-zero);
//! repeated points give a constant prediction.

use super::fit::{Fit, fit};
use super::method::{Forecast, Method, MethodError, Window};
use crate::types::Point;
use serde::{Deserialize, Serialize};

/// Fewest observations: two points give a line.
pub const MIN_POINTS: usize = 2;

/// Parameters of the `poly` mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PolyParams {
    /// How many of the most recent observations it fits (typical 40, the paper's
    /// observation length; at least 2).
    pub window: usize,
    /// The quadratic term is kept when its chi-square statistic (2 degrees of
    /// freedom, x and y) exceeds this; else the fit is linear. Typical 9.21 (1 %
    /// false-alarm rate). 0 always keeps it, infinity never does.
    pub quadratic_threshold: f64,
}

impl Default for PolyParams {
    fn default() -> Self {
        Self {
            window: 40,
            quadratic_threshold: 9.21,
        }
    }
}

/// The `poly` mode as a [`Method`].
#[derive(Debug, Clone)]
pub struct Poly {
    params: PolyParams,
}

impl Method for Poly {
    const MIN_POINTS: usize = MIN_POINTS;

    type Params = PolyParams;

    fn new(params: &PolyParams, _max_points: usize) -> Result<Self, MethodError> {
        let p = *params;
        if p.window < 2 {
            return Err(MethodError::BadWindow { window: p.window });
        }
        if p.quadratic_threshold.is_nan() || p.quadratic_threshold < 0.0 {
            return Err(MethodError::BadParameter {
                name: "quadratic_threshold",
                value: p.quadratic_threshold,
                why: "must be >= 0 (infinity: always linear)",
            });
        }
        Ok(Self { params: p })
    }

    fn predict(&mut self, window: Window<'_>, out: Forecast<'_>) -> Result<(), MethodError> {
        let Window { xs, ys } = window.last(self.params.window);
        let Forecast {
            points: out,
            radius,
        } = out;
        let Some((fx, fy)) = fit_window(xs, ys, self.params.quadratic_threshold) else {
            return Ok(());
        };
        let m = xs.len();
        let dof = 2 * (m - (fx.degree + 1));
        let s2 = if dof > 0 {
            (fx.rss + fy.rss) / dof as f64
        } else {
            f64::NAN
        };
        for (j, o) in out.iter_mut().enumerate() {
            let t = (m + j) as f64;
            *o = Point::new(fx.poly.eval(t), fy.poly.eval(t));
        }
        for (j, r) in radius.iter_mut().enumerate() {
            *r = (s2 * fx.leverage((m + j) as f64)).sqrt();
        }
        Ok(())
    }
}

/// Predicts `out.len()` points after the window `(xs, ys)` (`xs.len() >= 2`).
/// Non-finite results (overflow) are left for the caller to detect.
pub fn extrapolate(xs: &[f64], ys: &[f64], quadratic_threshold: f64, out: &mut [Point]) {
    let m = xs.len();
    let Some((fx, fy)) = fit_window(xs, ys, quadratic_threshold) else {
        return;
    };
    for (j, o) in out.iter_mut().enumerate() {
        let t = (m + j) as f64;
        *o = Point::new(fx.poly.eval(t), fy.poly.eval(t));
    }
}

/// The x and y fits of the window, of the degree the test chooses.
fn fit_window(xs: &[f64], ys: &[f64], quadratic_threshold: f64) -> Option<(Fit, Fit)> {
    let m = xs.len();
    debug_assert!(m >= MIN_POINTS && ys.len() == m);
    let degree = if m >= 4 && keep_quadratic(xs, ys, quadratic_threshold) {
        2
    } else {
        1
    };
    Some((fit(0.0, xs, degree)?, fit(0.0, ys, degree)?))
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
