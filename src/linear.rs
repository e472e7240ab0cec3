//! Linear Q(λ) on the tool-use world (§8.5.1, §9): presets (the thesis' Tab. B.2–B.7, ours
//! re-tuned for this geometry, or a JSON file) and the `train-linear` / `tune-linear`
//! pipelines over the environments of [`crate::envs`].
//!
//! Features read the distance sensor s_dist (eq. 8.1) with the thesis layouts of
//! [`FeatureConfig::thesis`]: its ranges, 0…30 for tool–target and 0…15√2 for tool–origin
//! distances, are the extent of the 30 × 30 domain (checked against world2d's constants by a
//! test). The learner chooses only among the world's valid actions A(s)
//! ([`world2d::World::action_mask`], §8.3.1) unless [`LinearConfig::use_action_mask`] is off.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::envs::{CurriculumEnv, EnvError, WorldEnv};
use crate::linear_rl::{
    self, FeatureConfig, Params, Protocol, Repr, RunError, RunResult, SearchConfig, SearchResult,
    Summary, Trial,
};
use crate::ranking::RankingError;
use crate::world2d::{self, Frame, WorldConfig};
use curriculum::CurriculumConfig;

/// Errors of the linear-learner pipelines.
#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    /// The learner, protocol or search rejected its input or failed.
    #[error(transparent)]
    Learner(#[from] linear_rl::Error),
    /// The environment handed the learner a NaN or infinite observation or reward.
    #[error("at learning step {step}: {source}")]
    NonFiniteInput {
        /// Environment steps of the run when the value arrived.
        step: u64,
        /// Which input and its value.
        source: linear_rl::Error,
    },
    /// The world rejected its configuration.
    #[error(transparent)]
    World(#[from] world2d::Error),
    /// A curriculum could not be built.
    #[error(transparent)]
    Curriculum(#[from] curriculum::Error),
    /// The mutual-information ranking of the Table 9 experiment failed.
    #[error(transparent)]
    Ranking(#[from] RankingError),
    /// A preset name that is neither known nor a readable parameter file.
    #[error("preset `{name}`: {reason}")]
    Preset {
        /// The name or path given.
        name: String,
        /// Why it could not be used.
        reason: String,
    },
}

impl From<EnvError> for LinearError {
    fn from(e: EnvError) -> Self {
        match e {
            EnvError::World(e) => Self::World(e),
            EnvError::Curriculum(e) => Self::Curriculum(e),
        }
    }
}

/// A run's errors: a world error while learning stays a world error.
impl From<RunError<world2d::Error>> for LinearError {
    fn from(err: RunError<world2d::Error>) -> Self {
        match err {
            RunError::Learner(err) => Self::Learner(err),
            RunError::NonFiniteInput { step, source } => Self::NonFiniteInput { step, source },
            RunError::Environment(err) => Self::World(err),
        }
    }
}

/// A curriculum run's errors: the curriculum environment's own become ours.
impl From<RunError<EnvError>> for LinearError {
    fn from(err: RunError<EnvError>) -> Self {
        match err {
            RunError::Learner(err) => Self::Learner(err),
            RunError::NonFiniteInput { step, source } => Self::NonFiniteInput { step, source },
            RunError::Environment(err) => err.into(),
        }
    }
}

/// Our parameters for this world's geometry, one set for every frame and both
/// representations. The thesis' presets do not learn Extension-of-Reach here under either
/// reading of the learner (Alg. 4's, or RLPy's Boyan clock, trace and truncation): a random
/// policy solves 0.1–0.3 % of our episodes, so with Tab. B.4's ε = 0.76 and α_B ≈ 60 a run
/// has decayed or explored past the few goals it sees; see `docs/results/fidelity.md`. ε 0.1,
/// α₀ 0.1, α_B 10⁵, γ 0.99, λ 0.9 were found by hand and kept by `tune-linear` against 8 draws
/// from Tab. B.1 (`docs/results/table-9.md`). An episode cut by the step limit bootstraps
/// (RLPy's reading): treating the cut as terminal taught the same state a return of 0 at
/// random, and on the tuning seeds bootstrapping raised R_global from 162.8 ± 18.8 to
/// 185.4 ± 12.0 and removed the runs that never learn. It was not tuned per frame.
const TUNED: Params = Params {
    epsilon: 0.1,
    alpha0: 0.1,
    alpha_boyan: 1e5,
    gamma: 0.99,
    lambda: 0.9,
    boyan_clock: linear_rl::BoyanClock::Updates,
    trace: linear_rl::TraceMode::Watkins,
    truncation: linear_rl::Truncation::Bootstrap,
};

/// The preset names `--preset` accepts besides a file path.
pub const PRESET_HELP: &str = "auto or tuned (our parameters for this geometry), thesis (Tab. \
    B.2–B.7 for the frame), FRAME/REPR (the thesis' table of another frame), or a JSON file";

/// Resolves a preset for a frame and representation: `auto`/`tuned` (ours), `thesis`,
/// `FRAME/REPR` (a thesis table entry), or the path of a JSON file holding either the
/// parameters (`{"epsilon": …, "alpha0": …, "alpha_boyan": …, "gamma": …, "lambda": …}`) or a
/// `tune-linear` output (its `best.params`). Returns a label for reports and the parameters.
pub fn resolve_preset(
    spec: &str,
    frame: Frame,
    repr: Repr,
) -> Result<(String, Params), LinearError> {
    let label = |kind: &str| format!("{kind}:{}/{repr}", frame.name());
    match spec {
        "auto" | "tuned" => Ok((label("tuned"), TUNED)),
        "thesis" => Ok((
            label("thesis"),
            linear_rl::thesis_preset(frame.name(), repr)?,
        )),
        _ if spec.ends_with(".json") || Path::new(spec).is_file() => {
            Ok((format!("file:{spec}"), read_preset(Path::new(spec))?))
        }
        _ => {
            let (f, r) = spec.split_once('/').ok_or_else(|| LinearError::Preset {
                name: spec.into(),
                reason: format!("expected one of: {PRESET_HELP}"),
            })?;
            let r: Repr = r.parse()?;
            Ok((format!("thesis:{f}/{r}"), linear_rl::thesis_preset(f, r)?))
        }
    }
}

fn read_preset(path: &Path) -> Result<Params, LinearError> {
    let bad = |reason: String| LinearError::Preset {
        name: path.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let params = value
        .get("best")
        .and_then(|b| b.get("params"))
        .unwrap_or(&value)
        .clone();
    let params: Params = serde_json::from_value(params).map_err(|e| bad(e.to_string()))?;
    params.validate()?;
    Ok(params)
}

/// One `train-linear` job.
#[derive(Clone, Debug)]
pub struct LinearConfig {
    /// Scenario, frame (action set), rewards, noise and step limit.
    pub world: WorldConfig,
    /// Feature map.
    pub features: FeatureConfig,
    /// Learning parameters.
    pub params: Params,
    /// Steps, evaluation, runs and seed.
    pub protocol: Protocol,
    /// Restrict choices to the world's valid actions A(s).
    pub use_action_mask: bool,
    /// Source tasks to learn first, inside the same run (§10); `None`: regular learning.
    pub curriculum: Option<CurriculumConfig>,
}

impl Default for LinearConfig {
    fn default() -> Self {
        Self {
            // Extension-of-Reach with Target-Tool-Goal, r_goal = 10, noise 0.1, 100 steps.
            world: WorldConfig::default(),
            // 310 FSR features (App. B.1.1).
            features: FeatureConfig::thesis(Repr::Fsr),
            // Tab. B.4, FSR.
            params: Params::default(),
            // 500k steps, 25 × 100 evaluation episodes, 20 runs (§9.1).
            protocol: Protocol::default(),
            // The thesis' learner picks a_t ∈ A(s_t) (Alg. 4).
            use_action_mask: true,
            // Regular learning (§9).
            curriculum: None,
        }
    }
}

/// A `tune-linear` search: the job every trial runs and the search over its parameters. The
/// settings of `scaffolding tune-linear` and of `python -m scaffolding.experiments tune-linear`
/// (the extension's `TuneConfig`), defaults included: both front ends read them from
/// [`Default`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneConfig {
    /// Scenario, frame (action set), rewards, noise and step limit of every trial.
    pub world: WorldConfig,
    /// The representation (with the thesis' features for it, [`FeatureConfig::thesis`]).
    pub repr: Repr,
    /// Steps, evaluation, runs and seed of every trial.
    pub protocol: Protocol,
    /// Restrict choices to the world's valid actions A(s).
    pub use_action_mask: bool,
    /// Where the parameters are drawn, how many and with which seed, and trial 0's.
    pub search: SearchConfig,
}

impl Default for TuneConfig {
    fn default() -> Self {
        let job = LinearConfig::default();
        Self {
            world: job.world,
            repr: job.features.repr(),
            protocol: job.protocol,
            use_action_mask: job.use_action_mask,
            // Tab. B.1, 40 draws (App. B.1.2), from scratch.
            search: SearchConfig::default(),
        }
    }
}

impl TuneConfig {
    /// The `train-linear` job of every trial, with the default parameters that each trial
    /// replaces by its own.
    #[must_use]
    pub fn job(&self) -> LinearConfig {
        LinearConfig {
            world: self.world,
            features: FeatureConfig::thesis(self.repr),
            params: Params::default(),
            protocol: self.protocol,
            use_action_mask: self.use_action_mask,
            curriculum: None,
        }
    }

    /// Makes the preset `spec` (see [`resolve_preset`]) for this frame and representation
    /// the search's trial 0.
    pub fn start_from(&mut self, spec: &str) -> Result<(), LinearError> {
        self.search.start = Some(resolve_preset(spec, self.world.frame, self.repr)?.1);
        Ok(())
    }

    /// Checks the world, the protocol and the search before any run.
    pub fn validate(&self) -> Result<(), LinearError> {
        self.world.validate()?;
        self.protocol.validate()?;
        self.search.candidates()?;
        Ok(())
    }
}

/// The result of a `train-linear` job, as the CLI prints it (`--json`) and Python returns it.
#[derive(Clone, Debug, Serialize)]
pub struct TrainReport {
    /// Scenario name.
    pub scenario: String,
    /// Frame name.
    pub frame: String,
    /// `fsr` or `rbf`.
    pub repr: String,
    /// Where the parameters came from (`thesis:…`, `tuned:…`, `file:…`).
    pub preset: String,
    /// The learning parameters.
    pub params: Params,
    /// The protocol.
    pub protocol: Protocol,
    /// Features per action block, dim φ(s).
    pub features_per_action: usize,
    /// Number of weights, |A| · dim φ(s).
    pub weights: usize,
    /// Whether choices were restricted to A(s).
    pub use_action_mask: bool,
    /// The curriculum of source tasks (`null`: regular learning).
    pub curriculum: Option<CurriculumConfig>,
    /// Mean learning steps per run spent on source tasks (part of `protocol.steps`).
    pub source_steps_mean: f64,
    /// Mean R_global (eq. 9.1) over runs.
    pub r_global_mean: f64,
    /// Its standard error.
    pub r_global_sem: f64,
    /// Learning steps until the mean success rate reached the threshold (`null`: never).
    pub steps_to_threshold: Option<u64>,
    /// Mean success rate at the last evaluation point.
    pub final_success_rate: f64,
    /// Runs that reached the threshold themselves.
    pub runs_reaching_threshold: usize,
    /// Learning steps of the evaluation points.
    pub eval_steps: Vec<u64>,
    /// Mean ⟨R⟩ curve.
    pub reward_mean: Vec<f64>,
    /// Its standard error.
    pub reward_sem: Vec<f64>,
    /// Mean success-rate curve.
    pub success_mean: Vec<f64>,
    /// Its standard error.
    pub success_sem: Vec<f64>,
    /// Every run.
    pub runs: Vec<RunResult>,
    /// Mean wall-clock seconds of one run (each run is single-threaded).
    pub run_wall_seconds_mean: f64,
    /// Wall-clock seconds of the whole job (runs in parallel).
    pub wall_seconds: f64,
}

impl TrainReport {
    fn new(config: &LinearConfig, preset: &str, summary: Summary, wall_seconds: f64) -> Self {
        let features_per_action = linear_rl::FeatureMap::new(&config.features)
            .map(|m| m.len())
            .unwrap_or(0);
        let n_runs = summary.runs.len().max(1) as f64;
        Self {
            scenario: config.world.scenario.name().into(),
            frame: config.world.frame.name().into(),
            repr: config.features.repr().name().into(),
            preset: preset.into(),
            params: config.params,
            protocol: config.protocol,
            features_per_action,
            weights: features_per_action * config.world.n_actions(),
            use_action_mask: config.use_action_mask,
            curriculum: config.curriculum,
            source_steps_mean: summary
                .runs
                .iter()
                .map(|r| r.source_steps as f64)
                .sum::<f64>()
                / n_runs,
            r_global_mean: summary.r_global_mean,
            r_global_sem: summary.r_global_sem,
            steps_to_threshold: summary.steps_to_threshold,
            final_success_rate: summary.final_success_rate,
            runs_reaching_threshold: summary.runs_reaching_threshold,
            run_wall_seconds_mean: summary.runs.iter().map(|r| r.wall_seconds).sum::<f64>()
                / n_runs,
            eval_steps: summary.eval_steps,
            reward_mean: summary.reward_mean,
            reward_sem: summary.reward_sem,
            success_mean: summary.success_mean,
            success_sem: summary.success_sem,
            runs: summary.runs,
            wall_seconds,
        }
    }
}

fn env_factory(config: &LinearConfig) -> impl Fn(u64) -> Result<WorldEnv, world2d::Error> + Sync {
    let (world, mask) = (config.world, config.use_action_mask);
    move |seed| WorldEnv::new(world, seed, mask)
}

/// Trains `config.protocol.runs` learners in parallel; `progress` is called once per
/// evaluation point of every run. `preset` is the label reported with the parameters.
pub fn train(
    config: &LinearConfig,
    preset: &str,
    progress: &(dyn Fn() + Sync),
) -> Result<TrainReport, LinearError> {
    config.world.validate()?;
    let start = Instant::now();
    let summary = match &config.curriculum {
        None => linear_rl::train(
            &env_factory(config),
            &config.features,
            &config.params,
            &config.protocol,
            progress,
        )?,
        Some(curriculum) => {
            // Built once here so that a bad configuration fails before any run starts.
            CurriculumEnv::new(config.world, curriculum, 0, config.use_action_mask)?;
            let (world, mask) = (config.world, config.use_action_mask);
            let learning = move |seed| CurriculumEnv::new(world, curriculum, seed, mask);
            linear_rl::train_split(
                &learning,
                &env_factory(config),
                &config.features,
                &config.params,
                &config.protocol,
                progress,
            )?
        }
    };
    Ok(TrainReport::new(
        config,
        preset,
        summary,
        start.elapsed().as_secs_f64(),
    ))
}

/// Run `r` of `config` alone, single-threaded: the run [`train`] makes as its `r`-th, so a
/// job's runs can be spread over processes or machines and gathered with [`report`].
pub fn train_run(config: &LinearConfig, r: usize) -> Result<RunResult, LinearError> {
    config.world.validate()?;
    config.protocol.validate()?;
    config.params.validate()?;
    let seed = linear_rl::run_seed(&config.protocol, r);
    let (world, mask) = (config.world, config.use_action_mask);
    let (features, params, protocol) = (&config.features, &config.params, &config.protocol);
    Ok(match &config.curriculum {
        None => linear_rl::run(
            &env_factory(config),
            features,
            params,
            protocol,
            seed,
            &|| {},
        )?,
        Some(curriculum) => {
            let learning = move |seed| CurriculumEnv::new(world, curriculum, seed, mask);
            let target = env_factory(config);
            linear_rl::run_split(&learning, &target, features, params, protocol, seed, &|| {})?
        }
    })
}

/// The report of `config`'s runs made one by one with [`train_run`] (in run order), as
/// [`train`] reports them; `wall_seconds` is what the caller measured.
#[must_use]
pub fn report(
    config: &LinearConfig,
    preset: &str,
    runs: Vec<RunResult>,
    wall_seconds: f64,
) -> TrainReport {
    let summary = linear_rl::summarise(&config.protocol, runs);
    TrainReport::new(config, preset, summary, wall_seconds)
}

/// A `tune-linear` search, as `tune-linear --out` writes it (best parameters first, so
/// `--preset FILE` reads them).
#[derive(Clone, Debug, Serialize)]
pub struct TuneReport {
    /// Scenario name.
    pub scenario: String,
    /// Frame name.
    pub frame: String,
    /// `fsr` or `rbf`.
    pub repr: String,
    /// The protocol of every trial.
    pub protocol: Protocol,
    /// The search.
    pub search: SearchConfig,
    /// The trial with the highest mean R_global (the earliest on ties).
    pub best: Trial,
    /// Every trial, in draw order (trial 0 is the `start` parameters, if given).
    pub trials: Vec<Trial>,
    /// Wall-clock seconds of the search.
    pub wall_seconds: f64,
    #[serde(skip)]
    best_index: usize,
}

impl TuneReport {
    fn new(config: &TuneConfig, result: SearchResult, wall: f64) -> Self {
        Self {
            scenario: config.world.scenario.name().into(),
            frame: config.world.frame.name().into(),
            repr: config.repr.name().into(),
            protocol: config.protocol,
            search: config.search,
            best: result.trials[result.best].clone(),
            trials: result.trials,
            wall_seconds: wall,
            best_index: result.best,
        }
    }

    /// The trials as a text table, one line each, the best one marked.
    #[must_use]
    pub fn table(&self) -> String {
        let mut text = format!(
            "{:>5} {:>7} {:>7} {:>10} {:>6} {:>6} {:>16} {:>8}\n",
            "trial", "ε", "α₀", "α_B", "γ", "λ", "R_global", "success"
        );
        for (i, t) in self.trials.iter().enumerate() {
            let p = &t.params;
            let mark = if i == self.best_index {
                "  <- best"
            } else {
                ""
            };
            text += &format!(
                "{:>5} {:>7.3} {:>7.3} {:>10.1} {:>6.3} {:>6.3} {:>8.2} ± {:<5.2} {:>8.2}{mark}\n",
                i,
                p.epsilon,
                p.alpha0,
                p.alpha_boyan,
                p.gamma,
                p.lambda,
                t.r_global_mean,
                t.r_global_sem,
                t.final_success_rate,
            );
        }
        text
    }
}

/// The random search `config`; `progress` is called once per evaluation point of every run.
pub fn tune(config: &TuneConfig, progress: &(dyn Fn() + Sync)) -> Result<TuneReport, LinearError> {
    config.world.validate()?;
    let start = Instant::now();
    let job = config.job();
    let result = linear_rl::random_search(
        &env_factory(&job),
        &job.features,
        &config.search,
        &config.protocol,
        progress,
    )?;
    Ok(TuneReport::new(
        config,
        result,
        start.elapsed().as_secs_f64(),
    ))
}

/// Run `r` of trial `trial` of the search, alone and single-threaded: the run [`tune`]
/// makes, so a search's runs can be spread over processes or machines and gathered with
/// [`tune_from_runs`].
pub fn tune_run(config: &TuneConfig, trial: usize, r: usize) -> Result<RunResult, LinearError> {
    let candidates = config.search.candidates()?;
    check_run(candidates.len(), config.protocol.runs, trial, r)?;
    let job = LinearConfig {
        params: candidates[trial],
        ..config.job()
    };
    train_run(&job, r)
}

/// The search whose trials' runs (in trial and run order, every trial's) were made one by
/// one with [`tune_run`], as [`tune`] reports it; `wall_seconds` is what the caller measured.
pub fn tune_from_runs(
    config: &TuneConfig,
    runs: Vec<Vec<RunResult>>,
    wall_seconds: f64,
) -> Result<TuneReport, LinearError> {
    let candidates = config.search.candidates()?;
    check_rows(candidates.len(), config.protocol.runs, &runs)?;
    if runs.len() != candidates.len() {
        return Err(linear_rl::Error::InvalidProtocol(format!(
            "runs of {} trials for a search of {}",
            runs.len(),
            candidates.len()
        ))
        .into());
    }
    let summaries = runs
        .into_iter()
        .map(|trial| linear_rl::summarise(&config.protocol, trial))
        .collect();
    let result = SearchResult::gather(candidates, summaries);
    Ok(TuneReport::new(config, result, wall_seconds))
}

/// Refuses run `run` of row `row` of a table of `rows` rows of `runs` runs each.
pub(crate) fn check_run(
    rows: usize,
    runs: usize,
    row: usize,
    run: usize,
) -> Result<(), LinearError> {
    if row >= rows {
        return Err(invalid(format!("no row {row} in a table of {rows} rows")));
    }
    if run >= runs {
        return Err(invalid(format!("no run {run} in rows of {runs} runs")));
    }
    Ok(())
}

/// Refuses gathered runs that are not a prefix of a table's `rows` rows of `runs` runs each.
pub(crate) fn check_rows<T>(
    rows: usize,
    runs: usize,
    gathered: &[Vec<T>],
) -> Result<(), LinearError> {
    if gathered.len() > rows {
        return Err(invalid(format!(
            "{} rows of runs for a table of {rows} rows",
            gathered.len()
        )));
    }
    if let Some(row) = gathered.iter().find(|r| r.len() != runs) {
        return Err(invalid(format!(
            "a row of {} runs in a table of {runs} runs a row",
            row.len()
        )));
    }
    Ok(())
}

fn invalid(reason: String) -> LinearError {
    LinearError::Learner(linear_rl::Error::InvalidProtocol(reason))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear_rl::FsrConfig;
    use crate::world2d::{DISTANCE_DIM, DOMAIN_HALF};

    #[test]
    fn a_search_made_run_by_run_is_the_search_of_a_whole_run() {
        let config = TuneConfig {
            protocol: Protocol {
                steps: 600,
                eval_points: 2,
                eval_episodes: 3,
                runs: 2,
                seed: 3,
                ..Protocol::default()
            },
            search: SearchConfig {
                trials: 2,
                start: Some(TUNED),
                seed: 9,
                ..SearchConfig::default()
            },
            ..TuneConfig::default()
        };
        let whole = tune(&config, &|| {}).unwrap();
        let runs = (0..3)
            .map(|t| (0..2).map(|r| tune_run(&config, t, r).unwrap()).collect())
            .collect();
        let gathered = tune_from_runs(&config, runs, whole.wall_seconds).unwrap();
        let json = |r: &TuneReport| serde_json::to_string(r).unwrap();
        assert_eq!(json(&gathered), json(&whole));
        assert_eq!(gathered.table(), whole.table());
        assert!(tune_run(&config, 3, 0).is_err());
        assert!(tune_from_runs(&config, vec![vec![]], 0.0).is_err());
        assert!(tune_from_runs(&config, Vec::new(), 0.0).is_err());
        let mut started = TuneConfig::default();
        started.start_from("tuned").unwrap();
        assert_eq!(started.search.start, Some(TUNED));
        assert!(started.start_from("nonsense").is_err());
    }

    #[test]
    fn the_feature_ranges_cover_the_domain() {
        let FeatureConfig::Fsr(FsrConfig { continuous, binary }) = FeatureConfig::thesis(Repr::Fsr)
        else {
            unreachable!()
        };
        assert_eq!(binary, DISTANCE_DIM - 6);
        assert_eq!(continuous[0].high, 2.0 * DOMAIN_HALF);
        assert!((continuous[3].high - DOMAIN_HALF * std::f32::consts::SQRT_2).abs() < 1e-5);
    }

    #[test]
    fn presets_resolve_by_name_and_reject_nonsense() {
        let (label, p) = resolve_preset("thesis", Frame::World, Repr::Rbf).unwrap();
        assert_eq!(label, "thesis:world/rbf");
        assert_eq!(p.epsilon, 0.001);
        let (_, q) = resolve_preset("goal-tool/fsr", Frame::World, Repr::Rbf).unwrap();
        assert_eq!(q.alpha_boyan, 40.183);
        assert!(resolve_preset("nonsense", Frame::World, Repr::Fsr).is_err());
        assert!(resolve_preset("polar/fsr", Frame::World, Repr::Fsr).is_err());
        assert!(resolve_preset("missing.json", Frame::World, Repr::Fsr).is_err());
    }
}
