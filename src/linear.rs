//! Linear Q(λ) on the tool-use world (§8.5.1, §9): the world as a [`linear_rl::Environment`],
//! presets (the thesis' Tab. B.2–B.7, ours re-tuned for this geometry, or a JSON file), the
//! `train-linear` / `tune-linear` pipelines and the Table 9.1/9.2 experiment with its plots.
//!
//! Features read the distance sensor s_dist (eq. 8.1) with the thesis layouts of
//! [`FeatureConfig::thesis`]: its ranges, 0…30 for tool–target and 0…15√2 for tool–origin
//! distances, are the extent of the 30 × 30 domain (checked against world2d's constants by a
//! test). The learner chooses only among the world's valid actions A(s)
//! ([`World::action_mask`], §8.3.1) unless [`LinearConfig::use_action_mask`] is off.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::linear_rl::{
    self, Environment, FeatureConfig, Outcome, Params, Protocol, Repr, RunResult, SearchConfig,
    SearchResult, Summary,
};
use crate::ranking::{Ranking, RankingConfig, RankingError, rank_action_sets};
use crate::skill_transfer::CurriculumEnv;
use crate::world2d::{self, DISTANCE_DIM, Frame, World, WorldConfig};
use curriculum::CurriculumConfig;

/// Errors of the linear-learner pipelines.
#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    /// The learner, protocol or search rejected its input or failed.
    #[error(transparent)]
    Learner(#[from] linear_rl::Error),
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
    /// A plot could not be written.
    #[error("cannot write plot {path}: {reason}")]
    Plot {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

/// The tool-use world as a learning environment: observation s_dist, mask A(s).
pub struct WorldEnv {
    world: World,
    use_mask: bool,
}

impl WorldEnv {
    /// A world with the given configuration and seed.
    pub fn new(config: WorldConfig, seed: u64, use_mask: bool) -> Result<Self, world2d::Error> {
        Ok(Self {
            world: World::new(config, seed)?,
            use_mask,
        })
    }

    /// Starts the next episode from `task` instead of a start state of the scenario.
    pub fn reset_to(&mut self, task: world2d::Task) -> Result<(), world2d::Error> {
        self.world.reset_to(task)
    }

    /// The world.
    #[must_use]
    pub fn world(&self) -> &World {
        &self.world
    }
}

impl Environment for WorldEnv {
    fn n_actions(&self) -> usize {
        self.world.config().n_actions()
    }

    fn observation_len(&self) -> usize {
        DISTANCE_DIM
    }

    fn reset(&mut self) {
        self.world.reset();
    }

    fn observe(&self, out: &mut [f32]) {
        out.copy_from_slice(&self.world.distances());
    }

    fn action_mask(&self, mask: &mut [bool]) {
        if self.use_mask {
            mask.copy_from_slice(&self.world.action_mask()[..mask.len()]);
        } else {
            mask.fill(true);
        }
    }

    fn step(&mut self, action: usize) -> Result<Outcome, String> {
        let step = self.world.step(action).map_err(|e| e.to_string())?;
        Ok(Outcome {
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
        })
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

fn env_factory(config: &LinearConfig) -> impl Fn(u64) -> Result<WorldEnv, String> + Sync {
    let (world, mask) = (config.world, config.use_action_mask);
    move |seed| WorldEnv::new(world, seed, mask).map_err(|e| e.to_string())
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
            let learning = move |seed| {
                CurriculumEnv::new(world, curriculum, seed, mask).map_err(|e| e.to_string())
            };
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

/// Random search for `config`'s world and features (its `params` are ignored unless given
/// as `search.start`); `progress` is called once per evaluation point of every run.
pub fn tune(
    config: &LinearConfig,
    search: &SearchConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<SearchResult, LinearError> {
    config.world.validate()?;
    Ok(linear_rl::random_search(
        &env_factory(config),
        &config.features,
        search,
        &config.protocol,
        progress,
    )?)
}

/// A mean and its standard error.
type MeanSe = (f64, f64);

/// R_global ± SE of the thesis, Tab. 9.1 (FSR) and Tab. 9.2 (RBF), by frame.
pub const THESIS_R_GLOBAL: [(&str, MeanSe, MeanSe); 6] = [
    ("target-tool-goal", (181.37, 11.29), (160.14, 12.31)),
    ("tool-fixpoint", (67.97, 9.84), (115.14, 15.09)),
    ("goal-tool", (32.34, 6.58), (15.25, 5.11)),
    ("tool-centroid", (29.63, 5.62), (1.185, 0.55)),
    ("world", (5.02, 1.26), (1.48, 0.54)),
    ("target-tool", (3.46, 1.27), (63.09, 13.42)),
];

/// The Table 9 experiment: every frame with both representations on Extension-of-Reach,
/// ranked by R_global, beside the mutual-information ranking.
#[derive(Clone, Debug)]
pub struct Table9Config {
    /// Frames to train.
    pub frames: Vec<Frame>,
    /// Representations to train.
    pub reprs: Vec<Repr>,
    /// World settings (the frame is replaced per row).
    pub world: WorldConfig,
    /// Protocol of every training job.
    pub protocol: Protocol,
    /// Preset spec for every job (see [`resolve_preset`]; a file applies to all).
    pub preset: String,
    /// The mutual-information ranking to put beside it (`None` skips it).
    pub ranking: Option<RankingConfig>,
}

impl Default for Table9Config {
    fn default() -> Self {
        Self {
            // All six frames of Fig. 9.1.
            frames: Frame::ALL.to_vec(),
            // Tab. 9.1 (FSR) and Tab. 9.2 (RBF).
            reprs: Repr::ALL.to_vec(),
            // Extension-of-Reach, r_goal 10, noise 0.1, 100 steps (§9.1).
            world: WorldConfig::default(),
            // 500k steps, 25 × 100 evaluation episodes, 20 runs (§9.1).
            protocol: Protocol::default(),
            // Our parameters (the thesis' do not transfer, see `TUNED`).
            preset: "auto".into(),
            // The thesis' ranking setup (K = 100 and 1000, 10 repeats).
            ranking: Some(RankingConfig::default()),
        }
    }
}

impl Table9Config {
    /// Progress units: one per evaluation point of every run, plus the ranking's.
    #[must_use]
    pub fn work_units(&self) -> u64 {
        let train = self.frames.len() * self.reprs.len() * self.protocol.runs;
        (train * self.protocol.eval_points) as u64
            + self.ranking.as_ref().map_or(0, RankingConfig::work_units)
    }
}

/// Everything the Table 9 experiment produced.
#[derive(Clone, Debug, Serialize)]
pub struct Table9 {
    /// One report per representation and frame, in configuration order.
    pub results: Vec<TrainReport>,
    /// The mutual-information ranking, if computed.
    pub ranking: Option<Ranking>,
    /// Wall-clock seconds of the whole experiment.
    pub wall_seconds: f64,
}

/// Runs the Table 9 experiment.
pub fn table9(config: &Table9Config, progress: &(dyn Fn() + Sync)) -> Result<Table9, LinearError> {
    let start = Instant::now();
    let mut results = Vec::new();
    for &repr in &config.reprs {
        for &frame in &config.frames {
            let (preset, params) = resolve_preset(&config.preset, frame, repr)?;
            let job = LinearConfig {
                world: WorldConfig {
                    frame,
                    ..config.world
                },
                features: FeatureConfig::thesis(repr),
                params,
                protocol: config.protocol,
                use_action_mask: true,
                curriculum: None,
            };
            results.push(train(&job, &preset, progress)?);
        }
    }
    let ranking = match &config.ranking {
        Some(r) => Some(rank_action_sets(r, progress)?),
        None => None,
    };
    Ok(Table9 {
        results,
        ranking,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

/// 1-based ranks of `values` (largest first; ties share the better rank).
fn ranks(values: &[f64]) -> Vec<usize> {
    values
        .iter()
        .map(|v| 1 + values.iter().filter(|w| *w > v).count())
        .collect()
}

/// The Markdown report of a Table 9 run: per representation, frames ordered by our R_global,
/// with the thesis' R_global and rank, steps to the threshold, and ⟨M⟩ with its rank per K.
#[must_use]
pub fn table9_markdown(table: &Table9, command: &str) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let cells: Vec<usize> = table.ranking.as_ref().map_or_else(Vec::new, |r| {
        let mut c: Vec<usize> = r.results.iter().map(|x| x.cells).collect();
        c.dedup();
        c
    });
    let mut reprs: Vec<&str> = table.results.iter().map(|r| r.repr.as_str()).collect();
    reprs.dedup();
    for repr in reprs {
        let rows: Vec<&TrainReport> = table.results.iter().filter(|r| r.repr == repr).collect();
        let ours = ranks(&rows.iter().map(|r| r.r_global_mean).collect::<Vec<_>>());
        let thesis_of = |frame: &str| {
            THESIS_R_GLOBAL
                .iter()
                .find(|(f, _, _)| *f == frame)
                .map(|(_, fsr, rbf)| if repr == "fsr" { *fsr } else { *rbf })
        };
        let thesis_values: Vec<f64> = rows
            .iter()
            .map(|r| thesis_of(&r.frame).map_or(f64::NAN, |t| t.0))
            .collect();
        let thesis_ranks = ranks(&thesis_values);
        let table_no = if repr == "fsr" { "9.1" } else { "9.2" };
        writeln!(out, "### {} (Tab. {table_no})\n", repr.to_uppercase()).unwrap();
        let mut head = "| frame | R_global (ours) | rank | thesis R_global | thesis rank | steps to 80 % | runs ≥ 80 % | final success | preset |".to_owned();
        let mut rule = "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |".to_owned();
        for k in &cells {
            write!(head, " ⟨M⟩ {k} cells | M rank |").unwrap();
            rule.push_str(" ---: | ---: |");
        }
        writeln!(out, "{head}\n{rule}").unwrap();
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&i| ours[i]);
        for i in order {
            let r = rows[i];
            let thesis =
                thesis_of(&r.frame).map_or("–".to_owned(), |(m, s)| format!("{m:.2} ± {s:.2}"));
            let steps = r
                .steps_to_threshold
                .map_or("never".to_owned(), |s| s.to_string());
            write!(
                out,
                "| {} | {:.2} ± {:.2} | {} | {thesis} | {} | {steps} | {}/{} | {:.2} | {} |",
                r.frame,
                r.r_global_mean,
                r.r_global_sem,
                ours[i],
                thesis_ranks[i],
                r.runs_reaching_threshold,
                r.runs.len(),
                r.final_success_rate,
                r.preset
            )
            .unwrap();
            for &k in &cells {
                let m = table.ranking.as_ref().and_then(|rk| {
                    rk.results
                        .iter()
                        .find(|x| x.frame == r.frame && x.cells == k)
                });
                match m {
                    Some(m) => write!(
                        out,
                        " {:.3} ± {:.3} | {} |",
                        m.mean,
                        m.sem.unwrap_or(0.0),
                        m.rank
                    )
                    .unwrap(),
                    None => out.push_str(" – | – |"),
                }
            }
            out.push('\n');
        }
        out.push('\n');
    }
    let p = table
        .results
        .first()
        .map(|r| r.protocol)
        .unwrap_or_default();
    write!(
        out,
        "{} ⟨M⟩ in {} ({} estimator). Wall time {:.0} s.\n\nProduced by:\n\n```\n{command}\n```\n",
        r_global_legend(&p),
        table.ranking.as_ref().map_or("–", |r| r.unit.as_str()),
        table.ranking.as_ref().map_or("–", |r| r.estimator.as_str()),
        table.wall_seconds,
    )
    .unwrap();
    out
}

/// What R_global and steps to 80 % mean under `p`, for the legends of Tables 9 and 10.
pub(crate) fn r_global_legend(p: &Protocol) -> String {
    format!(
        "R_global = Σ of ⟨R⟩ over {} evaluation points ({} greedy Extension-of-Reach episodes \
         each) during {} learning steps; mean ± standard error over {} runs; r_goal = 10, so at \
         most {}. Steps to 80 %: first evaluation point where the mean success rate reaches 0.8 \
         (the thesis reads it off its curves, hence ≈).",
        p.eval_points,
        p.eval_episodes,
        p.steps,
        p.runs,
        10 * p.eval_points,
    )
}

/// Line colours of [`plot_curves`], in series order (the legend is the caller's).
pub const PLOT_COLOURS: [(&str, [u8; 3]); 6] = [
    ("blue", [31, 119, 180]),
    ("orange", [255, 127, 14]),
    ("green", [44, 160, 44]),
    ("red", [214, 39, 40]),
    ("purple", [148, 103, 189]),
    ("brown", [140, 86, 75]),
];

const PLOT_W: usize = 720;
const PLOT_H: usize = 420;
const MARGIN_LEFT: usize = 44;
const MARGIN_BOTTOM: usize = 28;
const MARGIN: usize = 12;

/// 3 × 5 glyphs for the tick labels: digits, `k`.
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b001, 0b001, 0b001],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        'k' => [0b100, 0b101, 0b110, 0b101, 0b101],
        _ => return None,
    })
}

struct Canvas {
    rgb: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: usize, y: usize, c: [u8; 3], alpha: f32) {
        if x < PLOT_W && y < PLOT_H {
            let i = 3 * (y * PLOT_W + x);
            for (px, &target) in self.rgb[i..i + 3].iter_mut().zip(&c) {
                let old = f32::from(*px);
                *px = (old + alpha * (f32::from(target) - old)).round() as u8;
            }
        }
    }

    fn text(&mut self, x: usize, y: usize, s: &str) {
        const SCALE: usize = 2;
        for (n, c) in s.chars().enumerate() {
            let Some(rows) = glyph(c) else { continue };
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        for dy in 0..SCALE {
                            for dx in 0..SCALE {
                                let px = x + (n * 4 + col) * SCALE + dx;
                                self.put(px, y + r * SCALE + dy, [0, 0, 0], 1.0);
                            }
                        }
                    }
                }
            }
        }
    }

    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3]) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1) * 2;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let (x, y) = (x0 + t * (x1 - x0), y0 + t * (y1 - y0));
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                self.put(x as usize + dx, y as usize + dy, c, 1.0);
            }
        }
    }
}

