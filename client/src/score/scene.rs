//! One scene through the offline closed loop (`pursuit_core::sim`: the same
//! `Guidance` + `ScenePlanner` the daemon runs, an ideal arm, seeded noise), its
//! summary (the keys of `pursuit run`'s summary that apply offline) and its run
//! directory.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use pursuit_core::scenario::Scenario;
use pursuit_core::scenegen::base_link_clear_way_until;
use pursuit_core::sim::{self, SimConfig, SimResult};
use pursuit_core::{MAX_OBSTACLES, Obstacle, Point};
use serde::Serialize;

use crate::operations::run::dir::list_files;
use crate::operations::run::figures::{errors_figure, path_figure};
use crate::operations::run::record::{Recorder, Sample};
use crate::operations::status::phase_name;

/// Control step of the offline loop, s: the daemon's default 1 kHz.
pub const SIM_DT_S: f64 = 0.001;
/// Ticks between recorded samples: 100 Hz, like a run's trajectory.
pub const RECORD_EVERY: usize = 10;

/// A scene and what the closed loop did with it.
#[derive(Debug, Clone)]
pub struct SceneRun {
    /// The scene.
    pub scenario: Scenario,
    /// The simulation it became.
    pub config: SimConfig,
    /// What happened.
    pub result: SimResult,
}

/// Runs `scenario` to its `duration_s` (the whole scene, as `pursuit reproduce`
/// does: the grasp time is the first instant within the tolerances).
pub fn run(scenario: &Scenario) -> Result<SceneRun> {
    let mut config = scenario
        .sim_config(SIM_DT_S)
        .with_context(|| format!("scenario {}", scenario.name))?;
    config.record_every = RECORD_EVERY;
    let result = sim::run(&config).with_context(|| format!("scenario {}", scenario.name))?;
    Ok(SceneRun {
        scenario: scenario.clone(),
        config,
        result,
    })
}

/// The first contact of a link with an obstacle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactSummary {
    /// When it began, s.
    pub t_s: f64,
    /// The link, 1-based.
    pub link: usize,
    /// The obstacle's name (its index when it has none).
    pub obstacle: String,
    /// The deepest the link went into it during that contact, mm.
    pub depth_mm: f64,
    /// The last time before the contact at which link 1, which only turns about the
    /// base, still had a way to stay clear to the end of the scene (from where joint
    /// 1 was then, within its limits and speed), s. Long before `t_s`: a contact of
    /// link 1 was sealed then, and only a controller that saw it coming that early
    /// could have avoided it. None: link 1 had no clear way from the start.
    /// (`pursuit_core::scenegen::base_link_clear_way_until`.)
    pub link1_clear_until_s: Option<f64>,
}

/// The summary of one scene: `summary.json`, `simulate --json`, a suite row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneSummary {
    /// Scenario name.
    pub scenario: String,
    /// Came within the grasp tolerances.
    pub grasped: bool,
    /// First time it did, s.
    pub t_grasp_s: Option<f64>,
    /// The path followed at the end, `C1`..`Ck` (None: no plan).
    pub path: Option<String>,
    /// Smallest link-to-obstacle-surface distance, mm (None without obstacles).
    pub min_clearance_mm: Option<f64>,
    /// Collisions begun (each obstacle's contact counts once until it ends).
    pub collisions: usize,
    /// Ticks in contact.
    pub collision_ticks: usize,
    /// Final end-effector to object distance, mm.
    pub final_position_error_mm: f64,
    /// Final orientation error, rad.
    pub final_orientation_error_rad: f64,
    /// The first contact, if any.
    pub first_contact: Option<ContactSummary>,
    /// Times the path in force was changed for another (re-planning).
    pub path_changes: u64,
    /// Time the constraints held the arm back, s.
    pub blocked_s: f64,
    /// Ticks in which the avoidance constraints could not all be met.
    pub relaxed_ticks: usize,
    /// Escapes of the guard for link 1 (times it began to turn joint 1 out of a
    /// closing way).
    pub guard_escapes: u64,
    /// Time the guard for link 1 spent turning joint 1, s.
    pub guard_escape_s: f64,
    /// Scene length, s.
    pub duration_s: f64,
    /// Control ticks run.
    pub ticks: usize,
}

fn round(x: f64, d: i32) -> f64 {
    let k = 10f64.powi(d);
    (x * k).round() / k
}

fn obstacle_name(s: &Scenario, j: usize) -> String {
    match s.obstacles.get(j) {
        Some(o) if !o.name.is_empty() => o.name.clone(),
        _ => format!("#{j}"),
    }
}

/// [`ContactSummary::link1_clear_until_s`] from the recorded samples.
fn link1_clear_until(r: &SceneRun, before: f64) -> Option<f64> {
    let q1: Vec<(f64, f64)> = r.result.samples.iter().map(|s| (s.t, s.q[0])).collect();
    base_link_clear_way_until(&r.scenario, &q1, before)
}

