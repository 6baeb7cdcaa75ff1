//! Reproduction of Simulation 4.1 (Fig. 9, Table 3): path prediction.
//!
//! Four curves (Fig. 9 plus the circle run the other way round), 40 observed
//! points `j = 0..39` with i.i.d. Gaussian noise per axis, 20 true points
//! `j = 40..59` to predict, SSI with `r_s = 20 mm` (eq. 31). For each curve, mode
//! and noise level we run 200 seeded experiments, and report the first 20 of them
//! as well (the paper's count). Run `r` of a curve uses `Noise::new(base + r)` at
//! every sigma and for every mode (common random numbers: the modes and the noise
//! levels see the same draws, scaled), so the output is the same on every run.
//!
//! A second table runs every mode, and each of the `multi` mode's motion models
//! alone, on our own test family ([`pursuit_core::predict::family`]), and gives
//! the share of true future points inside the `multi` and `poly` modes' 1-sigma
//! radius (an isotropic Gaussian promises 39.3 %).

use super::{Section, figure_path};
use crate::plot::{Figure, Legend, palette};
use pursuit_core::Point;
use pursuit_core::predict::family::{Curve as FamilyCurve, FAMILY};
use pursuit_core::predict::multi::MultiParams;
use pursuit_core::predict::multi::models::Model;
use pursuit_core::predict::{FilterParams, PredictMode, PredictParams, Predictor, Ssi, paper, ssi};
use pursuit_core::scene::Noise;
use serde::Serialize;
use std::f64::consts::PI;
use std::path::Path;

/// Observed points per experiment (Sim. 4.1).
pub const OBSERVED: usize = 40;
/// Predicted points per experiment (Sim. 4.1).
pub const HORIZON: usize = 20;
/// SSI's largest allowed deviation `r_s`, mm (eq. 31).
pub const R_S_MM: f64 = 20.0;
/// Noise levels of the table, mm.
pub const SIGMAS_MM: [f64; 2] = [0.5, 1.0];
/// Experiments per row: ours, and the paper's.
pub const RUNS: [usize; 2] = [200, 20];
/// Noise levels searched for the one closest to Table 3, mm.
pub const SIGMA_GRID_MM: [f64; 8] = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0];

/// A test curve of Fig. 9.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Curve {
    /// `(5 j, 5 j)`.
    Line,
    /// `(400 sin(0.03 pi j / 16), 400 cos(0.03 pi j / 16))`: clockwise.
    Circle,
    /// The same circle mirrored (`x -> -x`): counter-clockwise. Not in the paper.
    CircleCcw,
    /// `(0.05 j^2 + 2 j, 5 j)`.
    Combined,
}

impl Curve {
    /// All curves, in table order.
    pub const ALL: [Curve; 4] = [
        Curve::Line,
        Curve::Circle,
        Curve::CircleCcw,
        Curve::Combined,
    ];

