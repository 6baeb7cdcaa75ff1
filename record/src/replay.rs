//! `pursuit replay`: republish a recording's service channels with their recorded
//! timing, restamped to now.
//!
//! First [`check`] reads the whole file ([`crate::reader`]): it must be a complete
//! MCAP file, every channel to be replayed must carry exactly the schema this build
//! records for that service ([`crate::schema`]: name, `ros1msg` text, `ros1` message
//! encoding; anything else is refused by name), and every message must have its
//! type's size. Nothing is published from a file that fails the check.
//!
//! Then [`play`] reads it again and publishes each message of the chosen channels at
//! `start + (publish_time - first) / speed`, where `publish_time` is the stamp the
//! message was sent with and `first` the earliest one replayed. Every
//! `CLOCK_MONOTONIC` field of the message ([`crate::schema::MessageSchema::stamp_offsets`]:
//! the header's stamp, a joint state's command echo, a ground truth's evaluation
//! stamps) is mapped the same way when non-zero, so a fresh daemon takes the
//! messages as new. Sequence numbers and source ids stay as recorded.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use iceoryx2::prelude::{Config, Node, ipc};
use pursuit_interface::{
    ControlRequest, DaemonStatus, GroundTruth, InterfaceError, JointCommand, JointState,
    LatestPublisher, Message, Observation, PlantDescription, ServiceNames, Topic, open_node,
    publisher,
};
use pursuit_rt::clock::monotonic_ns;

use crate::reader::{self, At, Item, ReadError};
use crate::schema::{self, MESSAGE_ENCODING, SCHEMA_ENCODING};
use crate::writer::SESSION_METADATA;

/// Lateness beyond which a send counts as late, ns.
pub const LATE_NS: u64 = 5_000_000;
/// Fastest and slowest `--speed`.
pub const SPEED_RANGE: (f64, f64) = (0.01, 100.0);

/// Why a replay was refused or failed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file is not a complete, readable MCAP file.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A channel to replay does not carry the service's message type.
    #[error(transparent)]
    Schema(Box<SchemaMismatch>),
    /// A message of a replayed channel has the wrong size.
    #[error("{path}: message on {topic} at {at} has {len} bytes, {type_name} has {expected}")]
    Size {
        /// The file.
        path: PathBuf,
        /// Topic.
        topic: String,
        /// Where.
        at: At,
        /// Its length.
        len: usize,
        /// The type's size.
        expected: usize,
        /// The type.
        type_name: &'static str,
    },
    /// A message refers to a channel the file never declared.
    #[error(
        "{path}: message at {at} is on channel id {channel_id}, which the file does not declare before it"
    )]
    UnknownChannel {
        /// The file.
        path: PathBuf,
        /// Where.
        at: At,
        /// The id.
        channel_id: u16,
    },
    /// `--only` names a service the file has no channel for.
    #[error("{path} has no channel {topic:?} to replay (it has: {has})")]
    NotRecorded {
        /// The file.
        path: PathBuf,
        /// The MCAP topic asked for.
        topic: String,
        /// The service channels it has.
        has: String,
    },
    /// Shared memory failed.
    #[error(transparent)]
    Interface(#[from] InterfaceError),
}

/// A channel whose schema is not the one of the service it is named after.
#[derive(Debug, thiserror::Error)]
#[error(
    "{path}: channel {topic:?} (id {channel_id}, at {at}) is refused: {problem}; {service} expects schema {expected:?} ({SCHEMA_ENCODING}, the fields of {type_name}) with message encoding {MESSAGE_ENCODING}"
)]
pub struct SchemaMismatch {
    /// The file.
    pub path: PathBuf,
    /// The channel's topic.
    pub topic: String,
    /// Its id.
    pub channel_id: u16,
    /// Where its record is.
    pub at: At,
    /// What differs.
    pub problem: String,
    /// The service it would be published on.
    pub service: String,
    /// The schema this build records for it.
    pub expected: String,
    /// The iceoryx2 type name.
    pub type_name: &'static str,
}

/// A service channel of the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedChannel {
    /// MCAP channel id.
    pub id: u16,
    /// The service.
    pub topic: Topic,
    /// Messages in the file.
    pub messages: u64,
}

/// What [`check`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Checked {
    /// The file.
    pub path: PathBuf,
    /// Service channels to replay, by MCAP id.
    pub channels: BTreeMap<u16, RecordedChannel>,
    /// Channels in the file that are not replayed (their topics).
    pub skipped: Vec<String>,
    /// Earliest and latest publish time of the messages to replay, ns.
    pub span_ns: Option<(u64, u64)>,
    /// The prefix it was recorded under, from its session metadata.
    pub recorded_prefix: Option<String>,
    /// Bytes in the file.
    pub bytes: u64,
}

