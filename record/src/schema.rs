//! The recorded channels' schemas, derived from the interface's message types in one
//! place: one [`wire_message!`] table per `#[repr(C)]` type of `pursuit-interface`.
//!
//! A recorded message is its exact bytes from shared memory (native byte order,
//! little-endian on every platform Pursuit runs on, no padding). Those bytes are, field
//! for field, the ROS 1 serialization of a message definition with the same fields:
//! ROS 1 writes fixed-size arrays of fixed-size types without a length and without
//! padding, little-endian. So each channel carries the schema encoding `ros1msg` and
//! the message encoding `ros1`, which Foxglove, `mcap cat` and the Python
//! `mcap-ros1-support` decoder read without our code, and replay publishes the bytes
//! it read.
//!
//! Each table lists the fields of one type in declaration order. It generates:
//! - the ROS 1 definition ([`MessageSchema::ros1_text`]),
//! - the byte offsets of every time-stamp field (`stamp` below), so that replay can
//!   restamp a message without knowing its type ([`MessageSchema::stamp_offsets`]),
//! - the encoder ([`Wire::put`]), field by field, with no `unsafe`.
//!
//! [`MessageSchema::check_layout`] (run by the tests and at start-up) checks that the
//! fields tile the type exactly: a field added to an interface type and not here makes
//! the sizes differ, a field listed in the wrong order makes an offset differ. Adding a
//! field is therefore one line in its table.

use pursuit_interface::{
    ControlRequest, DaemonStatus, Evaluation, GroundTruth, Header, JointCommand, JointState,
    LatencySummary, Observation, ObservedObstacle, PlantDescription, Topic, TrueObstacle,
};

#[cfg(target_endian = "big")]
compile_error!("recorded bytes are the ROS 1 (little-endian) encoding only on little-endian hosts");

/// Schema encoding of every recorded service channel.
pub const SCHEMA_ENCODING: &str = "ros1msg";
/// Message encoding of every recorded service channel.
pub const MESSAGE_ENCODING: &str = "ros1";

/// The ROS 1 type of one field (arrays hold one of these `count` times).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Base {
    /// `uint8`.
    U8,
    /// `uint32`.
    U32,
    /// `uint64`.
    U64,
    /// `uint64` holding `CLOCK_MONOTONIC` ns (restamped on replay when non-zero).
    Stamp,
    /// `float64`.
    F64,
    /// A nested message.
    Message(MessageSchema),
}

impl Base {
    /// Size of one element, bytes.
    pub fn size(&self) -> usize {
        match self {
            Self::U8 => 1,
            Self::U32 => 4,
            Self::U64 | Self::Stamp | Self::F64 => 8,
            Self::Message(m) => m.size,
        }
    }

    fn ros1_name(&self) -> &str {
        match self {
            Self::U8 => "uint8",
            Self::U32 => "uint32",
            Self::U64 | Self::Stamp => "uint64",
            Self::F64 => "float64",
            Self::Message(m) => &m.name,
        }
    }
}

/// The type of one field: `count` elements of `base` (`count` 1 is a scalar).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldType {
    /// Element type.
    pub base: Base,
    /// Elements; 1 for a scalar.
    pub count: usize,
    /// Whether it is written as an array (`T[count]`), even when `count` is 1.
    pub array: bool,
}

/// One field of a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Field name, as in the Rust type and `docs/interface.md`.
    pub name: &'static str,
    /// Byte offset in the message.
    pub offset: usize,
    /// Its type.
    pub ty: FieldType,
}

/// The schema of one message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MessageSchema {
    /// ROS 1 type name, `pursuit/<Type>`.
    pub name: String,
    /// `size_of` the Rust type, bytes.
    pub size: usize,
    /// Fields in order.
    pub fields: Vec<Field>,
}

/// How a table disagrees with its type's layout.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LayoutError {
    /// A field does not start where the previous one ended.
    #[error(
        "{schema}: field {field} at offset {offset}, expected {expected} (a field missing or out of order in the table)"
    )]
    Offset {
        /// The schema.
        schema: String,
        /// The field.
        field: &'static str,
        /// Where it is.
        offset: usize,
        /// Where the previous field ended.
        expected: usize,
    },
    /// The fields do not add up to the type's size.
    #[error(
        "{schema}: fields cover {covered} bytes of {size} (a field of the type is not in the table)"
    )]
    Size {
        /// The schema.
        schema: String,
        /// Bytes the fields cover.
        covered: usize,
        /// `size_of` the type.
        size: usize,
    },
}

