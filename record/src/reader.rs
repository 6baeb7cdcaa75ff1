//! Reading an MCAP file record by record, knowing where each record is, so that a
//! bad file gets an error naming the file and the byte offset.
//!
//! The `mcap` crate parses every record ([`mcap::parse_record`]) and every chunk
//! ([`mcap::read::ChunkReader`]: decompression and CRC); this module only walks the
//! top-level framing (an opcode byte and a little-endian `u64` length before each
//! record, MCAP's magic at both ends) to keep the offset, streaming from the file so
//! that memory stays at one chunk.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use mcap::McapError;
use mcap::records::{Record, op};

/// Where a record is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct At {
    /// Byte offset of the top-level record (for a record inside a chunk: the chunk's).
    pub offset: u64,
    /// Index of the record inside its chunk, 0-based; `None` at the top level.
    pub in_chunk: Option<usize>,
}

impl std::fmt::Display for At {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.in_chunk {
            None => write!(f, "byte offset {}", self.offset),
            Some(i) => write!(f, "record {i} of the chunk at byte offset {}", self.offset),
        }
    }
}

/// What was wrong.
#[derive(Debug, thiserror::Error)]
pub enum Problem {
    /// The file could not be opened or read.
    #[error("{0}")]
    Io(std::io::Error),
    /// It does not start with MCAP's magic.
    #[error(
        "not an MCAP file: it starts with {found} instead of MCAP's magic 89 4D 43 41 50 30 0D 0A"
    )]
    NotMcap {
        /// The first bytes, hex.
        found: String,
    },
    /// It ends in the middle of something.
    #[error("the file ends inside {what}: {needed} more bytes needed, {left} left (truncated?)")]
    Truncated {
        /// What was being read.
        what: String,
        /// Bytes it needed.
        needed: u64,
        /// Bytes there were.
        left: u64,
    },
    /// It ends after a complete record without a footer: a recording cut short.
    #[error(
        "the file ends after a complete record without MCAP's footer and end magic (the recorder was stopped abruptly?)"
    )]
    NoFooter,
    /// A record's length runs past the end of the file.
    #[error("a record (opcode {opcode:#04x}) claims {length} bytes, the file has {left} left")]
    RecordTooLong {
        /// Its opcode.
        opcode: u8,
        /// Its claimed length.
        length: u64,
        /// Bytes left in the file after its header.
        left: u64,
    },
    /// The `mcap` crate refused a record.
    #[error("bad {what} record: {source}")]
    Record {
        /// The record's kind.
        what: &'static str,
        /// The crate's error.
        source: McapError,
    },
    /// A chunk claims more uncompressed bytes than a chunk may hold.
    #[error("a chunk claims {claimed} bytes uncompressed, more than the {limit} a chunk may hold")]
    ChunkTooLarge {
        /// Its claimed uncompressed size.
        claimed: u64,
        /// [`MAX_CHUNK_BYTES`].
        limit: u64,
    },
    /// A chunk's contents do not match its CRC (or do not decompress to its size).
    #[error("a corrupt chunk: {0}")]
    CorruptChunk(String),
    /// Bytes after the end magic, or a record after the footer.
    #[error("{0}")]
    Trailing(&'static str),
}

/// A bad MCAP file: which, where, what.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {problem} (at {at})")]
pub struct ReadError {
    /// The file.
    pub path: PathBuf,
    /// Where.
    pub at: At,
    /// What.
    pub problem: Problem,
}

/// One record the caller gets.
#[derive(Debug)]
pub enum Item<'a> {
    /// A schema.
    Schema {
        /// Its id.
        id: u16,
        /// Its name.
        name: &'a str,
        /// Its encoding.
        encoding: &'a str,
        /// Its data.
        data: &'a [u8],
    },
    /// A channel.
    Channel {
        /// Its id.
        id: u16,
        /// Its schema's id (0: none).
        schema_id: u16,
        /// Its topic.
        topic: &'a str,
        /// Its message encoding.
        message_encoding: &'a str,
        /// Its metadata.
        metadata: &'a BTreeMap<String, String>,
    },
    /// A message.
    Message {
        /// Its channel.
        channel_id: u16,
        /// MCAP sequence.
        sequence: u32,
        /// Log time, ns.
        log_time: u64,
        /// Publish time, ns.
        publish_time: u64,
        /// Its bytes.
        data: &'a [u8],
    },
    /// A metadata record.
    Metadata {
        /// Its name.
        name: &'a str,
        /// Its entries.
        entries: &'a BTreeMap<String, String>,
    },
}

