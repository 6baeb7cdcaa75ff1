//! The paper's extrapolation (eqs. 14-20) on spline-filtered points (eq. 12).
//!
//! With the filtered points `Q_1 .. Q_n` (1-based as in the paper):
//! - steps `a_i = Q_{i+1} - Q_i`, `i = 1 .. n-1`;
//! - turning angles `theta*_i` between `a_i` and `a_{i+1}` (eq. 14) and step ratios
//!   `W_i = |a_{i+1}| / |a_i|` (eq. 17), `i = 1 .. n-2`;
//! - least-squares fits `theta*(i)` of degree 2 (eq. 15) and `W(i)` of degree 1
//!   (eq. 18) over `i = 1 .. n-2`, abscissa `i`;
//! - from the last filtered step `a_{n-1}` and the last filtered point `Q_n`:
//!   `a_{i+1} = W(i) R(theta*(i)) a_i` for `i = n-1, n, ...` (eq. 19), with
//!   `W(i)` clamped at 0, and `Q_{i+1} = Q_i + a_i` for `i = n .. n+k-1` (eq. 20).
//!   So the first predicted point is `Q_{n+1} = Q_n + W(n-1) R(theta*(n-1)) a_{n-1}`,
//!   one sample after the last observation.
//!
//! **Rotation direction in `paper` mode.** Eq. 14's arccos is never negative, and
//! `R` of eq. 16 is the standard counter-clockwise rotation applied to the column
//! vector `a_i^T` (eq. 19). We keep exactly that. It looks as if it could only
//! predict counter-clockwise turns, yet it reproduces Table 3 for the paper's
//! clockwise circle (0.988 / 0.979 at sigma 0.5 mm against 0.9891 / 0.9814). The
//! reason is the spline filter's end effect: the filtered path straightens at
//! both ends, so the turning angles `theta*_i` rise from 0 to a maximum in the
//! middle and fall back to 0 at the end; the quadratic of eq. 15 fitted to that
//! hump is negative past the end, and a negative angle through the
//! counter-clockwise `R` turns clockwise. A counter-clockwise path gives the same
//! unsigned hump, so it is predicted turning clockwise too: wrong. This reading
//! also gives READING.md's reference figures (line at sigma 1 mm 0.996 / 0.989,
//! combined curve about 0.46). We tried the other readings (sigma 0.5 mm, 200
//! runs, circle): the row-vector reading `a_i R` (clockwise) scores 0.95 / 0.80;
//! with it, clamping `theta*(i) >= 0` gives 0.97 / 0.92, starting from the raw
//! last point 0.96 / 0.82, a linear `theta*(i)` 0.98 / 0.95. None matches Table 3.
//!
//! The `signed` mode measures `atan2(a_i x a_{i+1}, a_i . a_{i+1})` and applies it
//! through the same `R`. It treats both turning directions alike, but the same
//! hump now has the sign of the true turn, and its fit past the end has the
//! opposite sign: on circles it turns the wrong way (about 9 mm off after 20
//! samples of the paper's circle). The literal method is only as good as the
//! accident above; [`super::best`] avoids the end effect altogether.
//!
//! A zero-length step (repeated points) has no direction: its angle is taken as 0
//! and its ratio as 1.

use super::fit::fit;
use super::method::{Forecast, Method, MethodError, Window};
use crate::filter::{FilterError, SplineFilter};
use crate::types::Point;
use serde::{Deserialize, Serialize};

/// The spline filter of the `paper` and `signed` modes (eq. 13).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterParams {
    /// Sample interval `Delta x_s`, mm (paper: 1).
    pub dx_mm: f64,
    /// Cut-off length `lambda_c`, mm (paper: 40). Must exceed `dx_mm`.
    pub cutoff_mm: f64,
}

impl Default for FilterParams {
    fn default() -> Self {
        Self {
            dx_mm: 1.0,
            cutoff_mm: 40.0,
        }
    }
}

/// Fewest observations: two steps give one angle.
pub const MIN_POINTS: usize = 3;

/// How the turning angle is measured and applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Turning {
    /// `arccos` (eq. 14), always `>= 0` (the literal reading, see module doc).
    Unsigned,
    /// `atan2(cross, dot)`, applied with its sign (counter-clockwise positive).
    Signed,
}

/// Turning angle from step `a` to step `b`, and the ratio `|b| / |a|`
/// (eqs. 14, 17). `(0, 1)` when either step has no direction.
fn angle_and_ratio(a: Point, b: Point, turning: Turning) -> (f64, f64) {
    let (na, nb) = (a.norm(), b.norm());
    if !(na > 0.0 && nb > 0.0 && na.is_finite() && nb.is_finite()) {
        return (0.0, 1.0);
    }
    let dot = a.dot(&b);
    let theta = match turning {
        // arccos(dot / (|a| |b|)), computed as atan2(|cross|, dot): the same angle,
        // but well conditioned near 0 where arccos loses half the digits.
        Turning::Unsigned => (a.x * b.y - a.y * b.x).abs().atan2(dot),
        Turning::Signed => (a.x * b.y - a.y * b.x).atan2(dot),
    };
    (theta, nb / na)
}

