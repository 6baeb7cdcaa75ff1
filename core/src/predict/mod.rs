//! Path prediction (eqs. 14-20) and the SSI metric (eq. 31).
//!
//! Four modes, one module each, registered once in [`predictors!`] below:
//!
//! - `paper` ([`paper::Literal`]): the literal method (eqs. 12-20): spline
//!   filter, unsigned turning angles (arccos, eq. 14), quadratic fit of the
//!   angles and linear fit of the step ratios, extrapolation by rotating the last
//!   filtered step. It reproduces Table 3 for the line and the circle, but only
//!   by an accident of the filter's end effect that works for clockwise turns.
//! - `signed` ([`paper::Signed`]): the same with the signed turning angle
//!   `atan2(a_i x a_{i+1}, a_i . a_{i+1})`: both turning directions alike, but
//!   without the accident it turns the wrong way on circles (see [`paper`]).
//! - `poly` ([`poly::Poly`]): a windowed least-squares polynomial in time over
//!   the recent raw observations, degree 2 when the data show a significant
//!   quadratic term, else 1. It avoids the spline filter's end effect. Until the
//!   `multi` mode it was the default, under the name `best` (still accepted).
//! - `multi` ([`multi::Multi`], the default): five motion models (constant
//!   velocity, acceleration, jerk, turn rate, turn rate with acceleration) and
//!   likelihood-ratio tests that pick the one the window supports.
//!
//! Every mode predicts one point per future sample and a 1-sigma radius per
//! point (NaN for `paper` and `signed`, which have no error model). All modes
//! assume equally spaced observations in time. No mode returns a NaN or
//! infinite point: a result that overflows is an error
//! ([`PredictError::NonFiniteResult`]). [`Predictor`] preallocates its buffers;
//! `predict` does not allocate.
//!
//! **Adding a predictor**: a module with a type implementing [`Method`]
//! (`method.rs`: its own parameters as `Method::Params`, its own errors as
//! [`MethodError`]; it never names the registry), its parameters in a field of
//! [`PredictParams`] if it has any, and one line in [`predictors!`] naming the
//! type and that field. Names, parsing, the mode list, the minimum point counts and
//! the dispatch follow from that line.

pub mod family;
pub mod fit;
mod method;
pub mod multi;
pub mod paper;
pub mod poly;
mod ssi;

pub use method::{Forecast, Method, MethodError, Window};
pub use paper::FilterParams;
pub use ssi::{Ssi, ssi};

use crate::filter::{FilterError, SplineFilter};
use crate::types::Point;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The registry: `Variant = "name" | "alias" ... => Type { params: field }`
/// (`field`: the method's parameters in [`PredictParams`]). Generates
/// [`PredictMode`] (names, parsing, serde, [`PredictMode::ALL`],
/// [`PredictMode::min_points`]) and the dispatch enum behind [`Predictor`].
macro_rules! predictors {
    ($( $(#[$doc:meta])* $variant:ident = $name:literal $(| $alias:literal)* => $ty:ty { params: $field:ident }, )+) => {
        /// Which predictor to run.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum PredictMode {
            $( $(#[$doc])* #[serde(rename = $name $(, alias = $alias)*)] $variant, )+
        }

        impl PredictMode {
            /// All modes, in the order tables list them.
            pub const ALL: [PredictMode; [$($name),+].len()] = [$(PredictMode::$variant),+];

            /// The name used in config, CLI and JSON.
            pub fn name(self) -> &'static str {
                match self { $(PredictMode::$variant => $name,)+ }
            }

            /// Former names still accepted when parsing.
            pub fn aliases(self) -> &'static [&'static str] {
                match self { $(PredictMode::$variant => &[$($alias),*],)+ }
            }

            /// Fewest observations the mode accepts.
            pub fn min_points(self) -> usize {
                match self { $(PredictMode::$variant => <$ty as Method>::MIN_POINTS,)+ }
            }
        }

        /// The registered methods, one variant each.
        #[derive(Debug, Clone)]
        enum Engine {
            $( $variant($ty), )+
        }

        impl Engine {
            fn new(params: &PredictParams, max_points: usize) -> Result<Self, PredictError> {
                Ok(match params.mode {
                    $(PredictMode::$variant => Engine::$variant(
                        <$ty>::new(&params.$field, max_points).map_err(|e| e.in_mode(params.mode))?,
                    ),)+
                })
            }

            fn predict(&mut self, window: Window<'_>, out: Forecast<'_>) -> Result<(), MethodError> {
                match self { $(Engine::$variant(m) => m.predict(window, out),)+ }
            }
        }
    };
}

predictors! {
    /// The paper's method, read literally (eq. 14 with arccos).
    Paper = "paper" => paper::Literal { params: filter },
    /// The paper's method with the signed turning angle.
    Signed = "signed" => paper::Signed { params: filter },
    /// A windowed least-squares polynomial (linear, or quadratic when significant);
    /// the default before `multi`, then called `best`.
    Poly = "poly" | "best" => poly::Poly { params: poly },
    /// Five motion models chosen by likelihood-ratio tests, with a calibrated radius.
    Multi = "multi" => multi::Multi { params: multi },
}

impl Default for PredictMode {
    /// [`PredictMode::Multi`]: no worse than `poly` on the paper's curves and far
    /// better on turning paths (README "Prediction").
    fn default() -> Self {
        PredictMode::Multi
    }
}

impl std::fmt::Display for PredictMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown mode name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown prediction mode `{0}` (expected one of {names})", names = mode_names())]
pub struct UnknownMode(pub String);

fn mode_names() -> String {
    PredictMode::ALL.map(PredictMode::name).join(", ")
}

impl std::str::FromStr for PredictMode {
    type Err = UnknownMode;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        PredictMode::ALL
            .into_iter()
            .find(|m| {
                m.name().eq_ignore_ascii_case(s)
                    || m.aliases().iter().any(|a| a.eq_ignore_ascii_case(s))
            })
            .ok_or_else(|| UnknownMode(s.to_string()))
    }
}