impl MessageSchema {
    /// Checks that the fields tile the type with no gap and no overlap, recursively.
    pub fn check_layout(&self) -> Result<(), LayoutError> {
        let mut end = 0;
        for f in &self.fields {
            if f.offset != end {
                return Err(LayoutError::Offset {
                    schema: self.name.clone(),
                    field: f.name,
                    offset: f.offset,
                    expected: end,
                });
            }
            if let Base::Message(m) = &f.ty.base {
                m.check_layout()?;
            }
            end += f.ty.base.size() * f.ty.count;
        }
        if end != self.size {
            return Err(LayoutError::Size {
                schema: self.name.clone(),
                covered: end,
                size: self.size,
            });
        }
        Ok(())
    }

    /// The ROS 1 message definition: this type's fields, then each nested type once
    /// after a line of `=` and `MSG: <name>`, as ROS 1 (and MCAP's `ros1msg`) expects.
    pub fn ros1_text(&self) -> String {
        let mut nested: Vec<&MessageSchema> = Vec::new();
        self.collect_nested(&mut nested);
        let mut out = self.ros1_fields();
        for m in nested {
            out.push_str(&"=".repeat(80));
            out.push('\n');
            out.push_str(&format!("MSG: {}\n", m.name));
            out.push_str(&m.ros1_fields());
        }
        out
    }

    fn ros1_fields(&self) -> String {
        let mut out = String::new();
        for f in &self.fields {
            let ty = f.ty.base.ros1_name();
            if f.ty.array {
                out.push_str(&format!("{ty}[{}] {}", f.ty.count, f.name));
            } else {
                out.push_str(&format!("{ty} {}", f.name));
            }
            if f.ty.base == Base::Stamp {
                out.push_str(" # CLOCK_MONOTONIC ns");
            }
            out.push('\n');
        }
        out
    }

    fn collect_nested<'a>(&'a self, out: &mut Vec<&'a MessageSchema>) {
        for f in &self.fields {
            if let Base::Message(m) = &f.ty.base {
                if !out.iter().any(|n| n.name == m.name) {
                    out.push(m);
                }
                m.collect_nested(out);
            }
        }
    }

    /// Byte offsets of every [`Base::Stamp`] field, nested and array elements included.
    pub fn stamp_offsets(&self) -> Vec<usize> {
        let mut out = Vec::new();
        self.push_stamps(0, &mut out);
        out
    }

    fn push_stamps(&self, at: usize, out: &mut Vec<usize>) {
        for f in &self.fields {
            for i in 0..f.ty.count {
                let offset = at + f.offset + i * f.ty.base.size();
                match &f.ty.base {
                    Base::Stamp => out.push(offset),
                    Base::Message(m) => m.push_stamps(offset, out),
                    _ => {}
                }
            }
        }
    }
}

/// A type with a recorded layout: its field table and its field-by-field encoder.
pub trait Wire {
    /// The type of one value (for a field of this type).
    fn field_type() -> FieldType;
    /// Appends the value's bytes, little-endian, no padding.
    fn put(&self, out: &mut Vec<u8>);
}

/// A [`Wire`] type that is a message (has fields of its own).
pub trait WireMessage: Wire {
    /// Its schema.
    fn schema() -> MessageSchema;
}

