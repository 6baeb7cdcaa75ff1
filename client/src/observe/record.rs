//! `pursuit record [--prefix P] [--out FILE.mcap] [--duration S] [--scenario NAME|FILE]`.
//!
//! Writes every message of every service of the prefix into an MCAP file (see
//! `pursuit_record::writer` for the channels), until Ctrl-C, SIGTERM or `--duration`.
//! On stderr: [`READY`] once subscribed (what `pursuit run` waits for), a progress
//! line every 5 s, the counts at the end, and a warning naming each channel that
//! lost samples (also in the file's `pursuit.losses` metadata).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use pursuit_interface::{DEFAULT_PREFIX, Topic};
use pursuit_record::record::{Progress, RecordPlan, record};
use pursuit_record::writer::ChannelCounts;
use serde_json::json;

use crate::operations::run::dir::utc_stamp;
use crate::scenarios;

/// The first words of the line printed once every subscriber exists.
pub const READY: &str = "pursuit record: recording";

/// `pursuit record` arguments.
#[derive(Debug, Clone, Args)]
pub struct RecordArgs {
    /// Service prefix.
    #[arg(long, value_name = "P", default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// The MCAP file (default `<prefix>-<UTC time>.mcap` here).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
    /// Stop after this many seconds (default: at Ctrl-C or SIGTERM).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Scenario whose arm the 3D scene is drawn with (link lengths).
    #[arg(long, value_name = "NAME|FILE", default_value = scenarios::DEFAULT)]
    pub scenario: String,
    /// Replace the file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the final counts as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn line(p: &Progress) -> String {
    let per: Vec<String> = p
        .channels
        .iter()
        .map(|(t, c)| format!("{t} {}", c.received))
        .collect();
    format!(
        "{:.1} s, {} messages ({}), {} scene updates, lost {}",
        p.elapsed_s,
        p.received(),
        per.join(", "),
        p.scenes,
        p.lost()
    )
}

fn counts_json(channels: &[(Topic, ChannelCounts)]) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (t, c) in channels {
        m.insert(
            t.suffix().to_owned(),
            json!({"received": c.received, "lost": c.lost, "out_of_order": c.out_of_order,
                   "buffer": c.buffer, "buffer_wanted": c.wanted}),
        );
    }
    m.into()
}

/// Runs `pursuit record`.
pub fn execute(args: &RecordArgs) -> Result<()> {
    let pinned = super::off_control_cpu();
    let (names, config) = super::ipc(&args.prefix)?;
    let duration = super::duration(args.duration)?;
    let arm = super::arm_of(&args.scenario)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        PathBuf::from(format!("{}-{}.mcap", args.prefix, utc_stamp(now)))
    });
    anyhow::ensure!(
        args.force || !out.exists(),
        "{} exists: pass --force to replace it, or another --out",
        out.display()
    );
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        anyhow::ensure!(
            dir.is_dir(),
            "--out {}: directory {} does not exist",
            out.display(),
            dir.display()
        );
    }
    let stop = super::stop_flag()?;
    let plan = RecordPlan {
        out: out.clone(),
        duration,
        arm,
        arm_source: args.scenario.clone(),
    };
    let done = record(
        &names,
        &config,
        &plan,
        &stop,
        |taps| {
            let buffers: Vec<String> = taps
                .iter()
                .map(|(t, c)| format!("{t} {}", c.buffer))
                .collect();
            eprintln!(
                "{READY} prefix {} into {} ({pinned}; buffers, samples: {})",
                args.prefix,
                out.display(),
                buffers.join(", ")
            );
            for (t, c) in taps {
                if c.buffer < c.wanted {
                    eprintln!(
                        "pursuit record: warning: service {}/{t} buffers only {} samples per subscriber (created by another participant; Pursuit creates it with {}): samples may be lost, and are counted",
                        args.prefix, c.buffer, c.wanted
                    );
                }
            }
        },
        |p| eprintln!("pursuit record: {}", line(p)),
    )
    .with_context(|| format!("recording prefix {} into {}", args.prefix, out.display()));
    super::tidy(&config, &names);
    let done = done?;
    let bytes = std::fs::metadata(&out).map_or(0, |m| m.len());
    eprintln!(
        "pursuit record: wrote {} ({:.2} MB): {}",
        out.display(),
        bytes as f64 / 1e6,
        line(&done)
    );
    for (t, c) in &done.channels {
        if c.lost > 0 {
            eprintln!(
                "pursuit record: warning: lost {} samples of {t} (buffer {} samples): the recorder fell behind; counted in the file's pursuit.losses metadata",
                c.lost, c.buffer
            );
        }
    }
    if done.joint_count_mismatches > 0 {
        eprintln!(
            "pursuit record: warning: {} joint states had another joint count than scenario {}'s arm ({} joints) and were not drawn (pass the run's --scenario)",
            done.joint_count_mismatches,
            args.scenario,
            arm.joints()
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "file": out.display().to_string(),
                "bytes": bytes,
                "elapsed_s": done.elapsed_s,
                "messages": done.received(),
                "lost": done.lost(),
                "scene_updates": done.scenes,
                "errors_messages": done.errors,
                "channels": counts_json(&done.channels),
            }))?
        );
    }
    Ok(())
}
