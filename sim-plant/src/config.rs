//! `config/plant.toml`: the plant's own settings (the scenario file gives the true arm
//! and the scene). Every key is optional; unknown keys, wrong types and out-of-range
//! values are refused with the file, the key and the reason.

use std::path::{Path, PathBuf};

use pursuit_interface::ServiceNames;
use pursuit_rt::config::{KeyError, RtSection, RtSettings, TomlError};
use serde::Deserialize;

/// The file used when `--config` is not given, relative to the working directory.
pub const DEFAULT_PATH: &str = "config/plant.toml";

/// Lowest arm rate accepted, Hz.
pub const ARM_MIN_RATE_HZ: f64 = 100.0;
/// Highest arm rate accepted, Hz.
pub const ARM_MAX_RATE_HZ: f64 = 10_000.0;
/// Longest transport delay accepted, ms.
pub const MAX_TRANSPORT_DELAY_MS: f64 = 200.0;

/// Why the configuration was refused. Every variant names the file (or the command-line
/// flag) it is about.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// An explicitly given config file does not exist.
    #[error("{path}: no such config file")]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not TOML, a wrong type or an unknown key; toml's message names the key, the line
    /// and the column.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// toml's message.
        message: String,
    },
    /// A value outside its range.
    #[error("{path}: key `{key}`: {reason}")]
    Invalid {
        /// The file, `<defaults>` or the command-line flag.
        path: String,
        /// Dotted key, e.g. `arm.rate_hz`.
        key: String,
        /// What is wrong, with the numbers.
        reason: String,
    },
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// Service prefix (iceoryx2 prefix `{prefix}_`). Default `pursuit`; `--prefix`
    /// overrides it.
    pub prefix: String,
    /// iceoryx2 config file (relative to the working directory); `None`: iceoryx2's
    /// defaults. Its `global.prefix` is overridden with `{prefix}_` either way.
    pub iceoryx2_config: Option<PathBuf>,
    /// `[arm]`
    pub arm: ArmConfig,
    /// `[scene]`
    pub scene: SceneConfig,
    /// `[rt]`: real-time setup of the arm thread, as written (the table every
    /// process shares, [`pursuit_rt::config`]; missing keys take
    /// [`RtSettings::plant`]). [`PlantConfig::rt_settings`] resolves it.
    pub rt: RtSection,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            prefix: pursuit_interface::DEFAULT_PREFIX.to_owned(),
            iceoryx2_config: None,
            arm: ArmConfig::default(),
            scene: SceneConfig::default(),
            rt: RtSection::default(),
        }
    }
}

/// `[arm]`: how the simulated arm runs. Its geometry and limits come from the scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmConfig {
    /// Integration and joint-state rate, Hz, 100..=10000. Default 1000.
    pub rate_hz: f64,
    /// Command watchdog, ms: with no valid command stamped within this long, the arm
    /// holds at zero velocity. 1..=1000 and at least two arm periods. Default 10.
    pub watchdog_ms: f64,
    /// First-order actuator lag time constant, ms, 0..=1000; 0 = ideal actuator (a
    /// permitted target is reached within the period). Default 0.
    pub lag_time_constant_ms: f64,
    /// Transport delay between receiving a command and applying it, ms, 0..=200.
    /// Default 0.
    pub transport_delay_ms: f64,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            watchdog_ms: 10.0,
            lag_time_constant_ms: 0.0,
            transport_delay_ms: 0.0,
        }
    }
}

/// `[scene]`
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// Observation (and ground-truth) rate, Hz, 1..=1000; `None`: the scenario's
    /// `sensor.rate_hz` (50 in every built-in scenario).
    pub rate_hz: Option<f64>,
}

fn range(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), KeyError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(KeyError::new(key, format!("{v} is outside [{lo}, {hi}]")))
    }
}

