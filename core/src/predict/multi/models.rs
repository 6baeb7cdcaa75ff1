//! The motion models and their fits over one window.
//!
//! Time is the sample index `t` (0 at the window's first point), mapped to
//! `s = (t - centre) / scale` with `centre` the window's middle and `scale` its
//! half-length, so the window is `s in [-1, 1]` whatever its length. A path is
//! the complex signal `z = x + i y`; every model is linear in complex
//! coefficients once its turn rate `w` (rad per unit of `s`) is fixed:
//!
//! | model | `z(s)` | real parameters |
//! |---|---|---|
//! | [`Model::Cv`] constant velocity | `c0 + c1 s` | 4 |
//! | [`Model::Ca`] constant acceleration | `c0 + c1 s + c2 s^2` | 6 |
//! | [`Model::Cubic`] constant jerk | `c0 + c1 s + c2 s^2 + c3 s^3` | 8 |
//! | [`Model::Ct`] constant turn rate and speed | `c0 + c1 F1(s; w)` | 5 |
//! | [`Model::Cta`] constant turn rate, constant acceleration in the turning frame | `c0 + c1 F1(s; w) + c2 F2(s; w)` | 7 |
//!
//! with `F1(s) = int_0^s e^{i w u} du` and `F2(s) = int_0^s u e^{i w u} du`: the
//! velocity of `Cta` is `(c1 + c2 s) e^{i w s}`, a velocity that changes at a
//! constant rate in a frame turning at the constant rate `w`. Its tangential part
//! is the CTRA model's tangential acceleration (`c2` parallel to `c1`); the
//! normal part lets the radius of curvature change as well, so a widening
//! Archimedean spiral at a constant angular rate (`z = (r0 + b s) e^{i w s}`) is
//! exactly a `Cta` path and a plain CTRA fit would not be. At `w -> 0`, `F1 -> s`
//! and `F2 -> s^2 / 2`: `Ct` becomes `Cv` and `Cta` becomes `Ca`, and the
//! series used near 0 makes that limit exact (no division by `w`).
//!
//! The turn rate is found by variable projection: the residual of the linear
//! fit is minimised over `w` alone ([`fit_turn`]), starting from a phase estimate
//! of the rotation between lagged steps ([`turn_rate_guess`]).

use super::lsq::{Basis, C, MAX_BASIS, Normal, Solution};

use crate::types::Point;

/// A motion model (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Model {
    /// Constant velocity.
    Cv,
    /// Constant acceleration.
    Ca,
    /// Constant jerk (cubic polynomial).
    Cubic,
    /// Constant turn rate and speed (circular arc).
    Ct,
    /// Constant turn rate with a constant acceleration in the turning frame.
    Cta,
}

impl Model {
    /// Every model, simplest first (ties in selection go to the earlier one).
    pub const ALL: [Model; 5] = [Model::Cv, Model::Ct, Model::Ca, Model::Cta, Model::Cubic];

