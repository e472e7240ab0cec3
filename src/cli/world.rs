//! `scaffolding world …`: sample, render and roll out the tool-use world, and summarise its
//! recordings.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::{Args, Subcommand};
use serde::Serialize;

use super::image::{Pixels, write_png};
use super::output::{Overwrite, check_file, check_recording};
use super::recording::{Content, InfoArgs, read_for_info};
use super::values::{at_least_one, one_of};
use super::{Failure, print_json, record_into, with_threads};
use scaffolding::policy::LinearPolicy;
use scaffolding::rollout::{
    RolloutSummary, policy_rollout, random_rollout, record_policy_rollout, record_rollout,
    valid_random_rollout,
};
use scaffolding::world2d::{
    AGENT_SIZE, Frame, NoiseActions, RENDER_SIZE, Scenario, World, WorldConfig, tool_points,
};

#[derive(Subcommand)]
pub(crate) enum WorldCommand {
    /// Print start tasks drawn from a scenario.
    Sample(SampleArgs),
    /// Write a start state as a PNG (the RGB view, or the 84 × 84 agent image).
    Render(RenderArgs),
    /// Run episodes of a policy and print statistics and a determinism digest.
    Rollout(RolloutArgs),
    /// Summarise a recording of world episodes (an MCAP file): episodes, steps, outcomes,
    /// schemas.
    Info(InfoArgs),
}

/// `--scenario` of the world commands.
fn scenarios() -> impl clap::builder::TypedValueParser<Value = Scenario> {
    one_of::<Scenario>(Scenario::ALL.map(Scenario::name))
}

/// `--frame` of the world commands.
fn frames() -> impl clap::builder::TypedValueParser<Value = Frame> {
    one_of::<Frame>(Frame::ALL.map(Frame::name))
}

#[derive(Args)]
pub(crate) struct SampleArgs {
    /// Scenario of the start tasks.
    #[arg(long, default_value_t = WorldConfig::default().scenario, value_parser = scenarios())]
    scenario: Scenario,
    /// Number of tasks.
    #[arg(long, default_value_t = 10, value_parser = at_least_one::<usize>)]
    n: usize,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// Scenario of the start state.
    #[arg(long, default_value_t = WorldConfig::default().scenario, value_parser = scenarios())]
    scenario: Scenario,
    /// Coordinate frame (does not change a start state's picture; kept for symmetry).
    #[arg(long, default_value_t = WorldConfig::default().frame, value_parser = frames())]
    frame: Frame,
    /// Random seed of the start state.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output PNG file (.png; PNG is the only format written, lossless like the pictures).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    force: Overwrite,
    /// Write the agent's 84 × 84 grayscale image instead of the 300 × 300 RGB view.
    #[arg(long)]
    agent_view: bool,
}

/// `--policy`: a random policy, or a linear policy saved by `train-linear --save-policy`.
#[derive(Clone, Debug)]
pub(crate) enum PolicyArg {
    /// Uniformly random actions.
    Random,
    /// Uniformly random valid actions A(s), as the learner explores.
    RandomValid,
    /// A saved policy's directory, run greedily.
    Saved(PathBuf),
}

impl std::str::FromStr for PolicyArg {
    type Err = std::convert::Infallible;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "random" => PolicyArg::Random,
            "random-valid" => PolicyArg::RandomValid,
            dir => PolicyArg::Saved(PathBuf::from(dir)),
        })
    }
}

/// The world flags of `world rollout`: each replaces the default world's setting, or with a
/// saved policy the setting the policy was trained with.
#[derive(Args)]
pub(crate) struct RolloutWorld {
    /// Scenario [default: extension-of-reach, or the saved policy's].
    #[arg(long, value_parser = scenarios())]
    scenario: Option<Scenario>,
    /// Coordinate frame (action set) [default: target-tool-goal, or the saved policy's, the
    /// only one it can act in].
    #[arg(long, value_parser = frames())]
    frame: Option<Frame>,
    /// Probability of executing a random action instead of the chosen one [default: 0.1,
    /// or the saved policy's].
    #[arg(long)]
    action_noise: Option<f64>,
    /// Episode step limit [default: 100, or the saved policy's].
    #[arg(long, value_parser = at_least_one::<u32>)]
    max_steps: Option<u32>,
    /// What the action noise draws from: the whole action space, or the valid actions A(s)
    /// [default: all, or the saved policy's].
    #[arg(long, value_parser = one_of::<NoiseActions>(["all", "valid"]))]
    noise_actions: Option<NoiseActions>,
    /// Extension-of-Reach targets start at most this far from O, at least 10.5 [default:
    /// 12, or the saved policy's].
    #[arg(long)]
    outside_max: Option<f32>,
}

