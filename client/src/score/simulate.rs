//! `pursuit simulate`: one scene through the offline closed loop at full speed,
//! deterministic (the same scene and seed give the same bytes), with the summary of
//! `pursuit run` and a run directory.

use anyhow::Result;
use clap::Args;

use super::output::ScoreOutput;
use super::scene;
use crate::operations::run::dir::default_run_dir;
use crate::scenarios;

/// `pursuit simulate` arguments.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
#[command(mut_arg("json", |a| a.help(
    "Print one JSON object (the summary, the run directory and its files) on stdout"
)))]
#[command(mut_arg("out", |a| a.help(
    "Run directory (default runs/<scenario>-sim-<UTC timestamp>)"
)))]
pub struct SimulateArgs {
    /// Built-in scenario name or scenario file.
    #[arg(long, value_name = "NAME|FILE", default_value = scenarios::DEFAULT)]
    pub scenario: String,
    /// `--set`, `--json` and `--out`.
    #[command(flatten)]
    pub output: ScoreOutput,
}

/// Runs `pursuit simulate`.
pub fn execute(args: &SimulateArgs) -> Result<()> {
    let overrides = scenarios::parse_overrides(&args.output.set)?;
    let s = scenarios::load(&args.scenario, &overrides)?;
    scenarios::warn(&s);
    let run = scene::run(&s)?;
    let summary = scene::summary(&run);
    let dir = args
        .output
        .out
        .clone()
        .unwrap_or_else(|| default_run_dir(&format!("{}-sim", s.name)));
    let files = scene::write_dir(&dir, &run, &summary)?;
    if args.output.json {
        let mut v = serde_json::to_value(&summary)?;
        v["run_dir"] = dir.display().to_string().into();
        v["files"] = files.into();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", scene::summary_text(&summary));
        println!("run directory: {}", dir.display());
    }
    Ok(())
}
