//! `pursuit reproduce`: reruns the paper's simulations, prints our figures beside
//! the paper's, writes SVG figures.
//!
//! Each section is a module with `pub fn run(out: Option<&Path>) -> anyhow::Result<Section>`.

use std::path::{Path, PathBuf};

pub mod avoidance;
mod common;
pub mod controller;
pub mod figures;
pub mod jacobian;
pub mod prediction;
pub mod synthetic;

/// What one section of the reproduction produced.
#[derive(Debug, Clone)]
pub struct Section {
    /// Section key in the JSON output (`prediction`, `controller`, ...).
    pub name: &'static str,
    /// The rows, as listed in the README (a JSON array of objects).
    pub rows: serde_json::Value,
    /// Human-readable table, our figures beside the paper's.
    pub table: String,
    /// SVG files written (empty when no output directory was given).
    pub figures: Vec<PathBuf>,
}

/// The simulations `pursuit reproduce` can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Simulation 4.1: path prediction (Fig. 9, Table 3).
    Prediction,
    /// Simulation 1 and Fig. 11: common method vs virtual controller.
    Controller,
    /// Simulation 2: a Jacobian with length errors (Fig. 4).
    JacobianError,
    /// Simulation 4.2: LRCM vs potential field (Fig. 10).
    Avoidance,
    /// Simulation 4.4: the synthetic algorithm (Fig. 12).
    Synthetic,
    /// All of the above.
    All,
}

/// Runs the chosen sections.
pub fn run(which: Which, out: Option<&Path>) -> anyhow::Result<Vec<Section>> {
    let all = which == Which::All;
    let mut v = Vec::new();
    if all || which == Which::Prediction {
        v.push(prediction::run(out)?);
    }
    if all || which == Which::Controller {
        v.push(controller::run(out)?);
    }
    if all || which == Which::JacobianError {
        v.push(jacobian::run(out)?);
    }
    if all || which == Which::Avoidance {
        v.push(avoidance::run(out)?);
    }
    if all || which == Which::Synthetic {
        v.push(synthetic::run(out)?);
    }
    Ok(v)
}

/// One JSON object whose keys are the sections run.
pub fn to_json(sections: &[Section]) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for s in sections {
        m.insert(s.name.to_string(), s.rows.clone());
    }
    serde_json::Value::Object(m)
}

/// Creates `dir` if needed and returns the path of `file` inside it.
pub fn figure_path(dir: &Path, file: &str) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create output directory {}: {e}", dir.display()))?;
    Ok(dir.join(file))
}
