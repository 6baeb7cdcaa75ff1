//! How the `multi` predictor chooses its model: every single model and several
//! selection rules side by side, on the paper's curves and the test family, and
//! the coverage of radius definitions.
//!
//! `cargo run --release -p pursuit-core --example predict_models -- [RUNS]`
//!
//! Rules: `lrt` (the one `multi` uses: likelihood-ratio tests up the nesting
//! lattice at 1 % / 3, the sibling passed over kept in the walk), `lrt1` (the
//! same walk committed to one branch: the rule before the cross-branch step),
//! `bt` (rolling backtest: origins at 1/2, 5/8, 3/4, 7/8 of
//! the window, every model refitted on the points before the origin, turn rate
//! searched again, predicting up to the window's end; least mean squared
//! error), `aicc` and `bic` (least criterion over the window's fit), `blend`
//! (the predictions averaged with weights `exp(-(IC - IC_min) / 2)`, `IC = n ln
//! (RSS / n) + 9 k`), `blend10` (the same with `10 k`), and `oracle` (the best model of each run, in hindsight).

use pursuit_core::Point;
use pursuit_core::predict::family::{Curve, FAMILY};
use pursuit_core::predict::multi::lsq::C;
use pursuit_core::predict::multi::models::{self, Model, ModelFit};
use pursuit_core::predict::multi::turn;
use pursuit_core::predict::multi::{self, Analysis, MultiParams};
use pursuit_core::predict::{poly, ssi};
use pursuit_core::scene::Noise;
use std::f64::consts::PI;

const N: usize = 40;
const K: usize = 20;
const R_S: f64 = 20.0;

fn paper(name: &str, j: f64) -> Point {
    let t = 0.03 * PI * j / 16.0;
    match name {
        "line" => Point::new(5.0 * j, 5.0 * j),
        "circle" => Point::new(400.0 * t.sin(), 400.0 * t.cos()),
        "circle_ccw_400" => Point::new(-400.0 * t.sin(), 400.0 * t.cos()),
        _ => Point::new(0.05 * j * j + 2.0 * j, 5.0 * j),
    }
}

/// Information criterion `n ln(RSS / n) + penalty k` over both axes.
fn ic(f: &ModelFit, penalty: f64) -> f64 {
    let n = 2.0 * f.sol.count as f64;
    n * (f.sol.rss.max(1e-300) / n).ln() + penalty * f.model.parameters() as f64
}

fn aicc(f: &ModelFit) -> f64 {
    let n = 2.0 * f.sol.count as f64;
    let k = f.model.parameters() as f64 + 1.0;
    ic(f, 2.0) + 2.0 + 2.0 * k * (k + 1.0) / (n - k - 1.0).max(1.0)
}

/// The allowed model with the least key.
fn argmin(a: &Analysis, key: impl Fn(&ModelFit) -> f64) -> Model {
    Model::ALL
        .into_iter()
        .filter_map(|m| a.fits[m.index()].as_ref())
        .map(|f| (key(f), f.model))
        .fold(
            (f64::INFINITY, Model::Cv),
            |b, c| if c.0 < b.0 { c } else { b },
        )
        .1
}

/// Mean squared error of the rolling backtest per model.
fn backtest(z: &[C], a: &Analysis) -> [f64; 5] {
    let mut score = [f64::INFINITY; 5];
    for f in a.fits.iter().flatten() {
        let (mut sum, mut count) = (0.0, 0);
        for o in [N / 2, 5 * N / 8, 3 * N / 4, 7 * N / 8] {
            let head = &z[..o];
            let fold = if f.model.turns() {
                turn::fit_turn(f.model, head, f.frame, C::new(0.0, 0.0), f.w, 0.5, 1e-2)
            } else {
                models::fit_polys(head, f.frame, C::new(0.0, 0.0))[[
                    Model::Cv,
                    Model::Ca,
                    Model::Cubic,
                ]
                .iter()
                .position(|&m| m == f.model)
                .unwrap_or(0)]
            };
            let Some(g) = fold else { continue };
            for t in o..N {
                let p = g.point(t as f64);
                sum += (C::new(p.x, p.y) - z[t]).norm_sqr();
                count += 1;
            }
        }
        score[f.model.index()] = sum / count.max(1) as f64;
    }
    score
}