impl RolloutWorld {
    /// `base` with the flags given.
    fn over(&self, base: WorldConfig) -> WorldConfig {
        WorldConfig {
            scenario: self.scenario.unwrap_or(base.scenario),
            frame: self.frame.unwrap_or(base.frame),
            action_noise: self.action_noise.unwrap_or(base.action_noise),
            max_steps: self.max_steps.unwrap_or(base.max_steps),
            noise_actions: self.noise_actions.unwrap_or(base.noise_actions),
            outside_max: self.outside_max.unwrap_or(base.outside_max),
            ..base
        }
    }
}

#[derive(Args)]
pub(crate) struct RolloutArgs {
    /// Policy to run: random (uniform actions), random-valid (uniform among the valid
    /// actions A(s), as the learner explores), or the directory of a policy saved by
    /// `train-linear --save-policy`, run greedily.
    #[arg(long, default_value = "random", value_name = "random|random-valid|DIR")]
    policy: PolicyArg,
    #[command(flatten)]
    world: RolloutWorld,
    /// Number of episodes.
    #[arg(long, default_value_t = 100, value_parser = at_least_one::<usize>)]
    episodes: usize,
    #[command(flatten)]
    run: EpisodesRun,
}

/// How `world rollout` and `evaluate` run their episodes and where the results go.
#[derive(Args)]
pub(crate) struct EpisodesRun {
    /// Random seed of the worlds.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Worker threads (default: all cores); the results do not depend on it.
    #[arg(long, value_parser = at_least_one::<usize>)]
    pub(crate) threads: Option<usize>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub(crate) json: bool,
    /// Record every step (poses, action, reward, agent image) into this MCAP file (.mcap); it
    /// is written as FILE.partial and renamed when the run is complete.
    #[arg(long, value_name = "FILE")]
    pub(crate) record: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) force: Overwrite,
}

pub(crate) fn run(cmd: WorldCommand) -> Result<(), Failure> {
    match cmd {
        WorldCommand::Sample(args) => sample(args),
        WorldCommand::Render(args) => render(args),
        WorldCommand::Rollout(args) => rollout(args),
        WorldCommand::Info(args) => info(args),
    }
}

#[derive(Serialize)]
struct SampledTask {
    target: [f32; 3],
    tool: [f32; 3],
    tool_points: [[f32; 2]; 3],
}

fn sample(args: SampleArgs) -> Result<(), Failure> {
    use rand::SeedableRng;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(args.seed);
    let tasks: Vec<SampledTask> = (0..args.n)
        .map(|_| {
            let t = args.scenario.sample(&mut rng);
            let a = t.to_array();
            SampledTask {
                target: [a[0], a[1], a[2]],
                tool: [a[3], a[4], a[5]],
                tool_points: tool_points(&t.tool).map(|p| [p.x, p.y]),
            }
        })
        .collect();
    if args.json {
        return print_json(&tasks);
    }
    println!(
        "{:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "x_t", "y_t", "phi_t", "x_tool", "y_tool", "phi_tool"
    );
    for t in &tasks {
        println!(
            "{:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3}",
            t.target[0], t.target[1], t.target[2], t.tool[0], t.tool[1], t.tool[2]
        );
    }
    Ok(())
}

fn render(args: RenderArgs) -> Result<(), Failure> {
    check_file("--out", &args.out, &["png"], args.force)?;
    let config = WorldConfig {
        scenario: args.scenario,
        frame: args.frame,
        ..Default::default()
    };
    let mut world = World::new(config, args.seed).map_err(Failure::runtime)?;
    if args.agent_view {
        let mut img = vec![0u8; AGENT_SIZE * AGENT_SIZE];
        world.render_agent(&mut img).map_err(Failure::runtime)?;
        write_png(
            &args.out,
            &img,
            AGENT_SIZE as u32,
            AGENT_SIZE as u32,
            Pixels::Gray,
        )
    } else {
        let mut img = vec![0u8; RENDER_SIZE * RENDER_SIZE * 3];
        world.render_rgb(&mut img).map_err(Failure::runtime)?;
        write_png(
            &args.out,
            &img,
            RENDER_SIZE as u32,
            RENDER_SIZE as u32,
            Pixels::Rgb,
        )
    }
    .map_err(Failure::runtime)
}