    /// Short name (`cv`, `ca`, `cubic`, `ct`, `cta`).
    pub fn name(self) -> &'static str {
        match self {
            Model::Cv => "cv",
            Model::Ca => "ca",
            Model::Cubic => "cubic",
            Model::Ct => "ct",
            Model::Cta => "cta",
        }
    }

    /// Index into [`Model::ALL`].
    pub fn index(self) -> usize {
        match self {
            Model::Cv => 0,
            Model::Ct => 1,
            Model::Ca => 2,
            Model::Cta => 3,
            Model::Cubic => 4,
        }
    }

    /// Complex basis functions.
    pub fn basis_len(self) -> usize {
        match self {
            Model::Cv | Model::Ct => 2,
            Model::Ca | Model::Cta => 3,
            Model::Cubic => 4,
        }
    }

    /// Complex basis functions of the bias probe: the next richer model of the
    /// same family at the same turn rate (CV and CA: one more power; cubic: the
    /// quartic; CT: CTA; CTA: a constant jerk in the turning frame).
    pub fn probe_len(self) -> usize {
        match self {
            Model::Cv => 3,
            Model::Ct => 3,
            Model::Ca => 4,
            Model::Cta => 4,
            Model::Cubic => 5,
        }
    }

    /// Real parameters estimated (two per complex coefficient, one turn rate).
    pub fn parameters(self) -> usize {
        2 * self.basis_len() + usize::from(self.turns())
    }

    /// Whether the model has a turn rate.
    pub fn turns(self) -> bool {
        matches!(self, Model::Ct | Model::Cta)
    }

    /// Fewest window points for a fit: two for the line through them, else
    /// enough to leave at least two residual degrees of freedom (over both axes)
    /// for the tests of [`super::select`].
    pub fn min_points(self) -> usize {
        match self {
            Model::Cv => 2,
            Model::Ca | Model::Ct => 4,
            Model::Cubic | Model::Cta => 5,
        }
    }

    /// Whether every path of `self` is a path of `big` too (`self != big`): CV in
    /// all others, CT and CA in CTA, CA in cubic.
    pub fn nested_in(self, big: Model) -> bool {
        use Model::*;
        matches!(
            (self, big),
            (Cv, Ct | Ca | Cta | Cubic) | (Ct, Cta) | (Ca, Cta | Cubic)
        )
    }
}

/// Maps a window's sample index to the scaled abscissa `s` (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Sample index mapped to `s = 0`.
    pub centre: f64,
    /// Samples per unit of `s` (at least 1).
    pub scale: f64,
}

impl Frame {
    /// The frame of a window of `m` points (`t = 0 .. m - 1`).
    pub fn of_window(m: usize) -> Self {
        let centre = (m as f64 - 1.0) / 2.0;
        Self {
            centre,
            scale: centre.max(1.0),
        }
    }

    /// `s` of sample index `t`.
    #[inline]
    pub fn s(&self, t: f64) -> f64 {
        (t - self.centre) / self.scale
    }
}

/// `[1, s, s^2, s^3, s^4]` (the quartic only probes the cubic's bias).
#[inline]
pub fn poly_basis(s: f64) -> Basis {
    let s2 = s * s;
    [
        C::new(1.0, 0.0),
        C::new(s, 0.0),
        C::new(s2, 0.0),
        C::new(s2 * s, 0.0),
        C::new(s2 * s2, 0.0),
    ]
}

/// `[1, F1(s; w), F2(s; w), F3(s; w), 0]` (module doc; `F3 = int_0^s u^2
/// e^{i w u} du` only probes the bias of `Cta`).
#[inline]
pub fn turn_basis(s: f64, w: f64) -> Basis {
    let (sn, cs) = (w * s).sin_cos();
    turn_basis_with(s, w, C::new(cs, sn))
}

/// [`turn_basis`] given `e = e^{i w s}` (callers stepping through equally
/// spaced `s` rotate `e` instead of calling `sin_cos` per point).
#[inline]
pub fn turn_basis_with(s: f64, w: f64, e: C) -> Basis {
    let x = w * s;
    let zero = C::new(0.0, 0.0);
    let (f1, f2, f3) = if x.abs() < SERIES_BELOW {
        // Taylor series of e^{i w u} integrated term by term: F_n = s^n sum x^k
        // / ((k+n) k!), x = i w s; six terms leave under |x|^6 / 6! < 2e-15.
        let ix = C::new(0.0, x);
        let mut term = C::new(1.0, 0.0);
        let (mut a, mut b, mut c) = (zero, zero, zero);
        for k in 0..6 {
            a += term * INV[k + 1];
            b += term * INV[k + 2];
            c += term * INV[k + 3];
            term *= ix * INV[k + 1];
        }
        let s2 = s * s;
        (a * s, b * s2, c * (s2 * s))
    } else {
        // Closed forms (integration by parts). The cancellation costs about
        // eps / |x|^n relative in F_n: under 1e-9 here.
        let inv_iw = C::new(0.0, -1.0 / w);
        let f1 = (e - C::new(1.0, 0.0)) * inv_iw;
        let f2 = (e * s - f1) * inv_iw;
        (f1, f2, (e * (s * s) - f2 * 2.0) * inv_iw)
    };
    [C::new(1.0, 0.0), f1, f2, f3, zero]
}

