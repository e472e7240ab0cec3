//! What the two `info` subcommands share: their arguments, opening a recording (damaged or
//! not) and the message for a file that holds the other kind of recording.

use std::path::{Path, PathBuf};

use clap::Args;
use scaffolding::recording::{GLANCE_SCHEMA, Recording, RecordingError, WORLD_STEP_SCHEMA};

use super::Failure;

/// The arguments of `tactile info` and `world info`.
#[derive(Args)]
pub(crate) struct InfoArgs {
    /// The MCAP file.
    pub(crate) file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub(crate) json: bool,
    /// Read a damaged or unfinished file (e.g. FILE.partial of a killed recording) up to its
    /// last intact chunk; the damage is reported on standard error.
    #[arg(long)]
    pub(crate) recover: bool,
}

/// What a recording holds: one `info` subcommand each.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Content {
    Glances,
    WorldEpisodes,
}

impl Content {
    fn name(self) -> &'static str {
        match self {
            Content::Glances => "tactile glances",
            Content::WorldEpisodes => "world episodes",
        }
    }

    fn schema(self) -> &'static str {
        match self {
            Content::Glances => GLANCE_SCHEMA,
            Content::WorldEpisodes => WORLD_STEP_SCHEMA,
        }
    }

    fn command(self) -> &'static str {
        match self {
            Content::Glances => "scaffolding tactile info",
            Content::WorldEpisodes => "scaffolding world info",
        }
    }
}

/// Opens `args.file` for an `info` subcommand that reads `wanted`, and reads its messages
/// with `read`. Damage is a usage error naming the file; with `--recover`, the intact part
/// is read and the damage reported on standard error. A file with none of `wanted` but the
/// other content is a usage error naming the subcommand that reads it.
pub(crate) fn read_for_info<T>(
    args: &InfoArgs,
    wanted: Content,
    read: impl FnOnce(&Recording) -> Result<Vec<T>, RecordingError>,
) -> Result<(Recording, Vec<T>), Failure> {
    let file = args.file.display();
    let recording = open_recording(&args.file, args.recover)?;
    let items = read(&recording).map_err(|e| Failure::Usage(format!("{file}: {e}")))?;
    let other = match wanted {
        Content::Glances => Content::WorldEpisodes,
        Content::WorldEpisodes => Content::Glances,
    };
    if items.is_empty() && recording.schemas().iter().any(|s| s == other.schema()) {
        return Err(Failure::Usage(format!(
            "{file} holds {}, not {} (see `{}`)",
            other.name(),
            wanted.name(),
            other.command()
        )));
    }
    Ok((recording, items))
}

/// Opens an MCAP recording: damage is a usage error naming the file; with `recover`, the
/// intact part is read and the damage reported on standard error.
fn open_recording(file: &Path, recover: bool) -> Result<Recording, Failure> {
    let bad_file = |e: RecordingError| match e {
        RecordingError::Io { .. } => Failure::Usage(e.to_string()),
        _ => Failure::Usage(format!("{}: {e}", file.display())),
    };
    if recover {
        let recovered = Recording::recover(file).map_err(bad_file)?;
        if let Some(damage) = recovered.damage {
            eprintln!("warning: {}: {damage}", file.display());
        }
        Ok(recovered.recording)
    } else {
        Recording::open(file).map_err(bad_file)
    }
}
