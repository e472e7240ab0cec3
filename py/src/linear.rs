//! `scaffolding.linear`: the linear Q(λ) learners of the root package (`train-linear`).

use pyo3::prelude::*;
use scaffolding::linear::{LinearConfig, resolve_preset, train};
use scaffolding::linear_rl::{FeatureConfig, Protocol, Repr};
use world2d::{Frame, Scenario, WorldConfig};

use crate::errors::{Kind, error, from_linear, from_repr, from_world};
use crate::pool;

/// Trains linear Q(λ) learners on our world with the thesis' protocol and returns the report
/// as a dict (the same document as `scaffolding train-linear --json`).
#[pyfunction]
#[pyo3(signature = (*, scenario, frame, repr, preset, steps, eval_points, eval_episodes, runs, seed))]
#[allow(clippy::too_many_arguments)] // one per keyword argument of the Python function
pub(crate) fn train_linear<'py>(
    py: Python<'py>,
    scenario: &str,
    frame: &str,
    repr: &str,
    preset: &str,
    steps: u64,
    eval_points: usize,
    eval_episodes: usize,
    runs: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let frame: Frame = frame.parse().map_err(from_world)?;
    let scenario: Scenario = scenario.parse().map_err(from_world)?;
    let repr: Repr = repr.parse().map_err(from_repr)?;
    let (label, params) = resolve_preset(preset, frame, repr).map_err(from_linear)?;
    let config = LinearConfig {
        world: WorldConfig {
            scenario,
            frame,
            ..Default::default()
        },
        features: FeatureConfig::thesis(repr),
        params,
        protocol: Protocol {
            steps,
            eval_points,
            eval_episodes,
            runs,
            seed,
            ..Default::default()
        },
        use_action_mask: true,
        curriculum: None,
    };
    let pool = pool::get(py)?;
    let report = py
        .detach(|| pool.install(|| train(&config, &label, &|| {})))
        .map_err(from_linear)?;
    pythonize::pythonize(py, &report).map_err(|e| error(Kind::Base, e.to_string()))
}