impl PlantConfig {
    /// Parses and checks `text`; `origin` names it in errors (the file path).
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let c: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_owned(),
            message: TomlError::of(text, &e).to_string(),
        })?;
        c.check(origin)?;
        Ok(c)
    }

    /// Loads `explicit` (which must exist), else [`DEFAULT_PATH`] if it exists, else
    /// the defaults. Returns the file used, if any.
    pub fn load(explicit: Option<&Path>) -> Result<(Self, Option<PathBuf>), ConfigError> {
        let path = match pursuit_rt::source::config_file(explicit, Path::new(DEFAULT_PATH)) {
            Some(p) if !p.exists() => {
                return Err(ConfigError::Missing {
                    path: p.to_path_buf(),
                });
            }
            Some(p) => p.to_path_buf(),
            None => {
                let c = Self::default();
                c.check("<defaults>")?;
                return Ok((c, None));
            }
        };
        let text = std::fs::read_to_string(&path).map_err(|source| ConfigError::Read {
            path: path.clone(),
            source,
        })?;
        let c = Self::from_toml(&text, &path.display().to_string())?;
        Ok((c, Some(path)))
    }

    /// Checks every value's range; `origin` names the file in errors.
    pub fn check(&self, origin: &str) -> Result<(), ConfigError> {
        self.check_ranges().map_err(|e| ConfigError::Invalid {
            path: origin.to_owned(),
            key: e.key,
            reason: e.reason,
        })
    }

    fn check_ranges(&self) -> Result<(), KeyError> {
        ServiceNames::new(&self.prefix).map_err(|e| KeyError::new("prefix", e.to_string()))?;
        let a = &self.arm;
        range("arm.rate_hz", a.rate_hz, ARM_MIN_RATE_HZ, ARM_MAX_RATE_HZ)?;
        range("arm.watchdog_ms", a.watchdog_ms, 1.0, 1000.0)?;
        let period_ms = 1000.0 / a.rate_hz;
        if a.watchdog_ms < 2.0 * period_ms {
            return Err(KeyError::new(
                "arm.watchdog_ms",
                format!(
                    "{} is shorter than two arm periods (2 x {period_ms} ms at {} Hz)",
                    a.watchdog_ms, a.rate_hz
                ),
            ));
        }
        range(
            "arm.lag_time_constant_ms",
            a.lag_time_constant_ms,
            0.0,
            1000.0,
        )?;
        range(
            "arm.transport_delay_ms",
            a.transport_delay_ms,
            0.0,
            MAX_TRANSPORT_DELAY_MS,
        )?;
        if let Some(r) = self.scene.rate_hz {
            range("scene.rate_hz", r, 1.0, 1000.0)?;
        }
        self.rt.resolve(RtSettings::plant())?;
        if let Some(f) = &self.iceoryx2_config
            && f.as_os_str().is_empty()
        {
            return Err(KeyError::new(
                "iceoryx2_config",
                "is empty; leave it out for the defaults",
            ));
        }
        Ok(())
    }

    /// The `[rt]` settings: what the file says, [`RtSettings::plant`] for the rest.
    /// Checked when the file was read ([`PlantConfig::check`]).
    pub fn rt_settings(&self) -> RtSettings {
        self.rt
            .resolve(RtSettings::plant())
            .unwrap_or_else(|_| RtSettings::plant())
    }

    /// Replaces the prefix (from `--prefix`) and checks it.
    pub fn set_prefix(&mut self, prefix: &str) -> Result<(), ConfigError> {
        ServiceNames::new(prefix).map_err(|e| ConfigError::Invalid {
            path: "--prefix".into(),
            key: "prefix".into(),
            reason: e.to_string(),
        })?;
        self.prefix = prefix.to_owned();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        PlantConfig::from_toml(text, "x.toml")
            .expect_err("must be refused")
            .to_string()
    }

    #[test]
    fn empty_file_gives_the_defaults() {
        let c = PlantConfig::from_toml("", "x.toml").expect("empty is fine");
        assert_eq!(c, PlantConfig::default());
        assert_eq!(c.arm.rate_hz, 1000.0);
        assert_eq!(c.arm.watchdog_ms, 10.0);
    }

    #[test]
    fn shipped_file_parses() {
        let text = include_str!("../../config/plant.toml");
        let c = PlantConfig::from_toml(text, "config/plant.toml").expect("shipped config");
        assert_eq!(c.prefix, "pursuit");
        assert_eq!(c.arm, ArmConfig::default());
    }

    #[test]
    fn refusals_name_the_key_and_the_reason() {
        assert_eq!(
            err("[arm]\nrate_hz = 0"),
            "x.toml: key `arm.rate_hz`: 0 is outside [100, 10000]"
        );
        assert!(err("[arm]\nwatchdog_ms = 2\nrate_hz = 500").contains("two arm periods"));
        assert!(err("[arm]\ntransport_delay_ms = -1").contains("arm.transport_delay_ms"));
        assert!(err("[scene]\nrate_hz = 5000").contains("scene.rate_hz"));
        assert!(err("[rt]\nfifo_priority = 0").contains("rt.fifo_priority"));
        assert!(err("[rt]\ncpus = []").contains("rt.cpus"));
        assert!(err("prefix = \"a/b\"").contains("key `prefix`"));
        let unknown = err("[arm]\nrat_hz = 5");
        assert!(
            unknown.contains("rat_hz") && unknown.contains("unknown field"),
            "{unknown}"
        );
        let ty = err("[arm]\nrate_hz = \"fast\"");
        assert!(
            ty.contains("rate_hz") && ty.contains("invalid type"),
            "{ty}"
        );
    }

    #[test]
    fn rt_section_maps_to_the_daemon_config() {
        let c = PlantConfig::from_toml("[rt]\nmlock = true\ntimer_slack_ns = \"default\"", "x")
            .expect("valid");
        let r = c.rt_settings().thread_config(None);
        assert!(r.mlock);
        assert_eq!(r.timer_slack_ns, None);
        assert_eq!(r.fifo_priority, None);
    }
}
