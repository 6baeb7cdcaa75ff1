//! # pursuit-interface
//!
//! The shared-memory contract between the Pursuit daemon, a plant (the arm), a scene
//! (object and obstacle sensing) and clients: `#[repr(C)]` message types, their
//! iceoryx2 service names, the protocol version, and validation of every incoming
//! message. `docs/interface.md` specifies the same byte by byte for plants written in
//! other languages.
//!
//! | module | direction | message | service |
//! |---|---|---|---|
//! | [`plant_to_daemon`] | plant → daemon | [`JointState`] (544 B) | `{prefix}/joint_state` |
//! | [`daemon_to_plant`] | daemon → plant | [`JointCommand`] (224 B) | `{prefix}/joint_command` |
//! | [`scene_to_daemon`] | scene → daemon | [`Observation`] (1080 B) | `{prefix}/observation` |
//! | [`scene_to_client`] | scene → client | [`GroundTruth`] (1696 B) | `{prefix}/ground_truth` |
//! | [`daemon_to_client`] | daemon → client | [`DaemonStatus`] (696 B) | `{prefix}/status` |
//! | [`client_to_daemon`] | client → daemon | [`ControlRequest`] (32 B) | `{prefix}/control` |
//! | [`plant_description`] | plant → daemon | [`PlantDescription`] (448 B) | `{prefix}/plant_description` |
//!
//! Beside the messages, [`summary`] is the daemon's run summary file (`summary.json`,
//! serde), read by clients.
//!
//! Every message starts with a [`Header`]. Messages hold only integers, floats and
//! fixed arrays of them (no `bool`, no Rust enum), so every bit pattern a peer writes
//! is a valid value and validation can refuse it safely.
//!
//! Receiving: [`transport::LatestSubscriber::latest`] → `validate(now_ns, ..)` →
//! [`SequenceTracker::accept`]; count a refusal with [`Rejection::reason`].
//!
//! Units: mm, rad, s; time stamps are `CLOCK_MONOTONIC` nanoseconds.

/// Pins a shared-memory type's layout at compile time: `$name` is its documented
/// size in bytes, the type is 8-byte aligned, and `fields` spells the size out field
/// by field (so there is no padding).
macro_rules! pin_layout {
    ($(#[$doc:meta])* $name:ident: $t:ty = $size:expr, fields $sum:expr) => {
        $(#[$doc])*
        pub const $name: usize = $size;
        const _: () = assert!(size_of::<$t>() == $name);
        const _: () = assert!(align_of::<$t>() == 8);
        const _: () = assert!($name == $sum);
    };
}

pub mod cleanup;
pub mod client_to_daemon;
pub mod daemon_to_client;
pub mod daemon_to_plant;
pub mod header;
pub mod message;
pub mod names;
pub mod plant_description;
pub mod plant_to_daemon;
pub mod reject;
pub mod scene_to_client;
pub mod scene_to_daemon;
pub mod sequence;
pub mod summary;
pub mod transport;
pub mod validate;
mod wire;

pub use client_to_daemon::{ControlCommand, ControlRequest};
pub use daemon_to_client::{DaemonStatus, LatencyMetric, LatencySummary, Phase};
pub use daemon_to_plant::{JointCommand, ValidJointCommand};
pub use header::{Header, PROTOCOL_VERSION};
pub use message::{MAX_JOINTS, MAX_OBSERVED_OBSTACLES, Message, bits};
pub use names::{DEFAULT_PREFIX, PrefixError, ServiceNames, Topic};
pub use plant_description::{PlantDescription, ValidPlantDescription};
pub use plant_to_daemon::{CommandEcho, JointLimit, JointState, ValidJointState};
pub use reject::{RejectReason, Rejection};
pub use scene_to_client::{Evaluation, GroundTruth, TrueObstacle};
pub use scene_to_daemon::{Observation, ObservedObstacle, ValidObservation, ValidObstacle};
pub use sequence::{SequenceStep, SequenceTracker};
pub use summary::{DaemonSummary, SUMMARY_FILE};
pub use transport::{
    InterfaceError, LatestPublisher, LatestSubscriber, Received, iceoryx2_config, open_node,
    open_service, publisher, subscriber,
};
pub use validate::ValidationParams;
