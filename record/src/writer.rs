//! The MCAP file of a recording, written with the `mcap` crate.
//!
//! | channel | schema (encoding) | message encoding | log time / publish time |
//! |---|---|---|---|
//! | `/joint_state`, `/joint_command`, `/observation`, `/ground_truth`, `/status`, `/control` | `pursuit/<Type>` (`ros1msg`, [`crate::schema`]) | `ros1`: the message's bytes as sent | receive time (`CLOCK_REALTIME`) / the header's `stamp_ns` (`CLOCK_MONOTONIC`) |
//! | [`SCENE_TOPIC`] | `foxglove.SceneUpdate` (`protobuf`) | `protobuf` | draw time (`CLOCK_REALTIME`) / the same in `CLOCK_MONOTONIC` |
//! | [`ERRORS_TOPIC`] | `pursuit.Errors` (`jsonschema`) | `json` | as the scene |
//!
//! Log times are wall-clock, so Foxglove shows the date of the run; publish times
//! are the message stamps exactly as sent, which replay schedules by. The MCAP
//! message `sequence` is the header's `sequence` (low 32 bits).
//!
//! Metadata records: [`SESSION_METADATA`] at the start (prefix, protocol, clocks,
//! arm, buffers) and [`LOSSES_METADATA`] at the end (per channel: received, lost,
//! out of order, buffer). Chunks are zstd-compressed, 1 MiB, in the
//! recorder's thread.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use foxglove::Encode;
use foxglove::messages::SceneUpdate;
use mcap::records::{MessageHeader, Metadata};
use pursuit_interface::Topic;
use serde_json::Value;

use crate::derive::{ERRORS_SCHEMA_NAME, ERRORS_TOPIC, SCENE_TOPIC, errors_schema};
use crate::schema::{self, MESSAGE_ENCODING, SCHEMA_ENCODING};

/// Name of the metadata record written at the start.
pub const SESSION_METADATA: &str = "pursuit.session";
/// Name of the metadata record written at the end.
pub const LOSSES_METADATA: &str = "pursuit.losses";
/// The `library` field of the file's header.
pub const LIBRARY: &str = concat!("pursuit-record ", env!("CARGO_PKG_VERSION"));
/// Uncompressed chunk size, bytes.
pub const CHUNK_SIZE: u64 = 1 << 20;

/// A failure to write the file, naming it.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The file could not be created.
    #[error("cannot create {path}: {source}")]
    Create {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("writing {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        source: mcap::McapError,
    },
    /// A derived message could not be encoded.
    #[error("encoding a {what} message for {path}: {reason}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// Which message.
        what: &'static str,
        /// Why.
        reason: String,
    },
}

/// Counts of one recorded service channel, for [`LOSSES_METADATA`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ChannelCounts {
    /// Samples received and written.
    pub received: u64,
    /// Samples that never arrived (sequence gaps).
    pub lost: u64,
    /// Samples whose sequence went backwards for their source.
    pub out_of_order: u64,
    /// The subscriber's buffer, samples.
    pub buffer: usize,
    /// What Pursuit creates the service with, samples.
    pub wanted: usize,
}

/// An open recording.
pub struct Recording {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    service_channels: [u16; Topic::COUNT],
    scene_channel: u16,
    errors_channel: u16,
    derived_sequence: u32,
    buf: Vec<u8>,
}

