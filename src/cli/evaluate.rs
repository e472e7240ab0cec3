//! `scaffolding evaluate`: episodes of a trained policy on the world. A linear policy
//! (`train-linear --save-policy`) runs in every build, as `world rollout --policy` runs it; a
//! PyTorch agent's network (the DQN, the RAA3C) needs the feature `torch`.

use std::path::PathBuf;

use clap::Args;

use super::output::check_recording;
use super::values::at_least_one;
use super::world::{EpisodesRun, print_rollout};
use super::{Failure, record_into, with_threads};
use scaffolding::policy::{CARD_FILE, LinearPolicy};
use scaffolding::rollout::{policy_rollout, record_policy_rollout};
use scaffolding::world2d::{Scenario, WorldConfig};

#[derive(Args)]
pub(crate) struct EvaluateArgs {
    /// The policy: a linear policy's directory (`policy.json`, `weights.npy`), or a PyTorch
    /// agent's run directory holding `policy/` or that policy directory itself (`card.json`,
    /// `model.safetensors`; feature `torch`).
    #[arg(long, value_name = "DIR")]
    policy: PathBuf,
    /// Number of episodes.
    #[arg(long, default_value_t = 1000)]
    episodes: usize,
    /// Scenario to evaluate in (default: the one the policy was trained in).
    #[arg(long)]
    scenario: Option<Scenario>,
    /// Draw the RAA3C's actions and glimpse locations from its distributions, from seeded
    /// uniforms (default: greedy, the later glimpses at the location network's mean).
    #[arg(long)]
    sample: bool,
    /// libtorch's threads for each of a step's forward passes, which run at once on the world
    /// pool's threads (default: 1; the results do not depend on it).
    #[arg(long, value_name = "N", value_parser = at_least_one::<usize>)]
    torch_threads: Option<usize>,
    #[command(flatten)]
    run: EpisodesRun,
}

pub(crate) fn run(args: EvaluateArgs) -> Result<(), Failure> {
    if args.episodes == 0 {
        return Err(Failure::Usage("--episodes must be at least 1".into()));
    }
    if let Some(path) = &args.run.record {
        check_recording("--record", path, args.run.force)?;
    }
    if !args.policy.is_dir() {
        return Err(Failure::Usage(format!(
            "--policy {}: no such directory",
            args.policy.display()
        )));
    }
    if args.policy.join(CARD_FILE).is_file() {
        if args.sample || args.torch_threads.is_some() {
            return Err(Failure::Usage(
                "--sample and --torch-threads are for a PyTorch agent's policy; a linear policy acts greedily"
                    .into(),
            ));
        }
        linear(&args)
    } else {
        network(&args)
    }
}

/// The policy's world, in `--scenario` if given, which must have the policy's `n_actions`.
fn world(
    mut config: WorldConfig,
    scenario: Option<Scenario>,
    n_actions: usize,
) -> Result<WorldConfig, Failure> {
    if let Some(scenario) = scenario {
        config.scenario = scenario;
        if config.n_actions() != n_actions {
            return Err(Failure::Usage(format!(
                "the policy has {n_actions} actions, but {scenario} has {}",
                config.n_actions()
            )));
        }
    }
    Ok(config)
}

/// The episodes of `world rollout --policy`, with the same summary and digest.
fn linear(args: &EvaluateArgs) -> Result<(), Failure> {
    let policy = LinearPolicy::load(&args.policy).map_err(|e| Failure::Usage(e.to_string()))?;
    let card = policy.card();
    let config = world(card.env, args.scenario, card.weights_shape[0])?;
    let summary = with_threads(args.run.threads, || match &args.run.record {
        None => {
            policy_rollout(config, &policy, args.episodes, args.run.seed).map_err(Failure::runtime)
        }
        Some(path) => record_into(path, args.run.seed, |writer| {
            record_policy_rollout(config, &policy, args.episodes, args.run.seed, writer)
        }),
    })??;
    print_rollout(&summary, args.run.json)
}

#[cfg(not(feature = "torch"))]
fn network(args: &EvaluateArgs) -> Result<(), Failure> {
    Err(Failure::Usage(format!(
        "{}: no linear policy ({CARD_FILE}); a PyTorch agent's policy needs the CLI built with \
         the feature torch (README, \"Trained policies in Rust\")",
        args.policy.display()
    )))
}

#[cfg(feature = "torch")]
fn network(args: &EvaluateArgs) -> Result<(), Failure> {
    use super::print_json;
    use scaffolding::evaluation::{EvaluationSummary, Mode, Options, evaluate, record_evaluation};
    use scaffolding::torch_policy::{Architecture, Policy};

    let options = Options {
        mode: if args.sample {
            Mode::Sample
        } else {
            Mode::Greedy
        },
        torch_threads: args.torch_threads,
    };
    // libtorch's tensors are not `Send`: the policy is loaded on the thread that runs it.
    let run = || -> Result<EvaluationSummary, Failure> {
        let policy = Policy::load(&args.policy).map_err(|e| Failure::Usage(e.to_string()))?;
        let card = policy.card();
        if args.sample && card.architecture != Architecture::Raa3c {
            return Err(Failure::Usage(format!(
                "--sample: the {} policy acts greedily; only the RAA3C draws its actions",
                card.architecture.name()
            )));
        }
        let config = world(card.world, args.scenario, card.n_actions)?;
        let (episodes, seed) = (args.episodes, args.run.seed);
        match &args.run.record {
            None => evaluate(&policy, config, episodes, seed, options).map_err(Failure::runtime),
            Some(path) => record_into(path, seed, |writer| {
                record_evaluation(&policy, config, episodes, seed, options, writer)
            }),
        }
    };
    let summary = with_threads(args.run.threads, run)??;
    if args.run.json {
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