fn kind(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => "unknown",
    }
}

/// Hands `record` to `f` as an [`Item`], if it is one the caller wants.
fn hand<E>(
    at: At,
    record: &Record<'_>,
    f: &mut impl FnMut(At, Item<'_>) -> Result<(), E>,
) -> Result<(), E> {
    match record {
        Record::Schema { header, data } => f(
            at,
            Item::Schema {
                id: header.id,
                name: &header.name,
                encoding: &header.encoding,
                data,
            },
        ),
        Record::Channel(c) => f(
            at,
            Item::Channel {
                id: c.id,
                schema_id: c.schema_id,
                topic: &c.topic,
                message_encoding: &c.message_encoding,
                metadata: &c.metadata,
            },
        ),
        Record::Message { header, data } => f(
            at,
            Item::Message {
                channel_id: header.channel_id,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data,
            },
        ),
        Record::Metadata(m) => f(
            at,
            Item::Metadata {
                name: &m.name,
                entries: &m.metadata,
            },
        ),
        _ => Ok(()),
    }
}

struct Cursor {
    path: PathBuf,
    file: BufReader<File>,
    offset: u64,
    len: u64,
}

impl Cursor {
    fn error(&self, at: u64, problem: Problem) -> ReadError {
        ReadError {
            path: self.path.clone(),
            at: At {
                offset: at,
                in_chunk: None,
            },
            problem,
        }
    }

    fn left(&self) -> u64 {
        self.len.saturating_sub(self.offset)
    }

    /// Reads exactly `n` bytes at the current offset, or says what was cut short.
    fn take(
        &mut self,
        n: u64,
        what: impl FnOnce() -> String,
        at: u64,
    ) -> Result<Vec<u8>, ReadError> {
        if n > self.left() {
            let left = self.left();
            return Err(self.error(
                at,
                Problem::Truncated {
                    what: what(),
                    needed: n,
                    left,
                },
            ));
        }
        let mut buf = vec![0u8; n as usize];
        self.file
            .read_exact(&mut buf)
            .map_err(|e| self.error(at, Problem::Io(e)))?;
        self.offset += n;
        Ok(buf)
    }
}

/// What a complete read found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadEnd {
    /// Bytes in the file.
    pub bytes: u64,
    /// Top-level records.
    pub records: u64,
    /// Chunks.
    pub chunks: u64,
}

