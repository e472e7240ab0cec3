//! `scaffolding world …`: sample, render and roll out the tool-use world.

use std::path::PathBuf;

use clap::{Args, Subcommand};
use serde::Serialize;

use super::image::{Pixels, write_png};
use super::{Failure, command_line, print_json, with_threads};
use scaffolding::recording::{ChunkLimits, Provenance, RecordingWriter};
use scaffolding::rollout::{random_rollout, record_rollout, valid_random_rollout};
use scaffolding::world2d::{
    AGENT_SIZE, Frame, NoiseActions, OUTSIDE_MAX, RENDER_SIZE, Scenario, World, WorldConfig,
    tool_points,
};

#[derive(Subcommand)]
pub(crate) enum WorldCommand {
    /// Print start tasks drawn from a scenario.
    Sample(SampleArgs),
    /// Write a start state as a PNG (the RGB view, or the 84 × 84 agent image).
    Render(RenderArgs),
    /// Run episodes of a policy and print statistics and a determinism digest.
    Rollout(RolloutArgs),
}

#[derive(Args)]
pub(crate) struct SampleArgs {
    /// Scenario: single-object, extension-of-reach or tool-centered.
    #[arg(long, default_value_t = WorldConfig::default().scenario)]
    scenario: Scenario,
    /// Number of tasks.
    #[arg(long, default_value_t = 10)]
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
    #[arg(long, default_value_t = WorldConfig::default().scenario)]
    scenario: Scenario,
    /// Coordinate frame (does not change a start state's picture; kept for symmetry).
    #[arg(long, default_value_t = WorldConfig::default().frame)]
    frame: Frame,
    /// Random seed of the start state.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output PNG file.
    #[arg(long)]
    out: PathBuf,
    /// Write the agent's 84 × 84 grayscale image instead of the 300 × 300 RGB view.
    #[arg(long)]
    agent_view: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Policy {
    /// Uniformly random actions.
    Random,
    /// Uniformly random valid actions A(s), as the learner explores.
    RandomValid,
}

#[derive(Args)]
pub(crate) struct RolloutArgs {
    /// Scenario.
    #[arg(long, default_value_t = WorldConfig::default().scenario)]
    scenario: Scenario,
    /// Coordinate frame (action set).
    #[arg(long, default_value_t = WorldConfig::default().frame)]
    frame: Frame,
    /// Policy to run.
    #[arg(long, value_enum, default_value = "random")]
    policy: Policy,
    /// Number of episodes.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (default: all cores); the results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Probability of executing a random action instead of the chosen one.
    #[arg(long, default_value_t = WorldConfig::default().action_noise)]
    action_noise: f64,
    /// Episode step limit.
    #[arg(long, default_value_t = WorldConfig::default().max_steps)]
    max_steps: u32,
    /// What the action noise draws from: all (the whole action space) or valid (A(s)).
    #[arg(long, default_value = "all")]
    noise_actions: NoiseActions,
    /// Extension-of-Reach targets start at most this far from O (at least 10.5).
    #[arg(long, default_value_t = OUTSIDE_MAX)]
    outside_max: f32,
    /// Record every step (poses, action, reward, agent image) into this MCAP file; it is
    /// written as FILE.partial and renamed when the run is complete.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

pub(crate) fn run(cmd: WorldCommand) -> Result<(), Failure> {
    match cmd {
        WorldCommand::Sample(args) => sample(args),
        WorldCommand::Render(args) => render(args),
        WorldCommand::Rollout(args) => rollout(args),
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
    let config = WorldConfig {
        scenario: args.scenario,
        frame: args.frame,
        action_noise: args.action_noise,
        max_steps: args.max_steps,
        noise_actions: args.noise_actions,
        outside_max: args.outside_max,
        ..Default::default()
    };
    config
        .validate()
        .map_err(|e| Failure::Usage(e.to_string()))?;
    let summary = match (&args.record, args.policy) {
        (None, policy) => with_threads(args.threads, || match policy {
            Policy::Random => random_rollout(config, args.episodes, args.seed),
            Policy::RandomValid => valid_random_rollout(config, args.episodes, args.seed),
        })?
        .map_err(Failure::runtime)?,
        (Some(_), Policy::RandomValid) => {
            return Err(Failure::Usage(
                "--record records the random policy only".into(),
            ));
        }
        (Some(path), Policy::Random) => {
            let provenance = Provenance {
                command: command_line(),
                seed: args.seed,
                ..Provenance::default()
            };
            let mut writer = RecordingWriter::create(path, &provenance, ChunkLimits::default())
                .map_err(Failure::runtime)?;
            let summary = with_threads(args.threads, || {
                record_rollout(config, args.episodes, args.seed, &mut writer)
            })?
            .map_err(Failure::runtime)?;
            writer.finish().map_err(Failure::runtime)?;
            summary
        }
    };
    if args.json {
        return print_json(&summary);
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
