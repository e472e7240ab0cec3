//! Many worlds stepped in parallel into caller-provided contiguous buffers.

use rayon::prelude::*;
use seeding::derive_seed;

use crate::env::{DISTANCE_DIM, Step, World, WorldConfig};
use crate::error::Error;
use crate::render::AGENT_SIZE;
use crate::task::Task;

/// Worlds one rayon task steps at least. Handing work to another thread costs microseconds
/// (waking it, stealing, joining), about what stepping dozens of worlds costs: with runs of 32,
/// 64 worlds stepped slower on 2 threads than on 1 (`cargo bench --bench world -- batch`). So
/// batches below twice this step inline on the calling thread and larger ones are split into
/// runs of at least this many worlds. Where the splits fall changes no result: each world only
/// touches its own state and rows.
const MIN_WORLDS_PER_TASK: usize = 64;

/// Output buffers of a batch call, one row per world, written in place.
pub struct BatchBuffers<'a> {
    /// `n × 11` distance observations.
    pub distances: &'a mut [f32],
    /// `n × 84 × 84` agent images, or `None` to skip rendering.
    pub images: Option<&'a mut [u8]>,
    /// `n` rewards.
    pub rewards: &'a mut [f32],
    /// `n` termination flags (target in the goal).
    pub terminated: &'a mut [bool],
    /// `n` truncation flags (step limit).
    pub truncated: &'a mut [bool],
    /// `n` executed actions (after action noise).
    pub executed: &'a mut [u32],
    /// `n` flags: tool and target touched for the first time in the episode during this step.
    pub first_contact: &'a mut [bool],
}

/// A vector of independent worlds with next-step autoreset: the step after an episode ended
/// resets that world (its action is ignored, reward 0, both flags false), as Gymnasium 1.x's
/// default `AutoresetMode.NEXT_STEP` prescribes.
///
/// World `i` is seeded from the stream `[i]` of `seed` only, so results do not depend on the
/// thread count.
/// Like [`World`], a batch is a plain value: cloning or serialising it (feature `serde`) keeps
/// its whole future.
#[derive(Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Batch {
    worlds: Vec<World>,
    pending_reset: Vec<bool>,
}

