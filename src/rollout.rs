//! Random-policy rollouts with a determinism digest.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;
use xxhash_rust::xxh3::Xxh3;

use crate::world2d::{Error, World, WorldConfig, derive_seed};

/// Summary of a set of episodes.
#[derive(Clone, Debug, Serialize)]
pub struct RolloutSummary {
    /// Episodes run.
    pub episodes: usize,
    /// Environment steps taken in all.
    pub steps: u64,
    /// Fraction of episodes that ended with the target in the goal.
    pub success_rate: f64,
    /// Fraction of episodes in which tool and target touched.
    pub contact_rate: f64,
    /// Mean number of steps per episode.
    pub mean_episode_length: f64,
    /// Mean undiscounted return per episode.
    pub mean_return: f64,
    /// Steps per second of wall-clock time.
    pub env_steps_per_s: f64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Hash of every observation's bits, reward and flag of the run, in episode order.
    pub digest: String,
}

struct Episode {
    steps: u64,
    success: bool,
    contact: bool,
    ret: f64,
    digest: u64,
}

/// Runs `episodes` episodes of the uniform random policy. Episode `e` uses a world and a
/// policy seeded from `(seed, e)`, so the result is the same on any number of threads.
pub fn random_rollout(
    config: WorldConfig,
    episodes: usize,
    seed: u64,
) -> Result<RolloutSummary, Error> {
    config.validate()?;
    let start = Instant::now();
    let runs = (0..episodes as u64)
        .into_par_iter()
        .map(|e| {
            run_episode(
                config,
                derive_seed(seed, 2 * e),
                derive_seed(seed, 2 * e + 1),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let wall = start.elapsed().as_secs_f64();
    let steps: u64 = runs.iter().map(|r| r.steps).sum();
    let mut digest = Xxh3::new();
    for r in &runs {
        digest.update(&r.digest.to_le_bytes());
    }
    let n = episodes.max(1) as f64;
    Ok(RolloutSummary {
        episodes,
        steps,
        success_rate: runs.iter().filter(|r| r.success).count() as f64 / n,
        contact_rate: runs.iter().filter(|r| r.contact).count() as f64 / n,
        mean_episode_length: steps as f64 / n,
        mean_return: runs.iter().map(|r| r.ret).sum::<f64>() / n,
        env_steps_per_s: steps as f64 / wall.max(1e-9),
        wall_seconds: wall,
        digest: format!("{:016x}", digest.digest()),
    })
}

fn run_episode(config: WorldConfig, world_seed: u64, policy_seed: u64) -> Result<Episode, Error> {
    let mut world = World::new(config, world_seed)?;
    let mut policy = Pcg64Mcg::seed_from_u64(policy_seed);
    let mut hash = Xxh3::new();
    let mut ret = 0.0;
    let hash_obs = |hash: &mut Xxh3, world: &World| {
        for v in world.distances() {
            hash.update(&v.to_bits().to_le_bytes());
        }
    };
    hash_obs(&mut hash, &world);
    loop {
        let step = world.step(policy.random_range(0..config.n_actions()))?;
        hash_obs(&mut hash, &world);
        hash.update(&step.reward.to_bits().to_le_bytes());
        hash.update(&[
            u8::from(step.terminated),
            u8::from(step.truncated),
            step.executed_action as u8,
        ]);
        ret += f64::from(step.reward);
        if step.terminated || step.truncated {
            return Ok(Episode {
                steps: u64::from(world.steps()),
                success: step.terminated,
                contact: world.contacted(),
                ret,
                digest: hash.digest(),
            });
        }
    }
}
