//! `scaffolding rank-actions`: rank action sets by mutual information (the main job).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::str::FromStr;
use std::time::Instant;

use clap::{Args, ValueEnum};

use serde::Serialize;

use super::output::{Overwrite, check_file};
use super::values::{at_least_one, listed, one_of};
use super::{Failure, bar, write_output};
use scaffolding::experiments::{mean_se, over, thesis};
use scaffolding::infotheory::{Estimator, MiConfig, Unit};
use scaffolding::logged::rank_logged;
use scaffolding::ranking::{
    FrameResult, Placements, Ranking, RankingConfig, Readings, StateSpace, ToolAxis,
    rank_action_sets,
};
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

impl Format {
    /// The file extensions `--out` may have for this format.
    fn extensions(self) -> &'static [&'static str] {
        match self {
            Format::Table => &["md", "txt"],
            Format::Json => &["json"],
            Format::Csv => &["csv"],
        }
    }
}

/// `--samples`' help: without a file of transitions it defaults to the thesis' (and Table 9's)
/// placements, [`RankingConfig::default`]'s.
fn samples_help() -> String {
    format!(
        "Placements sampled to build the cells (default: {})",
        RankingConfig::default().samples
    )
}

#[derive(Args)]
pub(crate) struct RankArgs {
    /// Scenario of the random walks (default: extension-of-reach).
    #[arg(long, value_parser = one_of::<Scenario>(Scenario::ALL.map(Scenario::name)))]
    scenario: Option<Scenario>,
    /// Frames to rank, comma-separated (default: all six).
    #[arg(long, value_delimiter = ',', value_parser = one_of::<Frame>(Frame::ALL.map(Frame::name)))]
    frames: Option<Vec<Frame>>,
    /// Numbers of Voronoi cells, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = listed(RankingConfig::default().cells),
          value_parser = at_least_one::<usize>)]
    cells: Vec<usize>,
    // The help names the default: `samples_help`.
    #[arg(long, value_parser = at_least_one::<usize>, help = samples_help())]
    samples: Option<usize>,
    /// Transitions counted per frame, or a .npz file of logged transitions of any
    /// environment (arrays `state`, `action`, `next_state`, `action_set`; see the README).
    #[arg(long, default_value = listed([RankingConfig::default().transitions]))]
    transitions: Transitions,
    /// Where the placements that build the cells are drawn: visited (states of random walks
    /// of the scenario; the default), square (the target anywhere inside the walls, the
    /// selected location any of the five) or reach (the target where the scenario's rules let
    /// a walk push it, the selected location one that can be selected there). See
    /// docs/results/rank-actions-readings.md.
    #[arg(long, value_parser = one_of::<Placements>(Placements::ALL.iter().map(|p| p.name())))]
    placements: Option<Placements>,
    /// How a sensor vector becomes a state: joint (the whole standardised vector clustered
    /// into K cells; the default) or crossed (the six distances clustered alone into K cells,
    /// crossed with the five selected locations: 5K states).
    #[arg(long, value_parser = one_of::<StateSpace>(StateSpace::ALL.iter().map(|p| p.name())))]
    states: Option<StateSpace>,
    /// The second axis of Target-Tool and Goal-Tool: m1-m3 (handle end to hook tip; the
    /// default) or m1-m2 (along the arm).
    #[arg(long, value_parser = one_of::<ToolAxis>(ToolAxis::ALL.iter().map(|p| p.name())))]
    tool_axis: Option<ToolAxis>,
    /// Independent repeats (for a file: K-Means restarts with different seeds).
    #[arg(long, default_value_t = RankingConfig::default().repeats,
          value_parser = at_least_one::<usize>)]
    repeats: usize,
    /// Entropy estimator.
    #[arg(long, default_value = "plug-in",
          value_parser = one_of::<Estimator>(["plug-in", "miller-madow", "jackknife"]))]
    estimator: Estimator,
    /// Unit of ⟨M⟩.
    #[arg(long, default_value = "bits", value_parser = one_of::<Unit>(["bits", "nats"]))]
    unit: Unit,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Write the results to this file (.md or .txt for a table, .json, .csv) instead of
    /// standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    force: Overwrite,
    /// Put the thesis' values (Tab. 9.1) beside ours, with our ranks marked † where they
    /// differ. Only a run with the thesis' setup compares (scenario, all six frames, cells
    /// among 100 and 1000, samples, transitions, estimator, unit; repeats may differ, they only
    /// change the standard error): otherwise the values are left out and a note says which
    /// setting differs.
    #[arg(long)]
    compare_thesis: bool,
}

