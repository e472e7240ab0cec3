//! The Rust tables, run by Python's executor: the plan (the rows), one run, and the report
//! of every run's result are the root package's own (`scaffolding::experiments`), so a
//! table's logic exists once whether it runs in `scaffolding experiment table-10` or run by
//! run in processes or on a Ray cluster.

use pyo3::prelude::*;
use scaffolding::experiments::table10::{self, Table10Config};
use scaffolding::linear_rl::{Protocol, Repr, RunResult};
use serde::Deserialize;

use crate::errors::{Kind, error, from_curriculum, from_learner, from_linear, from_repr};

/// The settings of a Table 10 experiment, as the flags of `scaffolding experiment table-10`
/// name them (a dict in Python).
#[derive(Deserialize)]
struct Table10Spec {
    learner: String,
    n_sources: Vec<usize>,
    strategies: Vec<String>,
    metrics: Vec<String>,
    steps: u64,
    eval_points: usize,
    eval_episodes: usize,
    runs: usize,
    seed: u64,
    preset: String,
    cluster_samples: usize,
}

fn table10_config(spec: &Bound<'_, PyAny>) -> PyResult<Table10Config> {
    let spec: Table10Spec = pythonize::depythonize(spec).map_err(|e| {
        error(
            Kind::InvalidConfig,
            format!("a Table 10 specification: {e}"),
        )
    })?;
    let protocol = Protocol {
        steps: spec.steps,
        eval_points: spec.eval_points,
        eval_episodes: spec.eval_episodes,
        runs: spec.runs,
        seed: spec.seed,
        ..Protocol::default()
    };
    protocol.validate().map_err(from_learner)?;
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
        protocol,
        preset: spec.preset,
        cluster_samples: spec.cluster_samples,
        ..Table10Config::default()
    })
}

/// The keys of the table's rows in run order (`regular`, `strategy-2-15`,
/// `strategy-3-cos-15`, …); each row has `spec["runs"]` runs.
#[pyfunction]
pub(crate) fn table10_rows(spec: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let config = table10_config(spec)?;
    Ok(config.schemes().iter().map(table10::scheme_key).collect())
}

/// Run `run` of row `row`, single-threaded, as `scaffolding experiment table-10` runs it; its
/// result as a dict (the JSON of a run).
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
    pythonize::pythonize(py, &result).map_err(|e| error(Kind::Base, e.to_string()))
}

/// The table of every row's runs (a list per row, in row order; fewer rows make a partial
/// table): its JSON document and its Markdown report, as `scaffolding experiment table-10
/// --out` writes them. `command` is the command line the report names.
#[pyfunction]
pub(crate) fn table10_report(
    spec: &Bound<'_, PyAny>,
    rows: &Bound<'_, PyAny>,
    wall_seconds: f64,
    command: &str,
) -> PyResult<(String, String)> {
    let config = table10_config(spec)?;
    let rows: Vec<Vec<RunResult>> = pythonize::depythonize(rows)
        .map_err(|e| error(Kind::InvalidConfig, format!("the runs of a table: {e}")))?;
    let table = table10::table10_from_runs(&config, rows, wall_seconds).map_err(from_linear)?;
    let json =
        serde_json::to_string_pretty(&table).map_err(|e| error(Kind::Base, e.to_string()))?;
    Ok((json + "\n", table10::table10_markdown(&table, command)))
}
