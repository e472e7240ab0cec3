//! Reading recordings strictly or in recovery mode.
//!
//! The file is read whole and framed here, not by the mcap crate's readers: record lengths are
//! checked against the bytes that exist, chunks are decompressed with a bound and their CRC
//! checked before a record inside them is parsed, and the data-section and summary CRCs are
//! checked as their records arrive. Record bodies are then parsed by `mcap::read::parse_record`.
//! Damage of any kind ends the read with a [`RecordingError`] and keeps every message of the
//! intact chunks before it.

use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::Read;
use std::path::Path;

use mcap::MAGIC;
use mcap::read::parse_record;
use mcap::records::{Record, op};

use super::RecordingError;
use super::schema::{
    GLANCE_SCHEMA, Glance, GlanceJson, METADATA_NAME, RAW_IMAGE_SCHEMA, TOPIC_AGENT_IMAGE,
    TOPIC_GLANCE, TOPIC_PRESSURE, TOPIC_WORLD_STEP, WORLD_STEP_SCHEMA, WorldStep, decode_json,
    decode_mono8, decode_pressure,
};

/// Bytes of a record's opcode and length.
const RECORD_PREFIX: usize = 9;

/// A channel of a recording.
#[derive(Clone, Debug)]
struct Channel {
    topic: String,
    schema: String,
    message_encoding: String,
}

/// A channel as read: where it is kept and the sequence number its next message must have.
struct ChannelState {
    index: usize,
    next_sequence: u32,
}

/// One message as stored.
#[derive(Clone, Debug)]
struct Message {
    channel: usize,
    sequence: u32,
    data: Vec<u8>,
}

/// The messages of an MCAP file, with its channels and provenance.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    channels: Vec<Channel>,
    messages: Vec<Message>,
    metadata: BTreeMap<String, String>,
}

/// What a recovery read found: the intact part, and what ended the read early (`None` for an
/// undamaged file).
#[derive(Debug)]
pub struct Recovered {
    /// Every message of the chunks before the damage.
    pub recording: Recording,
    /// The truncation or corruption that ended the read.
    pub damage: Option<RecordingError>,
}

