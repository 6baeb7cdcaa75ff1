//! The turn-rate search of the turning models ([`Model::Ct`], [`Model::Cta`]) by
//! variable projection: for a fixed rate `w` the model is linear (module
//! [`super::models`]), so the residual of that linear fit is minimised over `w`
//! alone, from a phase estimate of the rotation between lagged steps
//! ([`turn_rate_guess`]).

use super::lsq::{C, MAX_BASIS, Normal, Solution};
use super::models::{DW, Frame, INV, Model, ModelFit, SERIES_BELOW, turn_basis_with};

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
        super::models::poly_normal(p, z, fit.frame)
    };
    n.solve(p)
}

#[cfg(test)]
mod tests {
    use super::*;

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
