//! MCAP recording: tactile glance datasets and world episodes, in one file format that
//! standard robotics tools (Foxglove, the `mcap` CLI, the `mcap` Python package) open.
//!
//! - [`RecordingWriter`] writes zstd-compressed chunks, finishes a chunk every
//!   [`ChunkLimits`] messages or bytes and hands it to the operating system at once, so a killed
//!   writer loses at most its last chunk. It writes to `FILE.partial` and renames the file into
//!   place when [`RecordingWriter::finish`] succeeds, so a half-written file never looks complete.
//! - [`Recording`] reads a file strictly ([`Recording::open`]: every CRC checked, any damage a
//!   [`RecordingError`]) or in recovery mode ([`Recording::recover`]: every message up to the
//!   last intact chunk, and what stopped the read).
//! - [`write_dataset`] records a simulated tactile dataset.
//! - The messages ([`Glance`], [`WorldStep`] and their images) and their topics are described
//!   in `docs/recording.md`; log times count ticks of [`TICK_NS`], never the wall clock, so the
//!   same run gives the same bytes.
//!
//! ```
//! use scaffolding::recording::{ChunkLimits, Glance, Provenance, Recording, RecordingWriter};
//!
//! let dir = std::env::temp_dir().join(format!("recording-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! let path = dir.join("glances.mcap");
//! let provenance = Provenance { command: "example".into(), seed: 0, ..Default::default() };
//! let mut writer = RecordingWriter::create(&path, &provenance, ChunkLimits::default())?;
//! let glance = Glance {
//!     object: "edge".into(), x: 0.5, phi: 0.1, event: "tactile".into(), depth: 0.8,
//!     pressure: [0.25; 256],
//! };
//! writer.write_glance(&glance)?;
//! writer.finish()?;
//! let glances = Recording::open(&path)?.glances()?;
//! assert_eq!(glances, vec![glance]);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod dataset;
mod framing;
mod reader;
mod schema;
mod writer;

pub use dataset::write_dataset;

pub use reader::{Recording, Recovered};
pub use schema::{
    GLANCE_SCHEMA, GLIMPSES_SCHEMA, Glance, METADATA_NAME, PlanarPose, RAW_IMAGE_SCHEMA,
    StepGlimpses, TACTILE_SIDE, TACTILE_TAXELS, TICK_NS, TOPIC_AGENT_IMAGE, TOPIC_GLANCE,
    TOPIC_GLIMPSES, TOPIC_PRESSURE, TOPIC_WORLD_STEP, WORLD_STEP_SCHEMA, WorldStep,
};
pub use writer::{ChunkLimits, Provenance, RecordingWriter, partial_path};

/// Everything that can go wrong writing or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be opened, read, written or renamed.
    #[error("cannot access {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file ends before its footer (a writer that was killed, or a cut copy).
    /// [`Recording::recover`] returns the messages of the intact chunks.
    #[error(
        "the recording is truncated at byte {offset}: it ends before its footer \
         ({recovered_messages} messages in intact chunks can be recovered)"
    )]
    Truncated {
        /// Where the file ends.
        offset: u64,
        /// Messages in the chunks before the cut.
        recovered_messages: usize,
    },
    /// The bytes are not a valid MCAP file: a bad magic, a failed CRC, a malformed record.
    #[error(
        "the recording is corrupt (found by byte {offset}): {reason} \
         ({recovered_messages} messages before it can be recovered)"
    )]
    Corrupt {
        /// How far the file had been read when the damage was found.
        offset: u64,
        /// What is wrong.
        reason: String,
        /// Messages in the intact chunks before the damage.
        recovered_messages: usize,
    },
    /// A message does not follow its schema (or a value cannot be written in it).
    #[error("message on {topic} does not follow its schema: {reason}")]
    Schema {
        /// The topic.
        topic: String,
        /// What is wrong.
        reason: String,
    },
    /// The MCAP library failed while writing.
    #[error("cannot write MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
}
