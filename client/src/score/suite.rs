//! `pursuit suite`: N seeded random scenes (`pursuit_core::scenegen`, documented key
//! by key in `config/scenarios/README.md`), each through `pursuit simulate`'s closed
//! loop, in parallel over the machine's cores (rayon), and a scoreboard.
//!
//! Scene `i` of seed `s` is the same scene whatever `--count` and `--jobs` are, so a
//! row can be rerun alone: `--out DIR` writes every scene, overrides applied, as
//! `DIR/scenes/<name>.toml` (`pursuit simulate --scenario DIR/scenes/<name>.toml`).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pursuit_core::scenario::{Override, Scenario};
use pursuit_core::scenegen::{self, Distribution, Exclusion, ExclusionCounts};
use rayon::prelude::*;
use serde::Serialize;
use serde_json::{Value, json};

use super::output::ScoreOutput;
use super::scene::{self, SceneSummary};
use crate::plot::{Figure, Legend, Rgb, palette};
use crate::scenarios;

/// `pursuit suite` arguments.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
#[command(mut_arg("set", |a| a.help(
    "Override a scenario key of every scene by its dotted path (`planner.prediction=false`); repeatable"
)))]
#[command(mut_arg("json", |a| a.help(
    "Print the scoreboard as one JSON object (with every scene's row)"
)))]
#[command(mut_arg("out", |a| a.help(
    "Write every scene as a scenario file, the scoreboard, the distribution and an SVG overview here"
)))]
pub struct SuiteArgs {
    /// Number of scenes.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub count: u64,
    /// Seed of the scene distribution.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// `--set`, `--json` and `--out`.
    #[command(flatten)]
    pub output: ScoreOutput,
    /// Draw the scenes from this distribution file (TOML: any of the keys of the
    /// default distribution, config/scenarios/README.md "Random scenes"; the rest
    /// default).
    #[arg(long, value_name = "FILE")]
    pub distribution: Option<PathBuf>,
    /// Scenes run at once (default: one per CPU).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
}

/// Most scenes one suite runs.
pub const MAX_COUNT: u64 = 100_000;

/// One scene's row: its summary and how many draws were excluded before it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Index in the suite.
    pub index: u64,
    /// The summary.
    #[serde(flatten)]
    pub summary: SceneSummary,
    /// Obstacles in the scene.
    pub obstacles: usize,
    /// Joints of the arm.
    pub joints: usize,
}

/// What a suite produced.
#[derive(Debug, Clone)]
pub struct Suite {
    /// Scenes.
    pub count: u64,
    /// Seed.
    pub seed: u64,
    /// The `--set` arguments.
    pub overrides: Vec<String>,
    /// The distribution drawn from.
    pub distribution: Distribution,
    /// The file it was read from (`None`: the default).
    pub distribution_file: Option<PathBuf>,
    /// Rows in scene order.
    pub rows: Vec<Row>,
    /// Excluded draws by reason, over all scenes.
    pub excluded: ExclusionCounts,
    /// Scenes whose draws all failed an exclusion (kept anyway, counted here).
    pub gave_up: usize,
    /// The scenes (overrides applied), in order.
    pub scenes: Vec<Scenario>,
    /// Wall time, s.
    pub elapsed_s: f64,
    /// Worker threads.
    pub jobs: usize,
}

/// Where a suite's scenes come from: the default distribution, or a file (its
/// scene-name label, [`distribution_label`], and its path as given).
#[derive(Debug, Clone, Default)]
pub struct Source {
    /// `(label, path)` of the distribution file; `None`: the default distribution.
    pub file: Option<(String, String)>,
}

impl Source {
    /// The source of `--distribution` (`None`: the default).
    pub fn of(path: Option<&Path>) -> Self {
        Self {
            file: path.map(|p| (distribution_label(p), p.display().to_string())),
        }
    }
}

