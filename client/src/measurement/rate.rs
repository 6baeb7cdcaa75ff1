//! `rate`: the real daemon (`pursuitd`) at 1, 2, 5 and 10 kHz with a real
//! `sim-plant` (arm and scene) for a few seconds each, one rate after the other, each
//! pair under its own iceoryx2 prefix `bench_rate_<pid>_<hz>`. The binaries are the
//! ones `pursuit run` starts ([`children::find`]: next to `pursuit`, or
//! `$PURSUIT_BIN_DIR`). Each pair is stopped like `pursuit run` stops it (daemon
//! first: SIGINT, wait, SIGKILL only as a last resort; then the plant), then the
//! prefix's `/dev/shm` files are removed. Ticks and missed deadlines come from the
//! daemon's own `summary.json` (its `--stats-dir`).
//!
//! A missed deadline is a whole control period the daemon's loop skipped because it
//! woke a period late or more ([`pursuit_rt::timing::Periodic`]); the deadlines of a
//! run are therefore `ticks + missed`, and `missed_pct = 100 missed / (ticks +
//! missed)`. `max_hz` is the highest rate with at most [`MAX_MISSED_PCT`] % missed
//! (0 when none qualifies).
//!
//! During the 1 kHz run the daemon's resident set is sampled ([`memory`]).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use pursuit_interface::transport::remove_shm_files;
use pursuit_interface::{DaemonSummary, SUMMARY_FILE, ServiceNames};

use super::memory::{self, MemoryResult};
use crate::children::child_args;
use crate::children::{self, Child, DAEMON_BIN, PLANT_BIN};

/// The rates run, Hz, in order.
pub const RATES_HZ: [u32; 4] = [1000, 2000, 5000, 10_000];
/// The rate whose run the resident set is sampled in, Hz (the daemon's default).
pub const MEMORY_RATE_HZ: u32 = 1000;
/// Largest missed-deadline share for a rate to count in `max_hz`, %.
pub const MAX_MISSED_PCT: f64 = 0.1;
/// Resident set samples taken during the [`MEMORY_RATE_HZ`] run.
pub const MEMORY_SAMPLES: u32 = 8;
/// How long a child gets to exit after SIGINT before SIGKILL.
pub const STOP_TIMEOUT: Duration = Duration::from_secs(3);
/// How often the run checks that both children are still alive.
const POLL: Duration = Duration::from_millis(50);

/// One rate's run.
#[derive(Debug, Clone, PartialEq)]
pub struct RateRun {
    /// Control rate, Hz.
    pub hz: u32,
    /// Ticks the daemon ran (its `summary.json` `ticks`).
    pub ticks: u64,
    /// Periods it skipped (its `summary.json` `missed_deadlines`).
    pub missed: u64,
    /// How each child ended (daemon, plant), [`children::StopReport::describe`].
    pub stops: Vec<String>,
}

impl RateRun {
    /// Missed deadlines as a share of all deadlines of the run, %.
    pub fn missed_pct(&self) -> f64 {
        missed_pct(self.ticks, self.missed)
    }
}

/// `100 missed / (ticks + missed)`, 0 when there were no deadlines at all.
pub fn missed_pct(ticks: u64, missed: u64) -> f64 {
    let all = ticks.saturating_add(missed);
    if all == 0 {
        0.0
    } else {
        100.0 * missed as f64 / all as f64
    }
}

/// The highest rate of `runs` with at most [`MAX_MISSED_PCT`] % missed and at least
/// one tick, Hz; 0 when none qualifies.
pub fn max_hz(runs: &[RateRun]) -> u32 {
    runs.iter()
        .filter(|r| r.ticks > 0 && r.missed_pct() <= MAX_MISSED_PCT)
        .map(|r| r.hz)
        .max()
        .unwrap_or(0)
}

/// What the rate section measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RateResult {
    /// One run per rate, in [`RATES_HZ`] order.
    pub runs: Vec<RateRun>,
    /// The daemon's resident set during the [`MEMORY_RATE_HZ`] run.
    pub memory: MemoryResult,
    /// Seconds each rate ran.
    pub seconds_each: f64,
    /// The daemon's real-time setup as it reported it (first run).
    pub rt: String,
}

impl RateResult {
    /// [`max_hz`] of the runs.
    pub fn max_hz(&self) -> u32 {
        max_hz(&self.runs)
    }
}

/// Runs every rate for `each`. The daemon's statistics and both children's logs go
/// to `out/rate/hz_<hz>/` when `out` is given, else to a temporary directory that is
/// removed afterwards.
pub fn run(each: Duration, out: Option<&Path>) -> Result<RateResult> {
    let daemon = children::find(DAEMON_BIN)?;
    let plant = children::find(PLANT_BIN)?;
    let (root, temporary) = match out {
        Some(d) => (d.join("rate"), false),
        None => (
            std::env::temp_dir().join(format!("pursuit-bench-rate-{}", std::process::id())),
            true,
        ),
    };
    let mut runs = Vec::new();
    let mut memory = MemoryResult::default();
    let mut rt = String::new();
    let result = (|| -> Result<()> {
        for hz in RATES_HZ {
            let dir = root.join(format!("hz_{hz}"));
            let (r, summary, samples) =
                one(hz, each, &dir, &daemon, &plant).with_context(|| format!("rate {hz} Hz"))?;
            if hz == MEMORY_RATE_HZ {
                memory = samples;
            }
            if rt.is_empty() {
                rt = summary.rt.report.unwrap_or_else(|| "unknown".into());
            }
            runs.push(r);
        }
        Ok(())
    })();
    if temporary {
        let _ = std::fs::remove_dir_all(&root);
    }
    result?;
    Ok(RateResult {
        runs,
        memory,
        seconds_each: each.as_secs_f64(),
        rt,
    })
}

