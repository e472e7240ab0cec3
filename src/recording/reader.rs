//! Reading recordings strictly or in recovery mode.
//!
//! The bytes stream through the mcap crate's sans-io [`LinearReader`]: it frames the records,
//! decompresses each chunk and checks its CRC before it yields a record inside it, and checks
//! the data-section CRC, the summary CRC and the closing magic. Schemas and channels are linked
//! by mcap's [`ChannelAccumulator`]. This module adds what the crate leaves to its callers: the
//! header comes first, the data-end and footer records come once and in order, and each
//! channel's sequence numbers have no gap. Damage of any kind ends the read with a
//! [`RecordingError`] and keeps every message before it: those of the intact chunks.

use std::collections::hash_map::Entry;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fs::File;
use std::io::{BufReader, ErrorKind, Read};
use std::path::Path;
use std::sync::Arc;

use mcap::read::{ChannelAccumulator, parse_record};
use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{MAGIC, McapError};

use super::RecordingError;
use super::framing::ChunkFraming;
use super::schema::{
    GLANCE_SCHEMA, GLIMPSES_SCHEMA, Glance, GlanceJson, METADATA_NAME, RAW_IMAGE_SCHEMA,
    StepGlimpses, TOPIC_AGENT_IMAGE, TOPIC_GLANCE, TOPIC_GLIMPSES, TOPIC_PRESSURE,
    TOPIC_WORLD_STEP, WORLD_STEP_SCHEMA, WorldStep, decode_json, decode_mono8, decode_pressure,
};

/// The longest record or chunk (compressed or not) the reader accepts. Our chunks hold about
/// 1 MiB ([`ChunkLimits`](super::ChunkLimits)); the bound keeps a damaged length field from
/// making the reader allocate without limit. The reader allocates a chunk's uncompressed size
/// before it decompresses, so the bound is what a few damaged bytes can cost: with 1 GiB a
/// flipped bit in a 6 kB file made it allocate and zero 512 MiB (found by `fuzz/`).
const RECORD_LIMIT: usize = 64 << 20;

/// The most bytes taken from the source at once, so a damaged length asks for no more memory
/// than the file has.
const READ_BLOCK: usize = 1 << 20;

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
    channels: Vec<Arc<mcap::Channel<'static>>>,
    messages: Vec<Message>,
    metadata: BTreeMap<String, String>,
}

/// What a recovery read found: the intact part, and what ended the read early (`None` for an
/// undamaged file).
#[derive(Debug)]
pub struct Recovered {
    /// Every message of the chunks before the damage.
    pub recording: Recording,
    /// The truncation, corruption or read error that ended the read.
    pub damage: Option<RecordingError>,
}

impl Recovered {
    /// The recording if the read reached the end undamaged, else what stopped it.
    fn strict(self) -> Result<Recording, RecordingError> {
        match self.damage {
            None => Ok(self.recording),
            Some(err) => Err(err),
        }
    }
}

