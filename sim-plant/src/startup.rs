//! What the halves report to [`crate::run`] at start-up, and why a run fails: the
//! words both halves and the run share (so neither half imports the run).

use pursuit_core::arm::ArmError;
use pursuit_interface::{PrefixError, transport};
use pursuit_plant::PlantError;
use pursuit_rt::rt::RtReport;
use pursuit_rt::timing::TimingError;

use crate::arm::ArmParamsError;
use crate::scene::SceneError;

/// Why the plant could not run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// `--no-arm` and `--no-scene` together.
    #[error("both halves are switched off (--no-arm and --no-scene): nothing to run")]
    NothingToRun,
    /// The prefix was refused.
    #[error(transparent)]
    Prefix(#[from] PrefixError),
    /// iceoryx2 config, node, service or port.
    #[error("{half}: {source}")]
    Interface {
        /// `arm`, `scene` or `config`.
        half: &'static str,
        /// What failed.
        source: transport::InterfaceError,
    },
    /// The arm from the scenario.
    #[error("arm: {0}")]
    ArmParams(#[from] ArmParamsError),
    /// The scene from the scenario.
    #[error("scene: {0}")]
    Scene(#[from] SceneError),
    /// The true arm for the evaluation.
    #[error("scene: true arm: {0}")]
    TrueArm(ArmError),
    /// The arm's plant loop could not start.
    #[error("arm: {0}")]
    Plant(PlantError),
    /// A rate the periodic sleeper refused.
    #[error("{half}: {source}")]
    Rate {
        /// `arm` or `scene`.
        half: &'static str,
        /// What was refused.
        source: TimingError,
    },
    /// A thread could not start or panicked.
    #[error("{half} thread: {reason}")]
    Thread {
        /// `arm` or `scene`.
        half: &'static str,
        /// What happened.
        reason: String,
    },
}

/// A half's start-up report.
#[derive(Debug, Clone)]
pub enum Ready {
    /// The arm half runs; its thread's real-time setup.
    Arm {
        /// What `rt::apply` achieved.
        rt: RtReport,
    },
    /// The scene half runs.
    Scene {
        /// Scene time 0, `CLOCK_MONOTONIC` ns.
        start_ns: u64,
    },
}
