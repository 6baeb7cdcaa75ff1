//! `suite`: how fast the yardstick runs: `pursuit suite` (seed 1, default
//! distribution, one job per CPU) over a fixed number of scenes, in scenes per
//! second. The budget: 100 scenes in under 60 s on the 2-core machine.

use anyhow::Result;

use crate::score::suite::{self, SuiteArgs};

/// What the section measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuiteSpeed {
    /// Scenes run.
    pub scenes: u64,
    /// Worker threads.
    pub jobs: usize,
    /// Wall time, s.
    pub elapsed_s: f64,
}

impl SuiteSpeed {
    /// Scenes per second.
    pub fn scenes_per_s(&self) -> f64 {
        self.scenes as f64 / self.elapsed_s.max(1e-9)
    }
}

/// Runs a suite of `scenes` scenes and times it.
pub fn run(scenes: u64) -> Result<SuiteSpeed> {
    let s = suite::run(&SuiteArgs {
        count: scenes,
        seed: 1,
        output: Default::default(),
        distribution: None,
        jobs: None,
    })?;
    Ok(SuiteSpeed {
        scenes,
        jobs: s.jobs,
        elapsed_s: s.elapsed_s,
    })
}