/// `|w s|` below which [`turn_basis`] uses the series.
const SERIES_BELOW: f64 = 1e-2;
/// `1 / k` for `k = 0 .. 8` (0 unused).
const INV: [f64; 9] = [
    0.0,
    1.0,
    1.0 / 2.0,
    1.0 / 3.0,
    1.0 / 4.0,
    1.0 / 5.0,
    1.0 / 6.0,
    1.0 / 7.0,
    1.0 / 8.0,
];

/// The basis of `model` at `s` (turn rate `w`, ignored by the polynomials).
#[inline]
pub fn basis(model: Model, s: f64, w: f64) -> Basis {
    if model.turns() {
        turn_basis(s, w)
    } else {
        poly_basis(s)
    }
}

/// Step in `w` for the residual's curvature and the profile's slope, rad per
/// unit of `s`.
const DW: f64 = 1e-2;

/// One model fitted to one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelFit {
    /// The model.
    pub model: Model,
    /// Turn rate, rad per unit of `s` (0 for the polynomials).
    pub w: f64,
    /// The linear fit at `w`.
    pub sol: Solution,
    /// Variance of `w` from the curvature of the residual in `w` (0 for the
    /// polynomials), (rad per unit of `s`)^2.
    pub var_w: f64,
    /// Coefficients of the linear fits at `w + DW` and `w - DW` (the profile's
    /// slope in `w`; unused by the polynomials).
    profile: [[C; MAX_BASIS]; 2],
    /// The window's frame.
    pub frame: Frame,
    /// Subtracted from every point before fitting (the window's mean), mm.
    pub origin: C,
}

impl ModelFit {
    /// Residual variance per axis, mm^2: `rss / (2 m - parameters)`.
    pub fn residual_variance(&self) -> f64 {
        let dof = 2 * self.sol.count;
        let dof = dof.saturating_sub(self.model.parameters()).max(1);
        self.sol.rss / dof as f64
    }

    /// The fitted path at sample index `t`, mm.
    pub fn point(&self, t: f64) -> Point {
        let z = self.sol.eval(&basis(self.model, self.frame.s(t), self.w)) + self.origin;
        Point::new(z.re, z.im)
    }

    /// Per-axis variance of [`ModelFit::point`] at `t` from the noise alone, if
    /// the model is right, with per-axis noise variance `s2`, mm^2. For a
    /// linearised model with parameters `(c, w)` it splits exactly into the
    /// variance at fixed `w` (`s2` times the leverage) plus the slope of the
    /// profile prediction (coefficients re-fitted as `w` moves) squared times
    /// `var_w`; that last share is spread over the two axes (halved).
    pub fn noise_variance(&self, t: f64, s2: f64) -> f64 {
        let s = self.frame.s(t);
        let linear = s2 * self.sol.leverage(&basis(self.model, s, self.w));
        if !self.model.turns() {
            return linear;
        }
        let eval = |c: &[C; MAX_BASIS], w: f64| {
            let phi = turn_basis(s, w);
            (0..self.sol.p).map(|j| c[j] * phi[j]).sum::<C>()
        };
        let slope = (eval(&self.profile[0], self.w + DW) - eval(&self.profile[1], self.w - DW))
            / (2.0 * DW);
        linear + self.var_w * slope.norm_sqr() / 2.0
    }
}

/// The window's points as complex numbers relative to their mean.
pub fn centred(xs: &[f64], ys: &[f64], out: &mut [C]) -> C {
    let m = xs.len().max(1) as f64;
    let origin = C::new(xs.iter().sum::<f64>() / m, ys.iter().sum::<f64>() / m);
    for ((o, &x), &y) in out.iter_mut().zip(xs).zip(ys) {
        *o = C::new(x, y) - origin;
    }
    origin
}

