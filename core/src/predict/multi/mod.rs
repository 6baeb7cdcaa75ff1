//! The `multi` predictor: five motion models fitted to the recent window, the
//! simplest one the data do not reject chosen by likelihood-ratio tests, and a
//! 1-sigma radius per predicted point.
//!
//! **Models** ([`models`]): constant velocity (CV), constant acceleration (CA),
//! constant jerk (cubic), constant turn rate and speed (CT), constant turn rate
//! with a constant acceleration in the turning frame (CTA, which holds CTRA's
//! tangential acceleration). Each is fitted by least squares to the last
//! [`MultiParams::window`] observations as one complex signal `x + i y`, so the
//! prediction turns and moves with the plane.
//!
//! **Selection** ([`select`]): the models nest (CV in CT and CA; CT and CA in
//! CTA; CA in cubic). Starting from CV, each step tests the next richer models
//! against the current one: the likelihood ratio `(RSS_small - RSS_big) /
//! s2_big` is chi-square with the difference in parameters as degrees of
//! freedom when the smaller model is right. A richer model is taken when that
//! test rejects the current one at [`MultiParams::significance`]; of two richer
//! siblings that both pass (CT and CA, or CTA and cubic), the richer one only
//! when it also beats the simpler sibling at that level; the walk goes on from
//! there. The sibling passed over stays in the walk for one step: a model
//! nesting it but not the current one (the cubic, over CA, when the walk went to
//! CT) is a candidate too, taken when it passes against that sibling and also
//! beats the current model and the current model's own richer models smaller
//! than it (CT and CTA) at the same level, the degrees of freedom of those two
//! tests counted from the richest model nested in both (cubic against CT: 4,
//! over CV; against CTA: 2, over CA), as the two share no more. Without the step
//! the walk never reached the cubic once it had gone to CT, on paths where a
//! turn and an acceleration fit the window about equally (`random_4`: CT on 97 %
//! of the windows); with the degrees of freedom counted as the difference in
//! parameters (3 and 1) it took the cubic on an exact circle now and then. This
//! generalises the `poly` mode's test of its quadratic term, which
//! is the step CV -> CA at 1 %. A walk makes up to three tests, so the default
//! level is 1 % / 3: on a path of one of the models the whole walk then
//! mistakes noise for a richer motion about as often as `poly`'s one test. Why this rule
//! and not a rolling backtest or an information criterion is measured in the
//! README ("Choosing the model"): a backtest refits on shorter windows over
//! shorter horizons than the real prediction and so prefers models that are too
//! simple (the paper's circle at 1 mm: 0.973 against 0.994), and AIC or BIC
//! accept a noise-made turn or jerk too often, whose extrapolation is far off
//! (the combined curve at 1 mm: 0.969 with BIC against 0.992).
//!
//! **Radius** ([`Analysis::radius_mm`]): the per-axis standard deviation of the
//! prediction error, modelled as an isotropic Gaussian (module [`models`],
//! [`ModelFit::noise_variance`]): a true future point lies inside it with
//! probability `1 - e^{-1/2} = 39.3 %` when the model is right.
//!
//! Nothing allocates: the window's complex samples live in a buffer the caller
//! owns (`Multi` in [`super`]).

pub mod lsq;
pub mod models;
pub mod stats;
pub mod turn;

use super::method::{Forecast, Method, MethodError, Window};
use crate::types::Point;
use lsq::{C, Solution};
use models::{Frame, Model, ModelFit};
use serde::{Deserialize, Serialize};

/// Parameters of the `multi` predictor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MultiParams {
    /// How many of the most recent observations are fitted (at least 2; typical
    /// 40, the paper's observation length).
    pub window: usize,
    /// Significance level of each likelihood-ratio test (0 to 1): a richer model
    /// is taken when a simpler one would show that much improvement by chance
    /// less often than this. Default 0.01 / 3 (module doc). 0 keeps constant
    /// velocity.
    pub significance: f64,
    /// Half-width of the turn-rate search about its first estimate, rad per half
    /// window (the window spans `s in [-1, 1]`). Typical 1.5.
    pub turn_search_rad: f64,
    /// Models allowed, indexed by [`Model::index`] (all by default; one alone
    /// gives that model's prediction, for comparisons).
    pub models: [bool; 5],
}

