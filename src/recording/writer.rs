//! The chunked, crash-tolerant MCAP writer.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use serde::Serialize;

use super::RecordingError;
use super::schema::{
    GLANCE_JSON_SCHEMA, GLANCE_SCHEMA, GLIMPSES_JSON_SCHEMA, GLIMPSES_SCHEMA, Glance, GlanceJson,
    METADATA_NAME, RAW_IMAGE_JSON_SCHEMA, RAW_IMAGE_SCHEMA, StepGlimpses, TICK_NS,
    TOPIC_AGENT_IMAGE, TOPIC_GLANCE, TOPIC_GLIMPSES, TOPIC_PRESSURE, TOPIC_WORLD_STEP,
    WORLD_STEP_JSON_SCHEMA, WORLD_STEP_SCHEMA, WorldStep, mono8_image, pressure_image,
};
use crate::atomic;

/// When the writer finishes a chunk and hands it to the operating system. A killed writer
/// loses at most one chunk: up to `messages` messages or about `bytes` bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkLimits {
    /// Messages per chunk at most.
    pub messages: usize,
    /// Uncompressed message bytes after which a chunk is finished; far below the 64 MiB that
    /// the reader accepts in one chunk.
    pub bytes: usize,
}

impl Default for ChunkLimits {
    fn default() -> Self {
        ChunkLimits {
            // About 500 glances (two messages each), or 100 world steps (their 84 × 84 images
            // make them ~10 kB): small enough that a crash costs little, large enough that
            // zstd finds the redundancy between messages.
            messages: 1000,
            bytes: 1 << 20,
        }
    }
}

/// What produced a recording, written into its `scaffolding` metadata record together with
/// the package version.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Provenance {
    /// The command line (or API call) that produced the file.
    pub command: String,
    /// The seed of the run.
    pub seed: u64,
    /// Further facts a reader needs to reproduce the data (for a tactile dataset its contact
    /// `model` and `sensor`), written beside the others.
    pub setup: BTreeMap<String, String>,
}

#[derive(Clone, Copy)]
enum Topic {
    Pressure,
    Glance,
    AgentImage,
    WorldStep,
    Glimpses,
}

impl Topic {
    const COUNT: usize = 5;

    fn name(self) -> &'static str {
        match self {
            Topic::Pressure => TOPIC_PRESSURE,
            Topic::Glance => TOPIC_GLANCE,
            Topic::AgentImage => TOPIC_AGENT_IMAGE,
            Topic::WorldStep => TOPIC_WORLD_STEP,
            Topic::Glimpses => TOPIC_GLIMPSES,
        }
    }

    fn schema(self) -> (&'static str, &'static str) {
        match self {
            Topic::Pressure | Topic::AgentImage => (RAW_IMAGE_SCHEMA, RAW_IMAGE_JSON_SCHEMA),
            Topic::Glance => (GLANCE_SCHEMA, GLANCE_JSON_SCHEMA),
            Topic::WorldStep => (WORLD_STEP_SCHEMA, WORLD_STEP_JSON_SCHEMA),
            Topic::Glimpses => (GLIMPSES_SCHEMA, GLIMPSES_JSON_SCHEMA),
        }
    }
}

/// Writes glances and world steps into an MCAP file.
///
/// The file is written as `PATH.partial` and renamed to `PATH` by [`finish`](Self::finish);
/// after a crash the `.partial` file stays, and [`Recording::recover`](super::Recording::recover)
/// reads every chunk it finished.
pub struct RecordingWriter {
    mcap: mcap::Writer<File>,
    path: PathBuf,
    partial: PathBuf,
    limits: ChunkLimits,
    channels: [Option<u16>; Topic::COUNT],
    chunk_messages: usize,
    chunk_bytes: usize,
    glances: u64,
    world_steps: u64,
}

/// The temporary name a recording has until it is finished: `PATH.partial`.
#[must_use]
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

impl RecordingWriter {
    /// Creates `PATH.partial` and writes the header and the provenance metadata.
    pub fn create(
        path: &Path,
        provenance: &Provenance,
        limits: ChunkLimits,
    ) -> Result<Self, RecordingError> {
        let partial = partial_path(path);
        let io = |source| RecordingError::Io {
            path: partial.display().to_string(),
            source,
        };
        let file = File::create(&partial).map_err(io)?;
        // Buffered chunks (no seeking back into a chunk) reach the file whole, in one write,
        // when finished: the file never holds a half-written chunk that is not at its end.
        // Unbuffered `File`: every finished chunk is with the operating system at once.
        // Single-threaded zstd so the bytes do not depend on the machine.
        let options = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(None)
            .disable_seeking(true);
        let mut mcap = options.create(file)?;
        let mut metadata = provenance.setup.clone();
        metadata.extend([
            ("command".to_string(), provenance.command.clone()),
            ("seed".to_string(), provenance.seed.to_string()),
            ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            (
                "producer".to_string(),
                format!("scaffolding {}", env!("CARGO_PKG_VERSION")),
            ),
        ]);
        mcap.write_metadata(&Metadata {
            name: METADATA_NAME.to_string(),
            metadata,
        })?;
        Ok(RecordingWriter {
            mcap,
            path: path.to_path_buf(),
            partial,
            limits,
            channels: [None; Topic::COUNT],
            chunk_messages: 0,
            chunk_bytes: 0,
            glances: 0,
            world_steps: 0,
        })
    }

