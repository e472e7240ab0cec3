//! Greedy episodes of a trained policy on the world's batches (feature `torch`), optionally
//! recorded into MCAP like [`crate::rollout`]'s random episodes.
//!
//! The run steps `min(episodes, WIDTH)` worlds of [`Batch::new`]`(config, width, seed)` together,
//! after one [`Batch::reset`] (as a Gymnasium vector environment is reset before its first
//! step), with one forward pass of the policy for all of them per step. World `i` runs the
//! episodes `i, i + width, i + 2·width, …` one after the other (its random stream continuing,
//! the batch's next-step autoreset starting each), so the episodes depend on the seed and the
//! episode count only, not on the thread count. A world whose episodes are done idles by
//! selecting home, which runs no physics. `scaffolding.agents.evaluation` runs the same
//! episodes from Python.
//!
//! The digest is SHA-256 (its first 16 hex digits) over every episode in index order: the
//! number of actions (`u32`, little-endian) and the chosen actions, one byte each.

use std::time::Instant;

use ::policy::Policy;
use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::recording::{RecordingWriter, WorldStep};
use crate::rollout::{RecordRolloutError, world_step};
use crate::world2d::{AGENT_SIZE, Batch, BatchBuffers, DISTANCE_DIM, Error, Step, WorldConfig};

/// Worlds stepped together: wide enough that a step's forward pass and thread hand-offs cost
/// little beside the physics, narrow enough that few worlds idle at the end of a run.
pub const WIDTH: usize = 256;

/// The `select home` action (index 0 in every scenario): an idle world's action.
const IDLE_ACTION: u32 = 0;

/// Summary of a greedy evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct EvaluationSummary {
    /// Episodes run.
    pub episodes: usize,
    /// Worlds stepped together.
    pub worlds: usize,
    /// Environment steps of the episodes, in all.
    pub steps: u64,
    /// Fraction of episodes that ended with the target in the goal.
    pub success_rate: f64,
    /// Mean undiscounted return per episode.
    pub mean_return: f64,
    /// Standard error of the mean return.
    pub sem_return: f64,
    /// Mean number of steps per episode.
    pub mean_episode_length: f64,
    /// Episodes per second of wall-clock time.
    pub episodes_per_s: f64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// SHA-256 of the action sequences (see the module docs).
    pub digest: String,
}

/// Runs `episodes` greedy episodes of `policy` in worlds of `config` (see the module docs).
pub fn evaluate(
    policy: &Policy,
    config: WorldConfig,
    episodes: usize,
    seed: u64,
) -> Result<EvaluationSummary, Error> {
    run(policy, config, episodes, seed, None).map_err(|e| match e {
        RecordRolloutError::World(e) => e,
        RecordRolloutError::Recording(_) | RecordRolloutError::Policy(_) => {
            unreachable!("nothing is recorded, and the network's forward pass cannot fail")
        }
    })
}

/// [`evaluate`], writing every step (start states included) with its agent image into
/// `writer`. Each episode is written whole when it ends, so episodes appear in the order they
/// end (by step, then world). The summary, digest included, is the same as without recording.
pub fn record_evaluation(
    policy: &Policy,
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    writer: &mut RecordingWriter,
) -> Result<EvaluationSummary, RecordRolloutError> {
    run(policy, config, episodes, seed, Some(writer))
}

/// One world's episode in progress.
struct Slot {
    /// Index of the episode it runs.
    episode: usize,
    /// Its actions so far.
    actions: Vec<u8>,
    ret: f64,
    /// Its recorded steps and agent images (when recording).
    frames: Vec<(WorldStep, Vec<u8>)>,
    /// The next step resets the world (its episode ended).
    resetting: bool,
}

struct Finished {
    actions: Vec<u8>,
    ret: f64,
    success: bool,
}

