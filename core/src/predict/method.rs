//! What a predictor implements ([`Method`]), and what it sees and fills: the
//! observed window ([`Window`]) and the forecast ([`Forecast`]). A method knows
//! its own parameters and errors ([`MethodError`]) but not the registry: the
//! registry in [`super`] names every method, stamps their errors with the mode,
//! and checks what all methods share (point counts, finite input and output).

use crate::filter::FilterError;
use crate::types::Point;
use thiserror::Error;

/// One predictor, statically dispatched through [`super::Predictor`].
pub trait Method: Sized {
    /// Its own parameters (a field of [`super::PredictParams`], named in the
    /// registry).
    type Params;

    /// Fewest observations it accepts.
    const MIN_POINTS: usize;

    /// Builds it for up to `max_points` observations per call; refuses parameters
    /// it cannot work with.
    fn new(params: &Self::Params, max_points: usize) -> Result<Self, MethodError>;

    /// Predicts one point per sample after the last observation of `window`
    /// (at least [`Method::MIN_POINTS`], finite) into `out`. Non-finite results
    /// are left for the registry to detect.
    fn predict(&mut self, window: Window<'_>, out: Forecast<'_>) -> Result<(), MethodError>;
}

/// The observations a method predicts from, mm, oldest first, equally spaced in
/// time; `xs` and `ys` are equally long.
#[derive(Debug, Clone, Copy)]
pub struct Window<'a> {
    /// x of each observation, mm.
    pub xs: &'a [f64],
    /// y of each observation, mm.
    pub ys: &'a [f64],
}

impl<'a> Window<'a> {
    /// Observations held.
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    /// The last `n` observations (all of them if there are fewer).
    pub fn last(&self, n: usize) -> Window<'a> {
        let from = self.len().saturating_sub(n);
        Window {
            xs: &self.xs[from..],
            ys: &self.ys[from..],
        }
    }
}

/// Where a method writes its prediction.
#[derive(Debug)]
pub struct Forecast<'a> {
    /// One point per future sample, mm.
    pub points: &'a mut [Point],
    /// Each point's 1-sigma radius, mm (NaN when the method has no error model),
    /// or empty when not asked for (else as long as `points`).
    pub radius: &'a mut [f64],
}

/// Why a method refused its parameters or a window (the registry adds the mode:
/// [`super::PredictError`]).
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum MethodError {
    /// Fewer observations than the method can fit.
    #[error("too few points: needs at least {need}, got {got}")]
    TooFewPoints {
        /// Fewest points it accepts.
        need: usize,
        /// Points given.
        got: usize,
    },
    /// A fitting window is too short.
    #[error("the window must be at least 2 points, got {window}")]
    BadWindow {
        /// The window given.
        window: usize,
    },
    /// A parameter outside its domain.
    #[error("parameter {name} = {value} is not valid: {why}")]
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// The spline filter refused (bad parameters, overflow).
    #[error("spline filter: {0}")]
    Filter(#[from] FilterError),
}