macro_rules! wire_primitive {
    ($t:ty, $base:expr) => {
        impl Wire for $t {
            fn field_type() -> FieldType {
                FieldType {
                    base: $base,
                    count: 1,
                    array: false,
                }
            }
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    };
}

wire_primitive!(u8, Base::U8);
wire_primitive!(u32, Base::U32);
wire_primitive!(u64, Base::U64);
wire_primitive!(f64, Base::F64);

impl<T: Wire, const N: usize> Wire for [T; N] {
    fn field_type() -> FieldType {
        FieldType {
            base: T::field_type().base,
            count: N,
            array: true,
        }
    }
    fn put(&self, out: &mut Vec<u8>) {
        for v in self {
            v.put(out);
        }
    }
}

/// `wire_message!(Type = "pursuit/Name" { field, field: stamp, ... })`: the table of
/// one message type. `: stamp` marks a `u64` of `CLOCK_MONOTONIC` ns.
macro_rules! wire_message {
    ($t:ty = $name:literal { $($field:ident $(: $kind:ident)?),+ $(,)? }) => {
        impl WireMessage for $t {
            fn schema() -> MessageSchema {
                MessageSchema {
                    name: $name.to_owned(),
                    size: size_of::<$t>(),
                    fields: vec![$(Field {
                        name: stringify!($field),
                        offset: core::mem::offset_of!($t, $field),
                        ty: wire_message!(@type $t, $field $(, $kind)?),
                    }),+],
                }
            }
        }
        impl Wire for $t {
            fn field_type() -> FieldType {
                FieldType { base: Base::Message(<$t as WireMessage>::schema()), count: 1, array: false }
            }
            fn put(&self, out: &mut Vec<u8>) {
                $(self.$field.put(out);)+
            }
        }
    };
    (@type $t:ty, $field:ident) => {
        field_type_of(|m: &$t| &m.$field)
    };
    (@type $t:ty, $field:ident, stamp) => {{
        // Only a `u64` can be a stamp.
        let _: fn(&$t) -> &u64 = |m: &$t| &m.$field;
        FieldType { base: Base::Stamp, count: 1, array: false }
    }};
}

/// The [`FieldType`] of the field `project` returns.
fn field_type_of<M, T: Wire>(_project: fn(&M) -> &T) -> FieldType {
    T::field_type()
}

// The tables: one per interface type, fields in declaration order (docs/interface.md
// section 3). A field added to an interface type is one line here.

wire_message!(Header = "pursuit/MessageHeader" {
    protocol_version, source_id, sequence, stamp_ns: stamp,
});

wire_message!(JointState = "pursuit/JointState" {
    header, joint_count, flags, last_command_sequence, last_command_stamp_ns: stamp,
    commands_refused, watchdog_holds, position_rad, velocity_rad_s, position_min_rad,
    position_max_rad, velocity_max_rad_s,
});

wire_message!(JointCommand = "pursuit/JointCommand" {
    header, joint_count, flags, position_rad, velocity_rad_s,
});

wire_message!(ObservedObstacle = "pursuit/ObservedObstacle" {
    x_mm, y_mm, radius_mm, id, flags,
});

wire_message!(Observation = "pursuit/Observation" {
    header, flags, obstacle_count, object_pose, obstacles,
});

wire_message!(TrueObstacle = "pursuit/TrueObstacle" {
    x_mm, y_mm, radius_mm, vx_mm_s, vy_mm_s, id, flags,
});

wire_message!(Evaluation = "pursuit/Evaluation" {
    joint_state_sequence, joint_state_stamp_ns: stamp, scenario_start_ns: stamp,
    grasp_stamp_ns: stamp, min_clearance_mm, clearance_mm, ee_position_error_mm,
    ee_orientation_error_rad, collisions, flags, contacts,
});

wire_message!(GroundTruth = "pursuit/GroundTruth" {
    header, flags, obstacle_count, object_pose, object_velocity, obstacles, evaluation,
});

wire_message!(LatencySummary = "pursuit/LatencySummary" {
    count, p50_ns, p99_ns, p999_ns, max_ns,
});

wire_message!(DaemonStatus = "pursuit/DaemonStatus" {
    header, phase, flags, pid, path, path_obstacle_id, joint_count, rate_hz, ticks,
    missed_deadlines, plant_losses, scene_losses, phase_transitions, error_count,
    rejected, latency, last_error, path_changes, blocked_ns,
});

wire_message!(PlantDescription = "pursuit/PlantDescription" {
    header, joint_count, flags, name, link_length_mm, position_min_rad, position_max_rad,
    velocity_max_rad_s,
});

wire_message!(ControlRequest = "pursuit/ControlRequest" {
    header, command, flags,
});

/// The schema of the message type that travels on `topic`.
pub fn topic_schema(topic: Topic) -> MessageSchema {
    match topic {
        Topic::JointState => JointState::schema(),
        Topic::JointCommand => JointCommand::schema(),
        Topic::Observation => Observation::schema(),
        Topic::GroundTruth => GroundTruth::schema(),
        Topic::Status => DaemonStatus::schema(),
        Topic::Control => ControlRequest::schema(),
        Topic::PlantDescription => PlantDescription::schema(),
    }
}

/// The iceoryx2 type name of `topic`'s message (`pursuit::JointState`, ...), as
/// `docs/interface.md` section 1.1 gives it.
pub fn type_name(topic: Topic) -> &'static str {
    match topic {
        Topic::JointState => "pursuit::JointState",
        Topic::JointCommand => "pursuit::JointCommand",
        Topic::Observation => "pursuit::Observation",
        Topic::GroundTruth => "pursuit::GroundTruth",
        Topic::Status => "pursuit::DaemonStatus",
        Topic::Control => "pursuit::ControlRequest",
        Topic::PlantDescription => "pursuit::PlantDescription",
    }
}

/// The MCAP topic of a recorded service: `/` and the service's suffix, e.g.
/// `/joint_state` (the prefix is in the file's metadata, so that a recording can be
/// replayed under another prefix).
pub fn mcap_topic(topic: Topic) -> String {
    format!("/{}", topic.suffix())
}

