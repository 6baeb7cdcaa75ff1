//! The daemon's errors: each names what it was about.

use std::path::PathBuf;

use crate::config::ConfigError;
use crate::scenario::{PlantMismatch, ScenarioLoadError};
use crate::stats::StatsError;
use pursuit_rt::timing::TimingError;

/// Why the daemon could not start or finish cleanly.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The configuration was refused.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The scenario was refused.
    #[error(transparent)]
    Scenario(#[from] ScenarioLoadError),
    /// The service prefix was refused.
    #[error("service prefix: {0}")]
    Prefix(#[from] pursuit_interface::PrefixError),
    /// Setting up iceoryx2 failed.
    #[error("{what}: {source}")]
    Ipc {
        /// Which part (e.g. "control thread").
        what: &'static str,
        /// The interface error (names the node, service or file).
        source: pursuit_interface::InterfaceError,
    },
    /// Another daemon holds the prefix (one commander per arm).
    #[error(
        "a pursuitd is already running on prefix {prefix:?} ({}; it holds the service {service}): one daemon commands an arm. Stop it first (`pursuit stop --prefix {prefix}`) or choose another --prefix",
        pid.map_or_else(|| "pid unknown: its node is not listed yet".to_owned(), |p| format!("pid {p}"))
    )]
    AlreadyRunning {
        /// The prefix.
        prefix: String,
        /// The claim's service.
        service: String,
        /// The running daemon's process id, when its node is listed.
        pid: Option<u32>,
    },
    /// The control rate was refused.
    #[error("control rate: {0}")]
    Timing(#[from] TimingError),
    /// Setting up or writing the statistics failed.
    #[error("statistics: {0}")]
    Stats(#[from] StatsError),
    /// A thread could not be started.
    #[error("cannot start the {thread} thread: {source}")]
    Spawn {
        /// Thread name.
        thread: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// A thread panicked.
    #[error("the {thread} thread panicked")]
    Panicked {
        /// Thread name.
        thread: &'static str,
    },
    /// The statistics directory cannot be created or written; found at start, so
    /// that a run's statistics are not lost at its end.
    #[error(
        "statistics directory {}: {what}: {source} (choose a writable --stats-dir or stats_dir)",
        dir.display()
    )]
    StatsDir {
        /// The directory.
        dir: PathBuf,
        /// What failed ("cannot create it", "cannot write into it").
        what: &'static str,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The plant found cannot do the scenario's task (or cannot be modelled).
    #[error("plant refused: {0}")]
    PlantRefused(#[from] PlantMismatch),
    /// Writing a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl DaemonError {
    /// An iceoryx2 set-up error of `what`.
    pub fn ipc(what: &'static str, source: pursuit_interface::InterfaceError) -> Self {
        Self::Ipc { what, source }
    }
}