impl Recording {
    /// Reads a whole file, strictly: a truncated or damaged file is an error.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        Self::from_bytes(&read_file(path)?)
    }

    /// Reads every message up to the last intact chunk of a file, e.g. the `.partial` file of
    /// a killed writer. Fails only when the file cannot be read at all.
    pub fn recover(path: &Path) -> Result<Recovered, RecordingError> {
        Ok(Self::recover_bytes(&read_file(path)?))
    }

    /// [`open`](Self::open) on bytes in memory.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, RecordingError> {
        let recovered = Self::recover_bytes(bytes);
        match recovered.damage {
            None => Ok(recovered.recording),
            Some(err) => Err(err),
        }
    }

    /// [`recover`](Self::recover) on bytes in memory.
    #[must_use]
    pub fn recover_bytes(bytes: &[u8]) -> Recovered {
        let mut scanner = Scanner {
            bytes,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            recording: Recording::default(),
        };
        let damage = scanner.run().err();
        Recovered {
            recording: scanner.recording,
            damage,
        }
    }

    /// Messages in the file (or in its intact part).
    #[must_use]
    pub fn message_count(&self) -> usize {
        self.messages.len()
    }

    /// Entries of the file's `scaffolding` metadata record (`command`, `seed`, `version`,
    /// `producer`); empty when the file has none.
    #[must_use]
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        &self.metadata
    }

    /// Names of the schemas of the file's channels, sorted.
    #[must_use]
    pub fn schemas(&self) -> Vec<String> {
        let names: BTreeSet<&str> = self.channels.iter().map(|c| c.schema.as_str()).collect();
        names.into_iter().map(str::to_string).collect()
    }

    /// The glances, in the order of their `scaffolding.Glance` messages, each with the pressure
    /// image of the same sequence number.
    pub fn glances(&self) -> Result<Vec<Glance>, RecordingError> {
        let (meta, mut pressure) = self.pairs(
            (TOPIC_GLANCE, GLANCE_SCHEMA),
            (TOPIC_PRESSURE, RAW_IMAGE_SCHEMA),
        )?;
        meta.into_iter()
            .map(|m| {
                let json: GlanceJson = decode_json(TOPIC_GLANCE, &m.data)?;
                let image = pressure
                    .remove(&m.sequence)
                    .ok_or_else(|| unpaired(TOPIC_GLANCE, m))?;
                if ![json.x, json.phi, json.depth].iter().all(|v| v.is_finite()) {
                    return Err(schema(TOPIC_GLANCE, "non-finite pose or depth"));
                }
                Ok(Glance {
                    object: json.object,
                    x: json.x,
                    phi: json.phi,
                    event: json.event,
                    depth: json.depth,
                    pressure: decode_pressure(&image.data)?,
                })
            })
            .collect()
    }

    /// The world steps, in file order, each with its `side × side` agent image.
    pub fn world_steps(&self, side: usize) -> Result<Vec<(WorldStep, Vec<u8>)>, RecordingError> {
        let (steps, mut images) = self.pairs(
            (TOPIC_WORLD_STEP, WORLD_STEP_SCHEMA),
            (TOPIC_AGENT_IMAGE, RAW_IMAGE_SCHEMA),
        )?;
        steps
            .into_iter()
            .map(|m| {
                let step: WorldStep = decode_json(TOPIC_WORLD_STEP, &m.data)?;
                let image = images
                    .remove(&m.sequence)
                    .ok_or_else(|| unpaired(TOPIC_WORLD_STEP, m))?;
                Ok((step, decode_mono8(TOPIC_AGENT_IMAGE, &image.data, side)?))
            })
            .collect()
    }

    /// The messages of a main topic in file order, and those of its companion topic by
    /// sequence number; every message must have exactly one partner.
    fn pairs(
        &self,
        main: (&str, &str),
        companion: (&str, &str),
    ) -> Result<(Vec<&Message>, HashMap<u32, &Message>), RecordingError> {
        let mut mains = Vec::new();
        let mut companions = HashMap::new();
        for m in &self.messages {
            let channel = &self.channels[m.channel];
            let is_main = channel.topic == main.0;
            if !is_main && channel.topic != companion.0 {
                continue;
            }
            let expected = if is_main { main.1 } else { companion.1 };
            if channel.schema != expected || channel.message_encoding != "json" {
                return Err(schema(
                    &channel.topic,
                    format!(
                        "channel has schema {:?} in encoding {:?}, expected {expected:?} in json",
                        channel.schema, channel.message_encoding
                    ),
                ));
            }
            if is_main {
                mains.push(m);
            } else if companions.insert(m.sequence, m).is_some() {
                return Err(schema(
                    &channel.topic,
                    format!("two messages with sequence number {}", m.sequence),
                ));
            }
        }
        if mains.len() != companions.len() {
            return Err(schema(
                main.0,
                format!(
                    "{} messages on {} but {} on {}",
                    mains.len(),
                    main.0,
                    companions.len(),
                    companion.0
                ),
            ));
        }
        Ok((mains, companions))
    }
}

