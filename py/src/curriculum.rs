//! `scaffolding.curriculum`: the skill-transfer sampler of the `curriculum` crate over the
//! world's Single-Object source tasks, for the Gymnasium wrapper `SkillTransfer`.

use pyo3::prelude::*;
use scaffolding::curriculum::{Curriculum, CurriculumConfig, Episode, Similarity, Strategy};
use scaffolding::envs::SourceTasks;

use crate::errors::{Kind, error, from_curriculum};
use crate::pool;

/// Picks each episode's task by one of the four strategies (Alg. 1–3); `next_task` gives a
/// source task (six floats) or `None` for a target task, `report` the episode's outcome.
#[pyclass(module = "scaffolding._native", name = "CurriculumSampler")]
pub(crate) struct PyCurriculum {
    inner: Curriculum<SourceTasks>,
    config: CurriculumConfig,
}

#[pymethods]
impl PyCurriculum {
    #[new]
    #[pyo3(signature = (*, strategy, metric, n_source, cluster_samples, seed))]
    fn new(
        py: Python<'_>,
        strategy: &str,
        metric: &str,
        n_source: usize,
        cluster_samples: usize,
        seed: u64,
    ) -> PyResult<Self> {
        let strategy: Strategy = strategy.parse().map_err(from_curriculum)?;
        let similarity: Similarity = metric.parse().map_err(from_curriculum)?;
        if strategy.uses_similarity() && cluster_samples == 0 {
            return Err(error(
                Kind::InvalidConfig,
                "cluster_samples must be at least 1",
            ));
        }
        let config = CurriculumConfig {
            strategy,
            similarity,
            n_source,
            cluster_samples,
            ..CurriculumConfig::default()
        };
        let pool = pool::get(py)?;
        // Strategies 3 and 4 cluster 10⁴ tasks: release the GIL meanwhile.
        let inner = py
            .detach(|| pool.install(|| Curriculum::new(SourceTasks, &config, seed)))
            .map_err(from_curriculum)?;
        Ok(Self { inner, config })
    }

    /// The task of the next episode: a source task (x_target, y_target, φ_target, x_tool,
    /// y_tool, φ_tool), or `None` for a target task.
    fn next_task(&mut self) -> Option<[f32; 6]> {
        match self.inner.next_task() {
            Episode::Source(task) => Some(task.to_array()),
            Episode::Target => None,
        }
    }

    /// The outcome of the episode started by the last `next_task`.
    fn report(&mut self, solved: bool) {
        self.inner.report(solved);
    }

    /// Source tasks still to solve.
    #[getter]
    fn remaining(&self) -> usize {
        self.inner.remaining()
    }

    /// Source tasks solved so far.
    #[getter]
    fn solved(&self) -> usize {
        self.inner.solved_count()
    }

    /// The set C as built (strategies 2–4), `None` for strategy 1.
    #[getter]
    fn task_set(&self) -> Option<Vec<[f32; 6]>> {
        self.inner
            .task_set()
            .map(|set| set.iter().map(|t| t.to_array()).collect())
    }

    /// The strategy's name.
    #[getter]
    fn strategy(&self) -> &'static str {
        self.config.strategy.name()
    }

    /// The metric's name.
    #[getter]
    fn metric(&self) -> &'static str {
        self.config.similarity.name()
    }

    /// The number of source tasks to solve.
    #[getter]
    fn n_source(&self) -> usize {
        self.config.n_source
    }
}
