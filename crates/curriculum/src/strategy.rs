//! The four skill-transfer strategies (Alg. 1–3) behind one episode-level sampler.

use std::fmt;
use std::str::FromStr;

use infotheory::{KMeansConfig, kmeans};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::error::Error;
use crate::similarity::Similarity;

/// The source tasks a curriculum draws from, and how the learner perceives each of them.
///
/// `embed` maps a task to its sensor-space description s (the learner's observation at the
/// task's start); Strategies 3 and 4 cluster and compare tasks only through it.
pub trait TaskSpace {
    /// A task configuration t.
    type Task: Clone;
    /// Draws a random source task.
    fn sample_source<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::Task;
    /// Length of the sensor-space vectors (at least 1).
    fn embedding_dim(&self) -> usize;
    /// Writes the sensor-space vector of `task` into `out` (length [`Self::embedding_dim`]).
    fn embed(&self, task: &Self::Task, out: &mut [f32]);
}

/// How source tasks are chosen before the learner moves on to the target task (§7.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Strategy {
    /// Strategy 1 (Alg. 1): a fresh random source task every episode until `n_source`
    /// episodes have been solved.
    #[cfg_attr(feature = "serde", serde(rename = "strategy-1"))]
    RandomTasks,
    /// Strategy 2 (Alg. 2): a fixed random set C of `n_source` tasks, one picked uniformly
    /// per episode; a solved task leaves C.
    #[cfg_attr(feature = "serde", serde(rename = "strategy-2"))]
    RandomSet,
    /// Strategy 3 (Alg. 2): as Strategy 2, but C holds one prototype per K-Means cluster of
    /// many sampled tasks in sensor space.
    #[cfg_attr(feature = "serde", serde(rename = "strategy-3"))]
    ClusteredSet,
    /// Strategy 4 (Alg. 3): the set of Strategy 3; once a task is solved, the next one is the
    /// unsolved task most similar to a randomly chosen solved one.
    #[cfg_attr(feature = "serde", serde(rename = "strategy-4"))]
    ScaffoldedSet,
}

impl Strategy {
    /// The four strategies in the thesis' order.
    pub const ALL: [Strategy; 4] = [
        Strategy::RandomTasks,
        Strategy::RandomSet,
        Strategy::ClusteredSet,
        Strategy::ScaffoldedSet,
    ];

    /// The command-line name, `strategy-1` … `strategy-4`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Strategy::RandomTasks => "strategy-1",
            Strategy::RandomSet => "strategy-2",
            Strategy::ClusteredSet => "strategy-3",
            Strategy::ScaffoldedSet => "strategy-4",
        }
    }

    /// Whether the strategy uses a similarity metric (Strategies 3 and 4).
    #[must_use]
    pub const fn uses_similarity(self) -> bool {
        matches!(self, Strategy::ClusteredSet | Strategy::ScaffoldedSet)
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Strategy {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Strategy::ALL
            .into_iter()
            .find(|st| st.name() == s)
            .ok_or_else(|| Error::UnknownName {
                what: "strategy",
                name: s.to_owned(),
                expected: "strategy-1, strategy-2, strategy-3, strategy-4",
            })
    }
}

/// A curriculum's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CurriculumConfig {
    /// How source tasks are chosen.
    pub strategy: Strategy,
    /// Metric of Strategies 3 and 4 (prototype choice, Strategy 4's ordering); ignored by 1, 2.
    pub similarity: Similarity,
    /// Source tasks to solve before the target task (0: none).
    pub n_source: usize,
    /// Source tasks sampled for the clustering of Strategies 3 and 4.
    pub cluster_samples: usize,
    /// Lloyd iterations of that clustering at most.
    pub kmeans_max_iterations: usize,
}

impl Default for CurriculumConfig {
    fn default() -> Self {
        Self {
            // The full scaffold (all four key aspects, §7.2).
            strategy: Strategy::ScaffoldedSet,
            // The best metric for Strategy 4 in Fig. 10.6.
            similarity: Similarity::Pearson,
            // Within the range the thesis recommends, N_source ∈ [1, 100] (§10.3).
            n_source: 25,
            // "10⁴ source-task configurations c_r(t, s) are sampled" (§10.1.2).
            cluster_samples: 10_000,
            // infotheory's (scikit-learn's) default.
            kmeans_max_iterations: KMeansConfig::default().max_iterations,
        }
    }
}

/// What the next episode should learn.
#[derive(Clone, Debug, PartialEq)]
pub enum Episode<T> {
    /// This source task.
    Source(T),
    /// A target task, drawn as the target scenario draws them.
    Target,
}