fn read_file(path: &Path) -> Result<Vec<u8>, RecordingError> {
    std::fs::read(path).map_err(|source| RecordingError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn schema(topic: &str, reason: impl Into<String>) -> RecordingError {
    RecordingError::Schema {
        topic: topic.to_string(),
        reason: reason.into(),
    }
}

fn unpaired(topic: &str, m: &Message) -> RecordingError {
    schema(
        topic,
        format!(
            "message {} has no image of the same sequence number",
            m.sequence
        ),
    )
}

/// Why framing stopped.
enum Cut {
    /// The bytes end inside a record.
    Short,
    /// The record cannot be right.
    Bad(String),
}

struct Scanner<'a> {
    bytes: &'a [u8],
    /// Schema id → name.
    schemas: HashMap<u16, String>,
    /// Channel id → its entry in `recording.channels`.
    channels: HashMap<u16, ChannelState>,
    recording: Recording,
}

impl Scanner<'_> {
    fn run(&mut self) -> Result<(), RecordingError> {
        let bytes = self.bytes;
        if bytes.len() < MAGIC.len() {
            return Err(if MAGIC.starts_with(bytes) {
                self.truncated(bytes.len())
            } else {
                self.corrupt(0, "not an MCAP file (no magic)")
            });
        }
        if &bytes[..MAGIC.len()] != MAGIC {
            return Err(self.corrupt(0, "not an MCAP file (bad magic)"));
        }
        let mut pos = MAGIC.len();
        // Where the summary section starts, once the data-end record is read.
        let mut summary_start = None;
        loop {
            let (opcode, body, next) = match frame(bytes, pos) {
                Ok(record) => record,
                // A file cut short rarely ends in the closing magic; one that does has a
                // damaged length field.
                Err(Cut::Short) if !ends_closed(bytes) => return Err(self.truncated(pos)),
                Err(Cut::Short) => {
                    return Err(self.corrupt(pos, "record length runs past the end of the file"));
                }
                Err(Cut::Bad(reason)) => return Err(self.corrupt(pos, reason)),
            };
            let in_summary = summary_start.is_some();
            match opcode {
                op::HEADER if pos == MAGIC.len() => {}
                _ if pos == MAGIC.len() => {
                    return Err(self.corrupt(pos, "the first record is not a header"));
                }
                op::HEADER => return Err(self.corrupt(pos, "a second header record")),
                op::FOOTER => {
                    let Some(start) = summary_start else {
                        return Err(self.corrupt(pos, "footer before the data-end record"));
                    };
                    return self.footer(pos, body, next, start);
                }
                _ if in_summary => {}
                op::DATA_END => {
                    let crc = data_end_crc(body).map_err(|r| self.corrupt(pos, r))?;
                    if crc != 0 && crc32fast::hash(&bytes[..pos]) != crc {
                        return Err(self.corrupt(pos, "data section CRC mismatch"));
                    }
                    summary_start = Some(next);
                }
                op::CHUNK => self.chunk(body).map_err(|r| self.corrupt(pos, r))?,
                op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                    let mut staged = Vec::new();
                    self.record(opcode, body, &mut staged)
                        .map_err(|r| self.corrupt(pos, r))?;
                    self.recording.messages.append(&mut staged);
                }
                op::METADATA => self.metadata(body).map_err(|r| self.corrupt(pos, r))?,
                // Indexes, statistics, attachments and private records are not needed to read
                // the messages; the data-section CRC covers them.
                _ => {}
            }
            pos = next;
        }
    }

    fn footer(
        &self,
        pos: usize,
        body: &[u8],
        next: usize,
        summary_start: usize,
    ) -> Result<(), RecordingError> {
        let bytes = self.bytes;
        let [start, offset_start, crc] = match body {
            [a @ .., b, c, d, e] if a.len() == 16 => [
                u64::from_le_bytes(a[..8].try_into().unwrap_or_default()),
                u64::from_le_bytes(a[8..].try_into().unwrap_or_default()),
                u64::from(u32::from_le_bytes([*b, *c, *d, *e])),
            ],
            _ => return Err(self.corrupt(pos, "footer of the wrong length")),
        };
        let summary_empty = summary_start == pos;
        let start_ok = if summary_empty {
            start == 0
        } else {
            start == summary_start as u64
        };
        if !start_ok || offset_start > pos as u64 || (offset_start != 0 && offset_start < start) {
            return Err(self.corrupt(pos, "footer offsets do not match the file"));
        }
        // The summary CRC covers the summary section and the footer up to its CRC field.
        let crc_end = pos + RECORD_PREFIX + 16;
        if crc != 0 && u64::from(crc32fast::hash(&bytes[summary_start..crc_end])) != crc {
            return Err(self.corrupt(pos, "summary section CRC mismatch"));
        }
        let tail = &bytes[next..];
        if tail == MAGIC {
            Ok(())
        } else if tail.len() < MAGIC.len() && MAGIC.starts_with(tail) {
            Err(self.truncated(bytes.len()))
        } else {
            Err(self.corrupt(next, "bad closing magic, or bytes after it"))
        }
    }

    /// Decompresses and checks a chunk, then takes its records; its messages are kept only if
    /// the whole chunk is sound.
    fn chunk(&mut self, body: &[u8]) -> Result<(), String> {
        let Record::Chunk { header, data } =
            parse_record(op::CHUNK, body).map_err(|e| format!("bad chunk header: {e}"))?
        else {
            return Err("bad chunk header".into());
        };
        let content = decompress(&header.compression, &data, header.uncompressed_size)?;
        if header.uncompressed_crc != 0 && crc32fast::hash(&content) != header.uncompressed_crc {
            return Err("chunk CRC mismatch".into());
        }
        let mut staged = Vec::new();
        let mut pos = 0;
        while pos < content.len() {
            let (opcode, record, next) = frame(&content, pos).map_err(|cut| match cut {
                Cut::Short => "a record runs past the end of its chunk".to_string(),
                Cut::Bad(reason) => reason,
            })?;
            match opcode {
                op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                    self.record(opcode, record, &mut staged)?
                }
                _ => return Err(format!("record 0x{opcode:02x} is not allowed in a chunk")),
            }
            pos = next;
        }
        self.recording.messages.append(&mut staged);
        Ok(())
    }

    fn record(&mut self, opcode: u8, body: &[u8], staged: &mut Vec<Message>) -> Result<(), String> {
        let record = parse_record(opcode, body).map_err(|e| format!("bad record: {e}"))?;
        match record {
            Record::Schema { header, .. } => {
                if header.id == 0 {
                    return Err("schema with id 0".into());
                }
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(channel) => {
                let schema = match channel.schema_id {
                    0 => String::new(),
                    id => self.schemas.get(&id).cloned().ok_or_else(|| {
                        format!("channel {} has unknown schema {id}", channel.topic)
                    })?,
                };
                let entry = Channel {
                    topic: channel.topic,
                    schema,
                    message_encoding: channel.message_encoding,
                };
                if let Some(known) = self.channels.get(&channel.id) {
                    let old = &self.recording.channels[known.index];
                    if old.topic != entry.topic || old.schema != entry.schema {
                        return Err(format!("channel {} redefined differently", channel.id));
                    }
                } else {
                    let state = ChannelState {
                        index: self.recording.channels.len(),
                        next_sequence: 0,
                    };
                    self.channels.insert(channel.id, state);
                    self.recording.channels.push(entry);
                }
            }
            Record::Message { header, data } => {
                let channel = self
                    .channels
                    .get_mut(&header.channel_id)
                    .ok_or_else(|| format!("message on unknown channel {}", header.channel_id))?;
                // Our writers number each topic's messages 0, 1, 2, …: a gap means a record was
                // lost (e.g. a chunk whose opcode was damaged and so skipped).
                if header.sequence != channel.next_sequence {
                    return Err(format!(
                        "message {} of channel {} follows message {}: messages are missing",
                        header.sequence,
                        header.channel_id,
                        i64::from(channel.next_sequence) - 1
                    ));
                }
                channel.next_sequence = channel.next_sequence.wrapping_add(1);
                staged.push(Message {
                    channel: channel.index,
                    sequence: header.sequence,
                    data: data.into_owned(),
                });
            }
            _ => {}
        }
        Ok(())
    }

    fn metadata(&mut self, body: &[u8]) -> Result<(), String> {
        if let Record::Metadata(metadata) =
            parse_record(op::METADATA, body).map_err(|e| format!("bad metadata: {e}"))?
            && metadata.name == METADATA_NAME
        {
            self.recording.metadata = metadata.metadata;
        }
        Ok(())
    }

    fn truncated(&self, offset: usize) -> RecordingError {
        RecordingError::Truncated {
            offset: offset as u64,
            recovered_messages: self.recording.messages.len(),
        }
    }

    fn corrupt(&self, offset: usize, reason: impl Into<String>) -> RecordingError {
        RecordingError::Corrupt {
            offset: offset as u64,
            reason: reason.into(),
            recovered_messages: self.recording.messages.len(),
        }
    }
}