/// Extrapolates `out.len()` points from the filtered points `(qx, qy)`
/// (`qx.len() >= MIN_POINTS`), using `theta` and `ratio` (at least `qx.len() - 2`
/// long) as scratch. Non-finite results are left for the caller to detect.
pub fn extrapolate(
    qx: &[f64],
    qy: &[f64],
    turning: Turning,
    theta: &mut [f64],
    ratio: &mut [f64],
    out: &mut [Point],
) {
    let n = qx.len();
    debug_assert!(n >= MIN_POINTS && qy.len() == n);
    let q = |k: usize| Point::new(qx[k], qy[k]);
    let m = n - 2;
    for k in 0..m {
        let (t, r) = angle_and_ratio(q(k + 1) - q(k), q(k + 2) - q(k + 1), turning);
        theta[k] = t;
        ratio[k] = r;
    }
    // Eqs. 15 and 18 over i = 1 .. n-2 (1-based: theta[k] is theta*_{k+1}).
    let (Some(theta_fit), Some(ratio_fit)) = (fit(1.0, &theta[..m], 2), fit(1.0, &ratio[..m], 1))
    else {
        return;
    };
    let mut a = q(n - 1) - q(n - 2); // a_{n-1}
    let mut p = q(n - 1); // Q_n
    for (j, o) in out.iter_mut().enumerate() {
        let i = (n - 1 + j) as f64;
        let th = theta_fit.poly.eval(i);
        let w = ratio_fit.poly.eval(i).max(0.0);
        let (s, c) = th.sin_cos();
        a = w * Point::new(c * a.x - s * a.y, s * a.x + c * a.y); // eqs. 16, 19
        p += a; // eq. 20
        *o = p;
    }
}

/// The literal method (`paper` mode).
pub type Literal = Paper<false>;
/// The signed-angle method (`signed` mode).
pub type Signed = Paper<true>;

/// Eqs. 12-20 as a [`Method`]: the spline filter (parameters
/// [`PredictParams::filter`]) and [`extrapolate`], turning angles signed when
/// `SIGNED`. No error model: the radius is NaN.
#[derive(Debug, Clone)]
pub struct Paper<const SIGNED: bool> {
    filter: SplineFilter,
    wx: Vec<f64>,
    wy: Vec<f64>,
    theta: Vec<f64>,
    ratio: Vec<f64>,
}

impl<const SIGNED: bool> Method for Paper<SIGNED> {
    const MIN_POINTS: usize = MIN_POINTS;

    type Params = FilterParams;

    fn new(f: &FilterParams, max_points: usize) -> Result<Self, MethodError> {
        let buf = || vec![0.0; max_points];
        Ok(Self {
            filter: SplineFilter::new(f.dx_mm, f.cutoff_mm, max_points)?,
            wx: buf(),
            wy: buf(),
            theta: buf(),
            ratio: buf(),
        })
    }

    fn predict(&mut self, window: Window<'_>, out: Forecast<'_>) -> Result<(), MethodError> {
        let n = window.len();
        self.filter.apply(window.xs, &mut self.wx[..n])?;
        self.filter.apply(window.ys, &mut self.wy[..n])?;
        let turning = if SIGNED {
            Turning::Signed
        } else {
            Turning::Unsigned
        };
        extrapolate(
            &self.wx[..n],
            &self.wy[..n],
            turning,
            &mut self.theta,
            &mut self.ratio,
            out.points,
        );
        out.radius.iter_mut().for_each(|r| *r = f64::NAN);
        Ok(())
    }
}

/// The spline-filtered observations (eq. 12) into `out` (as long as
/// `observed`), for plots. Allocates its filter.
pub fn filtered(
    params: &FilterParams,
    observed: &[Point],
    out: &mut [Point],
) -> Result<(), FilterError> {
    let n = observed.len();
    if out.len() != n {
        return Err(FilterError::LengthMismatch {
            input: n,
            output: out.len(),
        });
    }
    let mut filter = SplineFilter::new(params.dx_mm, params.cutoff_mm, n)?;
    let (xs, ys): (Vec<f64>, Vec<f64>) = observed.iter().map(|p| (p.x, p.y)).unzip();
    let (mut wx, mut wy) = (vec![0.0; n], vec![0.0; n]);
    filter.apply(&xs, &mut wx)?;
    filter.apply(&ys, &mut wy)?;
    for (k, p) in out.iter_mut().enumerate() {
        *p = Point::new(wx[k], wy[k]);
    }
    Ok(())
}