impl Checked {
    /// Messages to replay.
    pub fn messages(&self) -> u64 {
        self.channels.values().map(|c| c.messages).sum()
    }

    /// Length of the replayed stretch at speed 1, s.
    pub fn duration_s(&self) -> f64 {
        self.span_ns
            .map_or(0.0, |(a, b)| b.saturating_sub(a) as f64 / 1e9)
    }
}

/// Checks a declared channel against the service it is named after.
fn check_channel(
    path: &Path,
    at: At,
    (id, topic_name, encoding): (u16, &str, &str),
    schema: Option<&(String, String, Vec<u8>)>,
    topic: Topic,
) -> Result<(), ReplayError> {
    let want = schema::topic_schema(topic);
    let text = want.ros1_text();
    let problem = match schema {
        None => Some("it has no schema".to_owned()),
        Some((name, enc, data)) => {
            if *name != want.name {
                Some(format!("its schema is {name:?}"))
            } else if enc != SCHEMA_ENCODING {
                Some(format!("its schema encoding is {enc:?}"))
            } else if data.as_slice() != text.as_bytes() {
                Some(format!(
                    "its schema {name:?} lists other fields than this build's (recorded by another protocol version?)"
                ))
            } else if encoding != MESSAGE_ENCODING {
                Some(format!("its message encoding is {encoding:?}"))
            } else {
                None
            }
        }
    };
    match problem {
        None => Ok(()),
        Some(problem) => Err(ReplayError::Schema(Box::new(SchemaMismatch {
            path: path.to_path_buf(),
            topic: topic_name.to_owned(),
            channel_id: id,
            at,
            problem,
            service: topic.suffix().to_owned(),
            expected: want.name,
            type_name: schema::type_name(topic),
        }))),
    }
}

/// Reads the whole file and checks it for replaying the services in `only` (every
/// recorded service when empty).
pub fn check(path: &Path, only: &[Topic]) -> Result<Checked, ReplayError> {
    let mut schemas: BTreeMap<u16, (String, String, Vec<u8>)> = BTreeMap::new();
    let mut declared: BTreeMap<u16, Option<Topic>> = BTreeMap::new();
    let mut channels: BTreeMap<u16, RecordedChannel> = BTreeMap::new();
    let mut skipped: Vec<String> = Vec::new();
    let mut span: Option<(u64, u64)> = None;
    let mut recorded_prefix = None;
    let mut present: Vec<&'static str> = Vec::new();
    let wanted = |t: Topic| only.is_empty() || only.contains(&t);
    let end = reader::read::<ReplayError>(path, |at, item| {
        match item {
            Item::Schema {
                id,
                name,
                encoding,
                data,
            } => {
                schemas.insert(id, (name.to_owned(), encoding.to_owned(), data.to_vec()));
            }
            Item::Channel {
                id,
                schema_id,
                topic,
                message_encoding,
                ..
            } => {
                if declared.contains_key(&id) {
                    return Ok(()); // repeated in the summary section
                }
                if let Some(t) = schema::topic_of(topic) {
                    present.push(t.suffix());
                }
                let service = schema::topic_of(topic).filter(|t| wanted(*t));
                match service {
                    Some(t) => {
                        check_channel(
                            path,
                            at,
                            (id, topic, message_encoding),
                            schemas.get(&schema_id),
                            t,
                        )?;
                        channels.insert(
                            id,
                            RecordedChannel {
                                id,
                                topic: t,
                                messages: 0,
                            },
                        );
                    }
                    None => skipped.push(topic.to_owned()),
                }
                declared.insert(id, service);
            }
            Item::Message {
                channel_id,
                publish_time,
                data,
                ..
            } => match declared.get(&channel_id) {
                None => {
                    return Err(ReplayError::UnknownChannel {
                        path: path.to_path_buf(),
                        at,
                        channel_id,
                    });
                }
                Some(None) => {}
                Some(Some(t)) => {
                    let size = schema::topic_schema(*t).size;
                    if data.len() != size {
                        return Err(ReplayError::Size {
                            path: path.to_path_buf(),
                            topic: schema::mcap_topic(*t),
                            at,
                            len: data.len(),
                            expected: size,
                            type_name: schema::type_name(*t),
                        });
                    }
                    if let Some(c) = channels.get_mut(&channel_id) {
                        c.messages += 1;
                    }
                    span = Some(match span {
                        None => (publish_time, publish_time),
                        Some((a, b)) => (a.min(publish_time), b.max(publish_time)),
                    });
                }
            },
            Item::Metadata { name, entries } => {
                if name == SESSION_METADATA {
                    recorded_prefix = entries.get("prefix").cloned();
                }
            }
        }
        Ok(())
    })?;
    for t in only {
        if !channels.values().any(|c| c.topic == *t) {
            return Err(ReplayError::NotRecorded {
                path: path.to_path_buf(),
                topic: schema::mcap_topic(*t),
                has: if present.is_empty() {
                    "none".to_owned()
                } else {
                    present.join(", ")
                },
            });
        }
    }
    Ok(Checked {
        path: path.to_path_buf(),
        channels,
        skipped,
        span_ns: span,
        recorded_prefix,
        bytes: end.bytes,
    })
}

