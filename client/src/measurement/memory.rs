//! `memory`: the daemon's resident set size while it runs, read from
//! `/proc/<pid>/status` (`VmRSS`) a few times during the `rate` section's 1 kHz run
//! (the daemon's default rate).

use std::path::PathBuf;

use anyhow::{Context, Result};

/// KiB per MiB.
const KIB_PER_MIB: f64 = 1024.0;

/// The `VmRSS` line of a `/proc/<pid>/status` text, in MiB (`None` without one).
pub fn parse_vm_rss_mib(status: &str) -> Option<f64> {
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let mut words = line["VmRSS:".len()..].split_whitespace();
    let value: f64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") => Some(value / KIB_PER_MIB),
        _ => None,
    }
}

/// The resident set size of process `pid` now, MiB.
pub fn rss_mib(pid: u32) -> Result<f64> {
    let path = PathBuf::from(format!("/proc/{pid}/status"));
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    parse_vm_rss_mib(&text).with_context(|| format!("{}: no VmRSS line in kB", path.display()))
}

/// Resident set samples of one daemon run, MiB, in time order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MemoryResult {
    /// The samples, MiB.
    pub samples_mib: Vec<f64>,
}

impl MemoryResult {
    /// The largest sample, MiB (0 without samples).
    pub fn max_mib(&self) -> f64 {
        self.samples_mib.iter().copied().fold(0.0, f64::max)
    }

    /// The last sample, MiB (0 without samples).
    pub fn last_mib(&self) -> f64 {
        self.samples_mib.last().copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vm_rss_is_read_in_mib_and_other_lines_are_ignored() {
        let text = "Name:\tpursuitd\nVmHWM:\t   40000 kB\nVmRSS:\t   22488 kB\nThreads:\t4\n";
        let mib = parse_vm_rss_mib(text).expect("has VmRSS");
        assert!((mib - 22488.0 / 1024.0).abs() < 1e-12, "{mib}");
        assert_eq!(parse_vm_rss_mib("Name:\tx\n"), None);
        assert_eq!(parse_vm_rss_mib("VmRSS:\t12 MB\n"), None);
    }

    #[test]
    fn this_process_has_a_positive_resident_set() {
        let mib = rss_mib(std::process::id()).expect("own /proc status");
        assert!(mib > 0.0 && mib.is_finite(), "{mib}");
    }

    #[test]
    fn max_and_last_follow_the_samples() {
        let m = MemoryResult {
            samples_mib: vec![20.0, 23.5, 22.0],
        };
        assert_eq!((m.max_mib(), m.last_mib()), (23.5, 22.0));
        assert_eq!(MemoryResult::default().max_mib(), 0.0);
    }
}
