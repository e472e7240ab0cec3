//! `scaffolding experiment`: the linear learners' tables of the thesis (Tab. 9.1/9.2 and
//! 10.1/10.2), run and reported by [`scaffolding::experiments`].

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::linear::{RunProtocol, from_linear, reprs, similarities, strategies, usage};
use super::output::{Overwrite, check_dir};
use super::values::{at_least_one, listed, one_of};
use super::{Failure, bar, command_line, with_threads, write_output};
use scaffolding::curriculum::{Similarity, Strategy};
use scaffolding::experiments::table9::{self, Table9Config};
use scaffolding::experiments::table10::{self, Table10, Table10Config};
use scaffolding::linear_rl::Repr;
use scaffolding::ranking::RankingConfig;
use scaffolding::world2d::Frame;

#[derive(Subcommand)]
pub(crate) enum ExperimentCommand {
    /// Tab. 9.1/9.2 and Fig. 9.2/9.3: every frame with FSR and RBF on Extension-of-Reach,
    /// ranked by R_global, beside the mutual-information ranking. The thesis' R_global and
    /// ranks are shown only under its protocol (500 000 steps, 25 evaluation points; runs and
    /// evaluation episodes may differ); otherwise a note says which setting differs.
    #[command(name = "table-9")]
    Table9(Table9Args),
    /// Tab. 10.1/10.2 and Fig. 10.3/10.4: regular learning and the four skill-transfer
    /// strategies × metrics × N_source on Extension-of-Reach, beside the thesis' values when
    /// the protocol and the clustering's samples are the thesis' (a note says otherwise).
    #[command(name = "table-10")]
    Table10(Table10Args),
}

#[derive(Args)]
pub(crate) struct Table10Args {
    /// The learner's representation: fsr (Tab. 10.1) or rbf (Tab. 10.2).
    #[arg(long, default_value_t = Table10Config::default().repr, value_parser = reprs())]
    learner: Repr,
    #[command(flatten)]
    protocol: RunProtocol,
    /// Parameters of every run (see `train-linear --help`).
    #[arg(long, default_value_t = Table10Config::default().preset)]
    preset: String,
    /// Numbers of source tasks, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = listed(Table10Config::default().n_sources),
          value_parser = at_least_one::<usize>)]
    n_source: Vec<usize>,
    /// Strategies, comma-separated (default: all four).
    #[arg(long, value_delimiter = ',', value_parser = strategies())]
    strategies: Option<Vec<Strategy>>,
    /// Metrics of strategies 3 and 4, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = listed(Table10Config::default().similarities),
          value_parser = similarities())]
    metrics: Vec<Similarity>,
    /// Source tasks sampled for the clustering of strategies 3 and 4.
    #[arg(long, default_value_t = Table10Config::default().cluster_samples,
          value_parser = at_least_one::<usize>)]
    cluster_samples: usize,
    /// Directory for table-10-<learner>.md and .json (default: Markdown on stdout).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    force: Overwrite,
}

#[derive(Args)]
pub(crate) struct Table9Args {
    #[command(flatten)]
    protocol: RunProtocol,
    /// Parameters of every run (see `train-linear --help`).
    #[arg(long, default_value_t = Table9Config::default().preset)]
    preset: String,
    /// Frames, comma-separated (default: all six).
    #[arg(long, value_delimiter = ',', value_parser = one_of::<Frame>(Frame::ALL.map(Frame::name)))]
    frames: Option<Vec<Frame>>,
    /// Representations, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = listed(Table9Config::default().reprs),
          value_parser = reprs())]
    reprs: Vec<Repr>,
    /// Repeats of the mutual-information ranking (0 skips it).
    #[arg(long, default_value_t = Table9Config::default().ranking.repeats)]
    mi_repeats: usize,
    /// Placements sampled for the ranking's cells.
    #[arg(long, default_value_t = Table9Config::default().ranking.samples,
          value_parser = at_least_one::<usize>)]
    mi_samples: usize,
    /// Transitions counted per frame for the ranking.
    #[arg(long, default_value_t = Table9Config::default().ranking.transitions,
          value_parser = at_least_one::<usize>)]
    mi_transitions: usize,
    /// Directory for table-9.md and table-9.json (default: Markdown on stdout).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    force: Overwrite,
}

