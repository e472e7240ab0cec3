//! Skill transfer on the tool-use world (§7, §10): Single-Object start states as the source
//! tasks of a [`curriculum::Curriculum`], Extension-of-Reach as the target, the learning
//! environment that switches between them inside one run, and the Table 10.1/10.2 experiment.
//!
//! A task's sensor-space description s is the distance part of s_dist (eq. 8.1) at its start:
//! the six tool–target and tool–origin distances. The one-hot location is left out because
//! every episode starts at home, so it is the same for every task and would only add a
//! constant to every similarity.
//!
//! As in §10.1.1, the evaluation points always play greedy episodes of the target task, also
//! while the learner is still in its source stage; the source steps are part of the run's
//! learning steps.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use rand::Rng;
use serde::Serialize;

use crate::linear::{
    self, Curve, LinearConfig, LinearError, PLOT_COLOURS, TrainReport, WorldEnv, plot_curves,
    r_global_legend,
};
use crate::linear_rl::{Environment, FeatureConfig, Outcome, Protocol, Repr, derive_seed};
use crate::world2d::{Location, Scenario, Task, WorldConfig, distance_sensor};
use curriculum::{Curriculum, CurriculumConfig, Episode, Similarity, Strategy, TaskSpace};

/// Length of a task's sensor-space description: the six distances of s_dist.
pub const TASK_EMBEDDING_DIM: usize = 6;

/// The source tasks of §10: Single-Object start states, embedded by their distances.
#[derive(Clone, Copy, Debug, Default)]
pub struct SourceTasks;

impl TaskSpace for SourceTasks {
    type Task = Task;

    fn sample_source<R: Rng + ?Sized>(&self, rng: &mut R) -> Task {
        Scenario::SingleObject.sample(rng)
    }

    fn embedding_dim(&self) -> usize {
        TASK_EMBEDDING_DIM
    }

    fn embed(&self, task: &Task, out: &mut [f32]) {
        out.copy_from_slice(&distance_sensor(task, Location::Home)[..TASK_EMBEDDING_DIM]);
    }
}

/// Stream index of the curriculum under a learning environment's seed.
const CURRICULUM_STREAM: u64 = 7;

/// The learning environment of a skill-transfer run: each episode starts from the task the
/// curriculum picks (a source task, or a target task drawn by the world's own scenario), and
/// an episode that ends with `terminated` counts as solved.
pub struct CurriculumEnv {
    env: WorldEnv,
    curriculum: Curriculum<SourceTasks>,
    source: bool,
    solved: bool,
}

impl CurriculumEnv {
    /// A world for the target scenario of `world` with a curriculum of `config`; the world
    /// draws from `seed`, the curriculum from a stream derived from it.
    pub fn new(
        world: WorldConfig,
        config: &CurriculumConfig,
        seed: u64,
        use_mask: bool,
    ) -> Result<Self, LinearError> {
        let curriculum =
            Curriculum::new(SourceTasks, config, derive_seed(seed, CURRICULUM_STREAM))?;
        Ok(Self {
            env: WorldEnv::new(world, seed, use_mask)?,
            curriculum,
            source: false,
            solved: false,
        })
    }
}

impl Environment for CurriculumEnv {
    type Error = LinearError;

    fn n_actions(&self) -> usize {
        self.env.n_actions()
    }

    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    fn reset(&mut self) {
        self.curriculum.report(self.solved);
        self.solved = false;
        match self.curriculum.next_task() {
            Episode::Source(task) => {
                self.source = true;
                self.env
                    .reset_to(task)
                    .expect("Scenario::sample draws only valid tasks");
            }
            Episode::Target => {
                self.source = false;
                self.env.reset();
            }
        }
    }

    fn is_source_episode(&self) -> bool {
        self.source
    }

    fn observe(&self, out: &mut [f32]) {
        self.env.observe(out);
    }

    fn action_mask(&self, mask: &mut [bool]) {
        self.env.action_mask(mask);
    }

    fn step(&mut self, action: usize) -> Result<Outcome, LinearError> {
        let outcome = self.env.step(action)?;
        self.solved |= outcome.terminated;
        Ok(outcome)
    }
}

/// One curriculum setting of a table row: `None` is regular learning.
pub type Scheme = Option<CurriculumConfig>;