/// The service topic of an MCAP topic written by [`mcap_topic`].
pub fn topic_of(mcap_topic: &str) -> Option<Topic> {
    let suffix = mcap_topic.strip_prefix('/')?;
    Topic::ALL.into_iter().find(|t| t.suffix() == suffix)
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::Message;

    fn bytes<T: Wire>(m: &T) -> Vec<u8> {
        let mut out = Vec::new();
        m.put(&mut out);
        out
    }

    #[test]
    fn every_table_tiles_its_type() {
        for t in Topic::ALL {
            let s = topic_schema(t);
            s.check_layout().unwrap_or_else(|e| panic!("{t}: {e}"));
        }
        assert_eq!(JointState::schema().size, 544);
        assert_eq!(GroundTruth::schema().size, 1696);
        assert_eq!(DaemonStatus::schema().size, 696);
    }

    #[test]
    fn a_missing_or_misplaced_field_is_caught() {
        let mut s = JointCommand::schema();
        let removed = s.fields.remove(4);
        assert!(matches!(
            s.check_layout(),
            Err(LayoutError::Size {
                covered: 128,
                size: 224,
                ..
            })
        ));
        s.fields.insert(3, removed);
        assert!(matches!(
            s.check_layout(),
            Err(LayoutError::Offset {
                field: "velocity_rad_s",
                offset: 128,
                expected: 32,
                ..
            })
        ));
    }

    #[test]
    fn encoding_is_the_shared_memory_layout() {
        // from_bytes decodes at the documented offsets; put must produce the bytes
        // it reads back.
        let mut m = JointState::default();
        m.header.protocol_version = 1;
        m.header.source_id = 7;
        m.header.sequence = 42;
        m.header.stamp_ns = 123_456_789;
        m.joint_count = 6;
        m.last_command_stamp_ns = 99;
        for i in 0..12 {
            m.position_rad[i] = i as f64 * 0.1;
            m.velocity_max_rad_s[i] = 1.0 + i as f64;
        }
        let b = bytes(&m);
        assert_eq!(b.len(), JointState::SIZE);
        assert_eq!(JointState::from_bytes(&b), Some(m));
        assert_eq!(&b[16..24], &123_456_789u64.to_le_bytes());

        let mut s = DaemonStatus::default();
        s.latency[3].p99_ns = 5;
        s.last_error[0] = b'x';
        s.rejected[15] = 9;
        let b = bytes(&s);
        assert_eq!(DaemonStatus::from_bytes(&b), Some(s));

        let mut g = GroundTruth::default();
        g.obstacles[31].vy_mm_s = -3.5;
        g.evaluation.grasp_stamp_ns = 77;
        let b = bytes(&g);
        assert_eq!(GroundTruth::from_bytes(&b), Some(g));
    }

    #[test]
    fn stamps_are_found_where_the_interface_puts_them() {
        assert_eq!(JointCommand::schema().stamp_offsets(), vec![16]);
        // header.stamp_ns, last_command_stamp_ns @40.
        assert_eq!(JointState::schema().stamp_offsets(), vec![16, 40]);
        // header, then evaluation @1616: joint_state_stamp_ns @+8, scenario_start @+16,
        // grasp @+24.
        assert_eq!(
            GroundTruth::schema().stamp_offsets(),
            vec![16, 1624, 1632, 1640]
        );
    }

    #[test]
    fn ros1_text_lists_fields_and_nested_types_once() {
        let text = Observation::schema().ros1_text();
        assert!(
            text.starts_with("pursuit/MessageHeader header\nuint32 flags\n"),
            "{text}"
        );
        assert!(text.contains("float64[3] object_pose\n"), "{text}");
        assert!(
            text.contains("pursuit/ObservedObstacle[32] obstacles\n"),
            "{text}"
        );
        assert_eq!(
            text.matches("MSG: pursuit/MessageHeader\n").count(),
            1,
            "{text}"
        );
        assert!(
            text.contains("uint64 stamp_ns # CLOCK_MONOTONIC ns\n"),
            "{text}"
        );
        let status = DaemonStatus::schema().ros1_text();
        assert!(status.contains("uint8[128] last_error\n"), "{status}");
        assert!(
            status.contains("pursuit/LatencySummary[8] latency\n"),
            "{status}"
        );
    }

    #[test]
    fn topics_map_both_ways() {
        for t in Topic::ALL {
            assert_eq!(topic_of(&mcap_topic(t)), Some(t));
        }
        assert_eq!(topic_of("/scene"), None);
        assert_eq!(topic_of("joint_state"), None);
    }
}
