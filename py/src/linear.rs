//! `scaffolding.linear`: the linear Q(λ) learners of the root package (`train-linear`), and
//! the evaluation protocol they share with the deep learners.

use pyo3::prelude::*;
use scaffolding::linear::{LinearConfig, resolve_preset, train};
use scaffolding::linear_rl::{FeatureConfig, Protocol, Repr, r_global};
use world2d::{Frame, Scenario, WorldConfig};

use crate::errors::{Kind, error, from_learner, from_linear, from_repr, from_world};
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

/// The protocol of `steps` learning steps and `eval_points` evaluation points, checked.
fn protocol(steps: u64, eval_points: usize, success_threshold: f64) -> PyResult<Protocol> {
    let protocol = Protocol {
        steps,
        eval_points,
        success_threshold,
        ..Default::default()
    };
    protocol.validate().map_err(from_learner)?;
    Ok(protocol)
}

/// The learning steps after which a run of `steps` steps is evaluated (`eval_points` points,
/// evenly spaced), as for the linear learners.
#[pyfunction]
#[pyo3(signature = (*, steps, eval_points))]
pub(crate) fn eval_steps(steps: u64, eval_points: usize) -> PyResult<Vec<u64>> {
    Ok(protocol(steps, eval_points, 0.8)?.eval_steps())
}

/// R_global (eq. 9.1) and the steps to `success_threshold` of one run's evaluation curve
/// (mean reward and success rate per evaluation point), as for the linear learners.
#[pyfunction]
#[pyo3(signature = (*, steps, eval_points, reward, success, success_threshold))]
pub(crate) fn score_curve(
    steps: u64,
    eval_points: usize,
    reward: Vec<f64>,
    success: Vec<f64>,
    success_threshold: f64,
) -> PyResult<(f64, Option<u64>)> {
    let protocol = protocol(steps, eval_points, success_threshold)?;
    if reward.len() != eval_points || success.len() != eval_points {
        return Err(error(
            Kind::InvalidConfig,
            format!(
                "a curve of {eval_points} evaluation points needs {eval_points} rewards and \
                 success rates, got {} and {}",
                reward.len(),
                success.len()
            ),
        ));
    }
    Ok((r_global(&reward), protocol.steps_to_threshold(&success)))
}