/// Prediction parameters: the mode, and each mode's own.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PredictParams {
    /// Predictor. Default [`PredictMode::Multi`].
    pub mode: PredictMode,
    /// `paper` and `signed` modes: the spline filter. Checked whatever the mode.
    pub filter: FilterParams,
    /// `poly` mode.
    pub poly: poly::PolyParams,
    /// `multi` mode.
    pub multi: multi::MultiParams,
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
    /// A fitting window is too short.
    #[error("the {mode} mode's window must be at least 2 points, got {window}")]
    BadWindow {
        /// The mode.
        mode: PredictMode,
        /// The window given.
        window: usize,
    },
    /// A mode's parameter outside its domain.
    #[error("{mode} mode: parameter {name} = {value} is not valid: {why}")]
    BadParameter {
        /// The mode.
        mode: PredictMode,
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// `radius` given with a length other than the prediction's.
    #[error("radius buffer holds {radius} values for {points} predicted points")]
    RadiusLength {
        /// Predicted points asked for.
        points: usize,
        /// Radius buffer length.
        radius: usize,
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
    x: Vec<f64>,
    y: Vec<f64>,
    engine: Engine,
}

impl Predictor {
    /// A predictor for up to `max_points` observations per call.
    pub fn new(params: PredictParams, max_points: usize) -> Result<Self, PredictError> {
        // The filter parameters are checked whatever the mode: a bad value is a
        // mistake even where it is not used.
        SplineFilter::new(params.filter.dx_mm, params.filter.cutoff_mm, 0)?;
        Ok(Self {
            engine: Engine::new(&params, max_points)?,
            params,
            max_points,
            x: vec![0.0; max_points],
            y: vec![0.0; max_points],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &PredictParams {
        &self.params
    }

    /// Fewest observations `mode` accepts.
    pub fn min_points(mode: PredictMode) -> usize {
        mode.min_points()
    }

    /// Predicts `out.len()` future points (one per sample after the last
    /// observation) from `observed`, oldest first.
    pub fn predict(&mut self, observed: &[Point], out: &mut [Point]) -> Result<(), PredictError> {
        self.predict_with_radius(observed, out, &mut [])
    }

    /// [`Predictor::predict`], and each point's 1-sigma radius (mm) into `radius`
    /// (the same length as `out`, or empty): the per-axis standard deviation of
    /// an isotropic Gaussian model of the prediction error, so the true point
    /// lies inside it with probability `1 - e^{-1/2} = 39.3 %`. NaN where the
    /// mode has no error model (`paper`, `signed`).
    pub fn predict_with_radius(
        &mut self,
        observed: &[Point],
        out: &mut [Point],
        radius: &mut [f64],
    ) -> Result<(), PredictError> {
        if !(radius.is_empty() || radius.len() == out.len()) {
            return Err(PredictError::RadiusLength {
                points: out.len(),
                radius: radius.len(),
            });
        }
        let mode = self.params.mode;
        let n = observed.len();
        let need = mode.min_points();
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
        let window = Window {
            xs: &self.x[..n],
            ys: &self.y[..n],
        };
        let forecast = Forecast {
            points: &mut *out,
            radius,
        };
        self.engine
            .predict(window, forecast)
            .map_err(|e| e.in_mode(mode))?;
        match out
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            Some(index) => Err(PredictError::NonFiniteResult { index }),
            None => Ok(()),
        }
    }
}

impl MethodError {
    /// The registry's error for this method error of `mode`.
    fn in_mode(self, mode: PredictMode) -> PredictError {
        match self {
            MethodError::TooFewPoints { need, got } => {
                PredictError::TooFewPoints { mode, need, got }
            }
            MethodError::BadWindow { window } => PredictError::BadWindow { mode, window },
            MethodError::BadParameter { name, value, why } => PredictError::BadParameter {
                mode,
                name,
                value,
                why,
            },
            MethodError::Filter(e) => PredictError::Filter(e),
        }
    }
}

#[cfg(test)]
mod tests;
