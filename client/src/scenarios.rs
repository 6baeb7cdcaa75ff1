//! The scenario files of `config/scenarios/`, built into the binary so that every
//! command works from any directory; a path to a file of one's own works too.

use anyhow::{Context, Result};
use pursuit_core::scenario::Scenario;
use std::path::Path;

/// Built-in scenarios: (name, TOML text).
pub const BUILTIN: &[(&str, &str)] = &[
    ("fig3", include_str!("../../config/scenarios/fig3.toml")),
    ("fig4", include_str!("../../config/scenarios/fig4.toml")),
    (
        "fig10-static",
        include_str!("../../config/scenarios/fig10-static.toml"),
    ),
    (
        "fig10-moving",
        include_str!("../../config/scenarios/fig10-moving.toml"),
    ),
    (
        "fig11-36",
        include_str!("../../config/scenarios/fig11-36.toml"),
    ),
    (
        "fig11-63",
        include_str!("../../config/scenarios/fig11-63.toml"),
    ),
    (
        "fig11-90",
        include_str!("../../config/scenarios/fig11-90.toml"),
    ),
    ("fig12", include_str!("../../config/scenarios/fig12.toml")),
];

/// The default scenario of `pursuit run`.
pub const DEFAULT: &str = "fig12";

/// Loads a built-in scenario by name, or a scenario file by path.
pub fn load(name_or_path: &str) -> Result<Scenario> {
    if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        return Scenario::from_toml(text)
            .with_context(|| format!("built-in scenario {name_or_path}"));
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
        anyhow::bail!(
            "no scenario named {name_or_path:?} (built-in: {}) and no such file",
            names.join(", ")
        );
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario file {}", path.display()))?;
    Scenario::from_toml(&text).with_context(|| format!("scenario file {}", path.display()))
}
