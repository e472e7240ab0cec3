//! `scaffolding train-linear` and `tune-linear`: the linear Q(λ) learners on the tool-use
//! world (§8.5.1, §9).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use clap::builder::TypedValueParser;

use super::output::{Overwrite, check_dir, check_file};
use super::values::{at_least_one, one_of, serde_name};
use super::{Failure, bar, command_line, with_threads, write_output};
use scaffolding::curriculum::{CurriculumConfig, Error as CurriculumError, Similarity, Strategy};
use scaffolding::linear::{self, LinearConfig, LinearError, PRESET_HELP, TrainReport, TuneConfig};
use scaffolding::linear_rl::{
    BoyanClock, FeatureConfig, Params, Protocol, Repr, SearchConfig, TraceMode, Truncation,
};
use scaffolding::policy;
use scaffolding::world2d::{Frame, NoiseActions, Scenario, WorldConfig};

/// World, features, parameters and protocol: shared by `train-linear` and `tune-linear`.
#[derive(Args)]
pub(crate) struct JobArgs {
    /// Scenario.
    #[arg(long, default_value_t = WorldConfig::default().scenario,
          value_parser = one_of::<Scenario>(Scenario::ALL.map(Scenario::name)))]
    scenario: Scenario,
    /// Coordinate frame (action set).
    #[arg(long, default_value_t = WorldConfig::default().frame,
          value_parser = one_of::<Frame>(Frame::ALL.map(Frame::name)))]
    frame: Frame,
    /// State representation: fixed sparse (fsr) or Gaussian RBF features.
    #[arg(long, default_value_t = TuneConfig::default().repr, value_parser = reprs())]
    repr: Repr,
    #[command(flatten)]
    protocol: RunProtocol,
    /// Let the learner choose among all actions, not only the valid ones A(s).
    #[arg(long)]
    no_mask: bool,
    /// Reward the first tool–target contact of an episode with 0.1 · r_goal.
    #[arg(long)]
    contact_reward: bool,
    /// What the action noise draws from: the whole action space, or the valid actions A(s).
    #[arg(long, default_value = serde_name(&WorldConfig::default().noise_actions),
          value_parser = one_of::<NoiseActions>(["all", "valid"]))]
    noise_actions: NoiseActions,
    /// Extension-of-Reach targets start at most this far from O (at least 10.5).
    #[arg(long, default_value_t = WorldConfig::default().outside_max)]
    outside_max: f32,
}

impl JobArgs {
    fn config(&self, params: Params) -> Result<LinearConfig, Failure> {
        let config = LinearConfig {
            world: WorldConfig {
                scenario: self.scenario,
                frame: self.frame,
                contact_reward: self.contact_reward,
                noise_actions: self.noise_actions,
                outside_max: self.outside_max,
                ..WorldConfig::default()
            },
            features: FeatureConfig::thesis(self.repr),
            params,
            protocol: self.protocol.protocol(),
            use_action_mask: !self.no_mask,
            curriculum: None,
        };
        config.protocol.validate().map_err(usage)?;
        Ok(config)
    }

    fn work_units(&self) -> u64 {
        (self.protocol.runs * self.protocol.eval_points) as u64
    }
}

/// Overrides of single parameters on top of a preset.
#[derive(Args)]
pub(crate) struct ParamArgs {
    /// Parameters: a preset name or a JSON file (see --help).
    #[arg(long, default_value = "auto", long_help = PRESET_HELP)]
    preset: String,
    /// Override ε (probability of an exploratory action).
    #[arg(long)]
    epsilon: Option<f64>,
    /// Override the initial learning rate α₀.
    #[arg(long)]
    alpha0: Option<f64>,
    /// Override the Boyan decay factor α_B.
    #[arg(long)]
    alpha_boyan: Option<f64>,
    /// Override the discount factor γ.
    #[arg(long)]
    gamma: Option<f64>,
    /// Override the eligibility decay λ.
    #[arg(long)]
    lambda: Option<f64>,
    /// Override what the Boyan decay's t counts: updates (§8.5.1), episodes, or rlpy
    /// ((terminal episodes + 1)^1.1, RLPy's boyan mode).
    #[arg(long, value_parser = boyan_clocks())]
    boyan_clock: Option<BoyanClock>,
    /// Override the eligibility trace: watkins (cut on exploration, Alg. 4) or rlpy (never
    /// cut, clipped at 1).
    #[arg(long, value_parser = traces())]
    trace: Option<TraceMode>,
    /// Override the end of an episode cut by the step limit: terminal (Alg. 4) or bootstrap
    /// (RLPy).
    #[arg(long, value_parser = truncations())]
    truncation: Option<Truncation>,
}

