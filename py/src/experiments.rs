//! The Rust tables and the `tune-linear` search, run by Python's executor: the plan (the rows
//! or trials), one run, and the report of every run's result are the root package's own
//! (`scaffolding::experiments`, `scaffolding::linear`), so their logic exists once whether
//! they run in `scaffolding experiment table-9/10` / `tune-linear` or run by run in processes,
//! on a Ray cluster or on Ray Tune.

use pyo3::prelude::*;
use scaffolding::experiments::table9::{self, Table9Config};
use scaffolding::experiments::table10::{self, Table10Config};
use scaffolding::linear::{self, LinearConfig, TuneReport};
use scaffolding::linear_rl::{
    FeatureConfig, Params, Protocol, Repr, RunResult, SearchConfig, SearchSpace,
};
use scaffolding::ranking::{Ranking, RankingConfig};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use world2d::WorldConfig;

use crate::errors::{
    Kind, error, from_curriculum, from_learner, from_linear, from_ranking, from_repr, from_world,
};
use crate::pool;

/// The protocol that both tables' settings name.
#[derive(Deserialize)]
struct ProtocolSpec {
    steps: u64,
    eval_points: usize,
    eval_episodes: usize,
    runs: usize,
    seed: u64,
}

impl ProtocolSpec {
    fn protocol(&self) -> PyResult<Protocol> {
        let protocol = Protocol {
            steps: self.steps,
            eval_points: self.eval_points,
            eval_episodes: self.eval_episodes,
            runs: self.runs,
            seed: self.seed,
            ..Protocol::default()
        };
        protocol.validate().map_err(from_learner)?;
        Ok(protocol)
    }
}

/// The settings of a Table 9 experiment, as the flags of `scaffolding experiment table-9`
/// name them (a dict in Python).
#[derive(Deserialize)]
struct Table9Spec {
    frames: Vec<String>,
    reprs: Vec<String>,
    #[serde(flatten)]
    protocol: ProtocolSpec,
    preset: String,
    mi_repeats: usize,
    mi_samples: usize,
    mi_transitions: usize,
}

/// The settings of a Table 10 experiment, as the flags of `scaffolding experiment table-10`
/// name them (a dict in Python).
#[derive(Deserialize)]
struct Table10Spec {
    learner: String,
    n_sources: Vec<usize>,
    strategies: Vec<String>,
    metrics: Vec<String>,
    #[serde(flatten)]
    protocol: ProtocolSpec,
    preset: String,
    cluster_samples: usize,
}

/// The settings of a `tune-linear` search, as the flags of `scaffolding tune-linear` name
/// them (a dict in Python).
#[derive(Deserialize)]
struct TuneSpec {
    scenario: String,
    frame: String,
    repr: String,
    no_mask: bool,
    contact_reward: bool,
    noise_actions: String,
    outside_max: Option<f32>,
    #[serde(flatten)]
    protocol: ProtocolSpec,
    trials: usize,
    search_seed: u64,
    start: Option<String>,
    boyan_clock: String,
    trace: String,
    truncation: String,
}

fn depythonized<T: DeserializeOwned>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    pythonize::depythonize(value).map_err(|e| error(Kind::InvalidConfig, format!("{what}: {e}")))
}

fn pythonized<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| error(Kind::Base, e.to_string()))
}

/// A table's JSON document, as `scaffolding experiment … --out` writes it.
fn document(table: &impl serde::Serialize) -> PyResult<String> {
    let json = serde_json::to_string_pretty(table).map_err(|e| error(Kind::Base, e.to_string()))?;
    Ok(json + "\n")
}