/// The summary of a run, rounded as `pursuit run` rounds.
pub fn summary(r: &SceneRun) -> SceneSummary {
    let res = &r.result;
    SceneSummary {
        scenario: r.scenario.name.clone(),
        grasped: res.grasped,
        t_grasp_s: res.t_grasp_s.map(|t| round(t, 4)),
        path: res.path_number().map(|k| format!("C{k}")),
        min_clearance_mm: res
            .min_clearance_mm
            .is_finite()
            .then(|| round(res.min_clearance_mm, 3)),
        collisions: res.collisions,
        collision_ticks: res.collision_ticks,
        final_position_error_mm: round(res.final_position_error_mm, 3),
        final_orientation_error_rad: round(res.final_attitude_error_rad, 5),
        first_contact: res.first_contact.map(|c| ContactSummary {
            t_s: round(c.t_s, 4),
            link: c.link,
            obstacle: obstacle_name(&r.scenario, c.obstacle),
            depth_mm: round(c.depth_mm, 3),
            link1_clear_until_s: link1_clear_until(r, c.t_s).map(|t| round(t, 3)),
        }),
        path_changes: res.path_changes,
        blocked_s: round(res.blocked_s, 3),
        relaxed_ticks: res.relaxed_ticks,
        guard_escapes: res.guard_escapes,
        guard_escape_s: round(res.guard_escape_s, 3),
        duration_s: r.config.duration_s,
        ticks: res.ticks,
    }
}

/// The printed summary.
pub fn summary_text(s: &SceneSummary) -> String {
    let mut t = String::new();
    let opt = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |x| format!("{x:.d$}"));
    let _ = writeln!(
        t,
        "pursuit simulate {}: {} (scene {:.1} s, {} ticks)",
        s.scenario,
        if s.grasped {
            format!("grasped at {} s", opt(s.t_grasp_s, 3))
        } else {
            "not grasped".to_string()
        },
        s.duration_s,
        s.ticks
    );
    let _ = writeln!(
        t,
        "path {}  min clearance {} mm  collisions {}  final error {:.1} mm / {:.3} rad",
        s.path.as_deref().unwrap_or("-"),
        opt(s.min_clearance_mm, 1),
        s.collisions,
        s.final_position_error_mm,
        s.final_orientation_error_rad,
    );
    let _ = writeln!(
        t,
        "path changes {}  blocked {:.2} s  constraints relaxed in {} ticks",
        s.path_changes, s.blocked_s, s.relaxed_ticks
    );
    let _ = writeln!(
        t,
        "link-1 guard: {} escapes, {:.2} s turning joint 1",
        s.guard_escapes, s.guard_escape_s
    );
    if let Some(c) = &s.first_contact {
        let _ = writeln!(
            t,
            "first contact at {:.3} s: link {} into obstacle {} ({:.1} mm deep)",
            c.t_s, c.link, c.obstacle, c.depth_mm
        );
        let _ = writeln!(t, "{}", link1_way(c));
    }
    t
}

/// When link 1's clear way ended, in words.
pub fn link1_way(c: &ContactSummary) -> String {
    match c.link1_clear_until_s {
        Some(u) => format!(
            "link 1 had a clear way until {u:.2} s ({:.2} s before the contact)",
            c.t_s - u
        ),
        None => "link 1 had no clear way from the start".to_string(),
    }
}

/// The wire value of a phase, for the trajectory's `phase` column.
fn wire_phase(p: pursuit_core::pipeline::Phase) -> u32 {
    (0..8)
        .find(|&v| phase_name(v) == p.name())
        .unwrap_or(u32::MAX)
}

/// The run's samples in a trajectory recorder, with the obstacles of the scene.
pub fn recorder(r: &SceneRun) -> Recorder {
    let arm = r.config.true_arm;
    let mut rec = Recorder::new(arm, r.config.duration_s);
    let mut truth = [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES];
    let mut min_cl = f64::INFINITY;
    let last = r.result.samples.len().saturating_sub(1);
    for (i, s) in r.result.samples.iter().enumerate() {
        min_cl = min_cl.min(s.clearance_mm);
        let n = r.config.scene.obstacles_at(s.t, &mut truth);
        let mut q = [f64::NAN; pursuit_interface::MAX_JOINTS];
        let joints = arm.joints();
        q[..joints].copy_from_slice(&s.q.as_slice()[..joints]);
        let finite = |x: f64| if x.is_finite() { x } else { f64::NAN };
        let sample = Sample {
            t_s: s.t,
            phase: wire_phase(s.phase),
            path: s.path as u32,
            q,
            ee: [s.ee.x, s.ee.y, s.ee.z],
            object: [s.object.x, s.object.y, s.object.z],
            position_error_mm: s.position_error_mm,
            orientation_error_rad: s.attitude_error_rad,
            clearance_mm: finite(s.clearance_mm),
            min_clearance_mm: finite(min_cl),
            collisions: s.collisions as u64,
            grasped: s.grasped,
        };
        let line = arm
            .frames(&s.q)
            .points()
            .iter()
            .map(|p| (p.x, p.y))
            .collect();
        let circles = truth[..n]
            .iter()
            .map(|o| ((o.centre.x, o.centre.y), o.radius))
            .collect();
        rec.push(sample, Some(line), Some(circles), i == last);
    }
    rec
}

/// Writes `summary.json`, `trajectory.csv`, `path.svg`, `errors.svg` and the
/// scenario itself (`scenario.toml`, so the directory can be rerun) into `dir`;
/// returns the files written, relative to `dir`.
pub fn write_dir(dir: &Path, r: &SceneRun, s: &SceneSummary) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let write = |name: &str, text: String| -> Result<PathBuf> {
        let p = dir.join(name);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))?;
        Ok(p)
    };
    write("summary.json", serde_json::to_string_pretty(s)? + "\n")?;
    write("scenario.toml", r.scenario.to_toml())?;
    let rec = recorder(r);
    rec.write_csv(&dir.join("trajectory.csv"))?;
    let title = format!("{} (simulated)", r.scenario.name);
    path_figure(dir, &rec, &title)?;
    errors_figure(dir, &rec, &title)?;
    list_files(dir)
}