impl ParamArgs {
    fn resolve(&self, frame: Frame, repr: Repr) -> Result<(String, Params), Failure> {
        let (mut label, mut p) =
            linear::resolve_preset(&self.preset, frame, repr).map_err(usage)?;
        let overrides = [
            (self.epsilon, &mut p.epsilon),
            (self.alpha0, &mut p.alpha0),
            (self.alpha_boyan, &mut p.alpha_boyan),
            (self.gamma, &mut p.gamma),
            (self.lambda, &mut p.lambda),
        ];
        let mut changed = false;
        if let Some(clock) = self.boyan_clock {
            p.boyan_clock = clock;
            changed = true;
        }
        if let Some(trace) = self.trace {
            p.trace = trace;
            changed = true;
        }
        if let Some(truncation) = self.truncation {
            p.truncation = truncation;
            changed = true;
        }
        for (value, slot) in overrides {
            if let Some(v) = value {
                *slot = v;
                changed = true;
            }
        }
        if changed {
            label.push_str("+overrides");
        }
        p.validate().map_err(usage)?;
        Ok((label, p))
    }
}

#[derive(Args)]
pub(crate) struct TrainArgs {
    #[command(flatten)]
    job: JobArgs,
    #[command(flatten)]
    params: ParamArgs,
    /// Print the full report as JSON (curves, every run, wall time) instead of a summary;
    /// `python -m scaffolding.plots FILE.json --out FILE.png` draws its learning curves.
    #[arg(long)]
    json: bool,
    /// Write the output to this file (.json with --json, else .txt or .md) instead of
    /// standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Save the learned policy into this directory: weights.npy (the weights of the run
    /// with the best last evaluation) and its card policy.json (features, frame, parameters,
    /// world); `world rollout --policy DIR` runs it.
    #[arg(long, value_name = "DIR")]
    save_policy: Option<PathBuf>,
    /// Write the evaluation curve into this directory as CSV: curve.csv (mean and standard
    /// error per evaluation point) and runs.csv (every run's points).
    #[arg(long, value_name = "DIR")]
    logdir: Option<PathBuf>,
    #[command(flatten)]
    force: Overwrite,
    #[command(flatten)]
    curriculum: CurriculumArgs,
}

/// Skill transfer: source tasks before the target task, in the same run (§10).
#[derive(Args)]
pub(crate) struct CurriculumArgs {
    /// Source tasks first (Single-Object starts, then the scenario's): none, strategy-1
    /// (random tasks), strategy-2 (random set), strategy-3 (clustered set) or strategy-4
    /// (clustered set, similarity-ordered).
    #[arg(long, default_value = "none", value_parser = curricula())]
    curriculum: CurriculumChoice,
    /// Similarity metric of strategies 3 and 4: cosine (eq. 7.1) or Pearson (eq. 7.2).
    #[arg(long, default_value = "pearson", value_parser = similarities())]
    metric: Similarity,
    /// Source tasks to solve before the target task.
    #[arg(long, default_value_t = 25, value_parser = at_least_one::<usize>)]
    n_source: usize,
    /// Source tasks sampled for the clustering of strategies 3 and 4.
    #[arg(long, default_value_t = 10_000, value_parser = at_least_one::<usize>)]
    cluster_samples: usize,
}

/// `--curriculum`: a strategy, or `none` for regular learning.
#[derive(Clone, Copy)]
struct CurriculumChoice(Option<Strategy>);

impl std::str::FromStr for CurriculumChoice {
    type Err = CurriculumError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(CurriculumChoice(None)),
            _ => s.parse().map(|st| CurriculumChoice(Some(st))),
        }
    }
}

fn curricula() -> impl TypedValueParser<Value = CurriculumChoice> {
    one_of(std::iter::once("none").chain(Strategy::ALL.map(Strategy::name)))
}

pub(super) fn strategies() -> impl TypedValueParser<Value = Strategy> {
    one_of(Strategy::ALL.map(Strategy::name))
}

pub(super) fn similarities() -> impl TypedValueParser<Value = Similarity> {
    one_of(Similarity::ALL.map(Similarity::name))
}

pub(super) fn reprs() -> impl TypedValueParser<Value = Repr> {
    one_of(Repr::ALL.map(Repr::name))
}

fn boyan_clocks() -> impl TypedValueParser<Value = BoyanClock> {
    one_of(["updates", "episodes", "rlpy"])
}

fn traces() -> impl TypedValueParser<Value = TraceMode> {
    one_of(["watkins", "rlpy"])
}

fn truncations() -> impl TypedValueParser<Value = Truncation> {
    one_of(["terminal", "bootstrap"])
}