    /// Row name.
    pub fn name(self) -> &'static str {
        match self {
            Curve::Line => "line",
            Curve::Circle => "circle",
            Curve::CircleCcw => "circle_ccw",
            Curve::Combined => "combined",
        }
    }

    /// The point at sample `j`, mm.
    pub fn point(self, j: usize) -> Point {
        let j = j as f64;
        let t = 0.03 * PI * j / 16.0;
        match self {
            Curve::Line => Point::new(5.0 * j, 5.0 * j),
            Curve::Circle => Point::new(400.0 * t.sin(), 400.0 * t.cos()),
            Curve::CircleCcw => Point::new(-400.0 * t.sin(), 400.0 * t.cos()),
            Curve::Combined => Point::new(0.05 * j * j + 2.0 * j, 5.0 * j),
        }
    }

    /// Seed of run 0; run `r` uses `seed_base + r`.
    pub fn seed_base(self) -> u64 {
        match self {
            Curve::Line => 10_000,
            Curve::Circle => 20_000,
            Curve::CircleCcw => 30_000,
            Curve::Combined => 40_000,
        }
    }

    /// Table 3: (mean SSI, mean SSI_k); none for the counter-clockwise circle.
    pub fn paper(self) -> Option<(f64, f64)> {
        match self {
            Curve::Line => Some((0.9969, 0.9906)),
            Curve::Circle => Some((0.9891, 0.9814)),
            Curve::CircleCcw => None,
            Curve::Combined => Some((0.8043, 0.8890)),
        }
    }

    /// The noisy observations of run `run` at noise `sigma_mm`.
    pub fn observe(self, run: usize, sigma_mm: f64) -> Vec<Point> {
        let mut noise = Noise::new(self.seed_base() + run as u64);
        (0..OBSERVED)
            .map(|j| self.point(j) + noise.point(sigma_mm))
            .collect()
    }

    /// The true points to predict.
    pub fn truth(self) -> Vec<Point> {
        (OBSERVED..OBSERVED + HORIZON)
            .map(|j| self.point(j))
            .collect()
    }
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Curve name.
    pub curve: &'static str,
    /// Mode name.
    pub mode: &'static str,
    /// Noise per axis, mm.
    pub sigma_mm: f64,
    /// Experiments averaged.
    pub runs: usize,
    /// Mean SSI.
    pub ssi: f64,
    /// Mean SSI of the last predicted point.
    pub ssi_last: f64,
}

/// A predictor for the experiments (paper filter parameters, each mode's
/// default parameters).
fn predictor(mode: PredictMode) -> anyhow::Result<Predictor> {
    let params = PredictParams {
        mode,
        ..PredictParams::default()
    };
    Predictor::new(params, OBSERVED).map_err(|e| anyhow::anyhow!("predictor ({mode}): {e}"))
}

/// Prediction of one run.
fn predict_run(p: &mut Predictor, observed: &[Point]) -> anyhow::Result<Vec<Point>> {
    let mut out = vec![Point::zeros(); HORIZON];
    p.predict(observed, &mut out)
        .map_err(|e| anyhow::anyhow!("prediction ({}): {e}", p.params().mode))?;
    Ok(out)
}

/// The SSI of each of `runs` experiments.
pub fn experiments(
    curve: Curve,
    mode: PredictMode,
    sigma_mm: f64,
    runs: usize,
) -> anyhow::Result<Vec<Ssi>> {
    let mut p = predictor(mode)?;
    let truth = curve.truth();
    (0..runs)
        .map(|r| {
            let pred = predict_run(&mut p, &curve.observe(r, sigma_mm))?;
            Ok(ssi(&pred, &truth, R_S_MM))
        })
        .collect()
}

fn average(s: &[Ssi]) -> (f64, f64) {
    let n = s.len().max(1) as f64;
    (
        s.iter().map(|x| x.mean).sum::<f64>() / n,
        s.iter().map(|x| x.last).sum::<f64>() / n,
    )
}

/// All rows: curves x modes x sigmas x run counts.
pub fn rows() -> anyhow::Result<Vec<Row>> {
    let most = RUNS.iter().copied().max().unwrap_or(0);
    let mut rows = Vec::new();
    for curve in Curve::ALL {
        for mode in PredictMode::ALL {
            for sigma_mm in SIGMAS_MM {
                let all = experiments(curve, mode, sigma_mm, most)?;
                for runs in RUNS {
                    let (ssi, ssi_last) = average(&all[..runs]);
                    rows.push(Row {
                        curve: curve.name(),
                        mode: mode.name(),
                        sigma_mm,
                        runs,
                        ssi,
                        ssi_last,
                    });
                }
            }
        }
    }
    Ok(rows)
}

/// The noise level at which `paper` mode comes closest to Table 3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClosestSigma {
    /// The noise level, mm (from [`SIGMA_GRID_MM`]).
    pub sigma_mm: f64,
    /// Root-mean-square gap to Table 3 over the four figures compared.
    pub rms_gap: f64,
}

