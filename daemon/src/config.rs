//! `config/daemon.toml`: the daemon's settings, every key with its unit, unknown keys
//! refused, every value range-checked. Errors name the file, the key and the reason.
//!
//! | key | unit | default | range |
//! |---|---|---|---|
//! | `prefix` | | `"pursuit"` | 1-32 of `A-Z a-z 0-9 _ -` |
//! | `rate_hz` | Hz | 1000 | 100..=10000 |
//! | `planner_rate_hz` | Hz | 20 | 1..=1000 |
//! | `status_rate_hz` | Hz | 10 | 1..=100 |
//! | `plant_timeout_ms` | ms | 5 | 0.5..=10000 |
//! | `observation_stale_ms` | ms | 200 | 10..=60000 |
//! | `stats_dir` | path | none | |
//! | `iceoryx2_config` | path | none | |
//! | `rt.mlock` | | true | |
//! | `rt.fifo_priority` | | 80 | 1..=99 or `"none"` |
//! | `rt.cpus` | CPU numbers | `"auto"` | `"auto"`, `"none"` or a non-empty list, each < 1024 |
//! | `rt.process_cpus` | CPU numbers | `"auto"` | as `rt.cpus` |
//! | `rt.keep_awake` | | true | |
//! | `rt.timer_slack_ns` | ns | 1 | 1..=10000000 or `"default"` |
//!
//! `rt.cpus` pins the control thread; `"auto"` takes the last CPU the process may use
//! when it may use two or more. `rt.process_cpus` pins every other thread; `"auto"`
//! takes the CPUs the control thread does not use. `rt.keep_awake` runs a
//! `SCHED_IDLE` spinner on the control thread's CPUs (only when they are pinned);
//! see [`pursuit_rt::cpus`] for why.

use std::path::{Path, PathBuf};

use pursuit_rt::config::CpuChoice;
use pursuit_rt::config::{RtSection, RtSettings, TomlError};
use pursuit_rt::rt::RtConfig;
use serde::Deserialize;

/// The control rates the daemon accepts, Hz (shared with `pursuit run`).
pub use pursuit_rt::config::{DAEMON_MAX_RATE_HZ, DAEMON_MIN_RATE_HZ};

/// The file used when `--config` is not given, if it exists (relative to the current
/// directory: start the daemon from the repository root).
pub const DEFAULT_CONFIG_PATH: &str = "config/daemon.toml";

/// Why the configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read (missing, no permission).
    #[error("config file {}: cannot read it: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("config file {}: not valid TOML: {reason}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        reason: String,
    },
    /// A key is unknown, of the wrong type, or its value is out of range.
    #[error("config file {}: key `{key}`: {reason}", path.display())]
    Key {
        /// The file (`<defaults>` when no file was read).
        path: PathBuf,
        /// Dotted key, e.g. `rt.fifo_priority`.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A command-line override is out of range.
    #[error("command line {flag}: {reason}")]
    Flag {
        /// The flag, e.g. `--rate`.
        flag: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

/// The file as written (every key optional; defaults below).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaemonConfig {
    /// Service prefix shared with the plant, the scene and clients. Default `pursuit`.
    pub prefix: String,
    /// Control rate, Hz, 100..=10000. Default 1000.
    pub rate_hz: f64,
    /// Planner runs per second at most (also on every new observation), Hz. Default 20.
    pub planner_rate_hz: f64,
    /// Status messages per second, Hz (plus one on every phase or connection change).
    /// Default 10.
    pub status_rate_hz: f64,
    /// Plant-loss watchdog: no fresh joint state for this long means the plant is
    /// lost, ms. Default 5.
    pub plant_timeout_ms: f64,
    /// Observation-staleness budget: no object observation for this long and the arm
    /// holds, ms. Default 200.
    pub observation_stale_ms: f64,
    /// `[rt]`: real-time setup of the control thread, as written (missing keys take
    /// [`RtSettings::daemon`]).
    pub rt: RtSection,
    /// Directory for the statistics files written on exit; absent: none written.
    pub stats_dir: Option<PathBuf>,
    /// iceoryx2 config file (e.g. `config/iceoryx2.toml`); absent: iceoryx2's defaults.
    /// `global.prefix` is always overridden with `{prefix}_`.
    pub iceoryx2_config: Option<PathBuf>,
}

impl Default for DaemonConfig {
    fn default() -> Self {
        Self {
            prefix: pursuit_interface::DEFAULT_PREFIX.to_owned(),
            rate_hz: 1000.0,
            planner_rate_hz: 20.0,
            status_rate_hz: 10.0,
            plant_timeout_ms: 5.0,
            observation_stale_ms: 200.0,
            rt: RtSection::default(),
            stats_dir: None,
            iceoryx2_config: None,
        }
    }
}

/// The checked settings the daemon runs with.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The file read, if any.
    pub source: Option<PathBuf>,
    /// Service prefix.
    pub prefix: String,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Planner rate, Hz.
    pub planner_rate_hz: f64,
    /// Status rate, Hz.
    pub status_rate_hz: f64,
    /// Plant-loss watchdog, ns.
    pub plant_timeout_ns: u64,
    /// Observation-staleness budget, ns.
    pub observation_stale_ns: u64,
    /// Real-time setup of the control thread (`cpus` is filled in at start-up from
    /// [`Settings::cpus`]).
    pub rt: RtConfig,
    /// `rt.cpus` as written, resolved at start-up.
    pub cpus: CpuChoice,
    /// `rt.process_cpus` as written, resolved at start-up.
    pub process_cpus: CpuChoice,
    /// `rt.keep_awake`.
    pub keep_awake: bool,
    /// Statistics directory.
    pub stats_dir: Option<PathBuf>,
    /// iceoryx2 config file.
    pub iceoryx2_config: Option<PathBuf>,
}