impl Default for MultiParams {
    fn default() -> Self {
        Self {
            window: 40,
            significance: 0.01 / 3.0,
            turn_search_rad: 1.5,
            models: [true; 5],
        }
    }
}

impl MultiParams {
    /// Only `model`, with the other parameters default.
    pub fn only(model: Model) -> Self {
        let mut models = [false; 5];
        models[model.index()] = true;
        Self {
            models,
            ..Self::default()
        }
    }
}

/// The probe difference counts as bias only beyond this many times its own
/// noise: under a right model `|diff|^2 / own` is exponential with mean 1, so a
/// margin of 2 leaves a (small) bias term on `e^-2 = 14 %` of the windows (at 1,
/// on 37 %, and the radius covers 50-60 % on the paths the models hold:
/// `core/examples/predict_models.rs`, column `cov_m1`).
pub const PROBE_NOISE_MARGIN: f64 = 2.0;

/// The `multi` mode as a [`Method`]: [`analyse`] over the last
/// [`MultiParams::window`] observations.
#[derive(Debug, Clone)]
pub struct Multi {
    params: MultiParams,
    z: Vec<C>,
}

impl Method for Multi {
    const MIN_POINTS: usize = 2;

    type Params = MultiParams;

    fn new(params: &MultiParams, max_points: usize) -> Result<Self, MethodError> {
        let p = *params;
        let bad = |name, value, why| MethodError::BadParameter { name, value, why };
        if p.window < 2 {
            return Err(MethodError::BadWindow { window: p.window });
        }
        if !(0.0..=1.0).contains(&p.significance) {
            return Err(bad("significance", p.significance, "must be in [0, 1]"));
        }
        if !(p.turn_search_rad.is_finite() && p.turn_search_rad > 0.0) {
            return Err(bad(
                "turn_search_rad",
                p.turn_search_rad,
                "must be finite and > 0",
            ));
        }
        if !p.models.iter().any(|&m| m) {
            return Err(bad("models", 0.0, "at least one model must be allowed"));
        }
        Ok(Self {
            params: p,
            z: vec![C::new(0.0, 0.0); max_points.min(p.window)],
        })
    }

    fn predict(&mut self, window: Window<'_>, out: Forecast<'_>) -> Result<(), MethodError> {
        let w = window.last(self.params.window);
        let a = analyse(w.xs, w.ys, &self.params, &mut self.z);
        if a.chosen_fit().is_none() {
            // Only with a restricted model set: none of them fits this few points.
            let need = Model::ALL
                .into_iter()
                .filter(|m| self.params.models[m.index()])
                .map(Model::min_points)
                .min()
                .unwrap_or(Self::MIN_POINTS);
            return Err(MethodError::TooFewPoints { need, got: w.len() });
        }
        for (j, o) in out.points.iter_mut().enumerate() {
            *o = a.point(j + 1).unwrap_or(Point::new(f64::NAN, f64::NAN));
        }
        for (j, r) in out.radius.iter_mut().enumerate() {
            *r = a.radius_mm(j + 1).unwrap_or(f64::NAN);
        }
        Ok(())
    }
}

/// Residual sums below this share of the window's `z^H z` count as zero.
const RSS_FLOOR: f64 = 1e-12;

/// Tolerance of the turn-rate search, rad per half window.
const TURN_TOL: f64 = 1e-5;

/// Every model's fit over one window and the model chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Analysis {
    /// Each allowed model's fit (`None`: not allowed, too few points, or a
    /// degenerate window), indexed by [`Model::index`].
    pub fits: [Option<ModelFit>; 5],
    /// The model chosen ([`select`]).
    pub chosen: Model,
    /// The model the walk's last step was tested against ([`Choice::parent`];
    /// `None`: it stayed at the first).
    pub parent: Option<Model>,
    /// Weight of the chosen model against its parent in the prediction, 0 to 1
    /// ([`step_weight`]).
    pub weight: f64,
    /// The chosen model's bias probe ([`turn::probe`]).
    pub probe: Option<Solution>,
    /// The parent's bias probe.
    pub parent_probe: Option<Solution>,
    /// Residual sums below this count as zero in the walk's tests, mm^2
    /// ([`RSS_FLOOR`] of the centred window's `z^H z`).
    pub floor: f64,
    /// Window length.
    pub points: usize,
}