fn rollout(args: RolloutArgs) -> Result<(), Failure> {
    if let Some(path) = &args.run.record {
        if matches!(args.policy, PolicyArg::RandomValid) {
            return Err(Failure::Usage(
                "--record records the random policy or a saved policy, not random-valid".into(),
            ));
        }
        check_recording("--record", path, args.run.force)?;
    }
    let saved = match &args.policy {
        PolicyArg::Saved(dir) => Some(
            LinearPolicy::load(dir)
                .map_err(|e| Failure::Usage(format!("--policy {}: {e}", dir.display())))?,
        ),
        _ => None,
    };
    let config = args.world.over(
        saved
            .as_ref()
            .map_or_else(WorldConfig::default, |p| p.card().env),
    );
    if let Some(policy) = &saved
        && config.frame != policy.card().env.frame
    {
        return Err(Failure::Usage(format!(
            "--frame {}: the policy acts in frame {}",
            config.frame,
            policy.card().frame
        )));
    }
    config
        .validate()
        .map_err(|e| Failure::Usage(e.to_string()))?;
    let summary = match (&args.run.record, &args.policy) {
        (None, PolicyArg::Random) => with_threads(args.run.threads, || {
            random_rollout(config, args.episodes, args.run.seed)
        })?
        .map_err(Failure::runtime)?,
        (None, PolicyArg::RandomValid) => with_threads(args.run.threads, || {
            valid_random_rollout(config, args.episodes, args.run.seed)
        })?
        .map_err(Failure::runtime)?,
        (None, PolicyArg::Saved(_)) => {
            let policy = saved.as_ref().expect("loaded above");
            with_threads(args.run.threads, || {
                policy_rollout(config, policy, args.episodes, args.run.seed)
            })?
            .map_err(Failure::runtime)?
        }
        (Some(path), _) => with_threads(args.run.threads, || {
            record_into(path, args.run.seed, |writer| match &saved {
                None => record_rollout(config, args.episodes, args.run.seed, writer),
                Some(policy) => {
                    record_policy_rollout(config, policy, args.episodes, args.run.seed, writer)
                }
            })
        })??,
    };
    print_rollout(&summary, args.run.json)
}

/// Prints a rollout's summary as JSON or as a line of text.
pub(crate) fn print_rollout(summary: &RolloutSummary, json: bool) -> Result<(), Failure> {
    if json {
        return print_json(summary);
    }
    println!(
        "{} episodes, {} steps: success {:.3}, contact {:.3}, mean length {:.1}, {:.0} steps/s, digest {}",
        summary.episodes,
        summary.steps,
        summary.success_rate,
        summary.contact_rate,
        summary.mean_episode_length,
        summary.env_steps_per_s,
        summary.digest
    );
    Ok(())
}

/// What `world info` reports.
#[derive(Serialize)]
struct Info {
    episodes: usize,
    /// Actions taken, as `world rollout` and `evaluate` count them: each episode's start
    /// (its step-0 message) is no step.
    steps: usize,
    terminated: usize,
    truncated: usize,
    mean_episode_length: f64,
    mean_return: f64,
    schemas: Vec<String>,
    metadata: BTreeMap<String, String>,
}

/// One recorded episode, as `world info` sums it up.
#[derive(Default)]
struct EpisodeSummary {
    length: u32,
    reward: f64,
    terminated: bool,
    truncated: bool,
}

fn info(args: InfoArgs) -> Result<(), Failure> {
    let (recording, steps) =
        read_for_info(&args, Content::WorldEpisodes, |r| r.world_steps(AGENT_SIZE))?;
    let mut episodes = BTreeMap::<u64, EpisodeSummary>::new();
    for (step, _) in &steps {
        let e = episodes.entry(step.episode).or_default();
        e.length = e.length.max(step.step);
        e.reward += f64::from(step.reward);
        e.terminated |= step.terminated;
        e.truncated |= step.truncated;
    }
    let n = episodes.len();
    let per_episode =
        |f: fn(&EpisodeSummary) -> f64| episodes.values().map(f).sum::<f64>() / n.max(1) as f64;
    let info = Info {
        episodes: n,
        steps: episodes.values().map(|e| e.length as usize).sum(),
        terminated: episodes.values().filter(|e| e.terminated).count(),
        truncated: episodes.values().filter(|e| e.truncated).count(),
        mean_episode_length: per_episode(|e| f64::from(e.length)),
        mean_return: per_episode(|e| e.reward),
        schemas: recording.schemas(),
        metadata: recording.metadata().clone(),
    };
    if args.json {
        return print_json(&info);
    }
    println!(
        "{}: {} episodes, {} steps ({} messages)",
        args.file.display(),
        info.episodes,
        info.steps,
        recording.message_count()
    );
    println!(
        "terminated (goal) {}, truncated (step limit) {}, mean length {:.1}, mean return {:.3}",
        info.terminated, info.truncated, info.mean_episode_length, info.mean_return
    );
    println!("schemas: {}", info.schemas.join(", "));
    if let Some(command) = info.metadata.get("command") {
        println!("written by: {command}");
    }
    Ok(())
}
