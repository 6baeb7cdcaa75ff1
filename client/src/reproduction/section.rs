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

impl Section {
    /// A section named `name` of `rows`: one JSON object per row (`json`), and the
    /// table `head` with one `line` per row; no figures yet.
    pub fn tabulate<R>(
        name: &'static str,
        rows: &[R],
        json: impl Fn(&R) -> serde_json::Value,
        head: &str,
        line: impl Fn(&R) -> String,
    ) -> Self {
        let mut table = head.to_owned();
        for r in rows {
            table.push_str(&line(r));
        }
        Self {
            name,
            rows: serde_json::Value::Array(rows.iter().map(json).collect()),
            table,
            figures: Vec::new(),
        }
    }

    /// The section with the figures `draw` writes into `out`, when it is given.
    pub fn with_figures(
        mut self,
        out: Option<&Path>,
        draw: impl FnOnce(&Path) -> anyhow::Result<Vec<PathBuf>>,
    ) -> anyhow::Result<Self> {
        if let Some(dir) = out {
            self.figures = draw(dir)?;
        }
        Ok(self)
    }
}

/// The figures `draw` writes for each of `rows`, in order.
pub fn per_row<R>(
    dir: &Path,
    rows: &[R],
    draw: impl Fn(&Path, &R) -> anyhow::Result<Vec<PathBuf>>,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut f = Vec::new();
    for r in rows {
        f.extend(draw(dir, r)?);
    }
    Ok(f)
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
