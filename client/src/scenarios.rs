//! Scenario lookup for the command line: a built-in name
//! ([`pursuit_core::scenario::builtin`]) or a path to a file of one's own.

use anyhow::{Context, Result};
use pursuit_core::scenario::{Scenario, builtin};
use std::path::Path;

pub use builtin::DEFAULT;

/// Loads a built-in scenario by name, or a scenario file by path.
pub fn load(name_or_path: &str) -> Result<Scenario> {
    if let Some(text) = builtin::text(name_or_path) {
        return Scenario::from_toml(text)
            .with_context(|| format!("built-in scenario {name_or_path}"));
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        let names: Vec<&str> = builtin::names().collect();
        anyhow::bail!(
            "no scenario named {name_or_path:?} (built-in: {}) and no such file",
            names.join(", ")
        );
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario file {}", path.display()))?;
    Scenario::from_toml(&text).with_context(|| format!("scenario file {}", path.display()))
}