/// The three polynomial fits of one window (`Cv`, `Ca`, `Cubic`: leading blocks
/// of one normal matrix). `None` where the window is too short.
pub fn fit_polys(z: &[C], frame: Frame, origin: C) -> [Option<ModelFit>; 3] {
    let n = poly_normal(Model::Cubic.basis_len(), z, frame);
    [Model::Cv, Model::Ca, Model::Cubic].map(|model| {
        if z.len() < model.min_points() {
            return None;
        }
        n.solve(model.basis_len()).map(|sol| ModelFit {
            model,
            w: 0.0,
            sol,
            var_w: 0.0,
            profile: [sol.c; 2],
            frame,
            origin,
        })
    })
}

/// The normal equations of the first `p` powers `1, s, ...` over `z[k]` at
/// sample index `k` of `frame`. The powers are real, so `G` is the Hankel matrix
/// of the moments `sum s^(i+j)`: one pass accumulates those and `sum s^i z`.
pub fn poly_normal(p: usize, z: &[C], frame: Frame) -> Normal {
    let p = p.min(MAX_BASIS);
    let zero = C::new(0.0, 0.0);
    let mut moments = [0.0; 2 * MAX_BASIS - 1];
    let mut b = [zero; MAX_BASIS];
    let mut zz = 0.0;
    for (k, &zk) in z.iter().enumerate() {
        let s = frame.s(k as f64);
        let mut power = 1.0;
        for (i, m) in moments[..2 * p - 1].iter_mut().enumerate() {
            *m += power;
            if i < p {
                b[i] += zk * power;
            }
            power *= s;
        }
        zz += zk.norm_sqr();
    }
    let mut g = [[zero; MAX_BASIS]; MAX_BASIS];
    for i in 0..p {
        for j in 0..=i {
            g[i][j] = C::new(moments[i + j], 0.0);
        }
    }
    Normal::from_sums(p, g, b, zz, z.len())
}

/// The bias probe of `fit` over the same window: the fit of the next richer
/// model of its family at its turn rate ([`Model::probe_len`]). `None` when the
/// window leaves it fewer than two residual degrees of freedom.
pub fn probe(fit: &ModelFit, z: &[C]) -> Option<Solution> {
    let p = fit.model.probe_len();
    if z.len() < p + 2 {
        return None;
    }
    let n = if fit.model.turns() {
        turn_normal(p, z, fit.frame, fit.w)
    } else {
        poly_normal(p, z, fit.frame)
    };
    n.solve(p)
}

/// The linear fit of turning `model` at turn rate `w` over `z[k]` at sample
/// index `k` of `frame`.
pub fn solve_turn(model: Model, z: &[C], frame: Frame, w: f64) -> Option<Solution> {
    turn_normal(model.basis_len(), z, frame, w).solve(model.basis_len())
}

/// The residual sum of squares of turning `model` at `w`, infinite when
/// degenerate: the objective of the turn-rate search. The same fit as
/// [`solve_turn`], with the sums of its two or three basis functions
/// accumulated in straight-line code (no `F3`, one division per call).
pub fn turn_rss(model: Model, z: &[C], frame: Frame, w: f64) -> f64 {
    let p = model.basis_len();
    let zero = C::new(0.0, 0.0);
    let one = C::new(1.0, 0.0);
    let inv_iw = if w != 0.0 {
        C::new(0.0, -1.0 / w)
    } else {
        zero
    };
    let ds = 1.0 / frame.scale;
    let mut s = frame.s(0.0);
    let (sn, cs) = (w * s).sin_cos();
    let mut e = C::new(cs, sn);
    let (sn, cs) = (w * ds).sin_cos();
    let step = C::new(cs, sn);
    let (mut s1, mut s2, mut s11, mut s21, mut s22) = (zero, zero, 0.0, zero, 0.0);
    let (mut b0, mut b1, mut b2, mut zz) = (zero, zero, zero, 0.0);
    for &zk in z {
        let x = w * s;
        let (f1, f2) = if x.abs() < SERIES_BELOW {
            let ix = C::new(0.0, x);
            let mut term = one;
            let (mut a, mut b) = (zero, zero);
            for k in 0..6 {
                a += term * INV[k + 1];
                b += term * INV[k + 2];
                term *= ix * INV[k + 1];
            }
            (a * s, b * (s * s))
        } else {
            let f1 = (e - one) * inv_iw;
            (f1, (e * s - f1) * inv_iw)
        };
        let (c1, c2) = (f1.conj(), f2.conj());
        s1 += f1;
        s11 += f1.norm_sqr();
        b0 += zk;
        b1 += c1 * zk;
        if p > 2 {
            s2 += f2;
            s21 += c2 * f1;
            s22 += f2.norm_sqr();
            b2 += c2 * zk;
        }
        zz += zk.norm_sqr();
        e *= step;
        s += ds;
    }
    let mut g = [[zero; MAX_BASIS]; MAX_BASIS];
    g[0][0] = C::new(z.len() as f64, 0.0);
    g[1][0] = s1.conj();
    g[1][1] = C::new(s11, 0.0);
    g[2][0] = s2.conj();
    g[2][1] = s21;
    g[2][2] = C::new(s22, 0.0);
    let mut b = [zero; MAX_BASIS];
    b[..3].copy_from_slice(&[b0, b1, b2]);
    Normal::from_sums(p, g, b, zz, z.len())
        .solve(p)
        .map_or(f64::INFINITY, |sol| sol.rss)
}

