//! Scenario lookup for the command line: a built-in name
//! ([`pursuit_core::scenario::builtin`]) or a path to a file of one's own, by the
//! loader every process shares ([`pursuit_rt::source::load_named`]), with
//! `--set KEY=VALUE` overrides ([`pursuit_core::scenario::overrides`]).

use anyhow::Result;
use pursuit_core::scenario::{Override, Scenario, builtin};
use pursuit_rt::source::load_named;

pub use builtin::DEFAULT;

/// Loads a built-in scenario by name, or a scenario file by path, with `overrides`
/// applied in order (validated like the file; an error an override causes names it).
pub fn load(name: &str, overrides: &[Override]) -> Result<Scenario> {
    let parse = |t: &str| Scenario::from_toml_with(t, overrides);
    let s = load_named("scenario", name, builtin::BUILTIN, parse)?;
    Ok(s)
}

/// Parses `--set` arguments (`KEY=VALUE` each).
pub fn parse_overrides(args: &[String]) -> Result<Vec<Override>> {
    args.iter()
        .map(|a| Override::parse(a).map_err(anyhow::Error::from))
        .collect()
}

/// Prints the scenario's warnings on stderr (`pursuit: warning: ...`).
pub fn warn(s: &Scenario) {
    for w in s.warnings() {
        eprintln!("pursuit: warning: scenario {}: {w}", s.name);
    }
}