pub(crate) fn experiment(cmd: ExperimentCommand) -> Result<(), Failure> {
    match cmd {
        ExperimentCommand::Table9(args) => table9(args),
        ExperimentCommand::Table10(args) => table10(args),
    }
}

fn table10(args: Table10Args) -> Result<(), Failure> {
    if let Some(dir) = &args.out {
        let stem = format!("table-10-{}", args.learner);
        check_dir(
            "--out",
            dir,
            &[&format!("{stem}.md"), &format!("{stem}.json")],
            args.force,
        )?;
    }
    let defaults = Table10Config::default();
    let config = Table10Config {
        repr: args.learner,
        n_sources: args.n_source.clone(),
        strategies: args.strategies.clone().unwrap_or(defaults.strategies),
        similarities: args.metrics.clone(),
        protocol: args.protocol.protocol(),
        preset: args.preset.clone(),
        cluster_samples: args.cluster_samples,
        ..Table10Config::default()
    };
    config.validate().map_err(usage)?;
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::Runtime(format!("cannot create {}: {e}", dir.display())))?;
    }
    let command = command_line();
    let bar = bar("table-10", config.work_units());
    let mut failure = None;
    let mut save = |table: &Table10| {
        if let (Some(dir), None) = (&args.out, &failure) {
            failure = write_table10(table, dir, &command).err();
        }
    };
    let table = with_threads(args.protocol.threads, || {
        table10::table10(&config, &|| bar.inc(1), &mut save)
    })?
    .map_err(from_linear)?;
    bar.finish_and_clear();
    match (&args.out, failure) {
        (_, Some(failure)) => Err(failure),
        (None, None) => write_output(None, &table10::table10_markdown(&table, &command)),
        (Some(dir), None) => {
            eprintln!(
                "wrote {}",
                dir.join(format!("table-10-{}.md", table.repr)).display()
            );
            Ok(())
        }
    }
}

/// Writes `table-10-<repr>.md` and `.json` into `dir` (after every row of a run).
fn write_table10(table: &Table10, dir: &std::path::Path, command: &str) -> Result<(), Failure> {
    let stem = format!("table-10-{}", table.repr);
    let mut markdown = table10::table10_markdown(table, command);
    write!(markdown, "{}", figure_note(&format!("{stem}.json"))).unwrap();
    let json = serde_json::to_string_pretty(table).map_err(Failure::runtime)? + "\n";
    write_output(Some(&dir.join(format!("{stem}.json"))), &json)?;
    write_output(Some(&dir.join(format!("{stem}.md"))), &markdown)
}

/// How to draw the learning curves a table's JSON file holds.
fn figure_note(json: &str) -> String {
    let png = json.replace(".json", ".png");
    format!(
        "\nLearning curves (⟨R⟩ and success rate, mean ± SE): \
         `python -m scaffolding.plots {json} --out {png}`.\n"
    )
}

fn table9(args: Table9Args) -> Result<(), Failure> {
    if let Some(dir) = &args.out {
        check_dir("--out", dir, &["table-9.md", "table-9.json"], args.force)?;
    }
    let defaults = Table9Config::default();
    let config = Table9Config {
        frames: args.frames.clone().unwrap_or(defaults.frames),
        reprs: args.reprs.clone(),
        protocol: args.protocol.protocol(),
        preset: args.preset.clone(),
        ranking: RankingConfig {
            repeats: args.mi_repeats,
            samples: args.mi_samples,
            transitions: args.mi_transitions,
            ..defaults.ranking
        },
        ..Table9Config::default()
    };
    config.validate().map_err(usage)?;
    let bar = bar("table-9", config.work_units());
    let table = with_threads(args.protocol.threads, || {
        table9::table9(&config, &|| bar.inc(1))
    })?
    .map_err(from_linear)?;
    bar.finish_and_clear();
    let mut markdown = table9::table9_markdown(&table, &command_line());
    match &args.out {
        None => write_output(None, &markdown),
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .map_err(|e| Failure::Runtime(format!("cannot create {}: {e}", dir.display())))?;
            markdown.push_str(&figure_note("table-9.json"));
            let json = serde_json::to_string_pretty(&table).map_err(Failure::runtime)? + "\n";
            write_output(Some(&dir.join("table-9.json")), &json)?;
            write_output(Some(&dir.join("table-9.md")), &markdown)?;
            eprintln!("wrote {}", dir.join("table-9.md").display());
            Ok(())
        }
    }
}
