//! Rollouts of the random policies and of saved linear policies with a determinism digest,
//! optionally recorded into MCAP.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;
use xxhash_rust::xxh3::Xxh3;

use crate::policy::{LinearPolicy, PolicyError};
use crate::recording::{PlanarPose, RecordingError, RecordingWriter, WorldStep};
use crate::seeding::derive_seed;
use crate::world2d::{AGENT_SIZE, Error, Pose, Step, World, WorldConfig};

/// Episodes simulated in parallel before they are written, in order: bounds the memory of a
/// recording and lets its chunks reach the file while the run goes on.
const RECORD_WINDOW: u64 = 32;

/// A failure of a recorded rollout.
#[derive(Debug, thiserror::Error)]
pub enum RecordRolloutError {
    /// The world failed.
    #[error(transparent)]
    World(#[from] Error),
    /// The recording could not be written.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// The policy could not act.
    #[error(transparent)]
    Policy(#[from] PolicyError),
}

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
    rollout(config, episodes, seed, false)
}

/// [`random_rollout`] with actions drawn uniformly from the valid ones A(s)
/// ([`World::action_mask`]; all of them in a dead end), as a learner explores.
pub fn valid_random_rollout(
    config: WorldConfig,
    episodes: usize,
    seed: u64,
) -> Result<RolloutSummary, Error> {
    rollout(config, episodes, seed, true)
}

fn rollout(
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    valid_only: bool,
) -> Result<RolloutSummary, Error> {
    config.validate()?;
    let start = Instant::now();
    let runs = (0..episodes as u64)
        .into_par_iter()
        .map(|e| {
            let choose = |world: &World, rng: &mut Pcg64Mcg| {
                Ok::<_, Error>(random_action(world, rng, valid_only))
            };
            run_episode(config, seed, e, choose, |_, _| Ok(()))
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(summarise(&runs, start))
}

/// Runs `episodes` greedy episodes of a saved linear policy in `config`'s world (its frame
/// must be the policy's), with the worlds of [`random_rollout`]; ties are broken with the
/// policy stream of each episode.
pub fn policy_rollout(
    config: WorldConfig,
    policy: &LinearPolicy,
    episodes: usize,
    seed: u64,
) -> Result<RolloutSummary, PolicyError> {
    config.validate()?;
    let start = Instant::now();
    let runs = (0..episodes as u64)
        .into_par_iter()
        .map(|e| {
            let mut policy = policy.clone();
            let choose = |world: &World, rng: &mut Pcg64Mcg| policy.act(world, rng);
            run_episode(config, seed, e, choose, |_, _| Ok(()))
        })
        .collect::<Result<Vec<_>, PolicyError>>()?;
    Ok(summarise(&runs, start))
}

/// A uniformly random action, among the valid ones A(s) if `valid_only` (all of them in a
/// dead end).
fn random_action(world: &World, rng: &mut Pcg64Mcg, valid_only: bool) -> usize {
    let n = world.config().n_actions();
    let valid: Vec<usize> = if valid_only {
        let mask = world.action_mask();
        (0..n).filter(|&a| mask[a]).collect()
    } else {
        Vec::new()
    };
    if valid.is_empty() {
        rng.random_range(0..n)
    } else {
        valid[rng.random_range(0..valid.len())]
    }
}

/// [`random_rollout`], writing every step (start state included) with its agent image into
/// `writer`, in episode order. The summary, digest included, is the same as without recording.
pub fn record_rollout(
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    writer: &mut RecordingWriter,
) -> Result<RolloutSummary, RecordRolloutError> {
    record(config, episodes, seed, writer, || {
        |world: &World, rng: &mut Pcg64Mcg| Ok(random_action(world, rng, false))
    })
}

/// [`policy_rollout`], recorded as [`record_rollout`] records.
pub fn record_policy_rollout(
    config: WorldConfig,
    policy: &LinearPolicy,
    episodes: usize,
    seed: u64,
    writer: &mut RecordingWriter,
) -> Result<RolloutSummary, RecordRolloutError> {
    record(config, episodes, seed, writer, || {
        let mut policy = policy.clone();
        move |world: &World, rng: &mut Pcg64Mcg| Ok(policy.act(world, rng)?)
    })
}

/// Records the episodes of the policies `policy` makes, one per episode.
fn record<C>(
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    writer: &mut RecordingWriter,
    policy: impl Fn() -> C + Sync,
) -> Result<RolloutSummary, RecordRolloutError>
where
    C: FnMut(&World, &mut Pcg64Mcg) -> Result<usize, RecordRolloutError>,
{
    config.validate()?;
    let start = Instant::now();
    let mut runs = Vec::with_capacity(episodes);
    let episodes = episodes as u64;
    for first in (0..episodes).step_by(RECORD_WINDOW as usize) {
        let window = (first..episodes.min(first + RECORD_WINDOW))
            .into_par_iter()
            .map(|e| {
                let mut frames = Vec::new();
                let run = run_episode(config, seed, e, policy(), |world, step| {
                    let mut image = vec![0u8; AGENT_SIZE * AGENT_SIZE];
                    world.render_agent(&mut image)?;
                    frames.push((world_step(e, world, step), image));
                    Ok(())
                })?;
                Ok((run, frames))
            })
            .collect::<Result<Vec<_>, RecordRolloutError>>()?;
        for (run, frames) in window {
            for (step, image) in &frames {
                writer.write_world_step(step, image, AGENT_SIZE)?;
            }
            runs.push(run);
        }
    }
    Ok(summarise(&runs, start))
}

fn summarise(runs: &[Episode], start: Instant) -> RolloutSummary {
    let wall = start.elapsed().as_secs_f64();
    let episodes = runs.len();
    let steps: u64 = runs.iter().map(|r| r.steps).sum();
    let mut digest = Xxh3::new();
    for r in runs {
        digest.update(&r.digest.to_le_bytes());
    }
    let n = episodes.max(1) as f64;
    RolloutSummary {
        episodes,
        steps,
        success_rate: runs.iter().filter(|r| r.success).count() as f64 / n,
        contact_rate: runs.iter().filter(|r| r.contact).count() as f64 / n,
        mean_episode_length: steps as f64 / n,
        mean_return: runs.iter().map(|r| r.ret).sum::<f64>() / n,
        env_steps_per_s: steps as f64 / wall.max(1e-9),
        wall_seconds: wall,
        digest: format!("{:016x}", digest.digest()),
    }
}

fn planar(pose: Pose) -> PlanarPose {
    PlanarPose {
        x: pose.position.x,
        y: pose.position.y,
        angle: pose.angle,
    }
}

/// The record of the world after `step` (the chosen action and what it did), or of the start
/// state when `step` is `None`.
pub(crate) fn world_step(episode: u64, world: &World, step: Option<(usize, &Step)>) -> WorldStep {
    WorldStep {
        episode,
        step: world.steps(),
        target: planar(world.target()),
        tool: planar(world.tool()),
        action: step.map(|(action, _)| action as u32),
        executed_action: step.map(|(_, s)| s.executed_action as u32),
        reward: step.map_or(0.0, |(_, s)| s.reward),
        terminated: step.is_some_and(|(_, s)| s.terminated),
        truncated: step.is_some_and(|(_, s)| s.truncated),
    }
}

/// Runs episode `episode` of the run seeded with `seed`, with actions from `choose` (given
/// the world and the episode's policy stream), calling `observe` on the start state and after
/// every step with the chosen action and the step.
fn run_episode<E: From<Error>>(
    config: WorldConfig,
    seed: u64,
    episode: u64,
    mut choose: impl FnMut(&World, &mut Pcg64Mcg) -> Result<usize, E>,
    mut observe: impl FnMut(&mut World, Option<(usize, &Step)>) -> Result<(), Error>,
) -> Result<Episode, E> {
    let mut world = World::new(config, derive_seed(seed, &[2 * episode]))?;
    let mut policy = Pcg64Mcg::seed_from_u64(derive_seed(seed, &[2 * episode + 1]));
    let mut hash = Xxh3::new();
    let mut ret = 0.0;
    let hash_obs = |hash: &mut Xxh3, world: &World| {
        for v in world.distances() {
            hash.update(&v.to_bits().to_le_bytes());
        }
    };
    hash_obs(&mut hash, &world);
    observe(&mut world, None)?;
    loop {
        let action = choose(&world, &mut policy)?;
        let step = world.step(action)?;
        hash_obs(&mut hash, &world);
        observe(&mut world, Some((action, &step)))?;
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