impl std::fmt::Debug for Recording {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recording")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl Recording {
    /// Creates `path` (replacing a file there) with every channel and its schema
    /// declared, and `session` as the [`SESSION_METADATA`] record.
    pub fn create(path: &Path, session: BTreeMap<String, String>) -> Result<Self, WriteError> {
        let file = File::create(path).map_err(|source| WriteError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        let mcap_err = |source| WriteError::Mcap {
            path: path.to_path_buf(),
            source,
        };
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_SIZE))
            // Compress in the recorder's own thread (on its CPU), not in a pool of
            // one thread per physical CPU.
            .compression_threads(0)
            .library(LIBRARY)
            .profile("");
        let mut writer = options.create(BufWriter::new(file)).map_err(mcap_err)?;
        let mut service_channels = [0u16; Topic::COUNT];
        for t in Topic::ALL {
            let s = schema::topic_schema(t);
            let schema_id = writer
                .add_schema(&s.name, SCHEMA_ENCODING, s.ros1_text().as_bytes())
                .map_err(mcap_err)?;
            let meta = BTreeMap::from([
                ("type_name".to_owned(), schema::type_name(t).to_owned()),
                ("size_bytes".to_owned(), s.size.to_string()),
                (
                    "protocol_version".to_owned(),
                    pursuit_interface::PROTOCOL_VERSION.to_string(),
                ),
            ]);
            service_channels[t as usize] = writer
                .add_channel(schema_id, &schema::mcap_topic(t), MESSAGE_ENCODING, &meta)
                .map_err(mcap_err)?;
        }
        let scene = SceneUpdate::get_schema().ok_or_else(|| WriteError::Encode {
            path: path.to_path_buf(),
            what: "foxglove.SceneUpdate",
            reason: "the SDK has no schema for it".into(),
        })?;
        let scene_schema = writer
            .add_schema(&scene.name, &scene.encoding, &scene.data)
            .map_err(mcap_err)?;
        let rate = BTreeMap::from([(
            "rate_hz".to_owned(),
            crate::derive::SCENE_RATE_HZ.to_string(),
        )]);
        let scene_channel = writer
            .add_channel(
                scene_schema,
                SCENE_TOPIC,
                &SceneUpdate::get_message_encoding(),
                &rate,
            )
            .map_err(mcap_err)?;
        let errors_schema_id = writer
            .add_schema(
                ERRORS_SCHEMA_NAME,
                "jsonschema",
                errors_schema().to_string().as_bytes(),
            )
            .map_err(mcap_err)?;
        let errors_channel = writer
            .add_channel(errors_schema_id, ERRORS_TOPIC, "json", &BTreeMap::new())
            .map_err(mcap_err)?;
        writer
            .write_metadata(&Metadata {
                name: SESSION_METADATA.to_owned(),
                metadata: session,
            })
            .map_err(mcap_err)?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            service_channels,
            scene_channel,
            errors_channel,
            derived_sequence: 0,
            buf: Vec::with_capacity(4096),
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn err(&self, source: mcap::McapError) -> WriteError {
        WriteError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// Writes one received message of `topic`: its bytes, its header's sequence and
    /// stamp, the receive time.
    pub fn write_service(
        &mut self,
        topic: Topic,
        sequence: u64,
        stamp_ns: u64,
        received_unix_ns: u64,
        bytes: &[u8],
    ) -> Result<(), WriteError> {
        let header = MessageHeader {
            channel_id: self.service_channels[topic as usize],
            sequence: sequence as u32,
            log_time: received_unix_ns,
            publish_time: stamp_ns,
        };
        self.writer
            .write_to_known_channel(&header, bytes)
            .map_err(|e| self.err(e))
    }

    fn write_derived(
        &mut self,
        channel_id: u16,
        unix_ns: u64,
        mono_ns: u64,
    ) -> Result<(), WriteError> {
        self.derived_sequence = self.derived_sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id,
            sequence: self.derived_sequence,
            log_time: unix_ns,
            publish_time: mono_ns,
        };
        let buf = std::mem::take(&mut self.buf);
        let r = self.writer.write_to_known_channel(&header, &buf);
        self.buf = buf;
        r.map_err(|e| self.err(e))
    }

    /// Writes a scene update drawn at `mono_ns` (`unix_ns` on the wall clock).
    pub fn write_scene(
        &mut self,
        scene: &SceneUpdate,
        unix_ns: u64,
        mono_ns: u64,
    ) -> Result<(), WriteError> {
        self.buf.clear();
        scene
            .encode(&mut self.buf)
            .map_err(|e| WriteError::Encode {
                path: self.path.clone(),
                what: "foxglove.SceneUpdate",
                reason: e.to_string(),
            })?;
        self.write_derived(self.scene_channel, unix_ns, mono_ns)
    }

    /// Writes one errors object.
    pub fn write_errors(
        &mut self,
        errors: &Value,
        unix_ns: u64,
        mono_ns: u64,
    ) -> Result<(), WriteError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, errors).map_err(|e| WriteError::Encode {
            path: self.path.clone(),
            what: ERRORS_SCHEMA_NAME,
            reason: e.to_string(),
        })?;
        self.write_derived(self.errors_channel, unix_ns, mono_ns)
    }

    /// Writes [`LOSSES_METADATA`] and the summary, and closes the file.
    pub fn finish(
        mut self,
        counts: &[(Topic, ChannelCounts)],
        extra: BTreeMap<String, String>,
    ) -> Result<(), WriteError> {
        let mut m = extra;
        for (t, c) in counts {
            let k = t.suffix();
            m.insert(format!("{k}.received"), c.received.to_string());
            m.insert(format!("{k}.lost"), c.lost.to_string());
            m.insert(format!("{k}.out_of_order"), c.out_of_order.to_string());
            m.insert(format!("{k}.buffer"), c.buffer.to_string());
            m.insert(format!("{k}.buffer_wanted"), c.wanted.to_string());
        }
        let total: u64 = counts.iter().map(|(_, c)| c.lost).sum();
        m.insert("lost".to_owned(), total.to_string());
        self.writer
            .write_metadata(&Metadata {
                name: LOSSES_METADATA.to_owned(),
                metadata: m,
            })
            .map_err(|e| self.err(e))?;
        self.writer.finish().map_err(|e| self.err(e))?;
        let path = self.path.clone();
        let io = |source: std::io::Error| WriteError::Mcap {
            path: path.clone(),
            source: mcap::McapError::Io(source),
        };
        let file = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)
    }
}