/// The normal equations of the first `p` turn basis functions at `w`.
pub fn turn_normal(p: usize, z: &[C], frame: Frame, w: f64) -> Normal {
    let mut n = Normal::new(p);
    // e^{i w s_k} by rotation: s steps by 1 / scale per sample. Rounding grows
    // by about eps per step, 1e-13 after a 512-point window.
    let s0 = frame.s(0.0);
    let (sn, cs) = (w * s0).sin_cos();
    let mut e = C::new(cs, sn);
    let (sn, cs) = (w / frame.scale).sin_cos();
    let step = C::new(cs, sn);
    for (k, &zk) in z.iter().enumerate() {
        let s = frame.s(k as f64);
        n.add(&turn_basis_with(s, w, e), zk);
        e *= step;
    }
    n
}

/// A first estimate of the turn rate, rad per sample: the mean rotation between
/// successive lagged steps `d_k = z_{k+lag} - z_k`,
/// `arg sum d_{k+1} conj(d_k)`. Exact on a noise-free circle for any lag; a lag
/// of a quarter of the window makes the steps long against the noise.
pub fn turn_rate_guess(z: &[C]) -> f64 {
    let m = z.len();
    if m < 3 {
        return 0.0;
    }
    let lag = (m / 4).max(1);
    let mut acc = C::new(0.0, 0.0);
    for k in 0..m.saturating_sub(lag + 1) {
        let d0 = z[k + lag] - z[k];
        let d1 = z[k + lag + 1] - z[k + 1];
        acc += d1 * d0.conj();
    }
    if acc.norm_sqr() > 0.0 { acc.arg() } else { 0.0 }
}

/// Fits turning `model` (`Ct` or `Cta`) by variable projection: Brent's method
/// on the residual over `w` (rad per unit of `s`) to `tol`, first within
/// [`NARROW`] of `guess`, the window doubling and moving on while the minimum
/// lands on its edge, never beyond `guess +- bracket`. `var_w` is left 0 (see
/// [`profile`]). `None` when the window is too short or degenerate.
pub fn fit_turn(
    model: Model,
    z: &[C],
    frame: Frame,
    origin: C,
    guess: f64,
    bracket: f64,
    tol: f64,
) -> Option<ModelFit> {
    if z.len() < model.min_points() {
        return None;
    }
    let rss = |w: f64| turn_rss(model, z, frame, w);
    let (lo_limit, hi_limit) = (guess - bracket, guess + bracket);
    let (mut centre, mut half) = (guess, NARROW.min(bracket));
    let w = loop {
        let (lo, hi) = ((centre - half).max(lo_limit), (centre + half).min(hi_limit));
        let w = brent_min(rss, lo, hi, centre, tol, 40);
        let edge = 4.0 * tol * w.abs().max(1.0);
        let on_edge = (w - lo < edge && lo > lo_limit) || (hi - w < edge && hi < hi_limit);
        if !on_edge {
            break w;
        }
        (centre, half) = (w, 2.0 * half);
    };
    let sol = solve_turn(model, z, frame, w)?;
    Some(ModelFit {
        model,
        w,
        sol,
        var_w: 0.0,
        profile: [sol.c; 2],
        frame,
        origin,
    })
}