/// Searches [`SIGMA_GRID_MM`] for the noise level at which `paper` mode (200
/// runs) comes closest to Table 3, comparing mean SSI and SSI_k of the line and
/// the circle. The combined curve is left out: no reading of the method
/// reproduces it at any noise level (its SSI is limited by the method's bias, not
/// by the noise), so it would only add a constant.
pub fn closest_sigma() -> anyhow::Result<ClosestSigma> {
    let mut best: Option<ClosestSigma> = None;
    for sigma_mm in SIGMA_GRID_MM {
        let mut sq = 0.0;
        for curve in [Curve::Line, Curve::Circle] {
            let (m, l) = average(&experiments(curve, PredictMode::Paper, sigma_mm, RUNS[0])?);
            let (pm, pl) = curve.paper().unwrap_or((m, l));
            sq += (m - pm).powi(2) + (l - pl).powi(2);
        }
        let rms_gap = (sq / 4.0).sqrt();
        if best.is_none_or(|b| rms_gap < b.rms_gap) {
            best = Some(ClosestSigma { sigma_mm, rms_gap });
        }
    }
    best.ok_or_else(|| anyhow::anyhow!("empty sigma grid"))
}

fn table(rows: &[Row], closest: ClosestSigma) -> String {
    let mut t = String::from(
        "Simulation 4.1 / Table 3: path prediction (40 observed, 20 predicted, r_s = 20 mm)\n",
    );
    t += "curve       mode    sigma  runs  SSI     SSI_k   | Table 3: SSI  SSI_k\n";
    for r in rows {
        let paper = Curve::ALL
            .into_iter()
            .find(|c| c.name() == r.curve)
            .and_then(Curve::paper)
            .filter(|_| r.mode == "paper")
            .map_or(String::new(), |(m, l)| format!("{m:.4}  {l:.4}"));
        t += &format!(
            "{:<11} {:<7} {:<5.2}  {:>4}  {:.4}  {:.4}  | {paper}\n",
            r.curve, r.mode, r.sigma_mm, r.runs, r.ssi, r.ssi_last
        );
    }
    t += &format!(
        "closest to Table 3: sigma = {} mm (paper mode, line and circle, 200 runs, rms gap {:.4}; grid {:?} mm)\n",
        closest.sigma_mm, closest.rms_gap, SIGMA_GRID_MM
    );
    t
}

fn pts(p: &[Point]) -> Vec<(f64, f64)> {
    p.iter().map(|q| (q.x, q.y)).collect()
}

/// Fig. 9 (a)-(c): observed, filtered, predicted (each mode) and true path of run
/// 0 at the first sigma; Fig. 9 (d)-(i): SSI (lines) and SSI_k (dots) of every
/// run, 200 runs at the first sigma.
fn figures(dir: &Path) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let sigma = SIGMAS_MM[0];
    let mut files = Vec::new();
    for curve in Curve::ALL {
        let observed = curve.observe(0, sigma);
        let mut filtered = vec![Point::zeros(); OBSERVED];
        paper::filtered(&FilterParams::default(), &observed, &mut filtered)
            .map_err(|e| anyhow::anyhow!("filter: {e}"))?;
        let truth: Vec<Point> = (0..OBSERVED + HORIZON).map(|j| curve.point(j)).collect();
        let mut fig = Figure::new(
            &format!(
                "{}: predicted vs real path (sigma {sigma} mm, run 0)",
                curve.name()
            ),
            "x (mm)",
            "y (mm)",
        )
        .equal_aspect(true);
        fig.line("real path", palette(7), pts(&truth))
            .points("real future points", palette(7), pts(&curve.truth()))
            .points("observed (noisy)", palette(0), pts(&observed))
            .line("spline filtered", palette(1), pts(&filtered));
        for (k, mode) in PredictMode::ALL.into_iter().enumerate() {
            let pred = predict_run(&mut predictor(mode)?, &observed)?;
            fig.line(&format!("predicted ({mode})"), palette(2 + k), pts(&pred));
        }
        let path = figure_path(dir, &format!("prediction_path_{}.svg", curve.name()))?;
        fig.write_svg(&path)?;
        files.push(path);

        let mut fig = Figure::new(
            &format!("{}: SSI per run (sigma {sigma} mm)", curve.name()),
            "run",
            "SSI",
        )
        .y_range(0.0, 1.25)
        .legend(Legend::UpperRight);
        for (k, mode) in PredictMode::ALL.into_iter().enumerate() {
            let s = experiments(curve, mode, sigma, RUNS[0])?;
            let mean = s
                .iter()
                .enumerate()
                .map(|(r, x)| (r as f64, x.mean))
                .collect();
            let last = s
                .iter()
                .enumerate()
                .map(|(r, x)| (r as f64, x.last))
                .collect();
            fig.line(&format!("SSI ({mode})"), palette(2 + k), mean)
                .points(&format!("SSI_k ({mode})"), palette(2 + k), last);
        }
        let path = figure_path(dir, &format!("prediction_ssi_{}.svg", curve.name()))?;
        fig.write_svg(&path)?;
        files.push(path);
    }
    files.extend(family_figures(dir)?);
    Ok(files)
}