/// Maps recorded stamps onto now: `start + (stamp - first) / speed`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Restamp {
    /// The earliest recorded publish time, ns.
    pub first_ns: u64,
    /// The replay's start, `CLOCK_MONOTONIC` ns.
    pub start_ns: u64,
    /// Replay speed (2 = twice as fast).
    pub speed: f64,
}

impl Restamp {
    /// The new time of recorded time `t` (0 stays 0: "not set").
    pub fn map(&self, t: u64) -> u64 {
        if t == 0 {
            return 0;
        }
        let offset = (t as i128 - self.first_ns as i128) as f64 / self.speed;
        (self.start_ns as i128 + offset.round() as i128).clamp(1, u64::MAX as i128) as u64
    }

    /// Rewrites every stamp field of a message of `topic` in `bytes`.
    pub fn apply(&self, offsets: &[usize], bytes: &mut [u8]) {
        for &o in offsets {
            if let Some(field) = bytes.get_mut(o..o + 8) {
                let mut v = [0u8; 8];
                v.copy_from_slice(field);
                field.copy_from_slice(&self.map(u64::from_le_bytes(v)).to_le_bytes());
            }
        }
    }
}

/// One publisher per replayed service.
struct Publishers {
    joint_state: Option<LatestPublisher<ipc::Service, JointState>>,
    joint_command: Option<LatestPublisher<ipc::Service, JointCommand>>,
    observation: Option<LatestPublisher<ipc::Service, Observation>>,
    ground_truth: Option<LatestPublisher<ipc::Service, GroundTruth>>,
    status: Option<LatestPublisher<ipc::Service, DaemonStatus>>,
    control: Option<LatestPublisher<ipc::Service, ControlRequest>>,
    plant_description: Option<LatestPublisher<ipc::Service, PlantDescription>>,
}

fn open_if<T: Message>(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
    topics: &[Topic],
) -> Result<Option<LatestPublisher<ipc::Service, T>>, InterfaceError> {
    if topics.contains(&T::TOPIC) {
        publisher::<ipc::Service, T>(node, names).map(Some)
    } else {
        Ok(None)
    }
}

fn send<T: Message>(
    p: Option<&LatestPublisher<ipc::Service, T>>,
    bytes: &[u8],
) -> Result<bool, InterfaceError> {
    match (p, T::from_bytes(bytes)) {
        (Some(p), Some(m)) => p.send(&m).map(|_| true),
        _ => Ok(false),
    }
}

impl Publishers {
    fn open(
        node: &Node<ipc::Service>,
        names: &ServiceNames,
        topics: &[Topic],
    ) -> Result<Self, InterfaceError> {
        Ok(Self {
            joint_state: open_if(node, names, topics)?,
            joint_command: open_if(node, names, topics)?,
            observation: open_if(node, names, topics)?,
            ground_truth: open_if(node, names, topics)?,
            status: open_if(node, names, topics)?,
            control: open_if(node, names, topics)?,
            plant_description: open_if(node, names, topics)?,
        })
    }

    fn send(&self, topic: Topic, bytes: &[u8]) -> Result<bool, InterfaceError> {
        match topic {
            Topic::JointState => send(self.joint_state.as_ref(), bytes),
            Topic::JointCommand => send(self.joint_command.as_ref(), bytes),
            Topic::Observation => send(self.observation.as_ref(), bytes),
            Topic::GroundTruth => send(self.ground_truth.as_ref(), bytes),
            Topic::Status => send(self.status.as_ref(), bytes),
            Topic::Control => send(self.control.as_ref(), bytes),
            Topic::PlantDescription => send(self.plant_description.as_ref(), bytes),
        }
    }
}