impl Recording {
    /// Reads a whole file, strictly: a truncated or damaged file is an error.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        Self::recover(path)?.strict()
    }

    /// Reads every message up to the last intact chunk of a file, e.g. the `.partial` file of
    /// a killed writer. Fails only when the file cannot be opened.
    pub fn recover(path: &Path) -> Result<Recovered, RecordingError> {
        let name = path.display().to_string();
        let file = File::open(path).map_err(|source| RecordingError::Io {
            path: name.clone(),
            source,
        })?;
        Ok(Self::read(BufReader::new(file), name))
    }

    /// [`open`](Self::open) on bytes in memory.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, RecordingError> {
        Self::recover_bytes(bytes).strict()
    }

    /// [`recover`](Self::recover) on bytes in memory.
    #[must_use]
    pub fn recover_bytes(bytes: &[u8]) -> Recovered {
        Self::read(bytes, "the bytes in memory".into())
    }

    /// Streams `source` through the linear reader until its end or the first damage; `name`
    /// says what failed in an I/O error.
    fn read(source: impl Read, name: String) -> Recovered {
        let options = LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true)
            .with_record_length_limit(RECORD_LIMIT);
        let mut linear = LinearReader::new_with_options(options);
        let mut source = Source {
            inner: source,
            name,
            read: 0,
            tail: Vec::new(),
            framing: ChunkFraming::default(),
        };
        let mut contents = Contents::default();
        let stop = loop {
            let step = match linear.next_event() {
                None => break None,
                Some(Err(err)) => Err(Stop::from(err)),
                Some(Ok(LinearReadEvent::ReadRequest(want))) => source.fill(&mut linear, want),
                Some(Ok(LinearReadEvent::Record { opcode, data })) => contents.record(opcode, data),
            };
            if let Err(stop) = step {
                break Some(stop);
            }
        };
        let recovered_messages = contents.recording.messages.len();
        Recovered {
            recording: contents.recording,
            damage: stop.map(|stop| source.damage(stop, recovered_messages)),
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
        let names: BTreeSet<&str> = self.channels.iter().map(|c| schema_name(c)).collect();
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

    /// The glimpses of every world step, in file order (empty for a file without them, which
    /// an attention policy did not write); each pairs with the world step of its sequence
    /// number.
    pub fn world_glimpses(&self) -> Result<Vec<StepGlimpses>, RecordingError> {
        let has_glimpses = self.channels.iter().any(|c| c.topic == TOPIC_GLIMPSES);
        if !has_glimpses {
            return Ok(Vec::new());
        }
        let (glimpses, _) = self.pairs(
            (TOPIC_GLIMPSES, GLIMPSES_SCHEMA),
            (TOPIC_WORLD_STEP, WORLD_STEP_SCHEMA),
        )?;
        glimpses
            .into_iter()
            .map(|m| decode_json(TOPIC_GLIMPSES, &m.data))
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
            let found = schema_name(channel);
            if found != expected || channel.message_encoding != "json" {
                return Err(schema(
                    &channel.topic,
                    format!(
                        "channel has schema {found:?} in encoding {:?}, expected {expected:?} in json",
                        channel.message_encoding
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

/// The name of a channel's schema; empty for a channel without one.
fn schema_name<'a>(channel: &'a mcap::Channel<'_>) -> &'a str {
    channel.schema.as_ref().map_or("", |s| s.name.as_str())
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

/// What ended a read early.
enum Stop {
    /// The bytes end before the file does.
    Eof,
    /// The bytes cannot be right.
    Bad(String),
    /// The source could not be read.
    Io(std::io::Error),
}

impl From<McapError> for Stop {
    fn from(err: McapError) -> Self {
        match err {
            McapError::UnexpectedEof => Stop::Eof,
            other => Stop::Bad(other.to_string()),
        }
    }
}

/// The bytes of a recording, counted as they are handed to the linear reader.
struct Source<R> {
    inner: R,
    /// What the bytes are called in an I/O error.
    name: String,
    /// Bytes handed to the reader so far.
    read: u64,
    /// The last bytes handed over, a magic's length of them (all, when there are fewer): they
    /// tell a cut file from one with a damaged length field.
    tail: Vec<u8>,
    /// Where the reader must stop before a record that overruns its chunk.
    framing: ChunkFraming,
}

impl<R: Read> Source<R> {
    /// Hands the reader up to `want` more bytes; none at the end of the source.
    fn fill(&mut self, linear: &mut LinearReader, want: usize) -> Result<(), Stop> {
        self.check_framing()?;
        let buf = linear.insert(want.min(READ_BLOCK));
        let mut got = loop {
            match self.inner.read(buf) {
                Ok(got) => break got,
                Err(err) if err.kind() == ErrorKind::Interrupted => {}
                Err(err) => return Err(Stop::Io(err)),
            }
        };
        self.framing.feed(&buf[..got]);
        self.check_framing()?;
        if let Some((at, _)) = self.framing.overrun() {
            // The reader gets the bytes before the overrunning record only.
            got = got.min((at - self.read) as usize);
        }
        self.tail
            .extend_from_slice(&buf[got.saturating_sub(MAGIC.len())..got]);
        self.tail
            .drain(..self.tail.len().saturating_sub(MAGIC.len()));
        self.read += got as u64;
        linear.notify_read(got);
        Ok(())
    }

    /// Stops the read once every byte before an overrunning record is handed over.
    fn check_framing(&self) -> Result<(), Stop> {
        match self.framing.overrun() {
            Some((at, why)) if at <= self.read => Err(Stop::Bad(why.into())),
            _ => Ok(()),
        }
    }

    /// The error for what stopped the read, `recovered_messages` after the start.
    fn damage(&self, stop: Stop, recovered_messages: usize) -> RecordingError {
        let corrupt = |reason: String| RecordingError::Corrupt {
            offset: self.read,
            reason,
            recovered_messages,
        };
        match stop {
            Stop::Io(source) => RecordingError::Io {
                path: self.name.clone(),
                source,
            },
            Stop::Bad(reason) => corrupt(reason),
            Stop::Eof if self.read < MAGIC.len() as u64 && !MAGIC.starts_with(&self.tail) => {
                corrupt("not an MCAP file (no magic)".into())
            }
            // A file cut short rarely ends in the closing magic; one that does has a damaged
            // length field.
            Stop::Eof if self.read >= 2 * MAGIC.len() as u64 && self.tail.ends_with(MAGIC) => {
                corrupt("a record runs past the end of the file".into())
            }
            Stop::Eof => RecordingError::Truncated {
                offset: self.read,
                recovered_messages,
            },
        }
    }
}

/// Where in the file a record is.
#[derive(Clone, Copy, Default, PartialEq, Eq)]
enum Section {
    /// Before the header.
    #[default]
    Start,
    /// After the header, before the data-end record.
    Data,
    /// After the data-end record.
    Summary,
}

/// The recording as its records arrive.
#[derive(Default)]
struct Contents {
    section: Section,
    links: ChannelAccumulator<'static>,
    /// Channel id → its entry in `recording.channels`.
    channels: HashMap<u16, ChannelState>,
    recording: Recording,
}

impl Contents {
    fn record(&mut self, opcode: u8, data: &[u8]) -> Result<(), Stop> {
        let bad = |reason: &str| Err(Stop::Bad(reason.into()));
        match (self.section, opcode) {
            (Section::Start, op::HEADER) => self.section = Section::Data,
            (Section::Start, _) => return bad("the first record is not a header"),
            (_, op::HEADER) => return bad("a second header record"),
            (Section::Data, op::DATA_END) if data.len() != 4 => {
                return bad("data-end record of the wrong length");
            }
            (Section::Data, op::DATA_END) => self.section = Section::Summary,
            (Section::Summary, op::DATA_END) => return bad("a second data-end record"),
            (Section::Data, op::FOOTER) => return bad("footer before the data-end record"),
            // The summary repeats schemas and channels; its CRC covers it.
            (Section::Summary, _) => {}
            (Section::Data, op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA) => {
                let record = parse_record(opcode, data)
                    .map_err(|e| Stop::Bad(format!("bad record: {e}")))?;
                self.data_record(record)?;
            }
            // Indexes, statistics, attachments and private records are not needed to read
            // the messages; the data-section CRC covers them.
            (Section::Data, _) => {}
        }
        Ok(())
    }

    fn data_record(&mut self, record: Record) -> Result<(), Stop> {
        match record {
            Record::Schema { header, data } => self.links.add_schema_from_slice(header, &data)?,
            Record::Channel(channel) => {
                let id = channel.id;
                self.links.add_channel(channel)?;
                if let Entry::Vacant(entry) = self.channels.entry(id)
                    && let Some(linked) = self.links.get(id)
                {
                    entry.insert(ChannelState {
                        index: self.recording.channels.len(),
                        next_sequence: 0,
                    });
                    self.recording.channels.push(linked);
                }
            }
            Record::Message { header, data } => {
                let channel =
                    self.channels
                        .get_mut(&header.channel_id)
                        .ok_or(McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        ))?;
                // Our writers number each channel's messages 0, 1, 2, …: a gap means a record
                // was lost (e.g. a chunk whose opcode was damaged and so skipped).
                if header.sequence != channel.next_sequence {
                    return Err(Stop::Bad(format!(
                        "message {} of channel {} follows message {}: messages are missing",
                        header.sequence,
                        header.channel_id,
                        i64::from(channel.next_sequence) - 1
                    )));
                }
                channel.next_sequence = channel.next_sequence.wrapping_add(1);
                self.recording.messages.push(Message {
                    channel: channel.index,
                    sequence: header.sequence,
                    data: data.into_owned(),
                });
            }
            Record::Metadata(metadata) if metadata.name == METADATA_NAME => {
                self.recording.metadata = metadata.metadata;
            }
            _ => {}
        }
        Ok(())
    }
}
