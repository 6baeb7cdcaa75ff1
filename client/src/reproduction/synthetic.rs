//! Simulation 4.4 (Fig. 12): the synthetic algorithm, with observation, prediction
//! and planning (Fig. 12 c-f) and without (the direct path, Fig. 12 a, b).

use super::common::{config, fmt_opt, opt, round};
use super::figures;
use super::section::{Section, per_row};
use anyhow::Result;
use pursuit_core::sim::{self, SimConfig, SimResult};
use serde_json::json;
use std::path::Path;

/// Run length of the case without prediction, s (the issue: not grasped within 20 s).
pub const DIRECT_DURATION_S: f64 = 20.0;

/// One row.
#[derive(Debug, Clone)]
pub struct Row {
    /// Observation, prediction and planning on.
    pub prediction: bool,
    /// The configuration run.
    pub config: SimConfig,
    /// The run.
    pub result: SimResult,
}

/// The path name `C1`..`Ck` of a run.
pub fn path_name(r: &SimResult) -> Option<String> {
    r.path_number().map(|k| format!("C{k}"))
}

/// The section.
pub fn run(out: Option<&Path>) -> Result<Section> {
    let rows = rows()?;
    let json = |r: &Row| {
        json!({
            "prediction": r.prediction,
            "grasped": r.result.grasped,
            "t_grasp_s": opt(r.result.t_grasp_s, 3),
            "path": path_name(&r.result),
            "min_clearance_mm": round(r.result.min_clearance_mm, 2),
        })
    };
    let line = |r: &Row| {
        format!(
            "{:<11} {:<8} {:>11}  {:<4}  {:>23.1}  {:>18}\n",
            r.prediction,
            r.result.grasped,
            fmt_opt(r.result.t_grasp_s, 3),
            path_name(&r.result).unwrap_or_else(|| "-".into()),
            r.result.min_clearance_mm,
            r.result.collision_ticks
        )
    };
    Section::tabulate(
        "synthetic",
        &rows,
        json,
        "Synthetic algorithm (Simulation 4.4 / Fig. 12): grasp = within 2 mm and 0.02 rad\n\
         The paper: without prediction the object is not reached; with it, path C2 is chosen and the object is almost grasped at 9 s.\n\
         prediction  grasped  t_grasp [s]  path  min link clearance [mm]  collisions [ticks]\n",
        line,
    )
    .with_figures(out, |dir| {
        per_row(dir, &rows, |dir, r| {
            let tag = if r.prediction {
                "synthetic-prediction"
            } else {
                "synthetic-direct"
            };
            let mut f = figures::arm_snapshots(dir, tag, &r.config, &r.result)?;
            f.extend(figures::error_curves(
                dir,
                tag,
                &[(tag.to_string(), &r.result)],
                r.config.dt,
            )?);
            f.extend(figures::joint_angles(dir, tag, &r.result)?);
            Ok(f)
        })
    })
}

/// Runs both cases on the `fig12` scenario.
pub fn rows() -> Result<Vec<Row>> {
    let base = config("fig12")?;
    let mut out = Vec::new();
    for prediction in [true, false] {
        let mut cfg = base.clone();
        cfg.pipeline.prediction = prediction;
        if !prediction {
            cfg.duration_s = cfg.duration_s.max(DIRECT_DURATION_S);
        }
        let result = sim::run(&cfg)?;
        out.push(Row {
            prediction,
            config: cfg,
            result,
        });
    }
    Ok(out)
}
