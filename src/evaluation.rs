//! Episodes of a trained policy on the world's batches (feature `torch`), optionally recorded
//! into MCAP like [`crate::rollout`]'s random episodes: the DQN greedily on the distance
//! observation, the RAA3C on the agent image (byte / 255), greedily or with its actions and
//! glimpse locations drawn ([`Mode`]).
//!
//! The run steps `min(episodes, WIDTH)` worlds of [`Batch::new`]`(config, width, seed)` together,
//! after one [`Batch::reset`] (as a Gymnasium vector environment is reset before its first
//! step), with one forward pass of the policy for all of them per step. World `i` runs the
//! episodes `i, i + width, i + 2·width, …` one after the other (its random stream continuing,
//! the batch's next-step autoreset starting each), so the episodes depend on the seed and the
//! episode count only, not on the thread count. A world whose episodes are done idles by
//! selecting home, which runs no physics. `scaffolding.agents.evaluation` runs the same DQN
//! episodes from Python, `py/tests/raa3c_reference.py` the same RAA3C episodes.
//!
//! The RAA3C's draws (its first glimpse, and with [`Mode::Sample`] its later glimpses and its
//! action) are [`policy::uniform`]s of the path `[DRAWS, episode, step, j]` under the seed,
//! `j` = 0 … 2·S: pair `s` places glimpse `s`, the last one draws the action
//! ([`policy::sample_action`]). They depend on the episode and the step only, not on the world
//! or the thread that runs them. Greedy, the action is the best allowed one and the later
//! glimpses are at the location network's mean μ.
//!
//! Threads: the world pool's threads step the worlds, then run the forward passes, one per
//! chunk of worlds ([`LANES`]), each on its own [`Policy::replica`] and with libtorch on the
//! calling thread ([`TORCH_THREADS`] intra-op threads each, see its docs for the measurement
//! behind it). Every core works on both, and no pool of libtorch's waits beside the world
//! pool's.
//!
//! The digest is SHA-256 (its first 16 hex digits) over every episode in index order: the
//! number of actions (`u32`, little-endian) and the chosen actions, one byte each.

use std::time::Instant;

use ::policy::{Glimpses, Policy, Raa3c, greedy_action, sample_action, uniform};
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::recording::{RecordingWriter, StepGlimpses, WorldStep};
use crate::rollout::{RecordRolloutError, world_step};
use crate::world2d::{
    AGENT_SIZE, Batch, BatchBuffers, DISTANCE_DIM, Error, Step, World, WorldConfig,
};

/// Worlds stepped together: wide enough that a step's forward pass and thread hand-offs cost
/// little beside the physics, narrow enough that few worlds idle at the end of a run.
pub const WIDTH: usize = 256;

/// Forward passes per step: the worlds' rows go through the network in this many chunks of
/// `⌈worlds / LANES⌉` rows (fewer for fewer worlds), the chunks at once on the world pool's
/// threads. The chunks depend on the number of worlds only, not on the thread count, so
/// neither do the episodes; four of them let a thread take over another's chunk when the
/// machine is shared.
pub const LANES: usize = 4;

/// The `select home` action (index 0 in every scenario): an idle world's action.
const IDLE_ACTION: u32 = 0;

/// The stream of the RAA3C's draws under the evaluation's seed (see the module docs).
pub const DRAWS: u64 = 0x5241_4133;

/// How a policy acts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// The best allowed action (the RAA3C's later glimpses at the location network's mean).
    #[default]
    Greedy,
    /// The RAA3C's actions and glimpse locations drawn from its distributions, with the
    /// seeded uniforms of the module docs (a DQN has no distribution to draw from).
    Sample,
}

/// How an evaluation runs, beyond its episodes and seed.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// Greedy or drawn actions.
    pub mode: Mode,
    /// libtorch's intra-op threads; `None`: [`TORCH_THREADS`].
    pub torch_threads: Option<usize>,
}

/// libtorch's intra-op threads for each chunk's forward pass unless
/// [`Options::torch_threads`] says otherwise: one, so that a forward pass runs on the thread
/// that calls it.
///
/// Measured on a loaded 2-core machine (`docs/results/policy-runtime.md`), when the world
/// pool and libtorch's pool still took turns: libtorch's idle threads spin after each
/// product, taking the world pool's cores, and every product waits at a barrier for its
/// slowest thread, which on a shared machine is one the scheduler has put aside. The DQN ran
/// 16× faster on one libtorch thread than on two beside a pool of two, and the RAA3C, whose
/// products are large, still 3× faster. With the forward passes in lanes on the pool's own
/// threads, one libtorch thread each keeps every core busy without a second pool.
pub const TORCH_THREADS: usize = 1;

/// Summary of an evaluation.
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