impl CurriculumArgs {
    fn config(&self) -> Option<CurriculumConfig> {
        self.curriculum.0.map(|strategy| CurriculumConfig {
            strategy,
            similarity: self.metric,
            n_source: self.n_source,
            cluster_samples: self.cluster_samples,
            ..CurriculumConfig::default()
        })
    }
}

#[derive(Args)]
pub(crate) struct TuneArgs {
    #[command(flatten)]
    job: JobArgs,
    /// Parameter sets drawn from Tab. B.1.
    #[arg(long, default_value_t = TuneConfig::default().search.trials,
          value_parser = at_least_one::<usize>)]
    trials: usize,
    /// Seed of the parameter draws.
    #[arg(long, default_value_t = TuneConfig::default().search.seed)]
    search_seed: u64,
    /// Also evaluate this preset (name or file) as trial 0.
    #[arg(long)]
    start: Option<String>,
    /// What the Boyan decay's t counts in every trial: updates (§8.5.1), episodes or rlpy.
    #[arg(long, default_value = serde_name(&TuneConfig::default().search.space.boyan_clock),
          value_parser = boyan_clocks())]
    boyan_clock: BoyanClock,
    /// The trace of every trial: watkins (Alg. 4) or rlpy.
    #[arg(long, default_value = serde_name(&TuneConfig::default().search.space.trace),
          value_parser = traces())]
    trace: TraceMode,
    /// The end of a cut episode in every trial: terminal (Alg. 4) or bootstrap (RLPy; the
    /// tuned preset's).
    #[arg(long, default_value = serde_name(&TuneConfig::default().search.space.truncation),
          value_parser = truncations())]
    truncation: Truncation,
    /// Write the search (best preset first) as JSON to this file (.json); `--preset FILE`
    /// reads it.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    force: Overwrite,
}

/// The learning protocol of a command's runs (§9.1, the thesis' by default: [`Protocol`]'s
/// defaults), their seed and the threads they run on.
#[derive(Args)]
pub(crate) struct RunProtocol {
    /// Independent runs (of every row of a table), in parallel.
    #[arg(long, default_value_t = Protocol::default().runs, value_parser = at_least_one::<usize>)]
    runs: usize,
    /// Learning steps per run (source-task steps included).
    #[arg(long, default_value_t = Protocol::default().steps, value_parser = at_least_one::<u64>)]
    steps: u64,
    /// Evaluation points.
    #[arg(long, default_value_t = Protocol::default().eval_points,
          value_parser = at_least_one::<usize>)]
    eval_points: usize,
    /// Greedy evaluation episodes per point.
    #[arg(long, default_value_t = Protocol::default().eval_episodes,
          value_parser = at_least_one::<usize>)]
    eval_episodes: usize,
    /// Master seed.
    #[arg(long, default_value_t = Protocol::default().seed)]
    pub(super) seed: u64,
    /// Worker threads (default: all cores); the results do not depend on it.
    #[arg(long, value_parser = at_least_one::<usize>)]
    pub(super) threads: Option<usize>,
}

impl RunProtocol {
    /// The protocol of the flags (checked by the command's configuration).
    pub(super) fn protocol(&self) -> Protocol {
        Protocol {
            steps: self.steps,
            eval_points: self.eval_points,
            eval_episodes: self.eval_episodes,
            runs: self.runs,
            seed: self.seed,
            ..Protocol::default()
        }
    }
}

pub(super) fn usage(e: impl std::fmt::Display) -> Failure {
    Failure::Usage(e.to_string())
}

pub(super) fn from_linear(e: LinearError) -> Failure {
    match e {
        LinearError::Preset { .. } | LinearError::World(_) | LinearError::Curriculum(_) => usage(e),
        other => Failure::runtime(other),
    }
}

fn summary_text(r: &TrainReport) -> String {
    let mut out = String::new();
    let steps = r
        .steps_to_threshold
        .map_or("never".to_owned(), |s| s.to_string());
    writeln!(
        out,
        "{} / {} / {} ({}): R_global {:.2} ± {:.2}, final success {:.2}, steps to {:.0} % {steps} \
         ({}/{} runs reached it)",
        r.scenario,
        r.frame,
        r.repr,
        r.preset,
        r.r_global_mean,
        r.r_global_sem,
        r.final_success_rate,
        100.0 * r.protocol.success_threshold,
        r.runs_reaching_threshold,
        r.runs.len()
    )
    .unwrap();
    writeln!(out, "{:>10} {:>14} {:>14}", "step", "<R>", "success").unwrap();
    for k in 0..r.eval_steps.len() {
        writeln!(
            out,
            "{:>10} {:>7.3} ± {:<5.3} {:>6.3} ± {:<5.3}",
            r.eval_steps[k], r.reward_mean[k], r.reward_sem[k], r.success_mean[k], r.success_sem[k]
        )
        .unwrap();
    }
    writeln!(
        out,
        "wall {:.1} s ({:.1} s per run on one thread)",
        r.wall_seconds, r.run_wall_seconds_mean
    )
    .unwrap();
    out
}

