//! `scaffolding rank-actions`: rank action sets by mutual information (the main job).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::str::FromStr;
use std::time::Instant;

use clap::{Args, ValueEnum};

use serde::Serialize;

use super::{Failure, bar, write_output};
use scaffolding::experiments::thesis;
use scaffolding::infotheory::{Estimator, MiConfig, Unit};
use scaffolding::logged::rank_logged;
use scaffolding::ranking::{FrameResult, Ranking, RankingConfig, rank_action_sets};
use scaffolding::world2d::{Frame, Scenario};

/// `--transitions`: a count for our world, or a `.npz` file of logged transitions.
#[derive(Clone, Debug)]
pub(crate) enum Transitions {
    Count(usize),
    File(PathBuf),
}

impl FromStr for Transitions {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.parse::<usize>() {
            Ok(n) => Ok(Transitions::Count(n)),
            Err(_) if s.ends_with(".npz") => Ok(Transitions::File(PathBuf::from(s))),
            Err(_) => Err(format!(
                "expected a number of transitions or a .npz file, got `{s}`"
            )),
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Table,
    Json,
    Csv,
}

#[derive(Args)]
pub(crate) struct RankArgs {
    /// Scenario of the random walks.
    #[arg(long, default_value = "extension-of-reach")]
    scenario: Scenario,
    /// Frames to rank, comma-separated (default: all six).
    #[arg(long, value_delimiter = ',')]
    frames: Option<Vec<Frame>>,
    /// Numbers of Voronoi cells, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [100, 1000])]
    cells: Vec<usize>,
    /// Placements sampled to build the cells.
    #[arg(long, default_value_t = 50_000)]
    samples: usize,
    /// Transitions counted per frame, or a .npz file of logged transitions of any
    /// environment (arrays `state`, `action`, `next_state`, `action_set`; see the README).
    #[arg(long, default_value = "100000")]
    transitions: Transitions,
    /// Independent repeats (for a file: K-Means restarts with different seeds).
    #[arg(long, default_value_t = 10)]
    repeats: usize,
    /// Entropy estimator: plug-in, miller-madow or jackknife.
    #[arg(long, default_value = "plug-in")]
    estimator: Estimator,
    /// Unit: bits or nats.
    #[arg(long, default_value = "bits")]
    unit: Unit,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Write the results to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Add the thesis' values (Tab. 9.1) beside ours.
    #[arg(long)]
    compare_thesis: bool,
}

pub(crate) fn run(args: RankArgs) -> Result<(), Failure> {
    if args.repeats == 0 {
        return Err(Failure::Usage("--repeats must be at least 1".into()));
    }
    let mi = MiConfig {
        estimator: args.estimator,
        unit: args.unit,
        ..Default::default()
    };
    let start = Instant::now();
    let ranking = match &args.transitions {
        Transitions::File(path) => rank_logged(path, &args.cells, args.repeats, &mi, args.seed)
            .map_err(|e| Failure::Usage(e.to_string()))?,
        Transitions::Count(n) => {
            let config = RankingConfig {
                scenario: args.scenario,
                frames: args.frames.clone().unwrap_or_else(|| Frame::ALL.to_vec()),
                cells: args.cells.clone(),
                samples: args.samples,
                transitions: *n,
                repeats: args.repeats,
                mi,
                seed: args.seed,
            };
            config
                .validate()
                .map_err(|e| Failure::Usage(e.to_string()))?;
            let bar = bar("rank-actions", config.work_units());
            let ranking = rank_action_sets(&config, &|| bar.inc(1)).map_err(Failure::runtime)?;
            bar.finish_and_clear();
            ranking
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let text = match args.format {
        Format::Table => table(&ranking, args.compare_thesis),
        Format::Csv => csv(&ranking, args.compare_thesis),
        Format::Json => json(&ranking, args.compare_thesis, wall)?,
    };
    write_output(args.out.as_deref(), &text)?;
    eprintln!("ranked in {wall:.1} s");
    Ok(())
}

fn pm(mean: f64, sem: Option<f64>) -> String {
    match sem {
        Some(se) => format!("{mean:.3} ± {se:.3}"),
        None => format!("{mean:.3}"),
    }
}

/// The distinct K of a ranking, in order.
fn cell_counts(ranking: &Ranking) -> Vec<usize> {
    let mut cells: Vec<usize> = ranking.results.iter().map(|r| r.cells).collect();
    cells.dedup();
    cells
}

fn result<'a>(ranking: &'a Ranking, frame: &str, cells: usize) -> Option<&'a FrameResult> {
    ranking
        .results
        .iter()
        .find(|r| r.frame == frame && r.cells == cells)
}

/// A Markdown table in the layout of Tab. 9.1: one row per frame, ⟨M⟩ ± SE and rank per K,
/// frames ordered by their rank at the first K.
fn table(ranking: &Ranking, compare: bool) -> String {
    let cells = cell_counts(ranking);
    let mut head = "| frame |".to_owned();
    let mut rule = "| --- |".to_owned();
    for k in &cells {
        write!(head, " ⟨M⟩ {k} cells | rank |").unwrap();
        rule.push_str(" ---: | ---: |");
        if compare {
            write!(head, " thesis {k} | thesis rank |").unwrap();
            rule.push_str(" ---: | ---: |");
        }
    }
    let mut out = format!("{head}\n{rule}\n");
    for first in ranking.results.iter().filter(|r| r.cells == cells[0]) {
        write!(out, "| {} |", first.frame).unwrap();
        for &k in &cells {
            let r = result(ranking, &first.frame, k).expect("every frame at every K");
            write!(out, " {} | {} |", pm(r.mean, r.sem), r.rank).unwrap();
            if compare {
                match thesis::mutual_information(&first.frame, k) {
                    Some(t) => {
                        let m = t.value;
                        write!(out, " {} | {} |", pm(m.mean, Some(m.sem)), t.rank).unwrap();
                    }
                    None => out.push_str(" – | – |"),
                }
            }
        }
        out.push('\n');
    }
    write!(
        out,
        "\n⟨M⟩ in {} ({} estimator), mean ± standard error over repeats.\n",
        ranking.unit, ranking.estimator
    )
    .unwrap();
    out
}

fn csv(ranking: &Ranking, compare: bool) -> String {
    let mut out = "frame,cells,mean,sem,rank".to_owned();
    if compare {
        out.push_str(",thesis_mean,thesis_sem,thesis_rank");
    }
    out.push('\n');
    for r in &ranking.results {
        let sem = r.sem.map(|s| s.to_string()).unwrap_or_default();
        write!(out, "{},{},{},{},{}", r.frame, r.cells, r.mean, sem, r.rank).unwrap();
        if compare {
            match thesis::mutual_information(&r.frame, r.cells) {
                Some(t) => write!(out, ",{},{},{}", t.value.mean, t.value.sem, t.rank).unwrap(),
                None => out.push_str(",,,"),
            }
        }
        out.push('\n');
    }
    out
}

#[derive(Serialize)]
struct JsonRow<'a> {
    #[serde(flatten)]
    result: &'a FrameResult,
    #[serde(skip_serializing_if = "Option::is_none")]
    thesis_mean: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    thesis_sem: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    thesis_rank: Option<usize>,
}

#[derive(Serialize)]
struct JsonReport<'a> {
    unit: &'a str,
    estimator: &'a str,
    results: Vec<JsonRow<'a>>,
    wall_seconds: f64,
}

fn json(ranking: &Ranking, compare: bool, wall: f64) -> Result<String, Failure> {
    let results = ranking
        .results
        .iter()
        .map(|r| {
            let t = compare
                .then(|| thesis::mutual_information(&r.frame, r.cells))
                .flatten();
            JsonRow {
                result: r,
                thesis_mean: t.map(|t| t.value.mean),
                thesis_sem: t.map(|t| t.value.sem),
                thesis_rank: t.map(|t| t.rank),
            }
        })
        .collect();
    let report = JsonReport {
        unit: &ranking.unit,
        estimator: &ranking.estimator,
        results,
        wall_seconds: wall,
    };
    serde_json::to_string_pretty(&report)
        .map(|s| s + "\n")
        .map_err(Failure::runtime)
}