fn run(
    policy: &Policy,
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    mut writer: Option<&mut RecordingWriter>,
) -> Result<EvaluationSummary, RecordRolloutError> {
    if episodes == 0 {
        return Err(Error::InvalidConfig("an evaluation needs at least one episode".into()).into());
    }
    let start = Instant::now();
    ::policy::set_threads(rayon::current_num_threads());
    let width = episodes.min(WIDTH);
    let n_actions = config.n_actions();
    let image_len = AGENT_SIZE * AGENT_SIZE;
    let mut batch = Batch::new(config, width, seed)?;
    batch.reset(&vec![None; width])?;
    let mut distances = vec![0.0; width * DISTANCE_DIM];
    let mut images = writer.as_ref().map(|_| vec![0u8; width * image_len]);
    batch.observe(&mut distances, images.as_deref_mut())?;
    let mut slots: Vec<Slot> = (0..width)
        .map(|i| Slot {
            episode: i,
            actions: Vec::new(),
            ret: 0.0,
            frames: Vec::new(),
            resetting: false,
        })
        .collect();
    if let Some(images) = &images {
        for (i, slot) in slots.iter_mut().enumerate() {
            let world = &batch.worlds()[i];
            let image = images[i * image_len..(i + 1) * image_len].to_vec();
            slot.frames.push((world_step(i as u64, world, None), image));
        }
    }
    let mut finished: Vec<Option<Finished>> = (0..episodes).map(|_| None).collect();
    let mut masks = vec![false; width * n_actions];
    let mut rewards = vec![0.0; width];
    let mut terminated = vec![false; width];
    let mut truncated = vec![false; width];
    let mut executed = vec![0; width];
    let mut first_contact = vec![false; width];
    while slots.iter().any(|s| s.episode < episodes) {
        for (mask, world) in masks.chunks_mut(n_actions).zip(batch.worlds()) {
            mask.copy_from_slice(&world.action_mask()[..n_actions]);
        }
        let mut actions = policy.greedy(&distances, &masks);
        for (action, slot) in actions.iter_mut().zip(&slots) {
            if slot.resetting || slot.episode >= episodes {
                *action = IDLE_ACTION;
            }
        }
        batch.step(
            &actions,
            BatchBuffers {
                distances: &mut distances,
                images: images.as_deref_mut(),
                rewards: &mut rewards,
                terminated: &mut terminated,
                truncated: &mut truncated,
                executed: &mut executed,
                first_contact: &mut first_contact,
            },
        )?;
        for (i, slot) in slots.iter_mut().enumerate() {
            let world = &batch.worlds()[i];
            let image = || {
                images
                    .as_ref()
                    .map(|im| im[i * image_len..(i + 1) * image_len].to_vec())
            };
            if slot.resetting {
                // The autoreset step: the world now shows the start of its next episode.
                slot.resetting = false;
                if let Some(image) = image() {
                    slot.frames
                        .push((world_step(slot.episode as u64, world, None), image));
                }
                continue;
            }
            if slot.episode >= episodes {
                continue;
            }
            slot.actions.push(actions[i] as u8);
            slot.ret += f64::from(rewards[i]);
            if let Some(image) = image() {
                let step = Step {
                    reward: rewards[i],
                    terminated: terminated[i],
                    truncated: truncated[i],
                    executed_action: executed[i] as usize,
                    first_contact: first_contact[i],
                };
                let record = world_step(
                    slot.episode as u64,
                    world,
                    Some((actions[i] as usize, &step)),
                );
                slot.frames.push((record, image));
            }
            if terminated[i] || truncated[i] {
                if let Some(writer) = writer.as_deref_mut() {
                    for (step, image) in slot.frames.drain(..) {
                        writer.write_world_step(&step, &image, AGENT_SIZE)?;
                    }
                }
                finished[slot.episode] = Some(Finished {
                    actions: std::mem::take(&mut slot.actions),
                    ret: std::mem::take(&mut slot.ret),
                    success: terminated[i],
                });
                slot.episode += width;
                slot.resetting = true;
            }
        }
    }
    let finished: Vec<Finished> = finished
        .into_iter()
        .map(|f| f.expect("every episode ran"))
        .collect();
    Ok(summarise(&finished, width, start))
}

fn summarise(runs: &[Finished], worlds: usize, start: Instant) -> EvaluationSummary {
    let wall = start.elapsed().as_secs_f64();
    let n = runs.len() as f64;
    let steps: u64 = runs.iter().map(|r| r.actions.len() as u64).sum();
    let mean_return = runs.iter().map(|r| r.ret).sum::<f64>() / n;
    let variance = if runs.len() > 1 {
        runs.iter()
            .map(|r| (r.ret - mean_return).powi(2))
            .sum::<f64>()
            / (n - 1.0)
    } else {
        0.0
    };
    let mut digest = Sha256::new();
    for r in runs {
        digest.update((r.actions.len() as u32).to_le_bytes());
        digest.update(&r.actions);
    }
    let digest: String = digest.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    EvaluationSummary {
        episodes: runs.len(),
        worlds,
        steps,
        success_rate: runs.iter().filter(|r| r.success).count() as f64 / n,
        mean_return,
        sem_return: (variance / n).sqrt(),
        mean_episode_length: steps as f64 / n,
        episodes_per_s: n / wall.max(1e-9),
        wall_seconds: wall,
        digest,
    }
}
