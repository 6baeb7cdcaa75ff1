//! The live progress line on stderr: rewritten in place about 5 times a second on a
//! terminal, one plain line a second otherwise (logs, CI).

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use pursuit_interface::scene_to_client::{EVAL_ARM_KNOWN, EVAL_CLEARANCE_VALID};
use pursuit_interface::{DaemonStatus, GroundTruth, LatencyMetric};

use crate::operations::status::{path_name, phase_name};

/// Refresh period on a terminal.
pub const TTY_PERIOD: Duration = Duration::from_millis(200);
/// Period of plain lines when stderr is not a terminal.
pub const PLAIN_PERIOD: Duration = Duration::from_secs(1);

/// One progress line: phase, scene time, position error, clearance, path and the
/// control loop's p99 (tick compute and wake-up lateness).
pub fn line(t_s: f64, status: Option<&DaemonStatus>, truth: Option<&GroundTruth>) -> String {
    let e = truth.map(|t| t.evaluation);
    let err = e
        .filter(|e| e.flags & EVAL_ARM_KNOWN != 0)
        .map_or("-".into(), |e| format!("{:.1}", e.ee_position_error_mm));
    let clr = e
        .filter(|e| e.flags & EVAL_CLEARANCE_VALID != 0)
        .map_or("-".into(), |e| format!("{:.1}", e.clearance_mm));
    let us = |m| {
        status.map_or("-".into(), |s| {
            format!("{:.1}", s.latency_for(m).p99_ns as f64 / 1e3)
        })
    };
    format!(
        "{:<9} t {:>6.2} s  error {:>6} mm  clearance {:>6} mm  path {:<3}  loop p99: tick {} us, wake {} us",
        status.map_or("-", |s| phase_name(s.phase)),
        t_s,
        err,
        clr,
        status
            .and_then(|s| path_name(s.path))
            .unwrap_or_else(|| "-".into()),
        us(LatencyMetric::TickCompute),
        us(LatencyMetric::WakeLateness),
    )
}

/// Writes progress lines to stderr at the right pace.
#[derive(Debug)]
pub struct Progress {
    tty: bool,
    enabled: bool,
    last: Option<Instant>,
    drawn: bool,
}

impl Progress {
    /// Progress on stderr; `enabled == false` prints nothing.
    pub fn new(enabled: bool) -> Self {
        Self {
            tty: std::io::stderr().is_terminal(),
            enabled,
            last: None,
            drawn: false,
        }
    }

    /// Shows `text` if its period has passed (`make` is only called then).
    pub fn update(&mut self, make: impl FnOnce() -> String) {
        if !self.enabled {
            return;
        }
        let period = if self.tty { TTY_PERIOD } else { PLAIN_PERIOD };
        if self.last.is_some_and(|l| l.elapsed() < period) {
            return;
        }
        self.last = Some(Instant::now());
        let text = make();
        let mut err = std::io::stderr().lock();
        let _ = if self.tty {
            write!(err, "\r{text}\x1b[K")
        } else {
            writeln!(err, "{text}")
        };
        let _ = err.flush();
        self.drawn = true;
    }

    /// Shows `text` now, whatever the period (the final state).
    pub fn update_now(&mut self, make: impl FnOnce() -> String) {
        self.last = None;
        self.update(make);
    }

    /// Ends the in-place line (a newline on a terminal).
    pub fn finish(&mut self) {
        if self.enabled && self.tty && self.drawn {
            eprintln!();
        }
        self.drawn = false;
    }

    /// Prints a message on its own line, keeping the progress line intact.
    pub fn note(&mut self, text: &str) {
        self.finish();
        eprintln!("{text}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::LatencySummary;

    #[test]
    fn line_shows_phase_time_error_clearance_and_p99() {
        let mut s = DaemonStatus {
            phase: 2,
            path: 2,
            ..DaemonStatus::default()
        };
        s.latency[LatencyMetric::TickCompute as usize] = LatencySummary {
            p99_ns: 12_340,
            ..LatencySummary::default()
        };
        let mut g = GroundTruth::default();
        g.evaluation.flags = EVAL_ARM_KNOWN;
        g.evaluation.ee_position_error_mm = 45.26;
        g.evaluation.clearance_mm = 3.0;
        let l = line(7.3, Some(&s), Some(&g));
        assert!(l.starts_with("tracking"), "{l}");
        assert!(l.contains("t   7.30 s"), "{l}");
        assert!(l.contains("error   45.3 mm"), "{l}");
        assert!(
            l.contains("clearance      - mm"),
            "clearance not valid: {l}"
        );
        assert!(l.contains("path C2"), "{l}");
        assert!(l.contains("tick 12.3 us"), "{l}");
        let none = line(0.0, None, None);
        assert!(none.starts_with('-'), "{none}");
    }
}