/// The episode-level sampler of one learning run: [`Curriculum::next_task`] at the start of
/// every episode, [`Curriculum::report`] at its end. All randomness comes from the seed.
///
/// ```
/// use curriculum::{Curriculum, CurriculumConfig, Episode, Strategy, TaskSpace};
/// use rand::Rng;
///
/// /// Tasks are points on a line, perceived as themselves.
/// struct Line;
/// impl TaskSpace for Line {
///     type Task = f32;
///     fn sample_source<R: Rng + ?Sized>(&self, rng: &mut R) -> f32 { rng.random() }
///     fn embedding_dim(&self) -> usize { 1 }
///     fn embed(&self, task: &f32, out: &mut [f32]) { out[0] = *task; }
/// }
///
/// let config = CurriculumConfig { strategy: Strategy::RandomSet, n_source: 2, ..Default::default() };
/// let mut c = Curriculum::new(Line, &config, 7)?;
/// let mut seen = Vec::new();
/// while let Episode::Source(task) = c.next_task() {
///     seen.push(task);
///     c.report(true); // every task solved at once
/// }
/// assert_eq!(seen.len(), 2);
/// assert_ne!(seen[0], seen[1]); // a solved task leaves the set
/// # Ok::<(), curriculum::Error>(())
/// ```
pub struct Curriculum<S: TaskSpace> {
    space: S,
    strategy: Strategy,
    similarity: Similarity,
    rng: Pcg64Mcg,
    stage: Stage<S::Task>,
    current: Option<Handed>,
    solved: usize,
}

/// The source stage: a count of fresh draws (Strategy 1) or a set C (Strategies 2–4).
enum Stage<T> {
    Draws { remaining: usize },
    Set(TaskSet<T>),
}

struct TaskSet<T> {
    tasks: Vec<T>,
    /// Row-major embeddings of `tasks`.
    embeddings: Vec<f32>,
    dim: usize,
    /// Indices into `tasks`, in increasing order.
    unsolved: Vec<usize>,
    /// Indices into `tasks`, in the order they were solved.
    solved: Vec<usize>,
}

/// The source task handed out by the last [`Curriculum::next_task`].
#[derive(Clone, Copy)]
enum Handed {
    Drawn,
    Member(usize),
}

impl<S: TaskSpace> Curriculum<S> {
    /// Builds the source stage of `config` over `space` (for Strategies 3 and 4 this samples
    /// and clusters `config.cluster_samples` tasks), with every random choice drawn from
    /// `seed`.
    pub fn new(space: S, config: &CurriculumConfig, seed: u64) -> Result<Self, Error> {
        let dim = space.embedding_dim();
        if dim == 0 {
            return Err(Error::EmptyEmbedding);
        }
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let n = config.n_source;
        let stage = match config.strategy {
            Strategy::RandomTasks => Stage::Draws { remaining: n },
            Strategy::RandomSet => {
                let tasks: Vec<S::Task> = (0..n).map(|_| space.sample_source(&mut rng)).collect();
                let embeddings = embed_all(&space, &tasks)?;
                Stage::Set(TaskSet::new(tasks, embeddings, dim))
            }
            Strategy::ClusteredSet | Strategy::ScaffoldedSet => {
                if n > config.cluster_samples {
                    return Err(Error::TooFewSamples {
                        n_source: n,
                        samples: config.cluster_samples,
                    });
                }
                let samples: Vec<S::Task> = (0..config.cluster_samples)
                    .map(|_| space.sample_source(&mut rng))
                    .collect();
                let embeddings = embed_all(&space, &samples)?;
                let chosen = if n == 0 {
                    Vec::new()
                } else {
                    let kmeans = KMeansConfig {
                        k: n,
                        max_iterations: config.kmeans_max_iterations,
                        seed: rng.random(),
                        ..KMeansConfig::default()
                    };
                    prototypes(&embeddings, dim, config.similarity, &kmeans)?
                };
                let tasks = chosen.iter().map(|&i| samples[i].clone()).collect();
                let embeddings = chosen
                    .iter()
                    .flat_map(|&i| embeddings[i * dim..(i + 1) * dim].iter().copied())
                    .collect();
                Stage::Set(TaskSet::new(tasks, embeddings, dim))
            }
        };
        Ok(Self {
            space,
            strategy: config.strategy,
            similarity: config.similarity,
            rng,
            stage,
            current: None,
            solved: 0,
        })
    }

    /// The task of the next episode. A source task handed out before and never
    /// [reported](Self::report) counts as not solved.
    pub fn next_task(&mut self) -> Episode<S::Task> {
        self.current = None;
        match &mut self.stage {
            Stage::Draws { remaining: 0 } => Episode::Target,
            Stage::Draws { .. } => {
                self.current = Some(Handed::Drawn);
                Episode::Source(self.space.sample_source(&mut self.rng))
            }
            Stage::Set(set) if set.unsolved.is_empty() => Episode::Target,
            Stage::Set(set) => {
                let scaffolded = self.strategy == Strategy::ScaffoldedSet;
                let i = if scaffolded && !set.solved.is_empty() {
                    let k = set.solved[self.rng.random_range(0..set.solved.len())];
                    set.most_similar_unsolved(k, self.similarity)
                } else {
                    set.unsolved[self.rng.random_range(0..set.unsolved.len())]
                };
                self.current = Some(Handed::Member(i));
                Episode::Source(set.tasks[i].clone())
            }
        }
    }