/// The Table 10.1/10.2 experiment for one learner: regular learning and every strategy ×
/// metric × N_source on Extension-of-Reach (Target-Tool-Goal).
#[derive(Clone, Debug)]
pub struct Table10Config {
    /// FSR (Tab. 10.1) or RBF (Tab. 10.2).
    pub repr: Repr,
    /// Numbers of source tasks.
    pub n_sources: Vec<usize>,
    /// Strategies.
    pub strategies: Vec<Strategy>,
    /// Metrics of Strategies 3 and 4.
    pub similarities: Vec<Similarity>,
    /// Target world (Extension-of-Reach).
    pub world: WorldConfig,
    /// Protocol of every row.
    pub protocol: Protocol,
    /// Preset spec for every row (see [`linear::resolve_preset`]).
    pub preset: String,
    /// Sampled tasks for the clustering of Strategies 3 and 4.
    pub cluster_samples: usize,
}

impl Default for Table10Config {
    fn default() -> Self {
        Self {
            repr: Repr::Fsr,
            // The N_source column of Tab. 10.1–10.3.
            n_sources: vec![1, 15, 25, 50, 100, 5000],
            strategies: Strategy::ALL.to_vec(),
            similarities: Similarity::ALL.to_vec(),
            // Extension-of-Reach, Target-Tool-Goal, r_goal 10 (§10.1.1, the frame of §9).
            world: WorldConfig::default(),
            // 500k steps, 25 × 100 evaluation episodes, 20 runs (§10.1.1).
            protocol: Protocol::default(),
            // The parameters of `train-linear` (Table 9), as §10.1.1 keeps those of §9.
            preset: "auto".into(),
            // §10.1.2.
            cluster_samples: CurriculumConfig::default().cluster_samples,
        }
    }
}

impl Table10Config {
    /// The rows in the order they are run: regular learning, then for each N_source (in the
    /// order given) every strategy and, for 3 and 4, every metric. The report lists them in
    /// the thesis' order whatever this order; running the most telling N_source first makes
    /// an interrupted run useful.
    #[must_use]
    pub fn schemes(&self) -> Vec<Scheme> {
        let mut rows = vec![None];
        for &n_source in &self.n_sources {
            for &strategy in &self.strategies {
                let metrics: &[Similarity] = if strategy.uses_similarity() {
                    &self.similarities
                } else {
                    &[Similarity::Cosine]
                };
                for &similarity in metrics {
                    rows.push(Some(CurriculumConfig {
                        strategy,
                        similarity,
                        n_source,
                        cluster_samples: self.cluster_samples,
                        ..CurriculumConfig::default()
                    }));
                }
            }
        }
        rows
    }

    /// Progress units: one per evaluation point of every run of every row.
    #[must_use]
    pub fn work_units(&self) -> u64 {
        (self.schemes().len() * self.protocol.runs * self.protocol.eval_points) as u64
    }
}

/// Everything a Table 10 run produced.
#[derive(Clone, Debug, Serialize)]
pub struct Table10 {
    /// `fsr` or `rbf`.
    pub repr: String,
    /// One report per finished row, in [`Table10Config::schemes`] order.
    pub results: Vec<TrainReport>,
    /// Rows planned; more than `results.len()` while the experiment runs.
    pub rows_planned: usize,
    /// Wall-clock seconds of the experiment.
    pub wall_seconds: f64,
}

/// Runs the Table 10 experiment; `on_row` sees the table after every finished row (to save
/// partial results), `progress` is called once per evaluation point of every run.
pub fn table10(
    config: &Table10Config,
    progress: &(dyn Fn() + Sync),
    on_row: &mut dyn FnMut(&Table10),
) -> Result<Table10, LinearError> {
    let start = Instant::now();
    let (preset, params) = linear::resolve_preset(&config.preset, config.world.frame, config.repr)?;
    let schemes = config.schemes();
    let mut table = Table10 {
        repr: config.repr.name().into(),
        results: Vec::new(),
        rows_planned: schemes.len(),
        wall_seconds: 0.0,
    };
    for scheme in schemes {
        let job = LinearConfig {
            world: config.world,
            features: FeatureConfig::thesis(config.repr),
            params,
            protocol: config.protocol,
            use_action_mask: true,
            curriculum: scheme,
        };
        table.results.push(linear::train(&job, &preset, progress)?);
        table.wall_seconds = start.elapsed().as_secs_f64();
        on_row(&table);
    }
    Ok(table)
}

/// A thesis row: strategy (0 = regular learning), metric, N_source, R_global ± SE, steps to
/// 80 % in thousands (`None`: "–").
type ThesisRow = (u8, Option<Similarity>, usize, f64, f64, Option<u32>);

use Similarity::{Cosine as C, Pearson as P};

