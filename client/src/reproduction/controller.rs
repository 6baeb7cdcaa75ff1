//! Simulation 1 (Fig. 3) and Fig. 11: the common method against the virtual
//! controller. `t_1mm_s` is the first time the position error falls below 1 mm and
//! stays there.

use super::common::{DT, config, fmt_opt, opt, round, run_with_law};
use super::figures;
use super::section::Section;
use anyhow::Result;
use pursuit_core::control::{CommonParams, ControlLaw, VirtualParams};
use pursuit_core::sim::SimResult;
use serde_json::json;
use std::path::Path;

/// One row of the section.
#[derive(Debug, Clone)]
pub struct Row {
    /// `common` or `virtual`.
    pub method: &'static str,
    /// Object speed, mm/s (`None`: Simulation 1's back-and-forth object).
    pub speed_mm_s: Option<f64>,
    /// The run.
    pub result: SimResult,
}

/// The two laws compared, for a scenario whose virtual parameters are `virt`.
///
/// The common method's gain follows the paper's own rule of Simulation 1: `mu` is
/// chosen so that `k_p eta_0 mu_virtual = mu_common` ("the dX_r in both cases will
/// be coincident"): 0.048 with Table 1, 0.015 with Table 5. The paper gives no `mu`
/// for Fig. 11; carrying Simulation 1's 0.048 over to Table 5 would give the common
/// method a three times larger proportional gain than the virtual controller's.
pub fn laws(virt: VirtualParams) -> [(&'static str, ControlLaw); 2] {
    let common = CommonParams {
        mu: virt.equivalent_common_mu(),
        iteration_period_s: virt.iteration_period_s,
    };
    [
        ("common", ControlLaw::Common(common)),
        ("virtual", ControlLaw::Virtual(virt)),
    ]
}

fn virtual_params(cfg: &pursuit_core::sim::SimConfig) -> VirtualParams {
    match cfg.pipeline.tracker.law {
        ControlLaw::Virtual(v) => v,
        ControlLaw::Common(c) => VirtualParams {
            iteration_period_s: c.iteration_period_s,
            ..VirtualParams::table5()
        },
    }
}

/// Runs every row.
pub fn rows() -> Result<Vec<Row>> {
    let mut out = Vec::new();
    for (speed, name) in [(36.0, "fig11-36"), (63.0, "fig11-63"), (90.0, "fig11-90")] {
        let cfg = config(name)?;
        for (method, law) in laws(virtual_params(&cfg)) {
            out.push(Row {
                method,
                speed_mm_s: Some(speed),
                result: run_with_law(&cfg, law)?,
            });
        }
    }
    let cfg = config("fig3")?;
    for (method, law) in laws(virtual_params(&cfg)) {
        out.push(Row {
            method,
            speed_mm_s: None,
            result: run_with_law(&cfg, law)?,
        });
    }
    Ok(out)
}

/// What a row's object is: its speed, or the back-and-forth curve.
fn object(r: &Row) -> String {
    r.speed_mm_s
        .map_or_else(|| "back-and-forth".to_string(), |s| format!("{s:.0} mm/s"))
}

/// The section.
pub fn run(out: Option<&Path>) -> Result<Section> {
    let rows = rows()?;
    let json = |r: &Row| {
        json!({
            "method": r.method,
            "speed_mm_s": r.speed_mm_s,
            "t_1mm_s": opt(r.result.t_1mm_s, 3),
            "final_pos_err_mm": round(r.result.final_position_error_mm, 4),
            "final_att_err_rad": round(r.result.final_attitude_error_rad, 5),
        })
    };
    let line = |r: &Row| {
        format!(
            "{:<16} {:<9} {:>9}  {:>18.4}  {:>19.5}\n",
            object(r),
            r.method,
            fmt_opt(r.result.t_1mm_s, 3),
            r.result.final_position_error_mm,
            r.result.final_attitude_error_rad
        )
    };
    let mut section = Section::tabulate(
        "controller",
        &rows,
        json,
        "Controller (Simulation 1 / Fig. 3, Fig. 11): time to 1 mm, common method vs virtual controller\n\
         The paper gives no numbers, only the claim that the virtual controller converges much faster.\n\
         object           method    t_1mm [s]  final pos err [mm]  final att err [rad]\n",
        line,
    );
    for pair in rows.chunks(2) {
        if let [c, v] = pair
            && let (Some(tc), Some(tv)) = (c.result.t_1mm_s, v.result.t_1mm_s)
        {
            section.table.push_str(&format!(
                "  {}: virtual reaches 1 mm {:.0}% sooner\n",
                object(c),
                100.0 * (1.0 - tv / tc)
            ));
        }
    }
    section.with_figures(out, |dir| {
        let curves: Vec<_> = rows.iter().map(|r| (label(r), &r.result)).collect();
        figures::error_curves(dir, "controller", &curves, DT)
    })
}

fn label(r: &Row) -> String {
    match r.speed_mm_s {
        Some(s) => format!("{} {s:.0} mm/s", r.method),
        None => format!("{} back-and-forth", r.method),
    }
}
