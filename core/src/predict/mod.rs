//! Path prediction (eqs. 14-20) and the SSI metric (eq. 31).
//!
//! Three modes, selected by [`PredictParams::mode`]:
//!
//! - [`PredictMode::Paper`]: the literal method (eqs. 12-20), see [`paper`]: spline
//!   filter, unsigned turning angles (arccos, eq. 14), quadratic fit of the angles
//!   and linear fit of the step ratios, extrapolation by rotating the last filtered
//!   step. It reproduces Table 3 for the line and the circle, but only by an
//!   accident of the filter's end effect that works for clockwise turns only.
//! - [`PredictMode::Signed`]: the same with the signed turning angle
//!   `atan2(a_i x a_{i+1}, a_i . a_{i+1})`: both turning directions alike, but
//!   without the accident it turns the wrong way on circles (see [`paper`]).
//! - [`PredictMode::Best`] (the default): our own design, see [`best`]: a least-squares
//!   polynomial in time over the recent raw observations, degree 2 when the data
//!   show a significant quadratic term, else 1. It avoids the spline filter's end
//!   effect that makes the literal method fail on the combined curve.
//!
//! All modes assume equally spaced observations in time (one per sample) and
//! predict one point per future sample. No mode returns a NaN or infinite point:
//! a result that overflows is an error ([`PredictError::NonFiniteResult`]).
//! [`Predictor`] preallocates its buffers; `predict` does not allocate.

pub mod best;
pub mod fit;
pub mod paper;
mod ssi;

pub use ssi::{Ssi, ssi};

use crate::filter::{FilterError, SplineFilter};
use crate::types::Point;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which predictor to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PredictMode {
    /// The paper's method, read literally (eq. 14 with arccos).
    Paper,
    /// The paper's method with the signed turning angle.
    Signed,
    /// Our own predictor (least-squares polynomial in time), the default.
    #[default]
    Best,
}

impl PredictMode {
    /// All modes, in the order tables list them.
    pub const ALL: [PredictMode; 3] = [PredictMode::Paper, PredictMode::Signed, PredictMode::Best];

    /// The name used in config, CLI and JSON (`paper`, `signed`, `best`).
    pub fn name(self) -> &'static str {
        match self {
            PredictMode::Paper => "paper",
            PredictMode::Signed => "signed",
            PredictMode::Best => "best",
        }
    }
}

impl std::fmt::Display for PredictMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown mode name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown prediction mode `{0}` (expected paper, signed or best)")]
pub struct UnknownMode(pub String);

impl std::str::FromStr for PredictMode {
    type Err = UnknownMode;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PredictMode::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| UnknownMode(s.to_string()))
    }
}

/// Prediction parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PredictParams {
    /// Predictor. Default [`PredictMode::Best`]: it meets or beats the paper's
    /// Table 3 on all of its curves, and handles both turning directions.
    pub mode: PredictMode,
    /// Spline filter sample interval `Delta x_s`, mm (eq. 13; paper: 1).
    pub dx_mm: f64,
    /// Spline filter cut-off length `lambda_c`, mm (eq. 13; paper: 40). Must exceed `dx_mm`.
    pub cutoff_mm: f64,
    /// Best mode: how many of the most recent observations it fits (typical 40,
    /// the paper's observation length; at least 2).
    pub best_window: usize,
    /// Best mode: the quadratic term is kept when its chi-square statistic (2 degrees
    /// of freedom, x and y) exceeds this; else the fit is linear. Typical 9.21 (1 %
    /// false-alarm rate). 0 always keeps it, infinity never does.
    pub best_quadratic_threshold: f64,
}

impl Default for PredictParams {
    fn default() -> Self {
        Self {
            mode: PredictMode::Best,
            dx_mm: 1.0,
            cutoff_mm: 40.0,
            best_window: 40,
            best_quadratic_threshold: 9.21,
        }
    }
}

/// Why a prediction failed.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PredictError {
    /// Not enough observations for the mode.
    #[error("too few points: {mode} mode needs at least {need}, got {got}")]
    TooFewPoints {
        /// The mode.
        mode: PredictMode,
        /// Fewest points it accepts.
        need: usize,
        /// Points given.
        got: usize,
    },
    /// More observations than the predictor was sized for.
    #[error("too many points: the predictor was sized for {max}, got {got}")]
    TooManyPoints {
        /// Points given.
        got: usize,
        /// `max_points` given to [`Predictor::new`].
        max: usize,
    },
    /// An observation is NaN or infinite.
    #[error("observed point {index} is not finite ({x}, {y})")]
    NonFinite {
        /// Index of the first bad point.
        index: usize,
        /// Its x, mm.
        x: f64,
        /// Its y, mm.
        y: f64,
    },
    /// The best-mode window is too short.
    #[error("best-mode window must be at least 2 points, got {window}")]
    BadWindow {
        /// The window given.
        window: usize,
    },
    /// The extrapolation overflowed (huge inputs or a diverging step ratio).
    #[error("predicted point {index} is not finite (the extrapolation overflowed)")]
    NonFiniteResult {
        /// Index of the first bad predicted point.
        index: usize,
    },
    /// The spline filter refused (bad parameters, overflow).
    #[error("spline filter: {0}")]
    Filter(#[from] FilterError),
}