/// Tab. 10.1 (FSR).
pub const THESIS_TABLE_10_1: [ThesisRow; 37] = [
    (0, None, 0, 181.37, 11.29, Some(200)),
    (1, None, 1, 197.99, 8.83, Some(140)),
    (1, None, 15, 210.03, 4.69, Some(80)),
    (1, None, 25, 209.97, 5.07, Some(80)),
    (1, None, 50, 203.51, 4.93, Some(100)),
    (1, None, 100, 196.62, 6.94, Some(160)),
    (1, None, 5000, 5.85, 2.47, None),
    (2, None, 1, 188.72, 10.31, Some(160)),
    (2, None, 15, 210.47, 4.84, Some(60)),
    (2, None, 25, 210.44, 5.37, Some(60)),
    (2, None, 50, 202.795, 5.46, Some(100)),
    (2, None, 100, 195.15, 6.43, Some(120)),
    (2, None, 5000, 5.87, 2.26, None),
    (3, Some(C), 1, 197.14, 8.95, Some(140)),
    (3, Some(C), 15, 206.03, 7.75, Some(100)),
    (3, Some(C), 25, 203.49, 9.04, Some(130)),
    (3, Some(C), 50, 201.49, 7.54, Some(70)),
    (3, Some(C), 100, 194.89, 7.34, Some(100)),
    (3, Some(C), 5000, 5.645, 2.45, None),
    (3, Some(P), 1, 192.47, 10.69, Some(200)),
    (3, Some(P), 15, 198.50, 9.28, Some(140)),
    (3, Some(P), 25, 206.83, 5.78, Some(100)),
    (3, Some(P), 50, 205.61, 6.94, Some(110)),
    (3, Some(P), 100, 198.80, 6.46, Some(120)),
    (3, Some(P), 5000, 8.74, 4.14, None),
    (4, Some(C), 1, 197.14, 8.95, Some(140)),
    (4, Some(C), 15, 192.55, 10.86, Some(220)),
    (4, Some(C), 25, 206.64, 5.77, Some(80)),
    (4, Some(C), 50, 201.55, 7.79, Some(160)),
    (4, Some(C), 100, 195.54, 6.92, Some(180)),
    (4, Some(C), 5000, 8.905, 3.60, None),
    (4, Some(P), 1, 192.47, 10.69, Some(200)),
    (4, Some(P), 15, 209.85, 5.98, Some(100)),
    (4, Some(P), 25, 210.95, 4.46, Some(70)),
    (4, Some(P), 50, 205.40, 5.44, Some(80)),
    (4, Some(P), 100, 192.46, 8.63, Some(160)),
    (4, Some(P), 5000, 6.075, 2.31, None),
];

/// Tab. 10.2 (RBF).
pub const THESIS_TABLE_10_2: [ThesisRow; 37] = [
    (0, None, 0, 160.14, 12.31, Some(260)),
    (1, None, 1, 173.33, 17.64, Some(280)),
    (1, None, 15, 204.67, 9.88, Some(160)),
    (1, None, 25, 205.73, 9.20, Some(140)),
    (1, None, 50, 199.5, 12.00, Some(170)),
    (1, None, 100, 200.81, 12.12, Some(140)),
    (1, None, 5000, 141.74, 11.08, Some(420)),
    (2, None, 1, 188.79, 12.97, Some(260)),
    (2, None, 15, 212.24, 8.34, Some(100)),
    (2, None, 25, 205.63, 11.16, Some(100)),
    (2, None, 50, 213.44, 7.65, Some(120)),
    (2, None, 100, 210.94, 7.79, Some(100)),
    (2, None, 5000, 140.595, 11.85, None),
    (3, Some(C), 1, 185.58, 16.11, Some(260)),
    (3, Some(C), 15, 209.03, 9.67, Some(140)),
    (3, Some(C), 25, 212.61, 7.35, Some(100)),
    (3, Some(C), 50, 188.75, 16.86, Some(180)),
    (3, Some(C), 100, 214.99, 8.14, Some(80)),
    (3, Some(C), 5000, 126.22, 11.81, None),
    (3, Some(P), 1, 156.87, 17.63, Some(320)),
    (3, Some(P), 15, 190.78, 14.94, Some(180)),
    (3, Some(P), 25, 187.38, 13.71, Some(200)),
    (3, Some(P), 50, 216.57, 7.06, Some(90)),
    (3, Some(P), 100, 209.29, 9.64, Some(110)),
    (3, Some(P), 5000, 150.37, 11.75, Some(260)),
    (4, Some(C), 1, 185.58, 16.11, Some(260)),
    (4, Some(C), 15, 195.94, 15.40, Some(180)),
    (4, Some(C), 25, 185.00, 17.64, Some(280)),
    (4, Some(C), 50, 208.70, 11.06, Some(100)),
    (4, Some(C), 100, 218.17, 6.94, Some(90)),
    (4, Some(C), 5000, 118.425, 15.14, None),
    (4, Some(P), 1, 156.87, 17.63, Some(320)),
    (4, Some(P), 15, 206.60, 9.44, Some(120)),
    (4, Some(P), 25, 216.62, 7.57, Some(60)),
    (4, Some(P), 50, 218.14, 7.67, Some(60)),
    (4, Some(P), 100, 213.65, 7.86, Some(100)),
    (4, Some(P), 5000, 151.15, 9.71, Some(240)),
];