    /// Reports the outcome of the episode started by the last [`Self::next_task`]; a target
    /// episode's outcome, or a second report, changes nothing.
    pub fn report(&mut self, solved: bool) {
        let Some(handed) = self.current.take() else {
            return;
        };
        if !solved {
            return;
        }
        self.solved += 1;
        match (&mut self.stage, handed) {
            (Stage::Draws { remaining }, Handed::Drawn) => *remaining -= 1,
            (Stage::Set(set), Handed::Member(i)) => {
                if let Ok(pos) = set.unsolved.binary_search(&i) {
                    set.unsolved.remove(pos);
                    set.solved.push(i);
                }
            }
            _ => {}
        }
    }

    /// Whether source tasks remain to be solved (the next episode is a source task).
    #[must_use]
    pub fn in_source_stage(&self) -> bool {
        self.remaining() > 0
    }

    /// Source tasks still to be solved before the target task.
    #[must_use]
    pub fn remaining(&self) -> usize {
        match &self.stage {
            Stage::Draws { remaining } => *remaining,
            Stage::Set(set) => set.unsolved.len(),
        }
    }

    /// Source tasks solved so far.
    #[must_use]
    pub fn solved_count(&self) -> usize {
        self.solved
    }

    /// The set C as built (Strategies 2–4), solved tasks included; `None` for Strategy 1.
    #[must_use]
    pub fn task_set(&self) -> Option<&[S::Task]> {
        match &self.stage {
            Stage::Draws { .. } => None,
            Stage::Set(set) => Some(&set.tasks),
        }
    }

    /// The strategy.
    #[must_use]
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }
}

impl<T> TaskSet<T> {
    fn new(tasks: Vec<T>, embeddings: Vec<f32>, dim: usize) -> Self {
        Self {
            unsolved: (0..tasks.len()).collect(),
            solved: Vec::new(),
            tasks,
            embeddings,
            dim,
        }
    }

    fn row(&self, i: usize) -> &[f32] {
        &self.embeddings[i * self.dim..(i + 1) * self.dim]
    }

    /// The unsolved task most similar to task `k` (lowest index on ties); `unsolved` must not
    /// be empty.
    fn most_similar_unsolved(&self, k: usize, similarity: Similarity) -> usize {
        let reference = self.row(k);
        let mut best = (self.unsolved[0], f64::NEG_INFINITY);
        for &u in &self.unsolved {
            let s = similarity.score(reference, self.row(u));
            if s > best.1 {
                best = (u, s);
            }
        }
        best.0
    }
}

fn embed_all<S: TaskSpace>(space: &S, tasks: &[S::Task]) -> Result<Vec<f32>, Error> {
    let dim = space.embedding_dim();
    let mut out = vec![0.0; tasks.len() * dim];
    for (task, row) in tasks.iter().zip(out.chunks_exact_mut(dim)) {
        space.embed(task, row);
    }
    if out.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            what: "a task embedding",
        });
    }
    Ok(out)
}

/// The prototypes of Strategy 3 (Fig. 7.2): clusters row-major `embeddings` (`n × dim`) into
/// `kmeans.k` clusters and returns, for cluster `c`, the index of the member most similar to
/// its centroid (lowest index on ties). A cluster left without members takes the most similar
/// sample not chosen yet, so the prototypes are always `k` distinct samples.
pub fn prototypes(
    embeddings: &[f32],
    dim: usize,
    similarity: Similarity,
    kmeans_config: &KMeansConfig,
) -> Result<Vec<usize>, Error> {
    let fit = kmeans(embeddings, dim, kmeans_config)?;
    let n = embeddings.len() / dim;
    let row = |i: usize| &embeddings[i * dim..(i + 1) * dim];
    let mut best: Vec<Option<(usize, f64)>> = vec![None; fit.k()];
    for (i, &label) in fit.labels().iter().enumerate() {
        let c = label as usize;
        let s = similarity.score(&fit.centroids()[c * dim..(c + 1) * dim], row(i));
        if best[c].is_none_or(|(_, b)| s > b) {
            best[c] = Some((i, s));
        }
    }
    let mut taken = vec![false; n];
    for &(i, _) in best.iter().flatten() {
        taken[i] = true;
    }
    let mut chosen = Vec::with_capacity(best.len());
    for (c, b) in best.iter().enumerate() {
        let i = match b {
            Some((i, _)) => *i,
            None => {
                let centroid = &fit.centroids()[c * dim..(c + 1) * dim];
                let i = (0..n)
                    .filter(|&i| !taken[i])
                    .map(|i| (i, similarity.score(centroid, row(i))))
                    .fold(None, |acc: Option<(usize, f64)>, (i, s)| match acc {
                        Some((_, b)) if b >= s => acc,
                        _ => Some((i, s)),
                    })
                    .map(|(i, _)| i)
                    .ok_or(Error::TooFewSamples {
                        n_source: fit.k(),
                        samples: n,
                    })?;
                taken[i] = true;
                i
            }
        };
        chosen.push(i);
    }
    Ok(chosen)
}
