//! `scaffolding tactile …`: the stimulus objects, single haptic glances and glance datasets.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::{Args, Subcommand};
use serde::Serialize;

use super::image::{Pixels, write_png};
use super::output::{Overwrite, check_file, check_recording};
use super::recording::{Content, InfoArgs, read_for_info};
use super::values::at_least_one;
use super::{Failure, bar, command_line, print_json, with_threads};
use scaffolding::recording::{Provenance, Recording, write_dataset};
use scaffolding::tactile::{
    ControllerConfig, Error, Grid, LEVELS, Model, STIMULI, SensorConfig, SensorPose, Simulator,
    catch_panic, object_index,
};

/// Side of one taxel in the PNG (pixels), so the 16 × 16 image is visible.
const PNG_SCALE: usize = 16;

#[derive(Subcommand)]
pub(crate) enum TactileCommand {
    /// List the stimulus objects, one name a line, with their profiles.
    Objects,
    /// Execute one haptic glance and print the pressure image.
    Glance(GlanceArgs),
    /// Simulate a glance dataset (the thesis' grid or the floating sensor's) into an MCAP file.
    Record(RecordArgs),
    /// Summarise a glance dataset (an MCAP file): glances per object, pose ranges, schemas.
    Info(InfoArgs),
}

/// `--model`: the contact model.
#[derive(Clone, Copy, clap::ValueEnum)]
enum ModelArg {
    Patch,
    Point,
}

impl From<ModelArg> for Model {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Patch => Model::Patch,
            ModelArg::Point => Model::Point,
        }
    }
}

#[derive(Args)]
pub(crate) struct GlanceArgs {
    /// Stimulus object (see `scaffolding tactile objects`).
    #[arg(long)]
    object: String,
    /// Position across the exploration zone, in [−1, 1].
    #[arg(long, allow_negative_numbers = true)]
    x: f32,
    /// Tilt about the y axis in radians, in [−0.3π, 0.3π].
    #[arg(long, allow_negative_numbers = true)]
    phi: f32,
    /// Contact model: patch (every taxel follows its own penetration, edges image as lines)
    /// or point (the thesis' Gaussians around two contact points).
    #[arg(long, value_enum, default_value = "patch")]
    model: ModelArg,
    /// Seed of the reading noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Also write the image as a PNG file (.png; scaled to its peak, 16 pixels a taxel).
    #[arg(long)]
    png: Option<PathBuf>,
    #[command(flatten)]
    force: Overwrite,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
#[command(group(clap::ArgGroup::new("poses").required(true).args(["grid", "floating"])))]
pub(crate) struct RecordArgs {
    /// Poses per object, `NXxNPHI` over x ∈ [−1, 1] and φ ∈ [−0.3π, 0.3π] (the thesis: 41x41).
    #[arg(long, value_parser = parse_grid)]
    grid: Option<Grid>,
    /// The floating sensor's dataset (App. C): the half-pitch sensor on a fine grid.
    #[arg(long)]
    floating: bool,
    /// With `--floating`: about this many glances in all (a square grid per object).
    #[arg(long, requires = "floating", default_value_t = Grid::FLOATING.len() * STIMULI.len(),
          value_parser = at_least_one::<usize>)]
    n: usize,
    /// Objects, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    objects: Vec<String>,
    /// Contact model: patch (every taxel follows its own penetration, edges image as lines)
    /// or point (the thesis' Gaussians around two contact points).
    #[arg(long, value_enum, default_value = "patch")]
    model: ModelArg,
    /// Seed of the reading noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (default: all cores); the file is the same for any number.
    #[arg(long, value_parser = at_least_one::<usize>)]
    threads: Option<usize>,
    /// The MCAP file to write (.mcap).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    force: Overwrite,
}

/// A failed simulator call: a panic caught inside it exits with 2, as a bad argument does,
/// since the pose it names is the input the simulator could not take.
fn simulation_failure(e: Error) -> Failure {
    match e {
        Error::Simulator { .. } => Failure::Usage(e.to_string()),
        e => Failure::runtime(e),
    }
}

fn parse_grid(text: &str) -> Result<Grid, String> {
    let parse = |v: &str| v.trim().parse::<usize>().ok().filter(|&n| n >= 2);
    match text
        .split_once(['x', 'X'])
        .map(|(a, b)| (parse(a), parse(b)))
    {
        Some((Some(nx), Some(nphi))) => Ok(Grid { nx, nphi }),
        _ => Err(format!(
            "expected NXxNPHI with both at least 2 (e.g. 41x41), got `{text}`"
        )),
    }
}

pub(crate) fn run(cmd: TactileCommand) -> Result<(), Failure> {
    match cmd {
        TactileCommand::Objects => {
            for p in &STIMULI {
                println!("{}\t{}", p.name, p.description);
            }
            Ok(())
        }
        TactileCommand::Glance(args) => glance(args),
        TactileCommand::Record(args) => record(args),
        TactileCommand::Info(args) => info(args),
    }
}

