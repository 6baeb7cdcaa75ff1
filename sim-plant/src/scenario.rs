//! `--scenario NAME|FILE`: a built-in scenario by name, or a scenario file.

use std::path::{Path, PathBuf};

use pursuit_core::scenario::{Scenario, ScenarioError, builtin};

/// Why the scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// Neither a built-in name nor an existing file.
    #[error("no scenario named {name:?} (built-in: {builtin}) and no such file")]
    Unknown {
        /// What was asked for.
        name: String,
        /// The built-in names, comma-separated.
        builtin: String,
    },
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The scenario was refused (key and reason).
    #[error("{origin}: {source}")]
    Invalid {
        /// `built-in scenario NAME` or the file.
        origin: String,
        /// What is wrong.
        source: ScenarioError,
    },
}

/// Loads `name_or_path`: a built-in name first, else a file.
pub fn load(name_or_path: &str) -> Result<Scenario, LoadError> {
    if let Some(text) = builtin::text(name_or_path) {
        return Scenario::from_toml(text).map_err(|source| LoadError::Invalid {
            origin: format!("built-in scenario {name_or_path}"),
            source,
        });
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        return Err(LoadError::Unknown {
            name: name_or_path.to_owned(),
            builtin: builtin::names().collect::<Vec<_>>().join(", "),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Scenario::from_toml(&text).map_err(|source| LoadError::Invalid {
        origin: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_names_and_unknown_names() {
        assert_eq!(load("fig12").expect("built in").name, "fig12");
        let e = load("no-such-scenario").expect_err("unknown").to_string();
        assert!(e.contains("fig12") && e.contains("no-such-scenario"), "{e}");
    }
}
