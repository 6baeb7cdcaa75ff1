//! Helpers shared by the closed-loop sections.

use anyhow::Result;
use pursuit_core::control::ControlLaw;
use pursuit_core::scenario::Override;
use pursuit_core::sim::{self, SimConfig, SimResult};

/// Control step of every reproduction, s: the daemon's default 1 kHz.
pub const DT: f64 = 0.001;

/// The simulation of a built-in scenario with the paper's algorithm
/// (`controller.avoidance = "paper"`, `planner.replan = false`: plan once,
/// `planner.arc_approach = false`: straight at the goal): the
/// reproduction is of the paper, whatever the scenario's defaults are.
pub fn config(name: &str) -> Result<SimConfig> {
    let set = PAPER_METHOD
        .iter()
        .map(|k| Override::parse(k))
        .collect::<Result<Vec<_>, _>>()?;
    let s = crate::scenarios::load(name, &set)?;
    Ok(s.sim_config(DT)?)
}

/// The scenario keys (`--set` form) that make a scenario run the paper's algorithm,
/// as every reproduction runs it.
pub const PAPER_METHOD: [&str; 4] = [
    "controller.avoidance=paper",
    "planner.replan=false",
    "planner.arc_approach=false",
    "planner.motion=false",
];

/// Runs `cfg` with the control law replaced by `law`.
pub fn run_with_law(cfg: &SimConfig, law: ControlLaw) -> Result<SimResult> {
    let mut c = cfg.clone();
    c.pipeline.tracker.law = law;
    Ok(sim::run(&c)?)
}

/// A number rounded for JSON (keeps tables and JSON in agreement).
pub fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

/// `Some(x)` rounded, or JSON null.
pub fn opt(v: Option<f64>, digits: i32) -> serde_json::Value {
    v.map_or(serde_json::Value::Null, |x| {
        serde_json::json!(round(x, digits))
    })
}

/// `x` formatted, or `-`.
pub fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
}