fn table9_config(spec: &Bound<'_, PyAny>) -> PyResult<Table9Config> {
    let spec: Table9Spec = depythonized(spec, "a Table 9 specification")?;
    let frames = spec.frames.iter().map(|n| n.parse());
    let reprs = spec.reprs.iter().map(|n| n.parse());
    let ranking = (spec.mi_repeats > 0).then(|| RankingConfig {
        repeats: spec.mi_repeats,
        samples: spec.mi_samples,
        transitions: spec.mi_transitions,
        seed: spec.protocol.seed,
        ..RankingConfig::default()
    });
    if let Some(r) = &ranking {
        r.validate().map_err(from_ranking)?;
    }
    Ok(Table9Config {
        frames: frames.collect::<Result<_, _>>().map_err(from_world)?,
        reprs: reprs.collect::<Result<_, _>>().map_err(from_repr)?,
        protocol: spec.protocol.protocol()?,
        preset: spec.preset,
        ranking,
        ..Table9Config::default()
    })
}

fn table10_config(spec: &Bound<'_, PyAny>) -> PyResult<Table10Config> {
    let spec: Table10Spec = depythonized(spec, "a Table 10 specification")?;
    let strategies = spec.strategies.iter().map(|n| n.parse());
    let similarities = spec.metrics.iter().map(|n| n.parse());
    Ok(Table10Config {
        repr: spec.learner.parse::<Repr>().map_err(from_repr)?,
        n_sources: spec.n_sources,
        strategies: strategies
            .collect::<Result<_, _>>()
            .map_err(from_curriculum)?,
        similarities: similarities
            .collect::<Result<_, _>>()
            .map_err(from_curriculum)?,
        protocol: spec.protocol.protocol()?,
        preset: spec.preset,
        cluster_samples: spec.cluster_samples,
        ..Table10Config::default()
    })
}

fn tune_config(spec: &Bound<'_, PyAny>) -> PyResult<(LinearConfig, SearchConfig)> {
    let spec: TuneSpec = depythonized(spec, "a tune-linear specification")?;
    let world = WorldConfig {
        scenario: spec.scenario.parse().map_err(from_world)?,
        frame: spec.frame.parse().map_err(from_world)?,
        contact_reward: spec.contact_reward,
        noise_actions: spec.noise_actions.parse().map_err(from_world)?,
        outside_max: spec
            .outside_max
            .unwrap_or(WorldConfig::default().outside_max),
        ..WorldConfig::default()
    };
    world.validate().map_err(from_world)?;
    let repr: Repr = spec.repr.parse().map_err(from_repr)?;
    let start = match &spec.start {
        Some(preset) => Some(
            linear::resolve_preset(preset, world.frame, repr)
                .map_err(from_linear)?
                .1,
        ),
        None => None,
    };
    let search = SearchConfig {
        space: SearchSpace {
            boyan_clock: spec.boyan_clock.parse().map_err(from_learner)?,
            trace: spec.trace.parse().map_err(from_learner)?,
            truncation: spec.truncation.parse().map_err(from_learner)?,
            ..SearchSpace::default()
        },
        trials: spec.trials,
        start,
        seed: spec.search_seed,
    };
    search.candidates().map_err(from_learner)?;
    let config = LinearConfig {
        world,
        features: FeatureConfig::thesis(repr),
        params: Params::default(),
        protocol: spec.protocol.protocol()?,
        use_action_mask: !spec.no_mask,
        curriculum: None,
    };
    Ok((config, search))
}

/// The keys of the Table 9 rows in run order (`fsr-world`, …, `rbf-goal-tool`); each row
/// has `spec["runs"]` runs.
#[pyfunction]
pub(crate) fn table9_rows(spec: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let config = table9_config(spec)?;
    let key = |(repr, frame): (Repr, world2d::Frame)| format!("{repr}-{}", frame.name());
    Ok(config.rows().into_iter().map(key).collect())
}

/// Run `run` of row `row` of Table 9, single-threaded; its result as a dict.
#[pyfunction]
pub(crate) fn table9_run<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    row: usize,
    run: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let config = table9_config(spec)?;
    let result = py
        .detach(|| table9::table9_run(&config, row, run))
        .map_err(from_linear)?;
    pythonized(py, &result)
}

