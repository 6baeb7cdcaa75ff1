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
