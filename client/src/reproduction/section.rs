//! What one section of the reproduction produces, and the JSON of several.

use std::path::{Path, PathBuf};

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