/// Fits every allowed model to the window `(xs, ys)` (equal lengths, at least
/// 2) and chooses one. `z` is scratch of at least `xs.len()` entries.
pub fn analyse(xs: &[f64], ys: &[f64], params: &MultiParams, z: &mut [C]) -> Analysis {
    let m = xs.len();
    let frame = Frame::of_window(m);
    let origin = models::centred(xs, ys, &mut z[..m]);
    let z = &z[..m];
    let mut fits: [Option<ModelFit>; 5] = [None; 5];
    let [cv, ca, cubic] = models::fit_polys(z, frame, origin);
    fits[Model::Cv.index()] = cv;
    fits[Model::Ca.index()] = ca;
    fits[Model::Cubic.index()] = cubic;
    let allowed = |model: Model| params.models[model.index()];
    if (allowed(Model::Ct) || allowed(Model::Cta)) && !straight(&fits, z, allowed) {
        // CTA's search starts from CT's turn rate: near it on every path where
        // the turn matters.
        let mut guess = turn::turn_rate_guess(z) * frame.scale;
        let bracket = params.turn_search_rad;
        for model in [Model::Ct, Model::Cta] {
            if allowed(model) {
                let fit = turn::fit_turn(model, z, frame, origin, guess, bracket, TURN_TOL);
                if let Some(f) = &fit {
                    guess = f.w;
                }
                fits[model.index()] = fit;
            }
        }
    }
    for model in Model::ALL {
        if !allowed(model) {
            fits[model.index()] = None;
        }
    }
    // The residual `z^H z - |y|^2` (lsq) carries rounding of a few eps z^H z:
    // on an exact path the tests must not read structure into it. Residuals
    // below 1e-12 z^H z (an RMS under 1e-6 of the window's spread) count as 0.
    let floor = RSS_FLOOR * z.iter().map(|v| v.norm_sqr()).sum::<f64>();
    let choice = select(&fits, params.significance, floor);
    for m in [Some(choice.model), choice.parent].into_iter().flatten() {
        if let Some(f) = &mut fits[m.index()] {
            turn::profile(f, z, params.turn_search_rad);
        }
    }
    let probe_of = |m: Model| fits[m.index()].and_then(|f| turn::probe(&f, z));
    Analysis {
        chosen: choice.model,
        parent: choice.parent,
        weight: choice.weight(params.significance),
        probe: probe_of(choice.model),
        parent_probe: choice.parent.and_then(probe_of),
        floor,
        fits,
        points: m,
    }
}

/// `true` when no turning model could pass its test, so their search can be
/// skipped: CA is no better than CV even at [`TURN_PRETEST`] (a turn and an
/// acceleration take the same curvature from the window, the turn with one
/// parameter and CA with two: a likelihood ratio under 3.2 for CA leaves the turn
/// a p-value over 0.07, far above the tests' level), and CV's residual is within
/// twice the noise the second differences show (else CA's own residual could
/// hide a turn, as on a path going round a full circle in the window).
fn straight(fits: &[Option<ModelFit>; 5], z: &[C], allowed: impl Fn(Model) -> bool) -> bool {
    let (Some(cv), Some(ca)) = (&fits[Model::Cv.index()], &fits[Model::Ca.index()]) else {
        return false;
    };
    if !(allowed(Model::Cv) && allowed(Model::Ca)) {
        return false;
    }
    let lr = (cv.sol.rss - ca.sol.rss) / ca.residual_variance();
    stats::chi2_sf(lr, 2) > TURN_PRETEST
        && cv.residual_variance() <= 2.0 * models::second_difference_variance(z)
}

/// The pre-test level of [`straight`].
const TURN_PRETEST: f64 = 0.2;

/// The walk of likelihood-ratio tests up the nesting lattice (module doc) over
/// the fitted models; residuals below `floor` (mm^2) count as zero. Starts from
/// the simplest fitted model.
pub fn select(fits: &[Option<ModelFit>; 5], significance: f64, floor: f64) -> Choice {
    select_walk(fits, significance, floor, true)
}