fn strategy_number(strategy: Strategy) -> u8 {
    match strategy {
        Strategy::RandomTasks => 1,
        Strategy::RandomSet => 2,
        Strategy::ClusteredSet => 3,
        Strategy::ScaffoldedSet => 4,
    }
}

/// A scheme's place in the thesis' tables: strategy, metric, N_source.
fn thesis_order(scheme: &Scheme) -> (u8, u8, usize) {
    scheme.map_or((0, 0, 0), |c| {
        let metric = match (c.strategy.uses_similarity(), c.similarity) {
            (false, _) => 0,
            (true, Similarity::Cosine) => 1,
            (true, Similarity::Pearson) => 2,
        };
        (strategy_number(c.strategy), metric, c.n_source)
    })
}

/// The thesis row of a scheme for `repr`, if the thesis has one.
fn thesis_row(repr: &str, scheme: &Scheme) -> Option<ThesisRow> {
    let table = if repr == "rbf" {
        &THESIS_TABLE_10_2
    } else {
        &THESIS_TABLE_10_1
    };
    let key = scheme.map_or((0, None, 0), |c| {
        let metric = c.strategy.uses_similarity().then_some(c.similarity);
        (strategy_number(c.strategy), metric, c.n_source)
    });
    table.iter().find(|r| (r.0, r.1, r.2) == key).copied()
}

fn scheme_label(scheme: &Scheme) -> (String, &'static str, String) {
    match scheme {
        None => ("regular learning".into(), "", "0".into()),
        Some(c) => (
            format!("Strategy {}", strategy_number(c.strategy)),
            if c.strategy.uses_similarity() {
                c.similarity.name()
            } else {
                ""
            },
            c.n_source.to_string(),
        ),
    }
}

/// The fastest row (fewest steps to the threshold, then the higher R_global), if any reached
/// it, among the rows `filter` admits.
fn fastest(table: &Table10, filter: impl Fn(&Scheme) -> bool) -> Option<usize> {
    table
        .results
        .iter()
        .enumerate()
        .filter(|(_, r)| filter(&r.curriculum) && r.steps_to_threshold.is_some())
        .min_by(|(_, a), (_, b)| {
            a.steps_to_threshold
                .cmp(&b.steps_to_threshold)
                .then(b.r_global_mean.total_cmp(&a.r_global_mean))
        })
        .map(|(i, _)| i)
}

/// The Markdown report of a Table 10 run: every row beside the thesis' Tab. 10.1/10.2.
#[must_use]
pub fn table10_markdown(table: &Table10, command: &str) -> String {
    let mut out = String::new();
    let number = if table.repr == "rbf" { "10.2" } else { "10.1" };
    let best = fastest(table, |_| true);
    let mut order: Vec<usize> = (0..table.results.len()).collect();
    order.sort_by_key(|&i| thesis_order(&table.results[i].curriculum));
    writeln!(
        out,
        "### {} (Tab. {number})\n\n| scheme | metric | N_source | R_global (ours) | steps to 80 % \
         (ours) | runs ≥ 80 % | final success | source steps | thesis R_global | thesis steps \
         to 80 % |\n| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        table.repr.to_uppercase()
    )
    .unwrap();
    for i in order {
        let r = &table.results[i];
        let (scheme, metric, n) = scheme_label(&r.curriculum);
        let steps = r
            .steps_to_threshold
            .map_or("–".to_owned(), |s| format!("≈ {}k", s / 1000));
        let (steps, ours) = if best == Some(i) {
            (
                format!("**{steps}**"),
                format!("**{:.2} ± {:.2}**", r.r_global_mean, r.r_global_sem),
            )
        } else {
            (
                steps,
                format!("{:.2} ± {:.2}", r.r_global_mean, r.r_global_sem),
            )
        };
        let (thesis_r, thesis_steps) = thesis_row(&table.repr, &r.curriculum).map_or(
            ("–".to_owned(), "–".to_owned()),
            |t| {
                (
                    format!("{:.2} ± {:.2}", t.3, t.4),
                    t.5.map_or("–".to_owned(), |k| format!("≈ {k}k")),
                )
            },
        );
        writeln!(
            out,
            "| {scheme} | {metric} | {n} | {ours} | {steps} | {}/{} | {:.2} | {:.0} | {thesis_r} | \
             {thesis_steps} |",
            r.runs_reaching_threshold,
            r.runs.len(),
            r.final_success_rate,
            r.source_steps_mean,
        )
        .unwrap();
    }
    if table.results.len() < table.rows_planned {
        write!(
            out,
            "\n**Partial: {} of {} rows finished.**\n",
            table.results.len(),
            table.rows_planned
        )
        .unwrap();
    }
    let p = table
        .results
        .first()
        .map(|r| r.protocol)
        .unwrap_or_default();
    write!(
        out,
        "\n{} Learning steps include those on source tasks; source steps: their mean per run. \
         Bold: the fastest row. Wall time {:.0} s.\n\nProduced by:\n\n```\n{command}\n```\n",
        r_global_legend(&p),
        table.wall_seconds,
    )
    .unwrap();
    out
}

