//! Command-line interface: a thin clap layer over the library.

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use scaffolding::atomic;
use scaffolding::recording::{ChunkLimits, Provenance, RecordingWriter};

mod evaluate;
mod experiment;
mod image;
mod linear;
mod output;
mod progress;
mod rank;
mod recording;
mod tactile;
mod values;
mod world;

pub(crate) use progress::bar;

/// Scaffolds for reinforcement learning: rank action sets, run the tool-use world.
#[derive(Parser)]
#[command(name = "scaffolding", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Rank action sets (coordinate frames) by the mutual information between action and
    /// next state (§4, §9; Tab. 9.1).
    RankActions(rank::RankArgs),
    /// Train linear Q(λ) learners (FSR or RBF features) with the thesis' protocol (§9.1).
    TrainLinear(linear::TrainArgs),
    /// Random search over the linear learner's parameters (Tab. B.1); writes the best preset.
    TuneLinear(linear::TuneArgs),
    /// Reproduce an experiment of the thesis.
    #[command(subcommand)]
    Experiment(experiment::ExperimentCommand),
    /// The mediated-interaction tool-use world.
    #[command(subcommand)]
    World(world::WorldCommand),
    /// The tactile simulator and its datasets: stimuli, haptic glances, recordings (§12.1).
    #[command(subcommand)]
    Tactile(tactile::TactileCommand),
    /// Greedy episodes of a trained policy: a linear one saved by `train-linear
    /// --save-policy`, or a DQN exported by `scaffolding.agents.dqn` (feature `torch`).
    Evaluate(evaluate::EvaluateArgs),
}

/// A failure of a command: usage errors exit with 2, everything else with 1.
pub(crate) enum Failure {
    /// Bad arguments or input files.
    Usage(String),
    /// A failure while running.
    Runtime(String),
}

impl Failure {
    pub(crate) fn runtime(e: impl std::fmt::Display) -> Self {
        Failure::Runtime(e.to_string())
    }
}

pub(crate) fn run() -> ExitCode {
    restore_sigpipe();
    let cli = parse();
    let result = match cli.command {
        Command::RankActions(args) => rank::run(args),
        Command::TrainLinear(args) => linear::train(args),
        Command::TuneLinear(args) => linear::tune(args),
        Command::Experiment(cmd) => experiment::experiment(cmd),
        Command::World(cmd) => world::run(cmd),
        Command::Tactile(cmd) => tactile::run(cmd),
        Command::Evaluate(args) => evaluate::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// Parses the command line with the conventions of every subcommand: an option's value may
/// be negative, so `--gamma -0.5` reaches the range check instead of being read as a flag
/// `-0`, and `--help` puts each option's text on the lines below it (clap would otherwise
/// choose the layout per subcommand, by the width of its longest line).
fn parse() -> Cli {
    fn conventions(cmd: clap::Command) -> clap::Command {
        cmd.next_line_help(true)
            .mut_args(|arg| {
                let takes_values = arg.get_action().takes_values();
                arg.allow_negative_numbers(takes_values)
            })
            .mut_subcommands(conventions)
    }
    let matches = conventions(Cli::command()).get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

/// Lets a write to a closed pipe (`scaffolding … | head`) end the process quietly, killed by
/// SIGPIPE as `cat` or `ls` are (status 141 in a shell), instead of a panic on the failed
/// `println!`: Rust ignores SIGPIPE by default.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread exists; SIG_DFL is always a
    // valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Runs `f` on a rayon pool of `threads` threads (all cores when `None`).
pub(crate) fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, Failure> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(Failure::Usage("--threads must be at least 1".into())),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(Failure::runtime),
    }
}

/// Records into the MCAP file `path` through `write`: a [`RecordingWriter`] with this
/// command's provenance, finished (renamed from `FILE.partial`) only when `write` succeeds.
pub(crate) fn record_into<T, E: std::fmt::Display>(
    path: &std::path::Path,
    seed: u64,
    write: impl FnOnce(&mut RecordingWriter) -> Result<T, E>,
) -> Result<T, Failure> {
    let provenance = Provenance {
        command: command_line(),
        seed,
        ..Provenance::default()
    };
    let mut writer = RecordingWriter::create(path, &provenance, ChunkLimits::default())
        .map_err(Failure::runtime)?;
    let value = write(&mut writer).map_err(Failure::runtime)?;
    writer.finish().map_err(Failure::runtime)?;
    Ok(value)
}

/// Writes `text` to `path` atomically ([`atomic::write`]), or to stdout.
pub(crate) fn write_output(path: Option<&std::path::Path>, text: &str) -> Result<(), Failure> {
    let Some(path) = path else {
        print!("{text}");
        return Ok(());
    };
    atomic::write(path, text.as_bytes())
        .map_err(|e| Failure::Runtime(format!("cannot write {}: {e}", path.display())))
}

/// Prints a value as pretty JSON on stdout.
pub(crate) fn print_json(value: &impl serde::Serialize) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(Failure::runtime)?;
    println!("{text}");
    Ok(())
}

/// The command line as typed, with the program's file name only (recorded with results).
pub(crate) fn command_line() -> String {
    let mut args = std::env::args();
    let program = args.next().map(|p| {
        std::path::Path::new(&p)
            .file_name()
            .map_or(p.clone(), |f| f.to_string_lossy().into_owned())
    });
    program
        .into_iter()
        .chain(args)
        .collect::<Vec<_>>()
        .join(" ")
}
