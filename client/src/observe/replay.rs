//! `pursuit replay FILE.mcap [--prefix P] [--only observation,...] [--speed X]`:
//! checks the whole file first (complete MCAP, the replayed channels' schemas those
//! of this build, every message its type's size; the error names the file and the
//! byte offset), then republishes the chosen channels on their services with the
//! recorded timing, restamped to now (`pursuit_record::replay`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use pursuit_interface::{DEFAULT_PREFIX, Topic};
use pursuit_record::replay::{SPEED_RANGE, check, play};
use serde_json::json;

/// `pursuit replay` arguments.
#[derive(Debug, Clone, Args)]
pub struct ReplayArgs {
    /// The recording.
    #[arg(value_name = "FILE.mcap")]
    pub file: PathBuf,
    /// Service prefix to publish under.
    #[arg(long, value_name = "P", default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// Services to replay, comma-separated (joint_state, joint_command, observation,
    /// ground_truth, status, control); default every one the file has. To drive a
    /// fresh pursuitd with `sim-plant --no-scene`: `--only observation`.
    #[arg(long, value_name = "SERVICE,...", value_delimiter = ',')]
    pub only: Vec<String>,
    /// Replay speed (2 = twice as fast).
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    pub speed: f64,
    /// Check the file and print what would be replayed, publish nothing.
    #[arg(long)]
    pub check: bool,
    /// Print the result as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// The services named by `--only`.
pub fn parse_only(only: &[String]) -> Result<Vec<Topic>> {
    only.iter()
        .map(|s| {
            let s = s.trim();
            Topic::ALL
                .into_iter()
                .find(|t| t.suffix() == s)
                .with_context(|| {
                    let names: Vec<&str> = Topic::ALL.iter().map(|t| t.suffix()).collect();
                    format!("--only: no service {s:?} (services: {})", names.join(", "))
                })
        })
        .collect()
}

/// Runs `pursuit replay`.
pub fn execute(args: &ReplayArgs) -> Result<()> {
    let (lo, hi) = SPEED_RANGE;
    anyhow::ensure!(
        args.speed.is_finite() && (lo..=hi).contains(&args.speed),
        "--speed {}: must be between {lo} and {hi}",
        args.speed
    );
    let only = parse_only(&args.only)?;
    let pinned = super::off_control_cpu();
    let checked = check(&args.file, &only)?;
    let per: Vec<String> = checked
        .channels
        .values()
        .map(|c| format!("{} {}", c.topic, c.messages))
        .collect();
    eprintln!(
        "pursuit replay: {} checked: {} messages to replay ({}) over {:.2} s, recorded under prefix {}; not replayed: {}",
        args.file.display(),
        checked.messages(),
        per.join(", "),
        checked.duration_s(),
        checked.recorded_prefix.as_deref().unwrap_or("?"),
        if checked.skipped.is_empty() {
            "nothing".to_owned()
        } else {
            checked.skipped.join(", ")
        }
    );
    if args.check {
        return Ok(());
    }
    let (names, config) = super::ipc(&args.prefix)?;
    let stop = super::stop_flag()?;
    eprintln!(
        "pursuit replay: publishing under prefix {} at speed {} ({pinned})",
        args.prefix, args.speed
    );
    let total = checked.messages();
    let played = play(&checked, &names, &config, args.speed, &stop, |sent| {
        eprintln!("pursuit replay: {sent} / {total} messages");
    });
    super::tidy(&config, &names);
    let played = played?;
    eprintln!(
        "pursuit replay: sent {} messages in {:.2} s ({} more than 5 ms late, max {:.2} ms late){}",
        played.sent.values().sum::<u64>(),
        played.elapsed_s,
        played.late,
        played.max_late_ns as f64 / 1e6,
        if played.interrupted {
            "; interrupted"
        } else {
            ""
        }
    );
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "file": args.file.display().to_string(),
                "sent": played.sent,
                "late": played.late,
                "max_late_ms": played.max_late_ns as f64 / 1e6,
                "elapsed_s": played.elapsed_s,
                "interrupted": played.interrupted,
            }))?
        );
    }
    anyhow::ensure!(!played.interrupted, "interrupted (Ctrl-C)");
    Ok(())
}
