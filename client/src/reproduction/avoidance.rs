//! Simulation 4.2 (Fig. 10): LRCM against the artificial potential field, past a
//! static and a moving obstacle.

use super::common::{config, fmt_opt, opt, round};
use super::figures;
use super::section::{Section, per_row};
use anyhow::Result;
use pursuit_core::avoid::EeAvoidance;
use pursuit_core::sim::{self, SimConfig, SimResult};
use serde_json::json;
use std::path::Path;

/// One row.
#[derive(Debug, Clone)]
pub struct Row {
    /// `lrcm` or `apf`.
    pub method: &'static str,
    /// `static` or `moving`.
    pub obstacle: &'static str,
    /// The configuration run.
    pub config: SimConfig,
    /// The run.
    pub result: SimResult,
}

/// The section.
pub fn run(out: Option<&Path>) -> Result<Section> {
    let rows = rows()?;
    let json = |r: &Row| {
        json!({
            "method": r.method,
            "obstacle": r.obstacle,
            "reached": r.result.t_reach_s.is_some(),
            "t_reach_s": opt(r.result.t_reach_s, 3),
            "min_ee_obstacle_mm": round(r.result.min_ee_obstacle_mm, 2),
            "min_clearance_mm": round(r.result.min_clearance_mm, 2),
        })
    };
    let line = |r: &Row| {
        format!(
            "{:<7} {:<9} {:<8} {:>11}  {:>18.1}  {:>23.1}\n",
            r.method,
            r.obstacle,
            r.result.t_reach_s.is_some(),
            fmt_opt(r.result.t_reach_s, 3),
            r.result.min_ee_obstacle_mm,
            r.result.min_clearance_mm
        )
    };
    Section::tabulate(
        "avoidance",
        &rows,
        json,
        "Avoidance (Simulation 4.2 / Fig. 10): reach the object (< 2 mm) past one obstacle; d_min = 30 mm\n\
         The paper: LRCM goes round the static and the moving obstacle; the potential field does not work well.\n\
         method  obstacle  reached  t_reach [s]  min EE-centre [mm]  min link clearance [mm]\n",
        line,
    )
    .with_figures(out, |dir| {
        per_row(dir, &rows, |dir, r| {
            let tag = format!("avoidance-{}-{}", r.method, r.obstacle);
            figures::arm_snapshots(dir, &tag, &r.config, &r.result)
        })
    })
}

/// Runs the four cases.
pub fn rows() -> Result<Vec<Row>> {
    let mut out = Vec::new();
    for (obstacle, name) in [("static", "fig10-static"), ("moving", "fig10-moving")] {
        let base = config(name)?;
        for (method, ee) in [("lrcm", EeAvoidance::Lrcm), ("apf", EeAvoidance::Apf)] {
            let mut cfg = base.clone();
            cfg.pipeline.tracker.ee_avoidance = ee;
            let result = sim::run(&cfg)?;
            out.push(Row {
                method,
                obstacle,
                config: cfg,
                result,
            });
        }
    }
    Ok(out)
}