/// [`select`], with `cross` false the walk before the cross-branch step: only
/// the models nesting the one it stands on are candidates, so the sibling it
/// passed over (CA when it went to CT) leaves the walk with its own richer
/// models (the cubic). Kept for the comparison in `examples/predict_models.rs`.
pub fn select_walk(
    fits: &[Option<ModelFit>; 5],
    significance: f64,
    floor: f64,
    cross: bool,
) -> Choice {
    let Some(mut current) = Model::ALL.into_iter().find(|m| fits[m.index()].is_some()) else {
        return Choice {
            model: Model::Cv,
            parent: None,
            p_value: 1.0,
        };
    };
    // The p-value of `small` against `big` (small: `big` explains more), the
    // extra parameters of `big` over `common` parameters counted as its degrees
    // of freedom.
    let p_over = |small: Model, big: Model, common: usize| -> f64 {
        let (Some(s), Some(b)) = (&fits[small.index()], &fits[big.index()]) else {
            return 1.0;
        };
        let df = big.parameters().saturating_sub(common).max(1);
        let s2 = b.residual_variance().max(floor);
        let lr = (s.sol.rss.max(floor) - b.sol.rss.max(floor)) / s2;
        stats::chi2_sf(lr, df)
    };
    let p_value = |small: Model, big: Model| p_over(small, big, small.parameters());
    // Against a model it does not nest: the degrees of freedom counted from the
    // richest model nested in both.
    let cross_p = |small: Model, big: Model| {
        let common = Model::ALL
            .into_iter()
            .filter(|&m| (m == small || m.nested_in(small)) && m.nested_in(big))
            .map(Model::parameters)
            .max()
            .unwrap_or(0);
        p_over(small, big, common)
    };
    let (mut parent, mut last_p) = (None, 1.0);
    // A sibling that passed its test at the last step but was not taken (it did
    // not beat the simpler one taken): the models nesting it stay candidates.
    let mut passed: Option<Model> = None;
    loop {
        // The significant next richer models, simplest first ([`Model::ALL`]
        // order), each with the model its test was against; a richer sibling
        // replaces a simpler one only if it is significantly better than that
        // one too.
        let mut step: Option<(Model, f64, Model)> = None;
        let mut also: Option<Model> = None;
        for big in Model::ALL {
            let base = if next_richer(current, fits).any(|m| m == big) {
                current
            } else {
                match passed {
                    Some(q) if cross && next_richer(q, fits).any(|m| m == big) => q,
                    _ => continue,
                }
            };
            let p = p_value(base, big);
            // A model nesting the passed-over sibling but not the current one
            // must also beat the current one and the current one's simpler
            // richer models (the cubic from CA: CT and CTA), as a sibling would.
            let beats_branch = base == current
                || (cross_p(current, big) < significance
                    && next_richer(current, fits)
                        .filter(|m| m.parameters() < big.parameters())
                        .all(|m| cross_p(m, big) < significance));
            if p >= significance || !beats_branch {
                continue;
            }
            match step {
                Some((simpler, _, _)) if p_value(simpler, big) >= significance => {
                    also = also.or(Some(big));
                }
                _ => step = Some((big, p, base)),
            }
        }
        match step {
            Some((big, p, base)) => {
                (parent, last_p, current, passed) = (Some(base), p, big, also);
            }
            None => {
                return Choice {
                    model: current,
                    parent,
                    p_value: last_p,
                };
            }
        }
    }
}

/// The outcome of [`select`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// The model the walk ended at.
    pub model: Model,
    /// The model its last step was tested against (`None`: no step taken): the
    /// one it left, or the passed-over sibling of a cross-branch step.
    pub parent: Option<Model>,
    /// The p-value of that step's test (1 with no step).
    pub p_value: f64,
}

impl Choice {
    /// The prediction's weight on [`Choice::model`] against its parent at level
    /// `significance` ([`step_weight`]; 1 with no step).
    pub fn weight(&self, significance: f64) -> f64 {
        self.parent
            .map_or(1.0, |_| step_weight(self.p_value, significance))
    }
}

/// How much of the last step the prediction takes: 0 at a p-value equal to the
/// significance level, rising linearly in `log p` to 1 at a p-value
/// [`FULL_STEP`] times smaller. A richer model just past the threshold is as
/// often noise as motion (a false alarm costs much: its extrapolation swings
/// far), so it moves the prediction only part of the way; the prediction also
/// changes continuously when the evidence hovers at the threshold.
pub fn step_weight(p_value: f64, significance: f64) -> f64 {
    if p_value.is_nan() || p_value <= 0.0 {
        return 1.0;
    }
    ((significance / p_value).ln() / FULL_STEP.ln()).clamp(0.0, 1.0)
}

