//! The action-set ranking: K-Means, nearest-centroid assignment, mutual information and the
//! two ranking pipelines, behind `scaffolding.infotheory`.
//!
//! The Python module converts and checks its arguments (dtypes, shapes, types of the
//! options) and calls these functions with plain values; what only Rust can check (finiteness,
//! index ranges, names) is reported through [`crate::errors`]. Every function copies its
//! arrays before releasing the GIL, so Python may change them meanwhile, and runs on the
//! fork-safe pool of [`crate::pool`], never on rayon's global one.

use std::path::PathBuf;

use infotheory::{Estimator, KMeansConfig, MiConfig, Unit, Voronoi};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use scaffolding::logged::{LoggedError, States, rank_transitions};
use scaffolding::ranking::{
    Placements, Ranking, RankingConfig, Readings, StateSpace, ToolAxis, rank_action_sets,
};
use scaffolding::world2d::{Frame, Scenario};

use crate::errors::{Kind, error, from_info, from_logged, from_ranking, from_world};
use crate::pool;

/// Every estimator, in the order the docs list them.
pub(crate) const ESTIMATORS: [Estimator; 3] = [
    Estimator::PlugIn,
    Estimator::MillerMadow,
    Estimator::Jackknife,
];
/// Every unit.
pub(crate) const UNITS: [Unit; 2] = [Unit::Bits, Unit::Nats];

/// The rows of a 2-D array as one row-major buffer (whatever the array's strides).
fn rows(array: &PyReadonlyArray2<'_, f32>) -> Vec<f32> {
    let view = array.as_array();
    match view.as_slice() {
        Some(slice) => slice.to_vec(),
        None => view.iter().copied().collect(),
    }
}

fn ids(array: &PyReadonlyArray1<'_, u32>) -> Vec<u32> {
    array.as_array().iter().copied().collect()
}

fn mi_config(estimator: &str, unit: &str, min_visits: u64) -> PyResult<MiConfig> {
    Ok(MiConfig {
        estimator: estimator.parse::<Estimator>().map_err(from_info)?,
        unit: unit.parse::<Unit>().map_err(from_info)?,
        min_visits,
    })
}

/// A fitted clustering, as `(centroids, labels, inertia_history, iterations, converged)`.
type Fit<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<f64>>,
    usize,
    bool,
);

/// K-Means of the rows of `points` (float32, `(n, d)`): k-means++ seeding with `seed`, then
/// Lloyd's iterations.
#[pyfunction]
#[pyo3(signature = (points, *, k, seed, max_iterations, tolerance))]
pub(crate) fn kmeans<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    k: usize,
    seed: u64,
    max_iterations: usize,
    tolerance: f64,
) -> PyResult<Fit<'py>> {
    let dim = points.as_array().ncols();
    let points = rows(&points);
    let config = KMeansConfig {
        k,
        max_iterations,
        tolerance,
        seed,
    };
    let pool = pool::get(py)?;
    let fit = py
        .detach(|| pool.install(|| infotheory::kmeans(&points, dim, &config)))
        .map_err(from_info)?;
    let centroids = Array2::from_shape_vec((fit.k(), dim), fit.centroids().to_vec())
        .expect("k × dim centroids")
        .into_pyarray(py);
    let labels: Vec<i64> = fit.labels().iter().map(|&l| i64::from(l)).collect();
    Ok((
        centroids,
        labels.into_pyarray(py),
        PyArray1::from_slice(py, fit.inertia_history()),
        fit.iterations(),
        fit.converged(),
    ))
}

/// The nearest centroid (lowest index on ties) of every row of `points`.
#[pyfunction]
pub(crate) fn assign<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    centroids: PyReadonlyArray2<'py, f32>,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let dim = centroids.as_array().ncols();
    let (n, found) = points.as_array().dim();
    let (points, centroids) = (rows(&points), rows(&centroids));
    if found != dim {
        return Err(from_info(infotheory::Error::LengthMismatch {
            what: "points row",
            expected: dim,
            found,
        }));
    }
    let pool = pool::get(py)?;
    let labels = py
        .detach(|| {
            pool.install(|| {
                let voronoi = Voronoi::new(centroids, dim)?;
                if n == 0 {
                    return Ok(Vec::new());
                }
                voronoi.assign(&points)
            })
        })
        .map_err(from_info)?;
    let labels: Vec<i64> = labels.into_iter().map(i64::from).collect();
    Ok(labels.into_pyarray(py))
}