pub(crate) fn train(args: TrainArgs) -> Result<(), Failure> {
    if let Some(path) = &args.out {
        let extensions: &[&str] = if args.json { &["json"] } else { &["txt", "md"] };
        check_file("--out", path, extensions, args.force)?;
    }
    if let Some(dir) = &args.save_policy {
        check_dir(
            "--save-policy",
            dir,
            &[policy::CARD_FILE, policy::WEIGHTS_FILE],
            args.force,
        )?;
    }
    if let Some(dir) = &args.logdir {
        check_dir("--logdir", dir, &[CURVE_FILE, RUNS_FILE], args.force)?;
    }
    let (preset, params) = args.params.resolve(args.job.frame, args.job.repr)?;
    let config = LinearConfig {
        curriculum: args.curriculum.config(),
        ..args.job.config(params)?
    };
    let bar = bar("train-linear", args.job.work_units());
    let report = with_threads(args.job.protocol.threads, || {
        linear::train(&config, &preset, &|| bar.inc(1))
    })?
    .map_err(from_linear)?;
    bar.finish_and_clear();
    if let Some(dir) = &args.save_policy {
        policy::save(
            dir,
            &report,
            config.world,
            &config.features,
            &command_line(),
        )
        .map_err(Failure::runtime)?;
        eprintln!("saved the policy to {}", dir.display());
    }
    if let Some(dir) = &args.logdir {
        write_curves(dir, &report)?;
    }
    let text = if args.json {
        serde_json::to_string_pretty(&report).map_err(Failure::runtime)? + "\n"
    } else {
        summary_text(&report)
    };
    write_output(args.out.as_deref(), &text)
}

/// The files `--logdir` writes.
const CURVE_FILE: &str = "curve.csv";
const RUNS_FILE: &str = "runs.csv";

/// Writes the evaluation curve of `report` into `dir`: `curve.csv` with the mean and standard
/// error over runs per evaluation point (the error empty for a single run), `runs.csv` with
/// every run's points.
fn write_curves(dir: &std::path::Path, report: &TrainReport) -> Result<(), Failure> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::Runtime(format!("cannot create {}: {e}", dir.display())))?;
    let single = report.runs.len() < 2;
    let sem = |v: f64| if single { String::new() } else { v.to_string() };
    let mut curve = "step,reward_mean,reward_sem,success_mean,success_sem,runs\n".to_owned();
    for k in 0..report.eval_steps.len() {
        writeln!(
            curve,
            "{},{},{},{},{},{}",
            report.eval_steps[k],
            report.reward_mean[k],
            sem(report.reward_sem[k]),
            report.success_mean[k],
            sem(report.success_sem[k]),
            report.runs.len()
        )
        .unwrap();
    }
    let mut runs = "run,step,reward,success\n".to_owned();
    for (r, run) in report.runs.iter().enumerate() {
        for (k, step) in report.eval_steps.iter().enumerate() {
            writeln!(runs, "{r},{step},{},{}", run.reward[k], run.success[k]).unwrap();
        }
    }
    write_output(Some(&dir.join(CURVE_FILE)), &curve)?;
    write_output(Some(&dir.join(RUNS_FILE)), &runs)
}

pub(crate) fn tune(args: TuneArgs) -> Result<(), Failure> {
    check_file("--out", &args.out, &["json"], args.force)?;
    let job = args.job.config(Params::default())?;
    let defaults = TuneConfig::default().search;
    let mut config = TuneConfig {
        world: job.world,
        repr: args.job.repr,
        protocol: job.protocol,
        use_action_mask: job.use_action_mask,
        search: SearchConfig {
            trials: args.trials,
            seed: args.search_seed,
            ..defaults
        },
    };
    config.search.space.boyan_clock = args.boyan_clock;
    config.search.space.trace = args.trace;
    config.search.space.truncation = args.truncation;
    if let Some(spec) = &args.start {
        config.start_from(spec).map_err(usage)?;
    }
    config.validate().map_err(from_linear)?;
    let n_trials = (args.trials + usize::from(config.search.start.is_some())) as u64;
    let bar = bar("tune-linear", n_trials * args.job.work_units());
    let report = with_threads(args.job.protocol.threads, || {
        linear::tune(&config, &|| bar.inc(1))
    })?
    .map_err(from_linear)?;
    bar.finish_and_clear();
    let json = serde_json::to_string_pretty(&report).map_err(Failure::runtime)? + "\n";
    write_output(Some(&args.out), &json)?;
    print!("{}", report.table());
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
