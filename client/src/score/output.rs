//! The options `simulate` and `suite` share.

use std::path::PathBuf;

use clap::Args;

/// `--set`, `--json` and `--out`. Each command words their help for what it
/// writes (`mut_arg` on its own arguments).
#[derive(Debug, Clone, Default, Args)]
pub struct ScoreOutput {
    /// Override a scenario key by its dotted path (`planner.prediction=false`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Where the files go.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}