fn main() {
    if std::env::var("TIMING").is_ok() {
        use pursuit_core::predict::{PredictParams, Predictor};
        let line: Vec<Point> = (0..N)
            .map(|j| Point::new(3.0 * j as f64, 1.0 * j as f64))
            .collect();
        let only_line = std::env::var("TIMING").ok().as_deref() == Some("line");
        for (name, pts) in FAMILY
            .iter()
            .map(|c| (c.name(), c.points(N)))
            .chain([("line".to_string(), line)])
            .filter(|(n, _)| !only_line || n == "line")
        {
            let mut noise = Noise::new(1);
            let obs: Vec<Point> = pts.iter().map(|p| p + noise.point(0.5)).collect();
            let mut p = Predictor::new(PredictParams::default(), N).expect("valid");
            let (mut out, mut r) = (vec![Point::zeros(); K], vec![0.0; K]);
            let t0 = std::time::Instant::now();
            for _ in 0..2000 {
                p.predict_with_radius(&obs, &mut out, &mut r)
                    .expect("predicts");
            }
            println!(
                "{:<15} {:6.1} us per prediction",
                name,
                t0.elapsed().as_secs_f64() / 2000.0 * 1e6
            );
        }
        return;
    }
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let mut curves: Vec<(String, Vec<Point>)> = ["line", "circle", "circle_ccw_400", "combined"]
        .iter()
        .map(|n| {
            (
                n.to_string(),
                (0..N + K).map(|j| paper(n, j as f64)).collect(),
            )
        })
        .collect();
    for c in FAMILY {
        curves.push((c.name(), c.points(N + K)));
    }
    // A new random curve per run (seed 1000 + run): the ensemble row.
    curves.push(("random_each".into(), Vec::new()));
    let params = MultiParams {
        significance: std::env::var("ALPHA")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(MultiParams::default().significance),
        ..MultiParams::default()
    };
    let mut zbuf = vec![C::new(0.0, 0.0); N];
    let single = Model::ALL.map(|m| m.name());
    println!(
        "mean SSI over {runs} runs, {N} observed, {K} predicted, r_s = {R_S} mm; coverage: % of true points inside the radius (isotropic Gaussian promise: 39.3 %)"
    );
    println!(
        "{:<15} {:>4} | {:>6} | {:>6} {:>6} {:>6} {:>6} {:>6} | {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>7} {:>6} | {:>5} {:>5} {:>5} | lrt picks {:?}",
        "curve",
        "sigma",
        "poly",
        single[0],
        single[1],
        single[2],
        single[3],
        single[4],
        "lrt",
        "lrt1",
        "bt",
        "aicc",
        "bic",
        "blend",
        "blend10",
        "oracle",
        "cov",
        "cov_m1",
        "noise",
        single
    );
    for sigma in [0.5, 1.0] {
        for (ci, (name, fixed)) in curves.iter().enumerate() {
            let mut poly = 0.0;
            let mut one = [0.0; 5];
            let mut rule = [0.0; 8];
            let mut picks = [0usize; 5];
            let mut cov = [0usize; 3];
            let mut total = 0usize;
            for r in 0..runs {
                let pts = if fixed.is_empty() {
                    Curve::Random(1000 + r as u64).points(N + K)
                } else {
                    fixed.clone()
                };
                let truth = &pts[N..];
                // The paper's curves with the seeds of `pursuit reproduce prediction`.
                let base = if ci < 4 {
                    10_000 * (ci as u64 + 1)
                } else {
                    100_000 + 1000 * ci as u64
                };
                let mut noise = Noise::new(base + r as u64);
                let obs: Vec<Point> = pts[..N].iter().map(|p| p + noise.point(sigma)).collect();
                let xs: Vec<f64> = obs.iter().map(|p| p.x).collect();
                let ys: Vec<f64> = obs.iter().map(|p| p.y).collect();
                let mut out = vec![Point::zeros(); K];
                poly::extrapolate(&xs, &ys, 9.21, &mut out);
                poly += ssi(&out, truth, R_S).mean;
                let production = multi::analyse(&xs, &ys, &params, &mut zbuf);
                // Every model fitted on its own (no pre-test) for the other rules.
                let mut a = production;
                for m in Model::ALL {
                    let only = MultiParams {
                        significance: params.significance,
                        ..MultiParams::only(m)
                    };
                    a.fits[m.index()] = multi::analyse(&xs, &ys, &only, &mut zbuf).fits[m.index()];
                }
                let zs: Vec<C> = obs.iter().map(|p| C::new(p.x, p.y)).collect();
                let pred = |m: Model| -> Vec<Point> {
                    (1..=K)
                        .map(|lead| {
                            a.fits[m.index()]
                                .map_or(Point::new(1e9, 1e9), |f| f.point((N - 1 + lead) as f64))
                        })
                        .collect()
                };
                let score = |m: Model| ssi(&pred(m), truth, R_S).mean;
                for m in Model::ALL {
                    one[m.index()] += score(m);
                }
                let bt = backtest(&zs, &a);
                let lrt: Vec<Point> = (1..=K)
                    .map(|l| production.point(l).unwrap_or(Point::new(1e9, 1e9)))
                    .collect();
                rule[0] += ssi(&lrt, truth, R_S).mean;
                let picked = [
                    a.chosen,
                    argmin(&a, |f| bt[f.model.index()]),
                    argmin(&a, aicc),
                    argmin(&a, |f| ic(f, (2.0 * N as f64).ln())),
                ];
                for (k, m) in picked.into_iter().enumerate().skip(1) {
                    rule[k] += score(m);
                }
                for (k, penalty) in [(4, 9.0), (6, 10.0)] {
                    let lo = a
                        .fits
                        .iter()
                        .flatten()
                        .map(|f| ic(f, penalty))
                        .fold(f64::INFINITY, f64::min);
                    let weights: Vec<(Model, f64)> = a
                        .fits
                        .iter()
                        .flatten()
                        .map(|f| (f.model, (-(ic(f, penalty) - lo) / 2.0).exp()))
                        .collect();
                    let wsum: f64 = weights.iter().map(|w| w.1).sum();
                    let blend: Vec<Point> = (0..K)
                        .map(|j| weights.iter().map(|&(m, w)| pred(m)[j] * (w / wsum)).sum())
                        .collect();
                    rule[k] += ssi(&blend, truth, R_S).mean;
                }
                // The walk committed to one branch, on the production fits.
                let one_branch = multi::select_walk(
                    &production.fits,
                    params.significance,
                    production.floor,
                    false,
                );
                let old = Analysis {
                    chosen: one_branch.model,
                    parent: one_branch.parent,
                    weight: one_branch.weight(params.significance),
                    ..production
                };
                let old: Vec<Point> = (1..=K)
                    .map(|l| old.point(l).unwrap_or(Point::new(1e9, 1e9)))
                    .collect();
                rule[7] += ssi(&old, truth, R_S).mean;
                rule[5] += Model::ALL.into_iter().map(score).fold(0.0, f64::max);
                picks[production.chosen.index()] += 1;
                let chosen = lrt;
                for j in 0..K {
                    let d = (chosen[j] - truth[j]).norm();
                    let (nv, diff, own) = production.radius_parts(j + 1).unwrap_or((0.0, 0.0, 0.0));
                    let r = production.radius_mm(j + 1).unwrap_or(0.0);
                    cov[0] += usize::from(d <= r);
                    cov[1] += usize::from(d <= (nv + (diff - own).max(0.0)).sqrt());
                    cov[2] += usize::from(d <= nv.sqrt());
                    total += 1;
                }
            }
            let n = runs as f64;
            let pct = |k: usize| 100.0 * k as f64 / total as f64;
            println!(
                "{:<15} {:>4} | {:.4} | {:.4} {:.4} {:.4} {:.4} {:.4} | {:.4} {:.4} {:.4} {:.4} {:.4} {:.4}  {:.4} {:.4} | {:>5.1} {:>5.1} {:>5.1} | {:?}",
                name,
                sigma,
                poly / n,
                one[0] / n,
                one[1] / n,
                one[2] / n,
                one[3] / n,
                one[4] / n,
                rule[0] / n,
                rule[7] / n,
                rule[1] / n,
                rule[2] / n,
                rule[3] / n,
                rule[4] / n,
                rule[6] / n,
                rule[5] / n,
                pct(cov[0]),
                pct(cov[1]),
                pct(cov[2]),
                picks
            );
        }
    }
}