/// Scene `index` of `seed` drawn from `d`, named for its `source`, with `overrides`
/// applied, validated like a file. Scenes of a distribution file are named
/// `suite-<file stem>-<seed>-<i>`, not like the default distribution's scene of the
/// same number, in the scene and in any error about it.
pub fn scene(
    d: &Distribution,
    source: &Source,
    seed: u64,
    index: u64,
    overrides: &[Override],
) -> Result<(Scenario, ExclusionCounts, bool)> {
    let mut g = scenegen::generate(d, seed, index);
    if let Some((label, file)) = &source.file {
        g.scenario.name = format!("suite-{label}-{seed}-{index:04}");
        g.scenario.description = format!("{} from distribution {file}", g.scenario.description);
    }
    let s = if overrides.is_empty() {
        // A distribution from a file can draw what no scenario file may hold.
        g.scenario
            .validate()
            .with_context(|| format!("scene {} ({})", index, g.scenario.name))?;
        g.scenario
    } else {
        Scenario::from_toml_with(&g.scenario.to_toml(), overrides)
            .with_context(|| format!("scene {} ({})", index, g.scenario.name))?
    };
    Ok((s, g.excluded, g.gave_up))
}

/// Runs the suite (a progress bar on stderr when it is a terminal).
pub fn run(args: &SuiteArgs) -> Result<Suite> {
    anyhow::ensure!(
        (1..=MAX_COUNT).contains(&args.count),
        "--count {}: must be 1 to {MAX_COUNT}",
        args.count
    );
    let jobs = match args.jobs {
        Some(0) => anyhow::bail!("--jobs 0: must be at least 1"),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let overrides = scenarios::parse_overrides(&args.output.set)?;
    let d = match &args.distribution {
        Some(path) => load_distribution(path)?,
        None => Distribution::default(),
    };
    let source = Source::of(args.distribution.as_deref());
    // A bad override fails here once, naming its key and the scene, before any
    // scene runs.
    scene(&d, &source, args.seed, 0, &overrides)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let bar = progress_bar(args.count);
    let start = Instant::now();
    let results: Vec<Result<(Row, Scenario, ExclusionCounts, bool)>> = pool.install(|| {
        (0..args.count)
            .into_par_iter()
            .map(|i| {
                let (s, excluded, gave_up) = scene(&d, &source, args.seed, i, &overrides)?;
                let r = scene::run(&s)?;
                let row = Row {
                    index: i,
                    summary: scene::summary(&r),
                    obstacles: s.obstacles.len(),
                    joints: s.arm.lengths_mm.len(),
                };
                bar.inc(1);
                Ok((row, s, excluded, gave_up))
            })
            .collect()
    });
    bar.finish_and_clear();
    let elapsed_s = start.elapsed().as_secs_f64();
    let mut suite = Suite {
        count: args.count,
        seed: args.seed,
        overrides: args.output.set.clone(),
        distribution: d,
        distribution_file: args.distribution.clone(),
        rows: Vec::with_capacity(results.len()),
        excluded: ExclusionCounts::default(),
        gave_up: 0,
        scenes: Vec::with_capacity(results.len()),
        elapsed_s,
        jobs,
    };
    for r in results {
        let (row, s, excluded, gave_up) = r?;
        suite.rows.push(row);
        suite.scenes.push(s);
        suite.excluded.merge(&excluded);
        suite.gave_up += usize::from(gave_up);
    }
    Ok(suite)
}

/// Reads a distribution file: TOML, any subset of [`Distribution`]'s keys (the rest
/// default), every key checked.
pub fn load_distribution(path: &Path) -> Result<Distribution> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read distribution file {}", path.display()))?;
    let d: Distribution =
        toml::from_str(&text).with_context(|| format!("distribution file {}", path.display()))?;
    d.validate()
        .with_context(|| format!("distribution file {}", path.display()))?;
    Ok(d)
}

/// A scene-name label from a distribution file's name: its stem, with anything but
/// letters, digits, `-` and `_` made `_`.
pub fn distribution_label(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let label: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if label.is_empty() {
        "distribution".into()
    } else {
        label
    }
}

/// The keys of `d` that differ from the default distribution, as `key = value`.
pub fn changed_keys(d: &Distribution) -> Vec<String> {
    let table = |d: &Distribution| match toml::Value::try_from(d) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::map::Map::new(),
    };
    let default = table(&Distribution::default());
    table(d)
        .into_iter()
        .filter(|(k, v)| default.get(k) != Some(v))
        .map(|(k, v)| format!("{k} = {v}"))
        .collect()
}

