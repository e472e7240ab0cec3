//! `scaffolding tactile …`: the haptic world's datasets.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::{Args, Subcommand};
use serde::Serialize;

use super::{Failure, print_json};
use scaffolding::recording::{Glance, Recording, RecordingError};

#[derive(Subcommand)]
pub(crate) enum TactileCommand {
    /// Summarise a glance dataset (an MCAP file): glances per object, pose ranges, schemas.
    Info(InfoArgs),
}

#[derive(Args)]
pub(crate) struct InfoArgs {
    /// The MCAP file.
    file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Read a damaged or unfinished file (e.g. FILE.partial of a killed recording) up to its
    /// last intact chunk; the damage is reported on standard error.
    #[arg(long)]
    recover: bool,
}

pub(crate) fn run(cmd: TactileCommand) -> Result<(), Failure> {
    match cmd {
        TactileCommand::Info(args) => info(args),
    }
}

/// The smallest and largest value of a pose component (`null` without glances).
#[derive(Serialize)]
struct Range {
    min: Option<f32>,
    max: Option<f32>,
}

impl Range {
    fn of(values: impl Iterator<Item = f32>) -> Self {
        let (min, max) = values.fold((None, None), |(lo, hi): (Option<f32>, Option<f32>), v| {
            (
                Some(lo.map_or(v, |l| l.min(v))),
                Some(hi.map_or(v, |h| h.max(v))),
            )
        });
        Range { min, max }
    }
}

#[derive(Serialize)]
struct PoseRanges {
    x: Range,
    phi: Range,
}

#[derive(Serialize)]
struct Info {
    glances: usize,
    objects: BTreeMap<String, usize>,
    events: BTreeMap<String, usize>,
    pose_ranges: PoseRanges,
    schemas: Vec<String>,
    metadata: BTreeMap<String, String>,
}

fn counts<'a>(names: impl Iterator<Item = &'a str>) -> BTreeMap<String, usize> {
    let mut counts = BTreeMap::new();
    for name in names {
        *counts.entry(name.to_string()).or_insert(0) += 1;
    }
    counts
}

fn info(args: InfoArgs) -> Result<(), Failure> {
    let bad_file = |e: RecordingError| match e {
        RecordingError::Io { .. } => Failure::Usage(e.to_string()),
        _ => Failure::Usage(format!("{}: {e}", args.file.display())),
    };
    let recording = if args.recover {
        let recovered = Recording::recover(&args.file).map_err(bad_file)?;
        if let Some(damage) = recovered.damage {
            eprintln!("warning: {}: {damage}", args.file.display());
        }
        recovered.recording
    } else {
        Recording::open(&args.file).map_err(bad_file)?
    };
    let glances: Vec<Glance> = recording.glances().map_err(bad_file)?;
    let info = Info {
        glances: glances.len(),
        objects: counts(glances.iter().map(|g| g.object.as_str())),
        events: counts(glances.iter().map(|g| g.event.as_str())),
        pose_ranges: PoseRanges {
            x: Range::of(glances.iter().map(|g| g.x)),
            phi: Range::of(glances.iter().map(|g| g.phi)),
        },
        schemas: recording.schemas(),
        metadata: recording.metadata().clone(),
    };
    if args.json {
        return print_json(&info);
    }
    println!(
        "{}: {} glances ({} messages)",
        args.file.display(),
        info.glances,
        recording.message_count()
    );
    for (object, n) in &info.objects {
        println!("  {object:<24} {n:>8}");
    }
    let range = |r: &Range| match (r.min, r.max) {
        (Some(lo), Some(hi)) => format!("[{lo:.4}, {hi:.4}]"),
        _ => "-".to_string(),
    };
    println!(
        "x {}, phi {}",
        range(&info.pose_ranges.x),
        range(&info.pose_ranges.phi)
    );
    println!("events: {:?}", info.events);
    println!("schemas: {}", info.schemas.join(", "));
    if let Some(command) = info.metadata.get("command") {
        println!("written by: {command}");
    }
    Ok(())
}