/// What [`play`] did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Played {
    /// Messages published, per service.
    pub sent: BTreeMap<&'static str, u64>,
    /// Sends more than [`LATE_NS`] behind their schedule.
    pub late: u64,
    /// Largest lateness, ns.
    pub max_late_ns: u64,
    /// Wall time of the replay, s.
    pub elapsed_s: f64,
    /// Stopped by the stop flag before the end.
    pub interrupted: bool,
}

/// Publishes the checked channels of `checked` under `names` with the recorded
/// timing at `speed`; stops early when `stop` is set. `progress` gets the messages
/// sent so far, about once a second.
pub fn play(
    checked: &Checked,
    names: &ServiceNames,
    iceoryx2: &Config,
    speed: f64,
    stop: &AtomicBool,
    mut progress: impl FnMut(u64),
) -> Result<Played, ReplayError> {
    let topics: Vec<Topic> = checked.channels.values().map(|c| c.topic).collect();
    let node = open_node::<ipc::Service>(iceoryx2, "pursuit-replay")?;
    let pubs = Publishers::open(&node, names, &topics)?;
    let offsets: std::collections::HashMap<Topic, Vec<usize>> = topics
        .iter()
        .map(|&t| (t, schema::topic_schema(t).stamp_offsets()))
        .collect();
    let Some((first_ns, _)) = checked.span_ns else {
        return Ok(Played::default());
    };
    let restamp = Restamp {
        first_ns,
        start_ns: monotonic_ns(),
        speed,
    };
    let mut played = Played::default();
    let mut sent_total = 0u64;
    let mut next_progress = restamp.start_ns + 1_000_000_000;
    let mut buf = Vec::with_capacity(2048);
    let result = reader::read::<ReplayError>(&checked.path, |_, item| {
        let Item::Message {
            channel_id,
            publish_time,
            data,
            ..
        } = item
        else {
            return Ok(());
        };
        let Some(c) = checked.channels.get(&channel_id) else {
            return Ok(());
        };
        if stop.load(Ordering::SeqCst) {
            played.interrupted = true;
            return Ok(());
        }
        let due = restamp.map(publish_time);
        let now = monotonic_ns();
        if due > now {
            std::thread::sleep(Duration::from_nanos(due - now));
        }
        let late = monotonic_ns().saturating_sub(due);
        if late > LATE_NS {
            played.late += 1;
        }
        played.max_late_ns = played.max_late_ns.max(late);
        buf.clear();
        buf.extend_from_slice(data);
        restamp.apply(&offsets[&c.topic], &mut buf);
        if pubs.send(c.topic, &buf)? {
            *played.sent.entry(c.topic.suffix()).or_default() += 1;
            sent_total += 1;
        }
        if monotonic_ns() >= next_progress {
            progress(sent_total);
            next_progress += 1_000_000_000;
        }
        Ok(())
    });
    played.elapsed_s = monotonic_ns().saturating_sub(restamp.start_ns) as f64 / 1e9;
    result?;
    Ok(played)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restamp_maps_the_recorded_timeline_onto_now() {
        let r = Restamp {
            first_ns: 1_000,
            start_ns: 50_000,
            speed: 1.0,
        };
        assert_eq!(r.map(1_000), 50_000);
        assert_eq!(r.map(1_500), 50_500);
        // Earlier than the first replayed message (a scenario start): kept in order.
        assert_eq!(r.map(400), 49_400);
        assert_eq!(r.map(0), 0);
        let fast = Restamp { speed: 2.0, ..r };
        assert_eq!(fast.map(3_000), 51_000);
    }

    #[test]
    fn restamp_rewrites_the_stamp_fields_only() {
        let r = Restamp {
            first_ns: 100,
            start_ns: 1_000_100,
            speed: 1.0,
        };
        let mut bytes = vec![0u8; 48];
        bytes[8..16].copy_from_slice(&7u64.to_le_bytes());
        bytes[16..24].copy_from_slice(&150u64.to_le_bytes());
        bytes[40..48].copy_from_slice(&0u64.to_le_bytes());
        r.apply(&[16, 40], &mut bytes);
        assert_eq!(&bytes[8..16], &7u64.to_le_bytes());
        assert_eq!(&bytes[16..24], &1_000_150u64.to_le_bytes());
        assert_eq!(&bytes[40..48], &0u64.to_le_bytes());
    }
}