/// The turn rate's variance of a [`fit_turn`] fit over the same window `z`,
/// from the residual's curvature at the optimum (`var(w) = 2 s2 / RSS''(w)`,
/// at most `bracket^2`), and the fits at `w +- DW` for the profile's slope. Only
/// the fits a prediction uses need it.
pub fn profile(fit: &mut ModelFit, z: &[C], bracket: f64) {
    if !fit.model.turns() {
        return;
    }
    let (Some(plus), Some(minus)) = (
        solve_turn(fit.model, z, fit.frame, fit.w + DW),
        solve_turn(fit.model, z, fit.frame, fit.w - DW),
    ) else {
        fit.var_w = bracket * bracket;
        return;
    };
    let curvature = (plus.rss - 2.0 * fit.sol.rss + minus.rss) / (DW * DW);
    let s2 = fit.residual_variance();
    fit.var_w = if curvature > 0.0 {
        (2.0 * s2 / curvature).min(bracket * bracket)
    } else {
        bracket * bracket
    };
    fit.profile = [plus.c, minus.c];
}

/// Per-axis noise variance estimated from second differences,
/// `sum |z_{k+1} - 2 z_k + z_{k-1}|^2 / (12 (m - 2))` (each difference of white
/// noise has variance 6 sigma^2 per axis): close to the noise on a path whose
/// acceleration per sample is small against it, larger otherwise.
pub fn second_difference_variance(z: &[C]) -> f64 {
    let m = z.len();
    if m < 3 {
        return f64::INFINITY;
    }
    let sum: f64 = z
        .windows(3)
        .map(|w| (w[2] - w[1] * 2.0 + w[0]).norm_sqr())
        .sum();
    sum / (12.0 * (m - 2) as f64)
}

/// First half-width of the turn-rate search, rad per unit of `s`: the guess of
/// [`turn_rate_guess`] is usually much closer than this.
pub const NARROW: f64 = 0.25;

