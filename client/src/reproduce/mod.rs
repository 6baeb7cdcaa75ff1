//! `pursuit reproduce`: reruns the paper's simulations, prints our figures beside
//! the paper's, writes SVG figures.
//!
//! Each section is a module with `pub fn run(out: Option<&Path>) -> anyhow::Result<Section>`.

use std::path::{Path, PathBuf};

pub mod prediction;

/// What one section of the reproduction produced.
#[derive(Debug, Clone)]
pub struct Section {
    /// Section key in the JSON output (`prediction`, `controller`, ...).
    pub name: &'static str,
    /// The rows, as listed in the issue / README (a JSON array of objects).
    pub rows: serde_json::Value,
    /// Human-readable table, our figures beside the paper's.
    pub table: String,
    /// SVG files written (empty when no output directory was given).
    pub figures: Vec<PathBuf>,
}

/// Creates `dir` if needed and returns the path of `file` inside it.
pub fn figure_path(dir: &Path, file: &str) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create output directory {}: {e}", dir.display()))?;
    Ok(dir.join(file))
}