fn progress_bar(n: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(n);
    if let Ok(style) = ProgressStyle::with_template(
        "suite {bar:40} {pos}/{len} scenes, {elapsed} elapsed, {eta} left",
    ) {
        bar.set_style(style);
    }
    bar
}

/// The `q`-quantile (0..=1) of sorted `v` by the nearest-rank method.
fn quantile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[k - 1])
}

/// Bins of the minimum-clearance distribution, mm: `[lo, hi)`.
pub const CLEARANCE_BINS: [(&str, f64, f64); 5] = [
    ("below_0", f64::NEG_INFINITY, 0.0),
    ("0_to_2", 0.0, 2.0),
    ("2_to_10", 2.0, 10.0),
    ("10_to_30", 10.0, 30.0),
    ("30_and_more", 30.0, f64::INFINITY),
];

impl Suite {
    /// Scenes grasped.
    pub fn grasped(&self) -> usize {
        self.rows.iter().filter(|r| r.summary.grasped).count()
    }

    /// Scenes with any contact.
    pub fn with_contact(&self) -> usize {
        self.rows
            .iter()
            .filter(|r| r.summary.collisions > 0)
            .count()
    }

    /// Scenes grasped with no contact at any tick.
    pub fn grasped_without_contact(&self) -> usize {
        self.rows
            .iter()
            .filter(|r| r.summary.grasped && r.summary.collisions == 0)
            .count()
    }

    /// Scenes in which the path in force changed, the arm was blocked, and the
    /// guard for link 1 escaped (each at least once).
    fn interventions(&self) -> (usize, usize, usize) {
        let count =
            |f: &dyn Fn(&SceneSummary) -> bool| self.rows.iter().filter(|r| f(&r.summary)).count();
        (
            count(&|s| s.path_changes > 0),
            count(&|s| s.blocked_s > 0.0),
            count(&|s| s.guard_escapes > 0),
        )
    }

    fn grasp_times(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .rows
            .iter()
            .filter_map(|r| r.summary.t_grasp_s)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }

    fn clearances(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .rows
            .iter()
            .filter_map(|r| r.summary.min_clearance_mm)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }

    fn paths(&self) -> Vec<(String, usize)> {
        let mut m = std::collections::BTreeMap::<(usize, String), usize>::new();
        for r in &self.rows {
            let p = r.summary.path.clone().unwrap_or_else(|| "none".into());
            let k = p.trim_start_matches('C').parse().unwrap_or(usize::MAX);
            *m.entry((k, p)).or_default() += 1;
        }
        m.into_iter().map(|((_, p), n)| (p, n)).collect()
    }

    /// The scoreboard as JSON (rows included).
    pub fn to_json(&self) -> Value {
        let t = self.grasp_times();
        let c = self.clearances();
        let bins: serde_json::Map<String, Value> = CLEARANCE_BINS
            .iter()
            .map(|(name, lo, hi)| {
                let n = c.iter().filter(|x| **x >= *lo && **x < *hi).count();
                (name.to_string(), n.into())
            })
            .collect();
        let excluded: serde_json::Map<String, Value> = Exclusion::ALL
            .iter()
            .map(|e| (e.name().to_string(), self.excluded.of(*e).into()))
            .collect();
        let (changed, blocked, escaped) = self.interventions();
        let paths: serde_json::Map<String, Value> = self
            .paths()
            .into_iter()
            .map(|(p, n)| (p, n.into()))
            .collect();
        json!({
            "count": self.count,
            "seed": self.seed,
            "overrides": self.overrides,
            "distribution_file": self.distribution_file.as_ref().map(|p| p.display().to_string()),
            "distribution_changed": changed_keys(&self.distribution),
            "distribution": self.distribution,
            "grasped": self.grasped(),
            "with_contact": self.with_contact(),
            "grasped_without_contact": self.grasped_without_contact(),
            "t_grasp_s": { "median": quantile(&t, 0.5), "p90": quantile(&t, 0.9) },
            "min_clearance_mm": {
                "min": c.first(), "p10": quantile(&c, 0.1), "median": quantile(&c, 0.5),
                "p90": quantile(&c, 0.9), "bins": bins, "no_obstacles": self.rows.len() - c.len(),
            },
            "paths": paths,
            "scenes_with_path_changes": changed,
            "scenes_blocked": blocked,
            "scenes_with_guard_escapes": escaped,
            "excluded": excluded,
            "gave_up": self.gave_up,
            "elapsed_s": (self.elapsed_s * 1000.0).round() / 1000.0,
            "jobs": self.jobs,
            "scenes_per_s": self.count as f64 / self.elapsed_s.max(1e-9),
            "scenes": self.rows,
        })
    }

