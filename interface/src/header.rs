//! The header every message starts with.

use iceoryx2::prelude::ZeroCopySend;

use crate::wire::Reader;

/// Wire protocol version; every header carries it and receivers refuse any other.
/// Any change of a message layout, meaning or type name increments it. Version 2
/// added the plant's description (`PlantDescription`, `{prefix}/plant_description`)
/// and `DaemonStatus::path_changes`, `blocked_ns` and `STATUS_BLOCKED`.
pub const PROTOCOL_VERSION: u32 = 2;

/// The first 24 bytes of every message.
///
/// | offset | size | type | field |
/// |---|---|---|---|
/// | 0 | 4 | u32 | `protocol_version` |
/// | 4 | 4 | u32 | `source_id` |
/// | 8 | 8 | u64 | `sequence` |
/// | 16 | 8 | u64 | `stamp_ns` |
///
/// No padding: the two `u32` fill the first 8-byte word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::Header")]
pub struct Header {
    /// [`PROTOCOL_VERSION`] of the sender's build. A receiver refuses any other value.
    pub protocol_version: u32,
    /// Identifies the publishing instance. Should differ between runs (the process id
    /// is a good choice), so a restarted publisher is recognised as a new source and
    /// its sequence numbers are not compared with its predecessor's.
    pub source_id: u32,
    /// Strictly increasing per `source_id`, starting anywhere (commands start at 1,
    /// since `JointState::last_command_sequence == 0` means "none yet").
    pub sequence: u64,
    /// `CLOCK_MONOTONIC` at the source when the content was sampled, ns.
    pub stamp_ns: u64,
}

pin_layout!(
    /// Size of [`Header`] in bytes.
    HEADER_SIZE: Header = 24, fields 4 + 4 + 8 + 8
);

impl Header {
    /// A header of the current protocol version.
    pub const fn new(source_id: u32, sequence: u64, stamp_ns: u64) -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION,
            source_id,
            sequence,
            stamp_ns,
        }
    }

    pub(crate) fn read(r: &mut Reader<'_>) -> Self {
        Self {
            protocol_version: r.u32(),
            source_id: r.u32(),
            sequence: r.u64(),
            stamp_ns: r.u64(),
        }
    }
}

impl Default for Header {
    /// Current protocol version, everything else 0.
    fn default() -> Self {
        Self::new(0, 0, 0)
    }
}