/// Command-line values that override the file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `--prefix`.
    pub prefix: Option<String>,
    /// `--rate`, Hz.
    pub rate_hz: Option<f64>,
    /// `--stats-dir`.
    pub stats_dir: Option<PathBuf>,
}

fn range(v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} {unit} is outside {lo}..={hi} {unit}"))
    }
}

fn ms_to_ns(ms: f64) -> u64 {
    (ms * 1e6).round() as u64
}

impl DaemonConfig {
    /// Parses `text` (the content of `path`, used in messages).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| {
            let located = TomlError::of(text, &e);
            match located.key {
                Some(key) => ConfigError::Key {
                    path: path.to_path_buf(),
                    key,
                    reason: located.message,
                },
                None => ConfigError::Syntax {
                    path: path.to_path_buf(),
                    reason: located.full,
                },
            }
        })
    }

    /// Reads and parses `path`.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Applies `over`, checks every value and converts to [`Settings`]; `source` is
    /// the file the values came from (for messages).
    pub fn settings(
        &self,
        source: Option<&Path>,
        over: &Overrides,
    ) -> Result<Settings, ConfigError> {
        let path = source.map_or_else(|| PathBuf::from("<defaults>"), Path::to_path_buf);
        let key = |key: &str, reason: String| ConfigError::Key {
            path: path.clone(),
            key: key.to_owned(),
            reason,
        };
        let prefix = match &over.prefix {
            Some(p) => {
                pursuit_interface::ServiceNames::new(p).map_err(|e| ConfigError::Flag {
                    flag: "--prefix",
                    reason: e.to_string(),
                })?;
                p.clone()
            }
            None => {
                pursuit_interface::ServiceNames::new(&self.prefix)
                    .map_err(|e| key("prefix", e.to_string()))?;
                self.prefix.clone()
            }
        };
        let rate_hz = match over.rate_hz {
            Some(r) => {
                range(r, DAEMON_MIN_RATE_HZ, DAEMON_MAX_RATE_HZ, "Hz").map_err(|reason| {
                    ConfigError::Flag {
                        flag: "--rate",
                        reason,
                    }
                })?
            }
            None => range(self.rate_hz, DAEMON_MIN_RATE_HZ, DAEMON_MAX_RATE_HZ, "Hz")
                .map_err(|r| key("rate_hz", r))?,
        };
        let planner_rate_hz = range(self.planner_rate_hz, 1.0, 1000.0, "Hz")
            .map_err(|r| key("planner_rate_hz", r))?;
        let status_rate_hz =
            range(self.status_rate_hz, 1.0, 100.0, "Hz").map_err(|r| key("status_rate_hz", r))?;
        let plant_timeout_ms = range(self.plant_timeout_ms, 0.5, 10_000.0, "ms")
            .map_err(|r| key("plant_timeout_ms", r))?;
        let observation_stale_ms = range(self.observation_stale_ms, 10.0, 60_000.0, "ms")
            .map_err(|r| key("observation_stale_ms", r))?;
        let rt = self
            .rt
            .resolve(RtSettings::daemon())
            .map_err(|e| ConfigError::Key {
                path: path.clone(),
                key: e.key,
                reason: e.reason,
            })?;
        Ok(Settings {
            source: source.map(Path::to_path_buf),
            prefix,
            rate_hz,
            planner_rate_hz,
            status_rate_hz,
            plant_timeout_ns: ms_to_ns(plant_timeout_ms),
            observation_stale_ns: ms_to_ns(observation_stale_ms),
            rt: rt.thread_config(None),
            cpus: rt.cpus.clone(),
            process_cpus: rt.process_cpus.clone(),
            keep_awake: rt.keep_awake,
            stats_dir: over.stats_dir.clone().or_else(|| self.stats_dir.clone()),
            iceoryx2_config: self.iceoryx2_config.clone(),
        })
    }
}