/// The first value that `values` lists twice.
fn repeated<T: PartialEq>(values: &[T]) -> Option<&T> {
    values
        .iter()
        .enumerate()
        .find(|(i, v)| values[..*i].contains(v))
        .map(|(_, v)| v)
}

/// What is wrong with flags that parsed each on its own.
fn check(args: &RankArgs) -> Result<(), Failure> {
    let usage = |text: String| Err(Failure::Usage(text));
    if let Some(k) = repeated(&args.cells) {
        return usage(format!("--cells lists {k} twice"));
    }
    if let Some(frame) = args.frames.as_deref().and_then(repeated) {
        return usage(format!("--frames lists {} twice", frame.name()));
    }
    if args.cells.contains(&1) {
        return usage(
            "--cells 1: a single cell carries no information (⟨M⟩ = 0 for every action set); \
             give at least 2"
                .into(),
        );
    }
    let ours = args.frames.is_some()
        || args.samples.is_some()
        || args.scenario.is_some()
        || args.placements.is_some()
        || args.states.is_some()
        || args.tool_axis.is_some();
    if matches!(args.transitions, Transitions::File(_)) && ours {
        return usage(
            "--frames, --samples, --scenario, --placements, --states and --tool-axis set up \
             our world's random walks and cells; a --transitions file brings its own action \
             sets and states"
                .into(),
        );
    }
    Ok(())
}