/// Per-state estimates: `(mean, mutual_information, entropy, conditional_entropy, visits,
/// visited, excluded, estimator, unit)`, with NaN where a state has no estimate.
type Report<'py> = (
    f64,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u64>>,
    usize,
    usize,
    &'static str,
    &'static str,
);

/// Counts the transitions `(s, a, s')` and estimates the mutual information between action and
/// next state in every state.
#[pyfunction]
#[pyo3(signature = (states, actions, next_states, *, n_states, n_actions, estimator, unit, min_visits))]
#[allow(clippy::too_many_arguments)] // one per keyword argument of the Python function
pub(crate) fn mutual_information<'py>(
    py: Python<'py>,
    states: PyReadonlyArray1<'py, u32>,
    actions: PyReadonlyArray1<'py, u32>,
    next_states: PyReadonlyArray1<'py, u32>,
    n_states: usize,
    n_actions: usize,
    estimator: &str,
    unit: &str,
    min_visits: u64,
) -> PyResult<Report<'py>> {
    let config = mi_config(estimator, unit, min_visits)?;
    let (s, a, s2) = (ids(&states), ids(&actions), ids(&next_states));
    let pool = pool::get(py)?;
    let report = py
        .detach(|| {
            pool.install(|| {
                infotheory::mutual_information(&s, &a, &s2, n_states, n_actions, &config)
            })
        })
        .map_err(from_info)?;
    let column = |f: fn(&infotheory::CellEstimate) -> f64| -> Vec<f64> {
        report
            .per_state
            .iter()
            .map(|c| c.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    let mi = column(|c| c.mutual_information);
    let entropy = column(|c| c.entropy);
    let conditional = column(|c| c.conditional_entropy);
    // Visits of every state, excluded ones included (an excluded state has no estimate).
    let mut visits = vec![0u64; n_states];
    for &state in &s {
        visits[state as usize] += 1;
    }
    Ok((
        report.mean,
        mi.into_pyarray(py),
        entropy.into_pyarray(py),
        conditional.into_pyarray(py),
        visits.into_pyarray(py),
        report.visited,
        report.excluded,
        report.estimator.name(),
        report.unit.name(),
    ))
}

/// A ranking as the CLI's JSON: `{"unit", "estimator", "results": [{"frame", "cells", "mean",
/// "sem", "rank", "values", "visited", "transitions"}]}`.
fn ranking_dict<'py>(py: Python<'py>, ranking: &Ranking) -> PyResult<Bound<'py, PyDict>> {
    let results = PyList::empty(py);
    for r in &ranking.results {
        let row = PyDict::new(py);
        row.set_item("frame", &r.frame)?;
        row.set_item("cells", r.cells)?;
        row.set_item("mean", r.mean)?;
        row.set_item("sem", r.sem)?;
        row.set_item("rank", r.rank)?;
        row.set_item("values", &r.values)?;
        row.set_item("visited", &r.visited)?;
        row.set_item("transitions", r.transitions)?;
        results.append(row)?;
    }
    let out = PyDict::new(py);
    out.set_item("unit", &ranking.unit)?;
    out.set_item("estimator", &ranking.estimator)?;
    out.set_item("results", results)?;
    if let Some(r) = &ranking.readings {
        let readings = PyDict::new(py);
        readings.set_item("placements", r.placements.name())?;
        readings.set_item("states", r.states.name())?;
        readings.set_item("tool_axis", r.tool_axis.name())?;
        out.set_item("readings", readings)?;
    }
    Ok(out)
}

/// The keyword arguments of `scaffolding.infotheory.rank_actions` at their defaults, those of
/// `scaffolding rank-actions` ([`RankingConfig::default`], the thesis' setup).
pub(crate) fn ranking_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let config = RankingConfig::default();
    let defaults = PyDict::new(py);
    defaults.set_item("scenario", config.scenario.name())?;
    defaults.set_item("cells", config.cells)?;
    defaults.set_item("samples", config.samples)?;
    defaults.set_item("transitions", config.transitions)?;
    defaults.set_item("repeats", config.repeats)?;
    defaults.set_item("estimator", config.mi.estimator.name())?;
    defaults.set_item("unit", config.mi.unit.name())?;
    defaults.set_item("seed", config.seed)?;
    defaults.set_item("placements", config.readings.placements.name())?;
    defaults.set_item("states", config.readings.states.name())?;
    defaults.set_item("tool_axis", config.readings.tool_axis.name())?;
    Ok(defaults)
}