/// Writes the Fig. 10.3/10.4-style plot of a Table 10 run (`table-10-<repr>.png` in `dir`):
/// regular learning, the fastest Strategy 1 row and the fastest row overall, as the thesis
/// selects them. Returns the file name and its legend.
pub fn table10_plot(table: &Table10, dir: &Path) -> Result<(String, String), LinearError> {
    let regular = table.results.iter().position(|r| r.curriculum.is_none());
    let first = fastest(table, |s| {
        s.is_some_and(|c| c.strategy == Strategy::RandomTasks)
    });
    let best = fastest(table, |s| s.is_some());
    let mut rows: Vec<usize> = Vec::new();
    for i in [regular, first, best].into_iter().flatten() {
        if !rows.contains(&i) {
            rows.push(i);
        }
    }
    let curves: Vec<Curve<'_>> = rows
        .iter()
        .map(|&i| {
            let r = &table.results[i];
            Curve {
                steps: &r.eval_steps,
                mean: &r.reward_mean,
                sem: &r.reward_sem,
            }
        })
        .collect();
    let name = format!("table-10-{}.png", table.repr);
    plot_curves(&dir.join(&name), &curves, 10.0)?;
    let legend = rows
        .iter()
        .zip(PLOT_COLOURS)
        .map(|(&i, (colour, _))| {
            let (scheme, metric, n) = scheme_label(&table.results[i].curriculum);
            let metric = if metric.is_empty() {
                String::new()
            } else {
                format!(", {metric}")
            };
            format!("{colour}: {scheme}{metric}, N_source = {n}")
        })
        .collect::<Vec<_>>()
        .join("; ");
    Ok((name, legend))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_row_has_a_thesis_value() {
        let config = Table10Config::default();
        let schemes = config.schemes();
        assert_eq!(schemes.len(), 37);
        for repr in ["fsr", "rbf"] {
            for s in &schemes {
                assert!(thesis_row(repr, s).is_some(), "{s:?}");
            }
        }
    }

    #[test]
    fn source_tasks_are_embedded_by_their_distances() {
        let task = Task::from_array([6.0, -6.0, 0.0, 0.0, 5.0, 0.0]);
        let mut s = [0.0; TASK_EMBEDDING_DIM];
        SourceTasks.embed(&task, &mut s);
        assert_eq!(s[..], distance_sensor(&task, Location::Home)[..6]);
    }

    #[test]
    fn a_curriculum_env_learns_source_tasks_first_and_counts_success() {
        let config = CurriculumConfig {
            strategy: Strategy::RandomSet,
            n_source: 2,
            ..CurriculumConfig::default()
        };
        let mut env = CurriculumEnv::new(WorldConfig::default(), &config, 3, true).unwrap();
        env.reset();
        assert!(env.is_source_episode());
        // A source task starts with the target inside the interaction range.
        let mut obs = [0.0; crate::world2d::DISTANCE_DIM];
        env.observe(&mut obs);
        assert!(env.env.world().target().position.length() < crate::world2d::RANGE_RADIUS);
        // Failed episodes keep the learner on source tasks.
        env.reset();
        env.reset();
        assert!(env.is_source_episode());
        assert_eq!(env.curriculum.remaining(), 2);
    }
}