/// The prefix of one rate's run.
pub fn prefix(hz: u32) -> String {
    format!("bench_rate_{}_{hz}", std::process::id())
}

/// One rate: start both, wait `each` (sampling the daemon's resident set at
/// [`MEMORY_RATE_HZ`]), stop both, clean the prefix, read `summary.json`.
fn one(
    hz: u32,
    each: Duration,
    dir: &Path,
    daemon: &Path,
    plant: &Path,
) -> Result<(RateRun, DaemonSummary, MemoryResult)> {
    let prefix = prefix(hz);
    let names = ServiceNames::new(&prefix).with_context(|| format!("prefix {prefix}"))?;
    let stats = dir.join("stats");
    std::fs::create_dir_all(&stats).with_context(|| format!("creating {}", stats.display()))?;
    // The children's own --duration is a backstop (each + a margin) should this
    // process die; normally they are stopped by signal after `each`.
    let (da, pa) = child_args(
        &prefix,
        pursuit_core::scenario::builtin::DEFAULT,
        f64::from(hz),
        &stats,
        each.as_secs_f64(),
    );
    let mut kids = vec![Child::spawn(daemon, &da, &dir.join("pursuitd.log"))?];
    kids.push(Child::spawn(plant, &pa, &dir.join("sim-plant.log"))?);
    let mut samples = MemoryResult::default();
    let sample_every = each / (MEMORY_SAMPLES + 1);
    let start = Instant::now();
    let mut next_sample = sample_every;
    let watched = (|| -> Result<()> {
        while start.elapsed() < each {
            for k in &mut kids {
                if let Some(s) = k.exited()? {
                    anyhow::bail!("{} exited early ({s})\n{}", k.name(), k.tail_report());
                }
            }
            if hz == MEMORY_RATE_HZ && start.elapsed() >= next_sample {
                samples.samples_mib.push(memory::rss_mib(kids[0].pid())?);
                next_sample += sample_every;
            }
            std::thread::sleep(POLL.min(each.saturating_sub(start.elapsed())));
        }
        Ok(())
    })();
    let mut stops = Vec::new();
    for k in &mut kids {
        stops.push(k.stop(STOP_TIMEOUT)?.describe());
    }
    let removed = remove_shm_files(&names);
    watched?;
    removed.with_context(|| format!("removing the /dev/shm files of prefix {prefix}"))?;
    let path: PathBuf = stats.join(SUMMARY_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "reading the daemon's {} ({})\n{}",
            path.display(),
            stops.join("; "),
            kids[0].tail_report()
        )
    })?;
    let summary: DaemonSummary = serde_json::from_str(&text)
        .with_context(|| format!("{}: not the daemon's summary", path.display()))?;
    let run = RateRun {
        hz,
        ticks: summary.ticks,
        missed: summary.missed_deadlines,
        stops,
    };
    Ok((run, summary, samples))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(hz: u32, ticks: u64, missed: u64) -> RateRun {
        RateRun {
            hz,
            ticks,
            missed,
            stops: Vec::new(),
        }
    }

    #[test]
    fn missed_pct_counts_skipped_periods_among_all_deadlines() {
        assert_eq!(missed_pct(999, 1), 0.1);
        assert_eq!(missed_pct(0, 0), 0.0);
        assert_eq!(missed_pct(1, 1), 50.0);
    }

    #[test]
    fn max_hz_is_the_highest_rate_within_the_limit() {
        let runs = [
            r(1000, 2000, 1),
            r(2000, 4000, 4),
            r(5000, 10_000, 11),
            r(10_000, 20_000, 500),
        ];
        // 0.05 %, 0.0999 % pass; 0.1099 %, 2.4 % do not.
        assert_eq!(max_hz(&runs), 2000);
        assert_eq!(max_hz(&runs[2..]), 0);
        // A failing low rate does not hide a passing higher one.
        assert_eq!(max_hz(&[r(1000, 100, 50), r(5000, 10_000, 0)]), 5000);
        // No ticks is no evidence.
        assert_eq!(max_hz(&[r(1000, 0, 0)]), 0);
    }

    #[test]
    fn prefixes_are_valid_and_distinct_per_rate() {
        let p: Vec<String> = RATES_HZ.iter().map(|&h| prefix(h)).collect();
        for x in &p {
            ServiceNames::new(x).expect("a valid prefix");
        }
        assert!(p.windows(2).all(|w| w[0] != w[1]));
    }
}