/// Runs `episodes` episodes of `policy` in worlds of `config` (see the module docs).
pub fn evaluate(
    policy: &Policy,
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    options: Options,
) -> Result<EvaluationSummary, Error> {
    run(policy, config, episodes, seed, options, None).map_err(|e| match e {
        RecordRolloutError::World(e) => e,
        RecordRolloutError::Recording(_) | RecordRolloutError::Policy(_) => {
            unreachable!("nothing is recorded, and the network's forward pass cannot fail")
        }
    })
}

/// [`evaluate`], writing every step (start states included) with its agent image into
/// `writer`, and for the RAA3C the glimpses it took on each image. Each episode is written
/// whole when it ends, so episodes appear in the order they end (by step, then world). The
/// summary, digest included, is the same as without recording.
pub fn record_evaluation(
    policy: &Policy,
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    options: Options,
    writer: &mut RecordingWriter,
) -> Result<EvaluationSummary, RecordRolloutError> {
    run(policy, config, episodes, seed, options, Some(writer))
}

/// One world's episode in progress.
struct Slot {
    /// Index of the episode it runs.
    episode: usize,
    /// Its actions so far.
    actions: Vec<u8>,
    ret: f64,
    /// Its recorded steps, agent images and the glimpses taken on each (when recording).
    frames: Vec<Frame>,
    /// The next step resets the world (its episode ended).
    resetting: bool,
}

struct Frame {
    step: WorldStep,
    image: Vec<u8>,
    /// The RAA3C's glimpse locations `(u, v)` on this image (empty after the last step).
    glimpses: Vec<[f32; 2]>,
}

struct Finished {
    actions: Vec<u8>,
    ret: f64,
    success: bool,
}

/// The actor of a run: the DQN on the distances, or the RAA3C on the images, one replica of
/// the policy per chunk of worlds (see [`LANES`]).
struct Actor {
    lanes: Vec<Policy>,
    mode: Mode,
    /// The last forward pass's glimpse locations `(worlds, S, 2)` (the RAA3C's).
    locations: Vec<f32>,
}

impl Actor {
    /// The actions of every world, given its episode and the steps taken in it: each chunk's
    /// forward pass on a thread of the pool, on its own replica.
    fn act(
        &mut self,
        seed: u64,
        (distances, images, masks): (&[f32], &[u8], &[bool]),
        slots: &[Slot],
    ) -> Vec<u32> {
        let n = self.lanes[0].card().n_actions;
        let chunk = slots.len().div_ceil(self.lanes.len());
        let sample = self.mode == Mode::Sample;
        let image_len = AGENT_SIZE * AGENT_SIZE;
        let chunks: Vec<(Vec<u32>, Vec<f32>)> = self
            .lanes
            .par_iter_mut()
            .enumerate()
            .map(|(k, policy)| {
                let rows = k * chunk..((k + 1) * chunk).min(slots.len());
                let masks = &masks[rows.start * n..rows.end * n];
                match policy.raa3c() {
                    None => {
                        let distances =
                            &distances[rows.start * DISTANCE_DIM..rows.end * DISTANCE_DIM];
                        (policy.greedy(distances, masks), Vec::new())
                    }
                    Some(net) => {
                        let images = &images[rows.start * image_len..rows.end * image_len];
                        raa3c_actions(net, sample, seed, (images, masks), &slots[rows])
                    }
                }
            })
            .collect();
        self.locations.clear();
        let mut actions = Vec::with_capacity(slots.len());
        for (chosen, locations) in chunks {
            actions.extend(chosen);
            self.locations.extend(locations);
        }
        actions
    }

    /// World `i`'s glimpse locations in the last forward pass.
    fn glimpses(&self, i: usize) -> Vec<[f32; 2]> {
        let Some(net) = self.lanes[0].raa3c() else {
            return Vec::new();
        };
        let count = net.shape().glimpses;
        self.locations[i * count * 2..(i + 1) * count * 2]
            .chunks(2)
            .map(|xy| [xy[0], xy[1]])
            .collect()
    }
}

/// The RAA3C's actions and glimpse locations for the worlds of `slots`, with their images and
/// masks: one forward pass, its draws those of the module docs.
fn raa3c_actions(
    net: &Raa3c,
    sample: bool,
    seed: u64,
    (images, masks): (&[u8], &[bool]),
    slots: &[Slot],
) -> (Vec<u32>, Vec<f32>) {
    let n = net.n_actions();
    let count = net.shape().glimpses;
    let pixels: Vec<f32> = images.iter().map(|&b| f32::from(b) / 255.0).collect();
    let per_world = 2 * count + 1;
    let mut uniforms = Vec::with_capacity(slots.len() * 2 * count);
    let mut action_draws = Vec::with_capacity(slots.len());
    for slot in slots {
        let path = |j: usize| {
            [
                DRAWS,
                slot.episode as u64,
                slot.actions.len() as u64,
                j as u64,
            ]
        };
        uniforms.extend((0..2 * count).map(|j| uniform(seed, &path(j))));
        action_draws.push(uniform(seed, &path(per_world - 1)));
    }
    let out = net.forward(
        &pixels,
        masks,
        Glimpses::Drawn {
            uniforms: &uniforms,
            sample,
        },
    );
    let actions = out
        .probabilities
        .chunks(n)
        .zip(out.logits.chunks(n))
        .zip(masks.chunks(n))
        .zip(action_draws)
        .map(|(((p, logits), mask), u)| {
            let a = if sample {
                sample_action(p, u)
            } else {
                greedy_action(logits, mask)
            };
            a as u32
        })
        .collect();
    (actions, out.locations)
}