/// One curve of a plot: x positions (learning steps), mean and standard error.
pub struct Curve<'a> {
    /// Learning steps of the points.
    pub steps: &'a [u64],
    /// Mean value per point.
    pub mean: &'a [f64],
    /// Standard error per point (drawn as a shaded band).
    pub sem: &'a [f64],
}

/// Writes a learning-curve plot (Fig. 9.2/9.3 style) as PNG: curves in the order of
/// [`PLOT_COLOURS`], mean ± SE bands, x from 0 to the last step (ticks labelled in thousands
/// of steps), y from 0 to `y_max` (five intervals, labelled).
pub fn plot_curves(path: &Path, curves: &[Curve<'_>], y_max: f64) -> Result<(), LinearError> {
    let fail = |reason: String| LinearError::Plot {
        path: path.display().to_string(),
        reason,
    };
    let x_max = curves
        .iter()
        .filter_map(|c| c.steps.last())
        .copied()
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let (x0, x1) = (MARGIN_LEFT as f64, (PLOT_W - MARGIN) as f64);
    let (y0, y1) = ((PLOT_H - MARGIN_BOTTOM) as f64, MARGIN as f64);
    let px = |s: f64| x0 + (x1 - x0) * s / x_max;
    let py = |v: f64| y0 + (y1 - y0) * (v / y_max).clamp(0.0, 1.0);
    let mut canvas = Canvas {
        rgb: vec![255; PLOT_W * PLOT_H * 3],
    };
    for i in 0..=5 {
        let v = y_max * f64::from(i) / 5.0;
        let y = py(v) as usize;
        for x in MARGIN_LEFT..PLOT_W - MARGIN {
            canvas.put(x, y, [200, 200, 200], 1.0);
        }
        let label = format!("{}", (v * 10.0).round() / 10.0);
        canvas.text(4, y.saturating_sub(5), &label.replace('.', ""));
        let s = x_max * f64::from(i) / 5.0;
        let x = px(s) as usize;
        for y in MARGIN..PLOT_H - MARGIN_BOTTOM {
            canvas.put(x, y, [225, 225, 225], 1.0);
        }
        let label = format!("{}k", (s / 1000.0).round());
        let left = x.saturating_sub(8).min(PLOT_W - 8 * label.len() - 2);
        canvas.text(left, PLOT_H - MARGIN_BOTTOM + 8, &label);
    }
    for x in MARGIN_LEFT..PLOT_W - MARGIN {
        canvas.put(x, y0 as usize, [0, 0, 0], 1.0);
    }
    for y in MARGIN..=PLOT_H - MARGIN_BOTTOM {
        canvas.put(MARGIN_LEFT, y, [0, 0, 0], 1.0);
    }
    for (curve, (_, colour)) in curves.iter().zip(PLOT_COLOURS) {
        // The band: for every pixel column between two points, interpolate mean ± SE.
        for w in 0..curve.steps.len().saturating_sub(1) {
            let (sa, sb) = (curve.steps[w] as f64, curve.steps[w + 1] as f64);
            for x in px(sa) as usize..=px(sb) as usize {
                let t = ((x as f64 - px(sa)) / (px(sb) - px(sa)).max(1e-9)).clamp(0.0, 1.0);
                let lerp = |v: &[f64]| v[w] + t * (v[w + 1] - v[w]);
                let (m, e) = (lerp(curve.mean), lerp(curve.sem));
                let (top, bottom) = (py(m + e) as usize, py(m - e) as usize);
                for y in top..=bottom {
                    canvas.put(x, y, colour, 0.18);
                }
            }
        }
        let points: Vec<(f64, f64)> = std::iter::once((px(0.0), py(0.0)))
            .chain(
                curve
                    .steps
                    .iter()
                    .zip(curve.mean)
                    .map(|(&s, &m)| (px(s as f64), py(m))),
            )
            .collect();
        for w in points.windows(2) {
            canvas.line(w[0], w[1], colour);
        }
    }
    let file = std::fs::File::create(path).map_err(|e| fail(e.to_string()))?;
    let mut encoder =
        png::Encoder::new(std::io::BufWriter::new(file), PLOT_W as u32, PLOT_H as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| fail(e.to_string()))?;
    writer
        .write_image_data(&canvas.rgb)
        .map_err(|e| fail(e.to_string()))
}

/// Writes Fig. 9.2/9.3-style plots of a Table 9 run, one PNG per representation
/// (`table-9-fsr.png`, `table-9-rbf.png` in `dir`); returns the files with their legends.
pub fn table9_plots(table: &Table9, dir: &Path) -> Result<Vec<(String, String)>, LinearError> {
    let mut reprs: Vec<&str> = table.results.iter().map(|r| r.repr.as_str()).collect();
    reprs.dedup();
    let mut written = Vec::new();
    for repr in reprs {
        let rows: Vec<&TrainReport> = table.results.iter().filter(|r| r.repr == repr).collect();
        let curves: Vec<Curve<'_>> = rows
            .iter()
            .map(|r| Curve {
                steps: &r.eval_steps,
                mean: &r.reward_mean,
                sem: &r.reward_sem,
            })
            .collect();
        let name = format!("table-9-{repr}.png");
        plot_curves(&dir.join(&name), &curves, 10.0)?;
        let legend = rows
            .iter()
            .zip(PLOT_COLOURS)
            .map(|(r, (c, _))| format!("{c}: {}", r.frame))
            .collect::<Vec<_>>()
            .join(", ");
        written.push((name, legend));
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear_rl::FsrConfig;
    use crate::world2d::DOMAIN_HALF;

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

    #[test]
    fn ranks_share_ties() {
        assert_eq!(ranks(&[3.0, 5.0, 3.0, 1.0]), vec![2, 1, 2, 4]);
    }
}