/// Loads the settings: `explicit` (an error if it cannot be read), else
/// [`DEFAULT_CONFIG_PATH`] if it exists, else the defaults; then applies `over`.
pub fn load_settings(explicit: Option<&Path>, over: &Overrides) -> Result<Settings, ConfigError> {
    let path = pursuit_rt::source::config_file(explicit, Path::new(DEFAULT_CONFIG_PATH));
    let cfg = match path {
        Some(p) => DaemonConfig::load(p)?,
        None => DaemonConfig::default(),
    };
    cfg.settings(path, over)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Settings, ConfigError> {
        let p = Path::new("test.toml");
        DaemonConfig::from_toml(text, p)?.settings(Some(p), &Overrides::default())
    }

    fn key_error(text: &str) -> (String, String) {
        match parse(text) {
            Err(ConfigError::Key { key, reason, .. }) => (key, reason),
            other => panic!("{text:?}: expected a key error, got {other:?}"),
        }
    }

    #[test]
    fn empty_file_gives_the_documented_defaults() {
        let s = parse("").expect("defaults");
        assert_eq!(s.prefix, "pursuit");
        assert_eq!(s.rate_hz, 1000.0);
        assert_eq!(s.planner_rate_hz, 20.0);
        assert_eq!(s.status_rate_hz, 10.0);
        assert_eq!(s.plant_timeout_ns, 5_000_000);
        assert_eq!(s.observation_stale_ns, 200_000_000);
        assert_eq!(s.rt, RtConfig::default());
        assert_eq!(s.cpus, CpuChoice::Auto);
        assert_eq!(s.process_cpus, CpuChoice::Auto);
        assert!(s.keep_awake);
        assert_eq!(s.stats_dir, None);
    }

    #[test]
    fn the_shipped_file_parses_and_matches_the_defaults() {
        let text = include_str!("../../config/daemon.toml");
        let s = parse(text).expect("config/daemon.toml");
        let mut d = parse("").expect("defaults");
        d.source = s.source.clone();
        assert_eq!(s, d);
    }

    #[test]
    fn every_key_is_read() {
        let s = parse(
            "prefix = \"x-1\"\nrate_hz = 2000\nplanner_rate_hz = 5.0\nstatus_rate_hz = 20\n\
             plant_timeout_ms = 7.5\nobservation_stale_ms = 100\nstats_dir = \"s\"\n\
             iceoryx2_config = \"i.toml\"\n[rt]\nmlock = false\nfifo_priority = \"none\"\n\
             cpus = [1]\nprocess_cpus = \"none\"\nkeep_awake = false\n\
             timer_slack_ns = \"default\"\n",
        )
        .expect("valid");
        assert_eq!(s.prefix, "x-1");
        assert_eq!(s.rate_hz, 2000.0);
        assert_eq!(s.planner_rate_hz, 5.0);
        assert_eq!(s.status_rate_hz, 20.0);
        assert_eq!(s.plant_timeout_ns, 7_500_000);
        assert_eq!(s.observation_stale_ns, 100_000_000);
        assert_eq!(s.stats_dir, Some(PathBuf::from("s")));
        assert_eq!(s.iceoryx2_config, Some(PathBuf::from("i.toml")));
        assert_eq!(
            s.rt,
            RtConfig {
                mlock: false,
                fifo_priority: None,
                cpus: None,
                timer_slack_ns: None
            }
        );
        assert_eq!(s.cpus, CpuChoice::List(vec![1]));
        assert_eq!(s.process_cpus, CpuChoice::None);
        assert!(!s.keep_awake);
    }

    #[test]
    fn unknown_keys_are_named_with_their_table() {
        let (k, r) = key_error("rate_hz = 1000\nrate = 5\n");
        assert_eq!(k, "rate");
        assert!(r.contains("unknown field"), "{r}");
        let (k, r) = key_error("[rt]\nmlock = true\npriority = 5\n");
        assert_eq!(k, "rt.priority");
        assert!(r.contains("unknown field"), "{r}");
    }

    #[test]
    fn wrong_types_are_named() {
        let (k, r) = key_error("rate_hz = \"fast\"\n");
        assert_eq!(k, "rate_hz");
        assert!(r.contains("invalid type"), "{r}");
        let (k, _) = key_error("[rt]\nfifo_priority = \"high\"\n");
        assert_eq!(k, "rt.fifo_priority");
        let (k, _) = key_error("[rt]\nmlock = 1\n");
        assert_eq!(k, "rt.mlock");
    }

    #[test]
    fn out_of_range_values_are_named_with_the_range() {
        for (text, want) in [
            ("rate_hz = 50", "rate_hz"),
            ("rate_hz = 20000", "rate_hz"),
            ("rate_hz = nan", "rate_hz"),
            ("planner_rate_hz = 0", "planner_rate_hz"),
            ("status_rate_hz = 1000", "status_rate_hz"),
            ("plant_timeout_ms = 0.1", "plant_timeout_ms"),
            ("observation_stale_ms = -5", "observation_stale_ms"),
            ("prefix = \"a/b\"", "prefix"),
            ("[rt]\nfifo_priority = 0", "rt.fifo_priority"),
            ("[rt]\nfifo_priority = 100", "rt.fifo_priority"),
            ("[rt]\ncpus = []", "rt.cpus"),
            ("[rt]\ncpus = [5000]", "rt.cpus"),
            ("[rt]\ntimer_slack_ns = 0", "rt.timer_slack_ns"),
        ] {
            let (k, r) = key_error(text);
            assert_eq!(k, want, "{text}: {r}");
        }
        let (_, r) = key_error("rate_hz = 50");
        assert!(
            r.contains("50") && r.contains("100") && r.contains("10000"),
            "{r}"
        );
    }

    #[test]
    fn overrides_win_and_are_checked() {
        let cfg = DaemonConfig::default();
        let over = Overrides {
            prefix: Some("other".into()),
            rate_hz: Some(500.0),
            stats_dir: Some("d".into()),
        };
        let s = cfg.settings(None, &over).expect("valid overrides");
        assert_eq!((s.prefix.as_str(), s.rate_hz), ("other", 500.0));
        assert_eq!(s.stats_dir, Some(PathBuf::from("d")));
        let bad = Overrides {
            rate_hz: Some(99.0),
            ..Overrides::default()
        };
        assert!(matches!(
            cfg.settings(None, &bad),
            Err(ConfigError::Flag { flag: "--rate", .. })
        ));
    }

    #[test]
    fn a_missing_explicit_file_is_an_error_naming_it() {
        let p = Path::new("/nonexistent/pursuitd.toml");
        let e = load_settings(Some(p), &Overrides::default()).expect_err("missing");
        let msg = e.to_string();
        assert!(msg.contains("/nonexistent/pursuitd.toml"), "{msg}");
        assert!(matches!(e, ConfigError::Read { .. }));
    }

    #[test]
    fn syntax_errors_name_the_file() {
        let e = parse("rate_hz = = 3").expect_err("bad toml");
        assert!(e.to_string().contains("test.toml"), "{e}");
    }
}
