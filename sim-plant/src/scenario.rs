//! `--scenario NAME|FILE`: a built-in scenario by name, or a scenario file, by the
//! loader every process shares ([`pursuit_rt::source::load_named`]).

use pursuit_core::scenario::{Override, Scenario, ScenarioError, builtin};
use pursuit_rt::source::{SourceError, load_named};

/// Why the scenario could not be loaded.
pub type LoadError = SourceError<ScenarioError>;

/// Loads `name` (a built-in name first, else a file) with `overrides`.
pub fn load(name: &str, overrides: &[Override]) -> Result<Scenario, LoadError> {
    let parse = |t: &str| Scenario::from_toml_with(t, overrides);
    load_named("scenario", name, builtin::BUILTIN, parse)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_names_and_unknown_names() {
        assert_eq!(load("fig12", &[]).expect("built in").name, "fig12");
        let e = load("no-such-scenario", &[])
            .expect_err("unknown")
            .to_string();
        assert!(e.contains("fig12") && e.contains("no-such-scenario"), "{e}");
    }
}