/// Ranks the frames of our world (`scaffolding rank-actions`).
#[pyfunction]
#[pyo3(signature = (*, scenario, frames, cells, samples, transitions, repeats, estimator, unit, seed, placements, states, tool_axis))]
#[allow(clippy::too_many_arguments)] // one per keyword argument of the Python function
pub(crate) fn rank_actions<'py>(
    py: Python<'py>,
    scenario: &str,
    frames: Option<Vec<String>>,
    cells: Vec<usize>,
    samples: usize,
    transitions: usize,
    repeats: usize,
    estimator: &str,
    unit: &str,
    seed: u64,
    placements: &str,
    states: &str,
    tool_axis: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let unknown = |e: scaffolding::ranking::RankingError| error(Kind::UnknownName, e.to_string());
    let readings = Readings {
        placements: placements.parse::<Placements>().map_err(unknown)?,
        states: states.parse::<StateSpace>().map_err(unknown)?,
        tool_axis: tool_axis.parse::<ToolAxis>().map_err(unknown)?,
    };
    let frames = match frames {
        None => Frame::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|name| name.parse::<Frame>())
            .collect::<Result<_, _>>()
            .map_err(from_world)?,
    };
    let config = RankingConfig {
        scenario: scenario.parse::<Scenario>().map_err(from_world)?,
        frames,
        cells,
        samples,
        transitions,
        repeats,
        mi: mi_config(estimator, unit, 1)?,
        seed,
        readings,
    };
    config.validate().map_err(from_ranking)?;
    let pool = pool::get(py)?;
    let ranking = py
        .detach(|| pool.install(|| rank_action_sets(&config, &|| {})))
        .map_err(from_ranking)?;
    ranking_dict(py, &ranking)
}

/// Ranks the action sets of logged transitions in a `.npz` file (`scaffolding rank-actions
/// --transitions FILE.npz`).
#[pyfunction]
#[pyo3(signature = (path, *, cells, repeats, estimator, unit, seed))]
pub(crate) fn rank_logged_file<'py>(
    py: Python<'py>,
    path: PathBuf,
    cells: Vec<usize>,
    repeats: usize,
    estimator: &str,
    unit: &str,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    rank_logged_with(py, estimator, unit, |mi| {
        scaffolding::logged::rank_logged(&path, &cells, repeats, mi, seed)
    })
}

/// Runs a ranking of logged transitions on the pool, the GIL released, with the estimator and
/// unit of these names.
fn rank_logged_with<'py>(
    py: Python<'py>,
    estimator: &str,
    unit: &str,
    rank: impl FnOnce(&MiConfig) -> Result<Ranking, LoggedError> + Send,
) -> PyResult<Bound<'py, PyDict>> {
    let mi = mi_config(estimator, unit, 1)?;
    let pool = pool::get(py)?;
    let ranking = py
        .detach(|| pool.install(|| rank(&mi)))
        .map_err(from_logged)?;
    ranking_dict(py, &ranking)
}

/// States from Python: float32 `(N, D)` sensor vectors or uint32 `(N,)` cell ids.
fn logged_states(states: &Bound<'_, PyAny>) -> PyResult<States> {
    if let Ok(ids) = states.extract::<PyReadonlyArray1<'_, u32>>() {
        return Ok(States::Discrete(ids.as_array().to_vec()));
    }
    let rows_array: PyReadonlyArray2<'_, f32> = states.extract()?;
    Ok(States::Continuous {
        dim: rows_array.shape()[1],
        rows: rows(&rows_array),
    })
}

/// Ranks the action sets of logged transitions given as arrays (`scaffolding rank-actions
/// --transitions` without the file).
#[pyfunction]
#[pyo3(signature = (state, action, next_state, action_set, *, cells, repeats, estimator, unit, seed))]
#[allow(clippy::too_many_arguments)] // one per argument of the Python function
pub(crate) fn rank_logged<'py>(
    py: Python<'py>,
    state: &Bound<'py, PyAny>,
    action: PyReadonlyArray1<'py, u32>,
    next_state: &Bound<'py, PyAny>,
    action_set: PyReadonlyArray1<'py, u32>,
    cells: Vec<usize>,
    repeats: usize,
    estimator: &str,
    unit: &str,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let state = logged_states(state)?;
    let next_state = logged_states(next_state)?;
    let action = action.as_array().to_vec();
    let action_set = action_set.as_array().to_vec();
    rank_logged_with(py, estimator, unit, |mi| {
        rank_transitions(
            &state,
            &action,
            &next_state,
            &action_set,
            &cells,
            repeats,
            mi,
            seed,
        )
    })
}