/// The p-value ratio (to the significance level) at which a step counts fully.
pub const FULL_STEP: f64 = 100.0;

/// The fitted models that nest `model` with no fitted model between.
fn next_richer(model: Model, fits: &[Option<ModelFit>; 5]) -> impl Iterator<Item = Model> + '_ {
    let fitted = move |m: &Model| fits[m.index()].is_some();
    Model::ALL
        .into_iter()
        .filter(fitted)
        .filter(move |&big| model.nested_in(big))
        .filter(move |&big| {
            !Model::ALL
                .into_iter()
                .filter(fitted)
                .any(|mid| model.nested_in(mid) && mid.nested_in(big))
        })
}

impl Analysis {
    /// The chosen model's fit.
    pub fn chosen_fit(&self) -> Option<&ModelFit> {
        self.fits[self.chosen.index()].as_ref()
    }

    /// The parent's fit and the chosen model's weight against it, when the
    /// prediction blends the two.
    fn blend(&self) -> Option<(&ModelFit, f64)> {
        let parent = self.fits[self.parent?.index()].as_ref()?;
        (self.weight < 1.0).then_some((parent, self.weight))
    }

    /// The predicted point `lead` samples after the window's last one, mm: the
    /// chosen model's, moved towards its parent's by `1 - weight`.
    pub fn point(&self, lead: usize) -> Option<Point> {
        let t = (self.points - 1 + lead) as f64;
        let p = self.chosen_fit()?.point(t);
        Some(match self.blend() {
            Some((parent, w)) => {
                let q = parent.point(t);
                q + (p - q) * w
            }
            None => p,
        })
    }

    /// The 1-sigma radius of the prediction `lead` samples ahead, mm (module
    /// doc): of a blend, the per-axis variance of the two-model mixture.
    pub fn radius_mm(&self, lead: usize) -> Option<f64> {
        let t = (self.points - 1 + lead) as f64;
        let chosen = self.chosen_fit()?;
        let own = radius2(chosen, self.probe.as_ref(), t);
        let var = match self.blend() {
            Some((parent, w)) => {
                let theirs = radius2(parent, self.parent_probe.as_ref(), t);
                let gap = (chosen.point(t) - parent.point(t)).norm_squared();
                w * own + (1.0 - w) * theirs + w * (1.0 - w) * gap / 2.0
            }
            None => own,
        };
        Some(var.sqrt())
    }

    /// For the chosen model alone: the noise variance per axis, the squared
    /// difference from the bias probe and that difference's expected value from
    /// the noise alone, mm^2 (diagnostics).
    pub fn radius_parts(&self, lead: usize) -> Option<(f64, f64, f64)> {
        let f = self.chosen_fit()?;
        Some(radius_parts(
            f,
            self.probe.as_ref(),
            (self.points - 1 + lead) as f64,
        ))
    }
}

/// The per-axis variance of `f`'s prediction at `t`: noise, plus the probe's
/// difference beyond [`PROBE_NOISE_MARGIN`] times its own noise.
fn radius2(f: &ModelFit, probe: Option<&Solution>, t: f64) -> f64 {
    let (noise, diff, own) = radius_parts(f, probe, t);
    noise + (diff - PROBE_NOISE_MARGIN * own).max(0.0)
}

fn radius_parts(f: &ModelFit, probe: Option<&Solution>, t: f64) -> (f64, f64, f64) {
    let noise = f.noise_variance(t, f.residual_variance()).max(0.0);
    let (diff, own) = probe.map_or((0.0, 0.0), |probe| {
        let phi = models::basis(f.model, f.frame.s(t), f.w);
        let dof = (2 * probe.count).saturating_sub(2 * probe.p + usize::from(f.model.turns()));
        let s2 = probe.rss / dof.max(1) as f64;
        let diff = (probe.eval(&phi) - f.sol.eval(&phi)).norm_sqr();
        let own = 2.0 * s2 * (probe.leverage(&phi) - f.sol.leverage(&phi)).max(0.0);
        (diff, own)
    });
    (noise, diff, own)
}
