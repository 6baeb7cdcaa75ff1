//! Scenario lookup for the command line: a built-in name
//! ([`pursuit_core::scenario::builtin`]) or a path to a file of one's own, by the
//! loader every process shares ([`pursuit_rt::source::load_named`]).

use anyhow::Result;
use pursuit_core::scenario::{Scenario, builtin};
use pursuit_rt::source::{Override, load_named};

pub use builtin::DEFAULT;

/// Loads a built-in scenario by name, or a scenario file by path, with `overrides`.
pub fn load(name: &str, overrides: &[Override]) -> Result<Scenario> {
    let parse = Scenario::from_toml;
    let s = load_named("scenario", name, builtin::BUILTIN, overrides, parse)?;
    Ok(s)
}