/// One figure per family curve: run 0 at the first family sigma, the real path,
/// the observations, the `poly` and `multi` predictions and `multi`'s 1-sigma
/// radius around each of its points.
fn family_figures(dir: &Path) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let sigma = FAMILY_SIGMAS_MM[0];
    let mut files = Vec::new();
    let mut poly = predictor(PredictMode::Poly)?;
    let mut multi = predictor(PredictMode::Multi)?;
    for (index, curve) in FAMILY.into_iter().enumerate() {
        let source = Source::Family(curve);
        let path_points = source.points(0);
        // The seed of run 0 of this curve's row in the family table.
        let mut noise = Noise::new(200_000 + 1_000 * (Curve::ALL.len() + index) as u64);
        let observed: Vec<Point> = path_points[..OBSERVED]
            .iter()
            .map(|p| p + noise.point(sigma))
            .collect();
        let mut out = vec![Point::zeros(); HORIZON];
        let mut radius = vec![0.0; HORIZON];
        let mut fig = Figure::new(
            &format!(
                "{}: prediction and 1-sigma radius (sigma {sigma} mm, run 0)",
                curve.name()
            ),
            "x (mm)",
            "y (mm)",
        )
        .equal_aspect(true);
        fig.line("real path", palette(7), pts(&path_points)).points(
            "observed (noisy)",
            palette(0),
            pts(&observed),
        );
        poly.predict(&observed, &mut out)
            .map_err(|e| anyhow::anyhow!("{}: {e}", curve.name()))?;
        fig.line("predicted (poly)", palette(4), pts(&out));
        multi
            .predict_with_radius(&observed, &mut out, &mut radius)
            .map_err(|e| anyhow::anyhow!("{}: {e}", curve.name()))?;
        fig.line("predicted (multi)", palette(5), pts(&out))
            .circles(
                "1-sigma radius (multi)",
                palette(5),
                out.iter()
                    .zip(&radius)
                    .map(|(p, r)| ((p.x, p.y), *r))
                    .collect(),
            );
        let path = figure_path(dir, &format!("prediction_family_{}.svg", curve.name()))?;
        fig.write_svg(&path)?;
        files.push(path);
    }
    Ok(files)
}

/// Runs the section; writes figures into `out` when given.
pub fn run(out: Option<&Path>) -> anyhow::Result<Section> {
    let rows = rows()?;
    let closest = closest_sigma()?;
    let family = family_rows()?;
    let figures = match out {
        Some(dir) => figures(dir)?,
        None => Vec::new(),
    };
    let mut json = serde_json::to_value(&rows)?;
    if let Some(array) = json.as_array_mut() {
        for r in &family {
            array.push(serde_json::to_value(r)?);
        }
    }
    Ok(Section {
        name: "prediction",
        rows: json,
        table: table(&rows, closest) + "\n" + &family_table(&family),
        figures,
    })
}

