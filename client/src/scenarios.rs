//! Scenario lookup for the command line: a built-in name
//! ([`pursuit_core::scenario::builtin`]) or a path to a file of one's own, with
//! `--set KEY=VALUE` overrides ([`pursuit_core::scenario::overrides`]).

use anyhow::{Context, Result};
use pursuit_core::scenario::{Override, Scenario, builtin};
use std::path::Path;

pub use builtin::DEFAULT;

/// Loads a built-in scenario by name, or a scenario file by path.
pub fn load(name_or_path: &str) -> Result<Scenario> {
    load_with(name_or_path, &[])
}

/// Parses `--set` arguments (`KEY=VALUE` each).
pub fn parse_overrides(args: &[String]) -> Result<Vec<Override>> {
    args.iter()
        .map(|a| Override::parse(a).map_err(anyhow::Error::from))
        .collect()
}

/// Loads a built-in scenario by name, or a scenario file by path, with `overrides`
/// applied in order.
pub fn load_with(name_or_path: &str, overrides: &[Override]) -> Result<Scenario> {
    if let Some(text) = builtin::text(name_or_path) {
        return Scenario::from_toml_with(text, overrides)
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
    Scenario::from_toml_with(&text, overrides)
        .with_context(|| format!("scenario file {}", path.display()))
}

/// Prints the scenario's warnings on stderr (`pursuit: warning: ...`).
pub fn warn(s: &Scenario) {
    for w in s.warnings() {
        eprintln!("pursuit: warning: scenario {}: {w}", s.name);
    }
}
