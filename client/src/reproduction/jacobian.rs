//! Simulation 2 (Fig. 4): tracking with a Jacobian built from wrong link lengths.
//! The controller uses Table 2's `l^` (140, 150, 160, 141, 155, 149) mm; the arm
//! moves with the true 150 mm links.

use super::common::{DT, config, round};
use super::figures;
use super::section::Section;
use anyhow::Result;
use pursuit_core::arm::ArmModel;
use pursuit_core::sim::{self, SimResult};
use serde_json::json;
use std::path::Path;

/// Runs the exact and the perturbed model on the `fig4` scenario.
pub fn rows() -> Result<Vec<(&'static str, SimResult)>> {
    let base = config("fig4")?;
    let mut exact = base.clone();
    exact.model_arm = exact.true_arm;
    let mut perturbed = base;
    perturbed.model_arm = ArmModel::paper_perturbed();
    Ok(vec![
        ("exact", sim::run(&exact)?),
        ("perturbed", sim::run(&perturbed)?),
    ])
}

/// The section.
pub fn run(out: Option<&Path>) -> Result<Section> {
    let rows = rows()?;
    let json = |(m, r): &(&str, SimResult)| json!({"model": m, "final_pos_err_mm": round(r.final_position_error_mm, 4), "final_att_err_rad": round(r.final_attitude_error_rad, 5)});
    let line = |(m, r): &(&str, SimResult)| {
        format!(
            "{m:<11} {:>18.4}  {:>19.5}  {:>9}\n",
            r.final_position_error_mm,
            r.final_attitude_error_rad,
            super::common::fmt_opt(r.t_1mm_s, 3)
        )
    };
    Section::tabulate(
        "jacobian_error",
        &rows,
        json,
        "Jacobian with errors (Simulation 2 / Fig. 4): virtual controller, Table 1\n\
         The paper: the perturbed model still tracks; its steady position error is slightly larger, the attitude error the same.\n\
         model       final pos err [mm]  final att err [rad]  t_1mm [s]\n",
        line,
    )
    .with_figures(out, |dir| {
        let curves: Vec<_> = rows.iter().map(|(m, r)| (m.to_string(), r)).collect();
        figures::error_curves(dir, "jacobian", &curves, DT)
    })
}