fn run(
    policy: &Policy,
    config: WorldConfig,
    episodes: usize,
    seed: u64,
    options: Options,
    mut writer: Option<&mut RecordingWriter>,
) -> Result<EvaluationSummary, RecordRolloutError> {
    if episodes == 0 {
        return Err(Error::InvalidConfig("an evaluation needs at least one episode".into()).into());
    }
    let start = Instant::now();
    let torch_threads = options.torch_threads.unwrap_or(TORCH_THREADS);
    ::policy::set_threads(torch_threads);
    rayon::broadcast(|_| ::policy::set_threads(torch_threads));
    let width = episodes.min(WIDTH);
    let n_actions = config.n_actions();
    let image_len = AGENT_SIZE * AGENT_SIZE;
    if policy.raa3c().is_none() && options.mode == Mode::Sample {
        return Err(Error::InvalidConfig(format!(
            "a {} policy acts greedily only; drawn actions need the RAA3C",
            policy.card().architecture.name()
        ))
        .into());
    }
    let mut actor = Actor {
        lanes: (0..width.div_ceil(width.div_ceil(LANES)))
            .map(|_| policy.replica())
            .collect(),
        mode: options.mode,
        locations: Vec::new(),
    };
    // The RAA3C's glimpses are recorded with their centres, which need η.
    let eta = policy.raa3c().map(|net| net.shape().eta as f32);
    let needs_images = writer.is_some() || eta.is_some();
    let mut batch = Batch::new(config, width, seed)?;
    batch.reset(&vec![None; width])?;
    let mut distances = vec![0.0; width * DISTANCE_DIM];
    let mut images = needs_images.then(|| vec![0u8; width * image_len]);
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
    let recording = writer.is_some();
    let frame = |episode: usize,
                 world: &World,
                 step: Option<(usize, &Step)>,
                 images: &Option<Vec<u8>>,
                 i: usize| Frame {
        step: world_step(episode as u64, world, step),
        image: images.as_ref().expect("recorded images")[i * image_len..(i + 1) * image_len]
            .to_vec(),
        glimpses: Vec::new(),
    };
    if recording {
        for (i, slot) in slots.iter_mut().enumerate() {
            let start = frame(i, &batch.worlds()[i], None, &images, i);
            slot.frames.push(start);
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
        let observed = (&distances[..], images.as_deref().unwrap_or(&[]), &masks[..]);
        let mut actions = actor.act(seed, observed, &slots);
        for (i, (action, slot)) in actions.iter_mut().zip(&mut slots).enumerate() {
            if slot.resetting || slot.episode >= episodes {
                *action = IDLE_ACTION;
            } else if let Some(last) = slot.frames.last_mut() {
                last.glimpses = actor.glimpses(i);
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
            if slot.resetting {
                // The autoreset step: the world now shows the start of its next episode.
                slot.resetting = false;
                if recording {
                    slot.frames
                        .push(frame(slot.episode, world, None, &images, i));
                }
                continue;
            }
            if slot.episode >= episodes {
                continue;
            }
            slot.actions.push(actions[i] as u8);
            slot.ret += f64::from(rewards[i]);
            if recording {
                let step = Step {
                    reward: rewards[i],
                    terminated: terminated[i],
                    truncated: truncated[i],
                    executed_action: executed[i] as usize,
                    first_contact: first_contact[i],
                };
                let chosen = Some((actions[i] as usize, &step));
                slot.frames
                    .push(frame(slot.episode, world, chosen, &images, i));
            }
            if terminated[i] || truncated[i] {
                if let Some(writer) = writer.as_deref_mut() {
                    for frame in slot.frames.drain(..) {
                        match eta {
                            None => {
                                writer.write_world_step(&frame.step, &frame.image, AGENT_SIZE)?
                            }
                            Some(eta) => writer.write_world_step_with_glimpses(
                                &frame.step,
                                &frame.image,
                                AGENT_SIZE,
                                &glimpses_of(&frame, eta),
                            )?,
                        }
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

/// The recorded glimpses of `frame`: locations and their centres in pixels (§5.1).
fn glimpses_of(frame: &Frame, eta: f32) -> StepGlimpses {
    let side = AGENT_SIZE as f32;
    StepGlimpses {
        episode: frame.step.episode,
        step: frame.step.step,
        locations: frame.glimpses.clone(),
        centres: frame
            .glimpses
            .iter()
            .map(|&[u, v]| [(1.0 + eta * u) / 2.0 * side, (1.0 - eta * v) / 2.0 * side])
            .collect(),
    }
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
