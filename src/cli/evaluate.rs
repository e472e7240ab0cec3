//! `scaffolding evaluate`: greedy episodes of a trained policy on the world (feature `torch`).

use std::path::PathBuf;

use clap::Args;

use super::output::{Overwrite, check_recording};
use super::{Failure, print_json, record_into, with_threads};
use scaffolding::evaluation::{EvaluationSummary, evaluate, record_evaluation};
use scaffolding::torch_policy::Policy;
use scaffolding::world2d::Scenario;

#[derive(Args)]
pub(crate) struct EvaluateArgs {
    /// The policy: a run directory holding `policy/`, or the policy directory itself
    /// (`card.json` and `model.safetensors`).
    #[arg(long, value_name = "DIR")]
    policy: PathBuf,
    /// Number of episodes.
    #[arg(long, default_value_t = 1000)]
    episodes: usize,
    /// Scenario to evaluate in (default: the one the policy was trained in).
    #[arg(long)]
    scenario: Option<Scenario>,
    /// Random seed of the worlds.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads of the world and the network (default: all cores); the results do not
    /// depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Record every step (poses, action, reward, agent image) into this MCAP file; it is
    /// written as FILE.partial and renamed when the run is complete.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    #[command(flatten)]
    force: Overwrite,
}

pub(crate) fn run(args: EvaluateArgs) -> Result<(), Failure> {
    if args.episodes == 0 {
        return Err(Failure::Usage("--episodes must be at least 1".into()));
    }
    if let Some(path) = &args.record {
        check_recording("--record", path, args.force)?;
    }
    // libtorch's tensors are not `Send`: the policy is loaded on the thread that runs it.
    let summary = with_threads(args.threads, || evaluate_policy(&args))??;
    if args.json {
        return print_json(&summary);
    }
    println!(
        "{} episodes, {} steps: success {:.3}, return {:.3} ± {:.3}, mean length {:.1}, {:.0} episodes/s, digest {}",
        summary.episodes,
        summary.steps,
        summary.success_rate,
        summary.mean_return,
        summary.sem_return,
        summary.mean_episode_length,
        summary.episodes_per_s,
        summary.digest
    );
    Ok(())
}

fn evaluate_policy(args: &EvaluateArgs) -> Result<EvaluationSummary, Failure> {
    let policy = Policy::load(&args.policy).map_err(|e| Failure::Usage(e.to_string()))?;
    let mut config = policy.card().world;
    if let Some(scenario) = args.scenario {
        config.scenario = scenario;
        if config.n_actions() != policy.card().n_actions {
            return Err(Failure::Usage(format!(
                "the policy has {} actions, but {scenario} has {}",
                policy.card().n_actions,
                config.n_actions()
            )));
        }
    }
    match &args.record {
        None => evaluate(&policy, config, args.episodes, args.seed).map_err(Failure::runtime),
        Some(path) => record_into(path, args.seed, |writer| {
            record_evaluation(&policy, config, args.episodes, args.seed, writer)
        }),
    }
}
