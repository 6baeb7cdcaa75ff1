//! The command line of `pursuitd`.

use std::path::PathBuf;
use std::time::Duration;

use clap::Parser;

use crate::config::{ConfigError, Overrides};

/// pursuitd: the Pursuit real-time control daemon. Started with no arguments from the
/// repository root it reads `config/daemon.toml` (if present), runs the `fig12`
/// algorithm at 1 kHz under the prefix `pursuit`, and stops cleanly on Ctrl-C or
/// SIGTERM.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "pursuitd", version, about, long_about = None, allow_negative_numbers = true)]
pub struct Args {
    /// Daemon config file [default: config/daemon.toml if present, else built-in defaults].
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Scenario whose algorithm parameters to use (arm lengths and model, limits,
    /// controller, planner, grasp): a built-in name or a TOML file.
    #[arg(long, value_name = "NAME|FILE", default_value = pursuit_core::scenario::builtin::DEFAULT)]
    pub scenario: String,
    /// Service prefix (overrides the config's `prefix`).
    #[arg(long, value_name = "P")]
    pub prefix: Option<String>,
    /// Control rate, Hz, 100..=10000 (overrides the config's `rate_hz`).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Write the statistics here on exit (overrides the config's `stats_dir`).
    #[arg(long, value_name = "DIR")]
    pub stats_dir: Option<PathBuf>,
    /// Stop after this many seconds [default: run until stopped].
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Override a scenario key by its dotted path (`planner.replan=false`), parsed as
    /// TOML and validated like the file; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl Args {
    /// The values that override the config file.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            prefix: self.prefix.clone(),
            rate_hz: self.rate,
            stats_dir: self.stats_dir.clone(),
        }
    }

    /// `--duration` as a duration, checked (finite, > 0, at most a year).
    pub fn duration(&self) -> Result<Option<Duration>, ConfigError> {
        match self.duration {
            None => Ok(None),
            Some(s) if s.is_finite() && s > 0.0 && s <= 3.2e7 => {
                Ok(Some(Duration::from_secs_f64(s)))
            }
            Some(s) => Err(ConfigError::Flag {
                flag: "--duration",
                reason: format!("{s} s must be finite, > 0 and at most 3.2e7"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_arguments_give_the_defaults() {
        let a = Args::try_parse_from(["pursuitd"]).expect("no args");
        assert_eq!(a.scenario, "fig12");
        assert_eq!(
            (a.config, a.prefix, a.rate, a.stats_dir),
            (None, None, None, None)
        );
        assert_eq!(a.duration, None);
    }

    #[test]
    fn every_flag_is_read_and_duration_is_checked() {
        let a = Args::try_parse_from([
            "pursuitd",
            "--config",
            "c.toml",
            "--scenario",
            "fig3",
            "--prefix",
            "p",
            "--rate",
            "500",
            "--stats-dir",
            "d",
            "--duration",
            "2.5",
        ])
        .expect("all flags");
        assert_eq!(a.config, Some(PathBuf::from("c.toml")));
        assert_eq!(a.scenario, "fig3");
        let o = a.overrides();
        assert_eq!(o.prefix.as_deref(), Some("p"));
        assert_eq!(o.rate_hz, Some(500.0));
        assert_eq!(o.stats_dir, Some(PathBuf::from("d")));
        assert_eq!(a.duration().expect("ok"), Some(Duration::from_millis(2500)));
        let bad = Args::try_parse_from(["pursuitd", "--duration=-1"]).expect("parses");
        assert!(bad.duration().is_err());
        assert!(Args::try_parse_from(["pursuitd", "--rate", "fast"]).is_err());
    }
}