    /// The printed scoreboard.
    pub fn text(&self) -> String {
        let n = self.rows.len();
        let t = self.grasp_times();
        let c = self.clearances();
        let f = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |x| format!("{x:.d$}"));
        let pct = |k: usize| 100.0 * k as f64 / n.max(1) as f64;
        let mut o = format!(
            "pursuit suite: {n} scenes, seed {}, overrides: {}; {:.1} s on {} jobs ({:.1} scenes/s)\n",
            self.seed,
            if self.overrides.is_empty() {
                "none".to_string()
            } else {
                self.overrides.join(" ")
            },
            self.elapsed_s,
            self.jobs,
            n as f64 / self.elapsed_s.max(1e-9)
        );
        o += &match &self.distribution_file {
            None => "distribution: the default\n".to_string(),
            Some(p) => {
                let changed = changed_keys(&self.distribution);
                format!(
                    "distribution: {} ({})\n",
                    p.display(),
                    if changed.is_empty() {
                        "the default's values".to_string()
                    } else {
                        changed.join(", ")
                    }
                )
            }
        };
        let (g, w, gw) = (
            self.grasped(),
            self.with_contact(),
            self.grasped_without_contact(),
        );
        o += &format!("grasped                  {g:>6} / {n}  ({:.1} %)\n", pct(g));
        o += &format!("with contact             {w:>6} / {n}  ({:.1} %)\n", pct(w));
        o += &format!(
            "grasped without contact  {gw:>6} / {n}  ({:.1} %)\n",
            pct(gw)
        );
        o += &format!(
            "time to grasp [s]        median {}  p90 {}\n",
            f(quantile(&t, 0.5), 2),
            f(quantile(&t, 0.9), 2)
        );
        o += &format!(
            "min clearance [mm]       min {}  p10 {}  median {}  p90 {}\n",
            f(c.first().copied(), 1),
            f(quantile(&c, 0.1), 1),
            f(quantile(&c, 0.5), 1),
            f(quantile(&c, 0.9), 1)
        );
        o += "  scenes by min clearance:";
        for (name, lo, hi) in CLEARANCE_BINS {
            let k = c.iter().filter(|x| **x >= lo && **x < hi).count();
            o += &format!("  {}: {k}", name.replace('_', " "));
        }
        o += "\n";
        o += "paths (at the end)      ";
        for (p, k) in self.paths() {
            o += &format!("  {p}: {k}");
        }
        o += "\n";
        let (changed, blocked, escaped) = self.interventions();
        o += &format!(
            "scenes where             the path changed: {changed}  the arm was blocked: {blocked}  link 1's guard escaped: {escaped}\n"
        );
        o += "excluded draws          ";
        for e in Exclusion::ALL {
            o += &format!("  {}: {}", e.name(), self.excluded.of(e));
        }
        if self.gave_up > 0 {
            o += &format!("  (gave up on {} scenes)", self.gave_up);
        }
        o += "\n";
        let mut worst: Vec<&Row> = self
            .rows
            .iter()
            .filter(|r| r.summary.collisions > 0)
            .collect();
        worst.sort_by(|a, b| {
            let ca = a.summary.min_clearance_mm.unwrap_or(0.0);
            let cb = b.summary.min_clearance_mm.unwrap_or(0.0);
            ca.total_cmp(&cb)
        });
        if !worst.is_empty() {
            o += &format!(
                "deepest contacts ({} of {}):\n",
                worst.len().min(WORST_SHOWN),
                worst.len()
            );
            for r in worst.iter().take(WORST_SHOWN) {
                let s = &r.summary;
                if let Some(c) = &s.first_contact {
                    o += &format!(
                        "  {}  link {} into {} at {:.2} s, {:.1} mm deep; min clearance {} mm, path {}; {}\n",
                        s.scenario,
                        c.link,
                        c.obstacle,
                        c.t_s,
                        c.depth_mm,
                        f(s.min_clearance_mm, 1),
                        s.path.as_deref().unwrap_or("-"),
                        super::scene::link1_way(c)
                    );
                }
            }
        }
        o
    }

    /// Writes `scenes/<name>.toml` for every scene, `suite.json`, `distribution.toml`
    /// and `overview.svg` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let scenes = dir.join("scenes");
        std::fs::create_dir_all(&scenes)
            .with_context(|| format!("cannot create {}", scenes.display()))?;
        for s in &self.scenes {
            let p = scenes.join(format!("{}.toml", s.name));
            let text = format!(
                "# {}\n# Rerun: pursuit simulate --scenario {}\n{}",
                s.description,
                p.display(),
                s.to_toml()
            );
            std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))?;
        }
        let p = dir.join("suite.json");
        std::fs::write(&p, serde_json::to_string_pretty(&self.to_json())? + "\n")
            .with_context(|| format!("cannot write {}", p.display()))?;
        let p = dir.join("distribution.toml");
        let text = format!(
            "# The distribution of this suite. Rerun: pursuit suite --distribution {} --count {} --seed {}{}\n{}",
            p.display(),
            self.count,
            self.seed,
            self.overrides
                .iter()
                .map(|o| format!(" --set {o}"))
                .collect::<String>(),
            toml::to_string(&self.distribution).context("distribution as TOML")?
        );
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))?;
        self.overview(&dir.join("overview.svg"))?;
        Ok(())
    }

    /// `overview.svg`: one dot per scene, time to grasp (not grasped: at the scene's
    /// end) against minimum clearance, coloured by outcome.
    fn overview(&self, path: &Path) -> Result<()> {
        let mut fig = Figure::new(
            &format!(
                "pursuit suite: {} scenes, seed {}{}",
                self.rows.len(),
                self.seed,
                if self.overrides.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", self.overrides.join(" "))
                }
            ),
            "time to grasp (s); not grasped: at the end of the scene",
            "minimum link clearance (mm, drawn at most 100)",
        )
        .legend(Legend::UpperRight);
        let groups: [(&str, Rgb, Pick); 4] = [
            ("grasped, no contact", palette(2), |s| {
                s.grasped && s.collisions == 0
            }),
            ("grasped, with contact", palette(1), |s| {
                s.grasped && s.collisions > 0
            }),
            ("not grasped, no contact", palette(7), |s| {
                !s.grasped && s.collisions == 0
            }),
            ("not grasped, with contact", palette(3), |s| {
                !s.grasped && s.collisions > 0
            }),
        ];
        let t_max = self
            .rows
            .iter()
            .map(|r| r.summary.duration_s)
            .fold(0.0, f64::max);
        for (label, colour, pick) in groups {
            let pts: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter(|r| pick(&r.summary))
                .filter_map(|r| {
                    let s = &r.summary;
                    let c = s.min_clearance_mm?;
                    Some((s.t_grasp_s.unwrap_or(s.duration_s), c.min(100.0)))
                })
                .collect();
            if !pts.is_empty() {
                fig.points(&format!("{label} ({})", pts.len()), colour, pts);
            }
        }
        fig.line("contact", palette(3), vec![(0.0, 0.0), (t_max, 0.0)]);
        fig.write_svg(path)
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// Picks the scenes of one colour in the overview.
type Pick = fn(&SceneSummary) -> bool;

/// Contacts listed under the scoreboard.
pub const WORST_SHOWN: usize = 10;

/// Runs `pursuit suite`.
pub fn execute(args: &SuiteArgs) -> Result<()> {
    let suite = run(args)?;
    if let Some(dir) = &args.output.out {
        suite.write(dir)?;
    }
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&suite.to_json())?);
    } else {
        print!("{}", suite.text());
        if let Some(dir) = &args.output.out {
            println!(
                "scenes, suite.json, distribution.toml and overview.svg in {} (rerun a row: pursuit simulate --scenario {}/scenes/<name>.toml)",
                dir.display(),
                dir.display()
            );
        }
    }
    Ok(())
}