/// The mutual-information ranking of Table 9 (`None` with `mi_repeats` 0), on the package's
/// thread pool.
#[pyfunction]
pub(crate) fn table9_ranking<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let config = table9_config(spec)?;
    let pool = pool::get(py)?;
    let ranking = py
        .detach(|| pool.install(|| table9::table9_ranking(&config)))
        .map_err(from_linear)?;
    pythonized(py, &ranking)
}

/// Table 9 from every row's runs (row order; a prefix makes a partial table) and the
/// ranking: its JSON document and Markdown report, as `scaffolding experiment table-9 --out`
/// writes them. `command` is the command line the report names.
#[pyfunction]
pub(crate) fn table9_report(
    spec: &Bound<'_, PyAny>,
    rows: &Bound<'_, PyAny>,
    ranking: &Bound<'_, PyAny>,
    wall_seconds: f64,
    command: &str,
) -> PyResult<(String, String)> {
    let config = table9_config(spec)?;
    let rows: Vec<Vec<RunResult>> = depythonized(rows, "the runs of a table")?;
    let ranking: Option<Ranking> = depythonized(ranking, "the ranking of a table")?;
    let table =
        table9::table9_from_runs(&config, rows, ranking, wall_seconds).map_err(from_linear)?;
    Ok((document(&table)?, table9::table9_markdown(&table, command)))
}

/// The keys of the Table 10 rows in run order (`regular`, `strategy-2-15`,
/// `strategy-3-cos-15`, …); each row has `spec["runs"]` runs.
#[pyfunction]
pub(crate) fn table10_rows(spec: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let config = table10_config(spec)?;
    Ok(config.schemes().iter().map(table10::scheme_key).collect())
}

/// Run `run` of row `row` of Table 10, single-threaded; its result as a dict.
#[pyfunction]
pub(crate) fn table10_run<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    row: usize,
    run: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let config = table10_config(spec)?;
    let result = py
        .detach(|| table10::table10_run(&config, row, run))
        .map_err(from_linear)?;
    pythonized(py, &result)
}

/// Table 10 from every row's runs (row order; a prefix makes a partial table): its JSON
/// document and Markdown report, as `scaffolding experiment table-10 --out` writes them.
/// `command` is the command line the report names.
#[pyfunction]
pub(crate) fn table10_report(
    spec: &Bound<'_, PyAny>,
    rows: &Bound<'_, PyAny>,
    wall_seconds: f64,
    command: &str,
) -> PyResult<(String, String)> {
    let config = table10_config(spec)?;
    let rows: Vec<Vec<RunResult>> = depythonized(rows, "the runs of a table")?;
    let table = table10::table10_from_runs(&config, rows, wall_seconds).map_err(from_linear)?;
    Ok((
        document(&table)?,
        table10::table10_markdown(&table, command),
    ))
}

/// The parameter sets of a `tune-linear` search in trial order (the `start` preset first, if
/// given), as dicts; each trial has `spec["runs"]` runs.
#[pyfunction]
pub(crate) fn tune_trials<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let (_, search) = tune_config(spec)?;
    pythonized(py, &search.candidates().map_err(from_learner)?)
}

/// Run `run` of trial `trial` of a `tune-linear` search, single-threaded; its result as a
/// dict.
#[pyfunction]
pub(crate) fn tune_run<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    trial: usize,
    run: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let (config, search) = tune_config(spec)?;
    let result = py
        .detach(|| linear::tune_run(&config, &search, trial, run))
        .map_err(from_linear)?;
    pythonized(py, &result)
}

/// The search from every trial's runs (trial order): its JSON document, as `scaffolding
/// tune-linear --out` writes it, and the table of trials it prints.
#[pyfunction]
pub(crate) fn tune_report(
    spec: &Bound<'_, PyAny>,
    trials: &Bound<'_, PyAny>,
    wall_seconds: f64,
) -> PyResult<(String, String)> {
    let (config, search) = tune_config(spec)?;
    let runs: Vec<Vec<RunResult>> = depythonized(trials, "the runs of a search")?;
    let report: TuneReport =
        linear::tune_from_runs(&config, &search, runs, wall_seconds).map_err(from_linear)?;
    Ok((document(&report)?, report.table()))
}
