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
//! The turn rate is found by variable projection ([`super::turn`]).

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
pub(super) const SERIES_BELOW: f64 = 1e-2;
/// `1 / k` for `k = 0 .. 8` (0 unused).
pub(super) const INV: [f64; 9] = [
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
pub(super) const DW: f64 = 1e-2;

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
    pub(super) profile: [[C; MAX_BASIS]; 2],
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
}