/// Whether the file ends with a closing magic after its opening one.
fn ends_closed(bytes: &[u8]) -> bool {
    bytes.len() >= 2 * MAGIC.len() && bytes.ends_with(MAGIC)
}

/// The record at `pos`: opcode, body and where the next record starts.
fn frame(bytes: &[u8], pos: usize) -> Result<(u8, &[u8], usize), Cut> {
    let rest = &bytes[pos..];
    if rest.len() < RECORD_PREFIX {
        return Err(Cut::Short);
    }
    let opcode = rest[0];
    let mut len = [0u8; 8];
    len.copy_from_slice(&rest[1..RECORD_PREFIX]);
    let len = u64::from_le_bytes(len);
    if opcode == 0 {
        return Err(Cut::Bad("record with opcode 0".into()));
    }
    let available = (rest.len() - RECORD_PREFIX) as u64;
    if len > available {
        return Err(Cut::Short);
    }
    let end = RECORD_PREFIX + len as usize;
    Ok((opcode, &rest[RECORD_PREFIX..end], pos + end))
}

fn data_end_crc(body: &[u8]) -> Result<u32, String> {
    match body {
        [a, b, c, d] => Ok(u32::from_le_bytes([*a, *b, *c, *d])),
        _ => Err("data-end record of the wrong length".into()),
    }
}

/// A chunk's records, decompressed without ever holding more than `size` bytes.
fn decompress<'a>(compression: &str, data: &'a [u8], size: u64) -> Result<Cow<'a, [u8]>, String> {
    let content = match compression {
        "" => Cow::Borrowed(data),
        "zstd" => {
            let mut out = Vec::new();
            zstd::stream::read::Decoder::with_buffer(data)
                .and_then(|d| d.take(size.saturating_add(1)).read_to_end(&mut out))
                .map_err(|e| format!("zstd chunk does not decompress: {e}"))?;
            Cow::Owned(out)
        }
        other => {
            return Err(format!(
                "unsupported chunk compression {other:?} (this reader knows zstd and none)"
            ));
        }
    };
    if content.len() as u64 != size {
        return Err(format!(
            "chunk holds {} bytes, its header says {size}",
            content.len()
        ));
    }
    Ok(content)
}