/// Brent's minimisation (golden section with parabolic steps) of `f` on
/// `[a, b]` from `x0`, to `tol` or `max_iter` evaluations after the first.
fn brent_min(f: impl Fn(f64) -> f64, a: f64, b: f64, x0: f64, tol: f64, max_iter: usize) -> f64 {
    const GOLD: f64 = 0.381_966_011_250_105_1;
    let (mut a, mut b) = (a, b);
    let mut x = if x0 > a && x0 < b {
        x0
    } else {
        a + GOLD * (b - a)
    };
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..max_iter {
        let m = 0.5 * (a + b);
        let tol1 = tol * x.abs().max(1.0);
        let tol2 = 2.0 * tol1;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = if x < m { tol1 } else { -tol1 };
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_basis_is_right_on_both_sides_of_the_series_switch_and_at_zero() {
        for s in [-1.0, -0.3, 0.0, 0.7, 2.0] {
            let at0 = turn_basis(s, 0.0);
            assert!((at0[1] - C::new(s, 0.0)).norm() < 1e-15);
            assert!((at0[2] - C::new(s * s / 2.0, 0.0)).norm() < 1e-15);
            assert!((at0[3] - C::new(s * s * s / 3.0, 0.0)).norm() < 1e-15);
        }
        // Both sides of |w s| = 0.5 against a fine quadrature.
        for (s, w) in [
            (1.0, 0.009_999),
            (1.0, 0.010_001),
            (-2.0, 0.3),
            (0.5, 6.0),
            (3.0, 1e-3),
        ] {
            let got = turn_basis(s, w);
            let steps = 20_000;
            let (mut f1, mut f2, mut f3) = (C::new(0.0, 0.0), C::new(0.0, 0.0), C::new(0.0, 0.0));
            for k in 0..steps {
                let u = s * (k as f64 + 0.5) / steps as f64;
                let e = C::new((w * u).cos(), (w * u).sin());
                f1 += e * (s / steps as f64);
                f2 += e * (u * s / steps as f64);
                f3 += e * (u * u * s / steps as f64);
            }
            assert!((got[1] - f1).norm() < 1e-8, "F1 at {s} {w}");
            assert!((got[2] - f2).norm() < 1e-8, "F2 at {s} {w}");
            assert!((got[3] - f3).norm() < 1e-7, "F3 at {s} {w}");
        }
    }

    fn window(f: impl Fn(f64) -> C, m: usize) -> Vec<C> {
        (0..m).map(|k| f(k as f64)).collect()
    }

    #[test]
    fn turning_fits_recover_a_circle_and_a_spiral() {
        let m = 40;
        let frame = Frame::of_window(m);
        let circle = |t: f64| C::new(0.0, 0.07 * t).exp() * 150.0 + C::new(30.0, -20.0);
        let spiral = |t: f64| C::new(0.0, 0.05 * t).exp() * (100.0 + 2.0 * t);
        for (f, model) in [
            (&circle as &dyn Fn(f64) -> C, Model::Ct),
            (&spiral, Model::Cta),
        ] {
            let z = window(f, m);
            let guess = turn_rate_guess(&z);
            let fit = fit_turn(
                model,
                &z,
                frame,
                C::new(0.0, 0.0),
                guess * frame.scale,
                1.5,
                1e-10,
            )
            .expect("fits");
            // A minimum is found to about sqrt(eps) in its argument.
            let want = if model == Model::Ct { 0.07 } else { 0.05 };
            assert!((fit.w / frame.scale - want).abs() < 1e-6, "{model:?}");
            for t in [45.0, 59.0] {
                let p = fit.point(t);
                assert!((C::new(p.x, p.y) - f(t)).norm() < 1e-3, "{model:?} at {t}");
            }
        }
    }

    #[test]
    fn moment_normal_equations_match_the_general_ones() {
        let frame = Frame::of_window(17);
        let z = window(|t| C::new(0.2 * t * t - t, 3.0 * (0.3 * t).sin()), 17);
        let fast = poly_normal(5, &z, frame);
        let mut slow = Normal::new(5);
        for (k, &zk) in z.iter().enumerate() {
            slow.add(&poly_basis(frame.s(k as f64)), zk);
        }
        for p in 1..=5 {
            let (a, b) = (
                fast.solve(p).expect("regular"),
                slow.solve(p).expect("regular"),
            );
            for j in 0..p {
                assert!((a.c[j] - b.c[j]).norm() < 1e-9, "{p} {j}");
            }
            assert!((a.rss - b.rss).abs() < 1e-9 * b.rss.max(1.0));
        }
    }

    #[test]
    fn the_search_objective_is_the_fit_residual() {
        let frame = Frame::of_window(30);
        let z = window(
            |t| C::new(0.0, 0.04 * t).exp() * (90.0 + t) + C::new(0.3 * (t * 1.7).sin(), 0.0),
            30,
        );
        for model in [Model::Ct, Model::Cta] {
            for w in [0.0, 1e-3, 0.4, 1.2, -2.0] {
                let a = turn_rss(model, &z, frame, w);
                let b = solve_turn(model, &z, frame, w).expect("regular").rss;
                assert!(
                    (a - b).abs() <= 1e-9 * b.max(1.0),
                    "{model:?} {w}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn guess_is_exact_on_a_noise_free_circle() {
        let z = window(|t| C::new(0.0, -0.2 * t).exp() * 80.0, 40);
        assert!((turn_rate_guess(&z) + 0.2).abs() < 1e-12);
        assert_eq!(turn_rate_guess(&[C::new(1.0, 1.0); 10]), 0.0);
    }

    #[test]
    fn brent_finds_a_parabola_minimum() {
        let x = brent_min(|x| (x - 0.3).powi(2) + 1.0, -2.0, 2.0, 0.0, 1e-8, 50);
        assert!((x - 0.3).abs() < 1e-6);
    }
}