/// A predictor with preallocated buffers for up to `max_points` observations.
#[derive(Debug, Clone)]
pub struct Predictor {
    params: PredictParams,
    max_points: usize,
    filter: SplineFilter,
    /// Observed x, y; then filtered x, y; angles and step ratios (paper modes).
    x: Vec<f64>,
    y: Vec<f64>,
    wx: Vec<f64>,
    wy: Vec<f64>,
    theta: Vec<f64>,
    ratio: Vec<f64>,
}

impl Predictor {
    /// A predictor for up to `max_points` observations per call.
    pub fn new(params: PredictParams, max_points: usize) -> Result<Self, PredictError> {
        if params.best_window < 2 {
            return Err(PredictError::BadWindow {
                window: params.best_window,
            });
        }
        let filter = SplineFilter::new(params.dx_mm, params.cutoff_mm, max_points)?;
        let buf = || vec![0.0; max_points];
        Ok(Self {
            params,
            max_points,
            filter,
            x: buf(),
            y: buf(),
            wx: buf(),
            wy: buf(),
            theta: buf(),
            ratio: buf(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &PredictParams {
        &self.params
    }

    /// Fewest observations `mode` accepts.
    pub fn min_points(mode: PredictMode) -> usize {
        match mode {
            PredictMode::Paper | PredictMode::Signed => paper::MIN_POINTS,
            PredictMode::Best => best::MIN_POINTS,
        }
    }

    /// Predicts `out.len()` future points (one per sample after the last
    /// observation) from `observed`, oldest first.
    pub fn predict(&mut self, observed: &[Point], out: &mut [Point]) -> Result<(), PredictError> {
        let mode = self.params.mode;
        self.load(observed, Self::min_points(mode), mode)?;
        let n = observed.len();
        match mode {
            PredictMode::Paper | PredictMode::Signed => {
                self.filter_loaded(n)?;
                let turning = if mode == PredictMode::Paper {
                    paper::Turning::Unsigned
                } else {
                    paper::Turning::Signed
                };
                paper::extrapolate(
                    &self.wx[..n],
                    &self.wy[..n],
                    turning,
                    &mut self.theta,
                    &mut self.ratio,
                    out,
                );
            }
            PredictMode::Best => {
                let from = n.saturating_sub(self.params.best_window);
                best::extrapolate(
                    &self.x[from..n],
                    &self.y[from..n],
                    self.params.best_quadratic_threshold,
                    out,
                );
            }
        }
        match out
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            Some(index) => Err(PredictError::NonFiniteResult { index }),
            None => Ok(()),
        }
    }

    /// The spline-filtered observations (eq. 12) into `out` (same length as
    /// `observed`), for plots and diagnostics.
    pub fn filtered(&mut self, observed: &[Point], out: &mut [Point]) -> Result<(), PredictError> {
        let n = observed.len();
        if out.len() != n {
            return Err(FilterError::LengthMismatch {
                input: n,
                output: out.len(),
            }
            .into());
        }
        self.load(observed, 0, self.params.mode)?;
        self.filter_loaded(n)?;
        for (k, p) in out.iter_mut().enumerate() {
            *p = Point::new(self.wx[k], self.wy[k]);
        }
        Ok(())
    }

    fn load(
        &mut self,
        observed: &[Point],
        need: usize,
        mode: PredictMode,
    ) -> Result<(), PredictError> {
        let n = observed.len();
        if n < need {
            return Err(PredictError::TooFewPoints { mode, need, got: n });
        }
        if n > self.max_points {
            return Err(PredictError::TooManyPoints {
                got: n,
                max: self.max_points,
            });
        }
        for (k, p) in observed.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(PredictError::NonFinite {
                    index: k,
                    x: p.x,
                    y: p.y,
                });
            }
            self.x[k] = p.x;
            self.y[k] = p.y;
        }
        Ok(())
    }

    fn filter_loaded(&mut self, n: usize) -> Result<(), PredictError> {
        self.filter.apply(&self.x[..n], &mut self.wx[..n])?;
        self.filter.apply(&self.y[..n], &mut self.wy[..n])?;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