/// Noise levels of the family table, mm.
pub const FAMILY_SIGMAS_MM: [f64; 2] = [0.5, 1.0];
/// Experiments per family row.
pub const FAMILY_RUNS: usize = 200;
/// The row that draws a new random curve per run (seed `1000 + run`).
pub const RANDOM_EACH: &str = "random_each";

/// One row of the family table: every mode and every single model on one
/// curve at one noise level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FamilyRow {
    /// Always `family` (the Table 3 rows have no such key).
    pub table: &'static str,
    /// Curve name (`fig9_<curve>`, [`FAMILY`] names, or [`RANDOM_EACH`]).
    pub curve: String,
    /// Noise per axis, mm.
    pub sigma_mm: f64,
    /// Experiments averaged.
    pub runs: usize,
    /// Mean SSI per mode, in [`PredictMode::ALL`] order, as `(mode, SSI)`.
    pub modes: Vec<(&'static str, f64)>,
    /// Mean SSI of each of the `multi` mode's models alone, in [`Model::ALL`]
    /// order, as `(model, SSI)`.
    pub models: Vec<(&'static str, f64)>,
    /// Share of true future points inside the predicted 1-sigma radius, %, for
    /// the modes with an error model, as `(mode, %)`.
    pub inside_pct: Vec<(&'static str, f64)>,
}

impl FamilyRow {
    /// The best single model and its mean SSI.
    pub fn best_model(&self) -> (&'static str, f64) {
        self.models.iter().copied().fold(
            ("-", f64::NEG_INFINITY),
            |b, m| if m.1 > b.1 { m } else { b },
        )
    }

    /// The mean SSI of `mode`.
    pub fn mode(&self, mode: PredictMode) -> f64 {
        self.modes
            .iter()
            .find(|(m, _)| *m == mode.name())
            .map_or(f64::NAN, |m| m.1)
    }
}

/// A path of the family table.
#[derive(Debug, Clone, Copy)]
enum Source {
    /// A curve of Fig. 9, named `fig9_<name>`.
    Fig9(Curve),
    /// A curve of the test family.
    Family(FamilyCurve),
    /// A new random curve per run.
    RandomEach,
}

impl Source {
    fn name(self) -> String {
        match self {
            Source::Fig9(c) => format!("fig9_{}", c.name()),
            Source::Family(c) => c.name(),
            Source::RandomEach => RANDOM_EACH.into(),
        }
    }

    /// The path (observed then true points) of run `run`.
    fn points(self, run: usize) -> Vec<Point> {
        let n = OBSERVED + HORIZON;
        match self {
            Source::Fig9(c) => (0..n).map(|j| c.point(j)).collect(),
            Source::Family(c) => c.points(n),
            Source::RandomEach => FamilyCurve::Random(1000 + run as u64).points(n),
        }
    }
}

/// Every family row: the Fig. 9 curves, [`FAMILY`] and [`RANDOM_EACH`] at each
/// sigma. Run `r` of row `i` uses `Noise::new(200_000 + 1000 i + r)`.
pub fn family_rows() -> anyhow::Result<Vec<FamilyRow>> {
    let curves: Vec<(String, Source)> = Curve::ALL
        .into_iter()
        .map(Source::Fig9)
        .chain(FAMILY.into_iter().map(Source::Family))
        .chain([Source::RandomEach])
        .map(|s| (s.name(), s))
        .collect();
    // The modes, then each model alone (the multi mode restricted to it).
    let mut predictors: Vec<Predictor> = PredictMode::ALL
        .into_iter()
        .map(predictor)
        .collect::<anyhow::Result<_>>()?;
    for m in Model::ALL {
        let params = PredictParams {
            mode: PredictMode::Multi,
            multi: MultiParams::only(m),
            ..PredictParams::default()
        };
        predictors.push(
            Predictor::new(params, OBSERVED)
                .map_err(|e| anyhow::anyhow!("predictor ({}): {e}", m.name()))?,
        );
    }
    let modes = PredictMode::ALL.len();
    let with_radius = [PredictMode::Multi, PredictMode::Poly];
    let mut rows = Vec::new();
    for sigma_mm in FAMILY_SIGMAS_MM {
        for (index, (name, curve)) in curves.iter().enumerate() {
            let mut sum = vec![0.0; predictors.len()];
            let mut inside = [0usize; 2];
            let mut out = vec![Point::zeros(); HORIZON];
            let mut radius = vec![0.0; HORIZON];
            for run in 0..FAMILY_RUNS {
                let pts = curve.points(run);
                let mut noise = Noise::new(200_000 + 1_000 * index as u64 + run as u64);
                let observed: Vec<Point> = pts[..OBSERVED]
                    .iter()
                    .map(|p| p + noise.point(sigma_mm))
                    .collect();
                let truth = &pts[OBSERVED..];
                for (k, p) in predictors.iter_mut().enumerate() {
                    p.predict_with_radius(&observed, &mut out, &mut radius)
                        .map_err(|e| anyhow::anyhow!("{name}: prediction: {e}"))?;
                    sum[k] += ssi(&out, truth, R_S_MM).mean;
                    if let Some(slot) = with_radius
                        .iter()
                        .position(|m| k < modes && PredictMode::ALL[k] == *m)
                    {
                        inside[slot] += out
                            .iter()
                            .zip(truth)
                            .zip(&radius)
                            .filter(|((o, t), r)| (*o - *t).norm() <= **r)
                            .count();
                    }
                }
            }
            let n = FAMILY_RUNS as f64;
            let points = (FAMILY_RUNS * HORIZON) as f64;
            rows.push(FamilyRow {
                table: "family",
                curve: name.clone(),
                sigma_mm,
                runs: FAMILY_RUNS,
                modes: PredictMode::ALL
                    .into_iter()
                    .zip(&sum)
                    .map(|(m, s)| (m.name(), s / n))
                    .collect(),
                models: Model::ALL
                    .into_iter()
                    .zip(&sum[modes..])
                    .map(|(m, s)| (m.name(), s / n))
                    .collect(),
                inside_pct: with_radius
                    .into_iter()
                    .zip(inside)
                    .map(|(m, k)| (m.name(), 100.0 * k as f64 / points))
                    .collect(),
            });
        }
    }
    Ok(rows)
}

fn family_table(rows: &[FamilyRow]) -> String {
    let mut t = format!(
        "Beyond the paper: every mode and model on Fig. 9's curves and our test family ({OBSERVED} observed, {HORIZON} predicted, r_s = {R_S_MM} mm, {FAMILY_RUNS} runs, mean SSI)\n"
    );
    let Some(first) = rows.first() else {
        return t;
    };
    t += &format!("{:<15} {:<5} |", "curve", "sigma");
    for (m, _) in &first.modes {
        t += &format!(" {m:<6}");
    }
    t += " |";
    for (m, _) in &first.models {
        t += &format!(" {m:<6}");
    }
    t += " | best single  | inside r:";
    for (m, _) in &first.inside_pct {
        t += &format!(" {m:<6}");
    }
    t += "\n";
    for r in rows {
        t += &format!("{:<15} {:<5.2} |", r.curve, r.sigma_mm);
        for (_, v) in &r.modes {
            t += &format!(" {v:.4}");
        }
        t += " |";
        for (_, v) in &r.models {
            t += &format!(" {v:.4}");
        }
        let (name, best) = r.best_model();
        t += &format!(" | {best:.4} {name:<5} |          ");
        for (_, v) in &r.inside_pct {
            t += &format!(" {v:>5.1}%");
        }
        t += "\n";
    }
    t += &format!(
        "{RANDOM_EACH}: a new random smooth curve per run (seed 1000 + run); inside r: share of true future points within the predicted 1-sigma radius (an isotropic Gaussian promises 39.3 %)\n"
    );
    t
}