pub(crate) fn run(args: RankArgs) -> Result<(), Failure> {
    check(&args)?;
    if let Some(path) = &args.out {
        check_file("--out", path, args.format.extensions(), args.force)?;
    }
    let mi = MiConfig {
        estimator: args.estimator,
        unit: args.unit,
        ..Default::default()
    };
    let start = Instant::now();
    let (ranking, differences) = match &args.transitions {
        Transitions::File(path) => {
            let ranking = rank_logged(path, &args.cells, args.repeats, &mi, args.seed)
                .map_err(|e| Failure::Usage(e.to_string()))?;
            let differences = vec![format!(
                "transitions {} (thesis: random-policy transitions of the tool-use world)",
                path.display()
            )];
            (ranking, differences)
        }
        Transitions::Count(n) => {
            let thesis = RankingConfig::default();
            let config = RankingConfig {
                scenario: args.scenario.unwrap_or(thesis.scenario),
                frames: args.frames.clone().unwrap_or(thesis.frames),
                cells: args.cells.clone(),
                samples: args.samples.unwrap_or(thesis.samples),
                transitions: *n,
                repeats: args.repeats,
                mi,
                seed: args.seed,
                readings: Readings {
                    placements: args.placements.unwrap_or_default(),
                    states: args.states.unwrap_or_default(),
                    tool_axis: args.tool_axis.unwrap_or_default(),
                },
            };
            config
                .validate()
                .map_err(|e| Failure::Usage(e.to_string()))?;
            let bar = bar("rank-actions", config.work_units());
            let ranking = rank_action_sets(&config, &|| bar.inc(1)).map_err(Failure::runtime)?;
            bar.finish_and_clear();
            (ranking, thesis::ranking_differences(&config))
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let comparison = match (args.compare_thesis, differences.is_empty()) {
        (false, _) => Comparison::NotAsked,
        (true, true) => Comparison::Thesis,
        (true, false) => {
            let note = thesis::left_out_note("Tab. 9.1", &differences);
            eprintln!("note: {note}");
            Comparison::LeftOut(note)
        }
    };
    let subject = match args.transitions {
        Transitions::File(_) => Subject::ActionSet,
        Transitions::Count(_) => Subject::Frame,
    };
    let text = match args.format {
        Format::Table => table(&ranking, &comparison, subject),
        Format::Csv => csv(&ranking, &comparison, subject),
        Format::Json => json(&ranking, &comparison, &differences, wall)?,
    };
    write_output(args.out.as_deref(), &text)?;
    eprintln!("ranked in {wall:.1} s");
    Ok(())
}

/// What a ranking's rows are: our world's frames, or the action sets of a transitions file
/// (named by their ids).
#[derive(Clone, Copy)]
enum Subject {
    Frame,
    ActionSet,
}

impl Subject {
    /// The table's header of the first column.
    fn header(self) -> &'static str {
        match self {
            Subject::Frame => "frame",
            Subject::ActionSet => "action set",
        }
    }
}

/// Whether the thesis' values go beside ours.
enum Comparison {
    /// `--compare-thesis` was not given.
    NotAsked,
    /// Given, and the setup is the thesis'.
    Thesis,
    /// Given, but the setup differs: the sentence that says how.
    LeftOut(String),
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
/// frames ordered by their rank at the first K; beside the thesis' values, our rank is marked
/// † where it differs from the thesis'.
fn table(ranking: &Ranking, comparison: &Comparison, subject: Subject) -> String {
    let compare = matches!(comparison, Comparison::Thesis);
    let cells = cell_counts(ranking);
    let mut head = format!("| {} |", subject.header());
    let mut rule = "| --- |".to_owned();
    for k in &cells {
        write!(head, " ⟨M⟩ {k} cells | rank |").unwrap();
        rule.push_str(" ---: | ---: |");
        if compare {
            write!(head, " thesis {k} | thesis rank |").unwrap();
            rule.push_str(" ---: | ---: |");
        }
        head.push_str(" visited |");
        rule.push_str(" ---: |");
    }
    let mut out = format!("{head}\n{rule}\n");
    for first in ranking.results.iter().filter(|r| r.cells == cells[0]) {
        write!(out, "| {} |", first.frame).unwrap();
        for &k in &cells {
            let r = result(ranking, &first.frame, k).expect("every frame at every K");
            let t = compare
                .then(|| thesis::mutual_information(&first.frame, k))
                .flatten();
            let mark = if t.is_some_and(|t| t.rank != r.rank) {
                " †"
            } else {
                ""
            };
            write!(out, " {} | {}{mark} |", mean_se(r.mean, r.sem, 3), r.rank).unwrap();
            if compare {
                match t {
                    Some(t) => {
                        let m = t.value;
                        write!(out, " {} | {} |", mean_se(m.mean, Some(m.sem), 3), t.rank).unwrap();
                    }
                    None => out.push_str(" – | – |"),
                }
            }
            write!(out, " {} |", visited(r)).unwrap();
        }
        out.push('\n');
    }
    let repeats = ranking.results.first().map_or(0, |r| r.values.len());
    write!(
        out,
        "\n⟨M⟩ in {} ({} estimator), {}. Visited: the cells of the K in which at least one \
         counted transition starts (mean over the repeats), those that have an estimate; {}.",
        ranking.unit,
        ranking.estimator,
        over(repeats, "repeat"),
        transitions_note(ranking, subject)
    )
    .unwrap();
    // The readings are named where they are not the defaults (`--help` names those).
    if let Some(r) = ranking
        .readings
        .as_ref()
        .filter(|r| **r != Readings::default())
    {
        let states = match r.states {
            StateSpace::Joint => "the K cells of the whole vector".to_owned(),
            StateSpace::Crossed => "K cells of the distances × 5 selected locations".to_owned(),
        };
        write!(
            out,
            " Readings: placements {}, states {} ({states}), tool axis {}.",
            r.placements.name(),
            r.states.name(),
            r.tool_axis.name()
        )
        .unwrap();
    }
    match comparison {
        Comparison::NotAsked => {}
        Comparison::Thesis => out.push_str(" †: our rank differs from the thesis'."),
        Comparison::LeftOut(note) => write!(out, " {note}").unwrap(),
    }
    out.push('\n');
    out
}

/// The visited cells of a result: their count, or its mean over the repeats where they differ.
fn visited(r: &FrameResult) -> String {
    let mean = r.visited_mean();
    if r.visited.iter().all(|&v| v == r.visited[0]) {
        r.visited
            .first()
            .map_or_else(|| "–".into(), usize::to_string)
    } else {
        format!("{mean:.1}")
    }
}

/// How many transitions the rows count, for the table's note.
fn transitions_note(ranking: &Ranking, subject: Subject) -> String {
    let mut counts: Vec<usize> = ranking.results.iter().map(|r| r.transitions).collect();
    counts.sort_unstable();
    counts.dedup();
    let what = match subject {
        Subject::Frame => "frame",
        Subject::ActionSet => "action set",
    };
    match counts.as_slice() {
        [n] => format!("{n} transitions per {what} and repeat"),
        _ => format!(
            "{}–{} transitions per {what}",
            counts.first().unwrap_or(&0),
            counts.last().unwrap_or(&0)
        ),
    }
}

fn csv(ranking: &Ranking, comparison: &Comparison, subject: Subject) -> String {
    let compare = matches!(comparison, Comparison::Thesis);
    let mut out = format!(
        "{},cells,mean,sem,rank,visited,transitions",
        subject.header().replace(' ', "_")
    );
    if compare {
        out.push_str(",thesis_mean,thesis_sem,thesis_rank");
    }
    out.push('\n');
    for r in &ranking.results {
        let sem = r.sem.map(|s| s.to_string()).unwrap_or_default();
        write!(
            out,
            "{},{},{},{},{},{},{}",
            r.frame,
            r.cells,
            r.mean,
            sem,
            r.rank,
            r.visited_mean(),
            r.transitions
        )
        .unwrap();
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
    /// The readings of our world's ranking (absent for a transitions file).
    #[serde(skip_serializing_if = "Option::is_none")]
    readings: Option<&'a Readings>,
    /// With `--compare-thesis`: the settings that kept the thesis' values out (empty when
    /// they are beside ours).
    #[serde(skip_serializing_if = "Option::is_none")]
    thesis_differences: Option<&'a [String]>,
    wall_seconds: f64,
}

fn json(
    ranking: &Ranking,
    comparison: &Comparison,
    differences: &[String],
    wall: f64,
) -> Result<String, Failure> {
    let compare = matches!(comparison, Comparison::Thesis);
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
        readings: ranking.readings.as_ref(),
        thesis_differences: (!matches!(comparison, Comparison::NotAsked)).then_some(differences),
        wall_seconds: wall,
    };
    serde_json::to_string_pretty(&report)
        .map(|s| s + "\n")
        .map_err(Failure::runtime)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ranking of the six frames at K = 100 with the thesis' means, the first two swapped.
    fn swapped() -> Ranking {
        let mut results: Vec<FrameResult> = thesis::TABLE_9
            .iter()
            .map(|t| FrameResult {
                frame: t.frame.into(),
                cells: 100,
                mean: t.m_100_cells.mean,
                sem: Some(0.01),
                rank: thesis::mutual_information(t.frame, 100).unwrap().rank,
                values: vec![t.m_100_cells.mean; 3],
                visited: vec![97, 98, 98],
                transitions: 100_000,
            })
            .collect();
        for r in &mut results {
            r.rank = match r.rank {
                1 => 2,
                2 => 1,
                n => n,
            };
        }
        Ranking {
            unit: "bits".into(),
            estimator: "plug-in".into(),
            results,
            readings: None,
        }
    }

    #[test]
    fn beside_the_thesis_differing_ranks_are_marked() {
        let text = table(&swapped(), &Comparison::Thesis, Subject::Frame);
        let marked: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with('|') && l.contains(" †"))
            .collect();
        assert_eq!(marked.len(), 2, "{text}");
        assert!(text.contains("| target-tool-goal | 1.736 ± 0.010 | 2 † | 1.736 ± 0.013 | 1 |"));
        assert!(text.contains("n = 3 repeats"));
    }

    #[test]
    fn a_different_setup_prints_no_thesis_column_and_says_why() {
        let note = thesis::left_out_note("Tab. 9.1", &["samples 10 (thesis: 50000)".into()]);
        let text = table(&swapped(), &Comparison::LeftOut(note), Subject::Frame);
        assert!(!text.contains("thesis 100"), "{text}");
        assert!(!text.contains('†'));
        assert!(text.contains("differs from its setup in samples 10 (thesis: 50000)."));
    }

    #[test]
    fn one_repeat_has_no_standard_error() {
        let mut ranking = swapped();
        for r in &mut ranking.results {
            r.sem = None;
            r.values.truncate(1);
        }
        let text = table(&ranking, &Comparison::NotAsked, Subject::Frame);
        assert!(!text.contains('±'), "{text}");
        assert!(text.contains("n = 1 repeat, so no standard error"));
    }
}