#[derive(Serialize)]
struct GlanceReport<'a> {
    object: &'a str,
    x: f32,
    phi: f32,
    model: &'static str,
    event: &'static str,
    depth: f32,
    pressure: Vec<Vec<f32>>,
}

fn record(args: RecordArgs) -> Result<(), Failure> {
    check_recording("--out", &args.out, args.force)?;
    let usage = |e: scaffolding::tactile::Error| Failure::Usage(e.to_string());
    let objects = if args.objects.is_empty() {
        (0..STIMULI.len()).collect()
    } else {
        args.objects
            .iter()
            .map(|name| object_index(name))
            .collect::<Result<Vec<_>, _>>()
            .map_err(usage)?
    };
    let (grid, base, sensor_name) = match args.grid {
        Some(grid) => (grid, SensorConfig::default(), "arm"),
        None => {
            let side = ((args.n as f64 / objects.len() as f64).sqrt().round() as usize).max(2);
            let grid = Grid {
                nx: side,
                nphi: side,
            };
            (grid, SensorConfig::floating(), "floating")
        }
    };
    let model: Model = args.model.into();
    let sensor = SensorConfig { model, ..base };
    let sim = Simulator::new(sensor, ControllerConfig::default()).map_err(usage)?;
    let glances = grid.len() * objects.len();
    let progress = bar("simulate", glances as u64);
    let dataset = with_threads(args.threads, || {
        sim.dataset_with_progress(grid, &objects, args.seed, &|| progress.inc(1))
    })?
    .map_err(simulation_failure)?;
    progress.finish_and_clear();
    let progress = bar("write", glances as u64);
    let provenance = Provenance {
        command: command_line(),
        seed: args.seed,
        setup: BTreeMap::from([
            ("model".to_string(), model.name().to_string()),
            ("sensor".to_string(), sensor_name.to_string()),
        ]),
    };
    let messages = write_dataset(&dataset, &args.out, &provenance, &|| progress.inc(1))
        .map_err(Failure::runtime)?;
    progress.finish_and_clear();
    eprintln!(
        "wrote {glances} glances ({}×{} poses × {} objects, {messages} messages) to {}",
        grid.nx,
        grid.nphi,
        objects.len(),
        args.out.display()
    );
    Ok(())
}

fn glance(args: GlanceArgs) -> Result<(), Failure> {
    if let Some(path) = &args.png {
        check_file("--png", path, &["png"], args.force)?;
    }
    let usage = |e: scaffolding::tactile::Error| Failure::Usage(e.to_string());
    let object = object_index(&args.object).map_err(usage)?;
    let pose = SensorPose::new(args.x, args.phi).map_err(usage)?;
    let model = Model::from(args.model);
    let sensor = SensorConfig {
        model,
        ..SensorConfig::default()
    };
    let sim = Simulator::new(sensor, ControllerConfig::default()).map_err(Failure::runtime)?;
    let g = catch_panic(object, pose, || sim.glance(object, pose, args.seed))
        .map_err(simulation_failure)?;
    let n = sim.sensor().taxels;
    if let Some(path) = &args.png {
        let peak = g.pressure.iter().copied().fold(0.0, f32::max);
        let side = n * PNG_SCALE;
        let pixels: Vec<u8> = (0..side * side)
            .map(|k| {
                let (row, col) = (k / side / PNG_SCALE, k % side / PNG_SCALE);
                let p = g.pressure[row * n + col];
                if peak > 0.0 {
                    (255.0 * p / peak).round() as u8
                } else {
                    0
                }
            })
            .collect();
        write_png(path, &pixels, side as u32, side as u32, Pixels::Gray)
            .map_err(Failure::runtime)?;
    }
    let rows: Vec<Vec<f32>> = g.pressure.chunks(n).map(<[f32]>::to_vec).collect();
    if args.json {
        return print_json(&GlanceReport {
            object: STIMULI[object].name,
            x: pose.x,
            phi: pose.phi,
            model: model.name(),
            event: g.event.name(),
            depth: g.depth,
            pressure: rows,
        });
    }
    println!(
        "{} at x = {}, phi = {} ({} model): {}, depth {:.3} mm; readings in levels of {LEVELS}:",
        STIMULI[object].name,
        pose.x,
        pose.phi,
        model.name(),
        g.event.name(),
        g.depth
    );
    let top = (LEVELS - 1) as f32;
    for row in rows {
        let line: Vec<String> = row
            .iter()
            .map(|p| format!("{:>4}", (p * top).round()))
            .collect();
        println!("{}", line.join(""));
    }
    Ok(())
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
    let (recording, glances) = read_for_info(&args, Content::Glances, Recording::glances)?;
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