/// Reads `path` from start to end and calls `f` on every schema, channel, message and
/// metadata record, in file order (records in chunks included). Fails on the first
/// bad byte, naming the file and the offset; a file without footer (cut short) fails
/// at its end, after `f` has seen everything before.
pub fn read<E: From<ReadError>>(
    path: &Path,
    mut f: impl FnMut(At, Item<'_>) -> Result<(), E>,
) -> Result<ReadEnd, E> {
    let at0 = At {
        offset: 0,
        in_chunk: None,
    };
    let open_err = |e| ReadError {
        path: path.to_path_buf(),
        at: at0,
        problem: Problem::Io(e),
    };
    let file = File::open(path).map_err(open_err)?;
    let len = file.metadata().map_err(open_err)?.len();
    let mut c = Cursor {
        path: path.to_path_buf(),
        file: BufReader::with_capacity(1 << 16, file),
        offset: 0,
        len,
    };
    let magic_len = mcap::MAGIC.len() as u64;
    let start = if len < magic_len {
        let mut buf = Vec::new();
        c.file.read_to_end(&mut buf).map_err(open_err)?;
        buf
    } else {
        c.take(magic_len, || "the magic".into(), 0)?
    };
    if start != mcap::MAGIC {
        let found = start
            .iter()
            .map(|b| format!("{b:02X}"))
            .collect::<Vec<_>>()
            .join(" ");
        let found = if found.is_empty() {
            "nothing (empty file)".to_owned()
        } else {
            found
        };
        return Err(c.error(0, Problem::NotMcap { found }).into());
    }
    let mut end = ReadEnd {
        bytes: len,
        ..ReadEnd::default()
    };
    loop {
        let at = c.offset;
        if c.left() == 0 {
            return Err(c.error(at, Problem::NoFooter).into());
        }
        let head = c.take(9, || "a record header (opcode and length)".into(), at)?;
        let opcode = head[0];
        let mut length_bytes = [0u8; 8];
        length_bytes.copy_from_slice(&head[1..]);
        let length = u64::from_le_bytes(length_bytes);
        if length > c.left() {
            let left = c.left();
            return Err(c
                .error(
                    at,
                    Problem::RecordTooLong {
                        opcode,
                        length,
                        left,
                    },
                )
                .into());
        }
        let body = c.take(length, || format!("a {} record", kind(opcode)), at)?;
        end.records += 1;
        let bad = |source| Problem::Record {
            what: kind(opcode),
            source,
        };
        if end.records == 1 && opcode != op::HEADER {
            return Err(c
                .error(
                    at,
                    Problem::Record {
                        what: kind(opcode),
                        source: McapError::BadMagic,
                    },
                )
                .into());
        }
        let record = mcap::parse_record(opcode, &body).map_err(|e| c.error(at, bad(e)))?;
        let top = At {
            offset: at,
            in_chunk: None,
        };
        match record {
            Record::Chunk { header, data } => {
                end.chunks += 1;
                let data: Cow<'_, [u8]> = data;
                let (header, data) = unpack_chunk(header, data).map_err(|p| c.error(at, p))?;
                let reader =
                    mcap::read::ChunkReader::new(header, &data).map_err(|e| c.error(at, bad(e)))?;
                for (i, inner) in reader.enumerate() {
                    let inner_at = At {
                        offset: at,
                        in_chunk: Some(i),
                    };
                    let inner = inner.map_err(|source| ReadError {
                        path: path.to_path_buf(),
                        at: inner_at,
                        problem: Problem::Record {
                            what: "chunk",
                            source,
                        },
                    })?;
                    hand(inner_at, &inner, &mut f)?;
                }
            }
            Record::Footer(_) => {
                let magic_at = c.offset;
                let tail = c.take(magic_len, || "the end magic".into(), magic_at)?;
                if tail != mcap::MAGIC {
                    return Err(c
                        .error(magic_at, Problem::Trailing("no end magic after the footer"))
                        .into());
                }
                if c.left() != 0 {
                    let at = c.offset;
                    return Err(c
                        .error(at, Problem::Trailing("bytes after the end magic"))
                        .into());
                }
                return Ok(end);
            }
            other => hand(top, &other, &mut f)?,
        }
    }
}

/// The entries of the metadata record called `name` (the last one, if repeated).
pub fn metadata(path: &Path, name: &str) -> Result<Option<BTreeMap<String, String>>, ReadError> {
    let mut found = None;
    read::<ReadError>(path, |_, item| {
        if let Item::Metadata { name: n, entries } = item
            && n == name
        {
            found = Some(entries.clone());
        }
        Ok(())
    })?;
    Ok(found)
}

/// The most bytes a chunk may hold uncompressed (ours hold about
/// [`crate::writer::CHUNK_SIZE`]; other writers' defaults are smaller still).
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// Decompresses a zstd chunk within its declared size and checks its CRC before any
/// record inside it is parsed: the `mcap` crate checks the CRC only after the last
/// record, so a corrupt length inside would otherwise be believed (and allocated)
/// first. Returns the header and data of the same chunk, uncompressed. Chunks of
/// another compression go to the crate as they are.
fn unpack_chunk(
    header: mcap::records::ChunkHeader,
    data: Cow<'_, [u8]>,
) -> Result<(mcap::records::ChunkHeader, Cow<'_, [u8]>), Problem> {
    if header.uncompressed_size > MAX_CHUNK_BYTES {
        return Err(Problem::ChunkTooLarge {
            claimed: header.uncompressed_size,
            limit: MAX_CHUNK_BYTES,
        });
    }
    let plain = match header.compression.as_str() {
        "zstd" => {
            let size = header.uncompressed_size as usize;
            let out = zstd::bulk::decompress(&data, size)
                .map_err(|e| Problem::CorruptChunk(format!("zstd: {e}")))?;
            if out.len() != size {
                return Err(Problem::CorruptChunk(format!(
                    "{} bytes after decompression, its header says {size}",
                    out.len()
                )));
            }
            Cow::Owned(out)
        }
        "" => data,
        _ => return Ok((header, data)),
    };
    // MCAP: a CRC of 0 means "not computed".
    let crc = crc32fast::hash(&plain);
    if header.uncompressed_crc != 0 && crc != header.uncompressed_crc {
        return Err(Problem::CorruptChunk(format!(
            "CRC {crc:#010x} of its contents, its header says {:#010x}",
            header.uncompressed_crc
        )));
    }
    let header = mcap::records::ChunkHeader {
        compression: String::new(),
        compressed_size: plain.len() as u64,
        ..header
    };
    Ok((header, plain))
}
