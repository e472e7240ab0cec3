//! Python bindings of the `world2d` tool-use world, imported as `scaffolding._native`.
//!
//! This crate is the thin native layer under the `scaffolding` Python package: a single
//! [`World`](world::PyWorld) whose `step` builds the whole Gymnasium step tuple in Rust, and a
//! [`Batch`](batch::PyBatch) that steps many worlds in one call with the GIL released, writing
//! into numpy arrays it owns. The Gymnasium classes, spaces and registration live in Python
//! (`python/scaffolding`); this crate does no learning and keeps no Python-side policy.
//! Beside the worlds, it exposes the action-set ranking of `infotheory` and the `scaffolding`
//! package (K-Means, nearest-centroid cells, mutual information, `rank-actions`) for
//! `scaffolding.infotheory`.
//!
//! * `errors` — the one place where Rust errors become Python exceptions.
//! * `pool` — the rayon pool, rebuilt after `fork`.
//! * `config` — the environments' keyword arguments, their defaults and validation.
//! * `info` — the functions behind `scaffolding.infotheory`.
//! * `tactile` — the tactile simulator behind `scaffolding.tactile`.
//! * `recording` — glance datasets in MCAP, behind `scaffolding.tactile`.
//! * `curriculum` — the skill-transfer sampler behind `scaffolding.curriculum`.
//! * `experiments` — the Rust tables' and the search's settings, plan, runs and reports, for
//!   Python's executor.
#![warn(missing_docs)]

mod batch;
mod config;
mod curriculum;
mod errors;
mod experiments;
mod info;
mod linear;
mod pool;
mod recording;
mod tactile;
mod world;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<world::PyWorld>()?;
    m.add_class::<batch::PyBatch>()?;
    m.add_class::<tactile::PyTactileSimulator>()?;
    m.add_class::<tactile::PyPoseIndex>()?;
    m.add_class::<curriculum::PyCurriculum>()?;
    m.add_function(wrap_pyfunction!(batch::bench_batch, m)?)?;
    m.add_function(wrap_pyfunction!(pool::set_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(pool::num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(info::kmeans, m)?)?;
    m.add_function(wrap_pyfunction!(info::assign, m)?)?;
    m.add_function(wrap_pyfunction!(info::mutual_information, m)?)?;
    m.add_function(wrap_pyfunction!(info::rank_actions, m)?)?;
    m.add_function(wrap_pyfunction!(info::rank_logged, m)?)?;
    m.add_function(wrap_pyfunction!(info::rank_logged_file, m)?)?;
    m.add_function(wrap_pyfunction!(linear::train_linear, m)?)?;
    m.add_function(wrap_pyfunction!(linear::eval_steps, m)?)?;
    m.add_function(wrap_pyfunction!(linear::score_curve, m)?)?;
    m.add_class::<experiments::PyTable9Config>()?;
    m.add_class::<experiments::PyTable10Config>()?;
    m.add_class::<experiments::PyTuneConfig>()?;
    m.add_class::<experiments::PyReport>()?;
    m.add_function(wrap_pyfunction!(recording::read_glances, m)?)?;
    m.add_function(wrap_pyfunction!(recording::write_glances, m)?)?;
    m.add(
        "ESTIMATORS",
        info::ESTIMATORS.map(infotheory::Estimator::name).to_vec(),
    )?;
    m.add("UNITS", info::UNITS.map(infotheory::Unit::name).to_vec())?;
    m.add("MAX_ENVS", batch::MAX_ENVS)?;
    m.add("RANKING_DEFAULTS", info::ranking_defaults(m.py())?)?;
    m.add(
        "ENV_DEFAULTS",
        config::EnvSpec::default().arguments(m.py())?,
    )?;
    m.add(
        "DEFAULT_SCENARIO",
        world2d::WorldConfig::default().scenario.name(),
    )?;
    m.add("DISTANCE_DIM", world2d::DISTANCE_DIM)?;
    m.add("AGENT_SIZE", world2d::AGENT_SIZE)?;
    m.add("RENDER_SIZE", world2d::RENDER_SIZE)?;
    m.add("DOMAIN_HALF", world2d::DOMAIN_HALF)?;
    m.add("GOAL_RADIUS", world2d::GOAL_RADIUS)?;
    m.add("RANGE_RADIUS", world2d::RANGE_RADIUS)?;
    m.add(
        "SCENARIOS",
        world2d::Scenario::ALL.map(world2d::Scenario::name).to_vec(),
    )?;
    m.add(
        "FRAMES",
        world2d::Frame::ALL.map(world2d::Frame::name).to_vec(),
    )?;
    Ok(())
}