impl Batch {
    /// `n` worlds with the same configuration.
    pub fn new(config: WorldConfig, n: usize, seed: u64) -> Result<Self, Error> {
        if n == 0 {
            return Err(Error::InvalidConfig(
                "a batch needs at least one world".into(),
            ));
        }
        let worlds = (0..n as u64)
            .map(|i| World::new(config, derive_seed(seed, &[i])))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            worlds,
            pending_reset: vec![false; n],
        })
    }

    /// What a decoded batch must uphold (see [`crate::state`]): at least one world, every
    /// one restorable and configured alike, and one pending-reset flag per world.
    #[cfg(feature = "serde")]
    pub(crate) fn check_restored(&self) -> Result<(), Error> {
        let Some(first) = self.worlds.first() else {
            return Err(Error::InvalidState("a batch without worlds".into()));
        };
        check("pending resets", self.pending_reset.len(), self.len())?;
        if self.worlds.iter().any(|w| w.config() != first.config()) {
            return Err(Error::InvalidState(
                "the worlds of a batch differ in configuration".into(),
            ));
        }
        self.worlds.iter().try_for_each(World::check_restored)
    }

    /// Number of worlds.
    #[must_use]
    pub fn len(&self) -> usize {
        self.worlds.len()
    }

    /// Always false: a batch has at least one world.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.worlds.is_empty()
    }

    /// The worlds, for inspection.
    #[must_use]
    pub fn worlds(&self) -> &[World] {
        &self.worlds
    }

    /// Starts new episodes in every world; world `i` is first re-seeded with `seeds[i]` when
    /// that is given, and otherwise continues its random stream.
    pub fn reset(&mut self, seeds: &[Option<u64>]) -> Result<(), Error> {
        check("seeds", seeds.len(), self.len())?;
        (&mut self.worlds, &mut self.pending_reset, seeds)
            .into_par_iter()
            .with_min_len(MIN_WORLDS_PER_TASK)
            .for_each(|(world, pending, seed)| {
                if let Some(seed) = *seed {
                    world.reseed(seed);
                }
                world.reset();
                *pending = false;
            });
        Ok(())
    }

    /// Starts a new episode of world `index` from the given task (invalid tasks are rejected).
    pub fn reset_to(&mut self, index: usize, task: Task) -> Result<(), Error> {
        let n = self.len();
        let world = self
            .worlds
            .get_mut(index)
            .ok_or(Error::InvalidConfig(format!(
                "world index {index} out of range for a batch of {n}"
            )))?;
        world.reset_to(task)?;
        self.pending_reset[index] = false;
        Ok(())
    }

    /// Writes every world's current observation into the buffers' observation fields.
    pub fn observe(
        &mut self,
        distances: &mut [f32],
        images: Option<&mut [u8]>,
    ) -> Result<(), Error> {
        let n = self.len();
        check("distances", distances.len(), n * DISTANCE_DIM)?;
        if let Some(images) = images {
            check("images", images.len(), n * AGENT_SIZE * AGENT_SIZE)?;
            self.worlds
                .par_iter_mut()
                .zip(images.par_chunks_mut(AGENT_SIZE * AGENT_SIZE))
                .with_min_len(MIN_WORLDS_PER_TASK)
                .try_for_each(|(w, img)| w.render_agent(img))?;
        }
        self.worlds
            .par_iter()
            .zip(distances.par_chunks_mut(DISTANCE_DIM))
            .with_min_len(MIN_WORLDS_PER_TASK)
            .for_each(|(w, d)| d.copy_from_slice(&w.distances()));
        Ok(())
    }

    /// Steps every world with its action and writes the results.
    pub fn step(&mut self, actions: &[u32], out: BatchBuffers<'_>) -> Result<(), Error> {
        let n = self.len();
        check("actions", actions.len(), n)?;
        check("distances", out.distances.len(), n * DISTANCE_DIM)?;
        check("rewards", out.rewards.len(), n)?;
        check("terminated", out.terminated.len(), n)?;
        check("truncated", out.truncated.len(), n)?;
        check("executed", out.executed.len(), n)?;
        check("first_contact", out.first_contact.len(), n)?;
        let n_actions = self.worlds[0].config().n_actions();
        if let Some(&bad) = actions.iter().find(|&&a| a as usize >= n_actions) {
            return Err(Error::InvalidAction {
                action: i64::from(bad),
                n_actions,
            });
        }
        let image_len = AGENT_SIZE * AGENT_SIZE;
        let images: Vec<Option<&mut [u8]>> = match out.images {
            Some(images) => {
                check("images", images.len(), n * image_len)?;
                images.chunks_mut(image_len).map(Some).collect()
            }
            None => (0..n).map(|_| None).collect(),
        };
        (
            &mut self.worlds,
            &mut self.pending_reset,
            actions,
            out.distances.par_chunks_mut(DISTANCE_DIM),
            images,
            &mut *out.rewards,
            &mut *out.terminated,
            &mut *out.truncated,
            &mut *out.executed,
            &mut *out.first_contact,
        )
            .into_par_iter()
            .with_min_len(MIN_WORLDS_PER_TASK)
            .try_for_each(
                |(
                    world,
                    pending,
                    &action,
                    distances,
                    image,
                    reward,
                    terminated,
                    truncated,
                    executed,
                    first_contact,
                )| {
                    let step = if *pending {
                        world.reset();
                        Step {
                            reward: 0.0,
                            terminated: false,
                            truncated: false,
                            executed_action: action as usize,
                            first_contact: false,
                        }
                    } else {
                        world.step(action as usize)?
                    };
                    *pending = step.terminated || step.truncated;
                    distances.copy_from_slice(&world.distances());
                    if let Some(image) = image {
                        world.render_agent(image)?;
                    }
                    *reward = step.reward;
                    *terminated = step.terminated;
                    *truncated = step.truncated;
                    *executed = step.executed_action as u32;
                    *first_contact = step.first_contact;
                    Ok(())
                },
            )
    }
}

fn check(name: &'static str, got: usize, expected: usize) -> Result<(), Error> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::BufferLength {
            name,
            got,
            expected,
        })
    }
}