    /// Writes one glance: its pressure image and its `scaffolding.Glance` message.
    pub fn write_glance(&mut self, glance: &Glance) -> Result<(), RecordingError> {
        let finite = [glance.x, glance.phi, glance.depth]
            .iter()
            .chain(&glance.pressure)
            .all(|v| v.is_finite());
        if !finite {
            return Err(invalid(TOPIC_GLANCE, "non-finite pose, depth or pressure"));
        }
        let index = self.glances;
        let time = index * TICK_NS;
        self.write(
            Topic::Pressure,
            index,
            time,
            &pressure_image(&glance.pressure, time),
        )?;
        let json = GlanceJson {
            index,
            object: glance.object.clone(),
            x: glance.x,
            phi: glance.phi,
            event: glance.event.clone(),
            depth: glance.depth,
        };
        self.write(Topic::Glance, index, time, &json)?;
        self.glances += 1;
        self.end_frame()
    }

    /// Writes one world step and the agent image after it (`side × side` bytes, row-major).
    pub fn write_world_step(
        &mut self,
        step: &WorldStep,
        agent_image: &[u8],
        side: usize,
    ) -> Result<(), RecordingError> {
        self.write_world_step_with(step, agent_image, side, None)
    }

    /// [`write_world_step`](Self::write_world_step) with the glimpses a policy took on the
    /// image, in the same frame (a file's every world step has them, or none).
    pub fn write_world_step_with_glimpses(
        &mut self,
        step: &WorldStep,
        agent_image: &[u8],
        side: usize,
        glimpses: &StepGlimpses,
    ) -> Result<(), RecordingError> {
        let finite = glimpses
            .locations
            .iter()
            .chain(&glimpses.centres)
            .flatten()
            .all(|v| v.is_finite());
        if !finite || glimpses.locations.len() != glimpses.centres.len() {
            return Err(invalid(
                TOPIC_GLIMPSES,
                "non-finite glimpses, or locations and centres of different lengths",
            ));
        }
        self.write_world_step_with(step, agent_image, side, Some(glimpses))
    }

    fn write_world_step_with(
        &mut self,
        step: &WorldStep,
        agent_image: &[u8],
        side: usize,
        glimpses: Option<&StepGlimpses>,
    ) -> Result<(), RecordingError> {
        if agent_image.len() != side * side {
            return Err(invalid(
                TOPIC_AGENT_IMAGE,
                format!("{} bytes for a {side}×{side} image", agent_image.len()),
            ));
        }
        let finite = [step.target, step.tool]
            .iter()
            .flat_map(|p| [p.x, p.y, p.angle])
            .chain([step.reward])
            .all(f32::is_finite);
        if !finite {
            return Err(invalid(TOPIC_WORLD_STEP, "non-finite pose or reward"));
        }
        let index = self.world_steps;
        let time = index * TICK_NS;
        self.write(Topic::WorldStep, index, time, step)?;
        self.write(
            Topic::AgentImage,
            index,
            time,
            &mono8_image(agent_image, side, time),
        )?;
        if let Some(glimpses) = glimpses {
            self.write(Topic::Glimpses, index, time, glimpses)?;
        }
        self.world_steps += 1;
        self.end_frame()
    }

    /// Writes the last chunk and the summary, and renames `PATH.partial` to `PATH` once the
    /// file is on the disk ([`atomic::finish_partial`]). Returns the number of messages written.
    pub fn finish(mut self) -> Result<u64, RecordingError> {
        let summary = self.mcap.finish()?;
        let file = self.mcap.into_inner();
        atomic::finish_partial(&file, &self.partial, &self.path).map_err(|source| {
            RecordingError::Io {
                path: self.path.display().to_string(),
                source,
            }
        })?;
        Ok(summary
            .stats
            .map(|stats| stats.message_count)
            .unwrap_or_default())
    }

    fn channel(&mut self, topic: Topic) -> Result<u16, RecordingError> {
        if let Some(id) = self.channels[topic as usize] {
            return Ok(id);
        }
        let (name, text) = topic.schema();
        let schema = self.mcap.add_schema(name, "jsonschema", text.as_bytes())?;
        let id = self
            .mcap
            .add_channel(schema, topic.name(), "json", &BTreeMap::new())?;
        self.channels[topic as usize] = Some(id);
        Ok(id)
    }

    fn write(
        &mut self,
        topic: Topic,
        index: u64,
        time: u64,
        message: &impl Serialize,
    ) -> Result<(), RecordingError> {
        let channel_id = self.channel(topic)?;
        let data = serde_json::to_vec(message).map_err(|e| invalid(topic.name(), e.to_string()))?;
        let sequence = u32::try_from(index)
            .map_err(|_| invalid(topic.name(), "more than 2³² messages on one topic"))?;
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: time,
            publish_time: time,
        };
        self.mcap.write_to_known_channel(&header, &data)?;
        self.chunk_messages += 1;
        self.chunk_bytes += data.len();
        Ok(())
    }

    /// Finishes the chunk once it is full, never between the two messages of a glance or a
    /// step, so recovered files hold whole frames.
    fn end_frame(&mut self) -> Result<(), RecordingError> {
        if self.chunk_messages >= self.limits.messages || self.chunk_bytes >= self.limits.bytes {
            self.mcap.flush()?;
            self.chunk_messages = 0;
            self.chunk_bytes = 0;
        }
        Ok(())
    }
}

fn invalid(topic: &str, reason: impl Into<String>) -> RecordingError {
    RecordingError::Schema {
        topic: topic.to_string(),
        reason: reason.into(),
    }
}
