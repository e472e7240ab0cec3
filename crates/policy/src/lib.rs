//! Trained agents' networks on libtorch, loaded from the files the Python agents export, so
//! that a policy runs where the world runs: in Rust, without a Python interpreter.
//!
//! A policy directory holds `card.json` (what network, which world, see [`Card`]) and
//! `model.safetensors` (the weights, float32). The networks are defined again here with
//! `tch::nn` — no TorchScript, which current torch deprecates — and every weight is checked
//! against the card before it is used: unknown architectures, missing or extra tensors, wrong
//! shapes or dtypes and malformed cards are [`PolicyError`]s, never a panic.
//!
//! - [`Dqn`]: the DQN of Fig. 8.8 on the distance observation ([`Policy::q_values`],
//!   [`Policy::greedy`]).
//! - [`Raa3c`]: the RAA3C of §5.1 on the agent image, through glimpses
//!   ([`Raa3c::forward`], its glimpses placed as [`Glimpses`] says).
//!
//! ```no_run
//! let policy = policy::Policy::load("runs/dqn-1".as_ref())?;
//! let observations = vec![0.0f32; 2 * 11];
//! let masks = vec![true; 2 * policy.card().n_actions];
//! let actions = policy.greedy(&observations, &masks);
//! # Ok::<(), policy::PolicyError>(())
//! ```
//!
//! # Choices and their reasons
//!
//! - **The RAA3C's draws come from the caller, as uniforms.** libtorch's generator is global
//!   to the process and its stream depends on the order of the draws, so a batch run on other
//!   threads, or in Python, would draw other locations. The caller passes uniforms that are a
//!   function of (seed, episode, step) ([`uniform`]); the truncated normal is drawn from them
//!   by its inverse distribution function with the same torch operations as Python's, and the
//!   action by [`sample_action`], so Python reproduces every draw.
//! - **The glimpse vectors are cut in plain Rust**, with the float32 operations torch applies
//!   (the centre `(1 + η·u)/2 · 84`, rounding half to even, the 2 × 2 average summed row by
//!   row): the same bits as `scaffolding.agents.raa3c.glimpse` (the equality test checks every
//!   pixel), without a gather of a few hundred values through libtorch's dispatcher.
//! - **The card's list of tensor shapes is checked against its hyper-parameters** before the
//!   weights are read, so a card whose `glimpse_size`, context or widths disagree with the
//!   weights is refused with the first tensor that differs. The glimpse count S shapes no
//!   tensor (every glimpse passes the same layers); it is taken from the card as it stands.
//!
//! What this crate does not do: train, or run episodes (the `scaffolding` package evaluates a
//! policy on the world's batches).
#![warn(missing_docs)]

mod card;
mod dqn;
mod error;
mod raa3c;
mod sampling;
mod weights;

use std::path::{Path, PathBuf};

use tch::Tensor;

pub use card::{
    Architecture, CONTINUOUS, Card, FORMAT, LOCATION_DISTRIBUTION, Network, ONE_HOT, Observation,
    Raa3cShape, VERSION,
};
pub use dqn::Dqn;
pub use error::PolicyError;
pub use raa3c::{Glimpses, Raa3c, Raa3cOutput};
pub use sampling::{sample_action, uniform};
use world2d::DISTANCE_DIM;

/// The card's file name in a policy directory.
pub const CARD_FILE: &str = "card.json";
/// The weights' file name in a policy directory.
pub const WEIGHTS_FILE: &str = "model.safetensors";

/// A loaded policy: its card and its network.
#[derive(Debug)]
pub struct Policy {
    card: Card,
    network: Loaded,
}

#[derive(Debug)]
enum Loaded {
    Dqn(Dqn),
    Raa3c(Box<Raa3c>),
}

impl Policy {
    /// Loads the policy in `dir`: a run directory (holding `policy/`) or the policy directory
    /// itself.
    pub fn load(dir: &Path) -> Result<Self, PolicyError> {
        let dir = policy_dir(dir)?;
        let card = Card::read(&dir.join(CARD_FILE))?;
        let weights = dir.join(WEIGHTS_FILE);
        if !weights.is_file() {
            return Err(PolicyError::Io {
                path: weights,
                source: std::io::ErrorKind::NotFound.into(),
            });
        }
        let network = match card.architecture {
            Architecture::Dqn => Loaded::Dqn(Dqn::load(&card, &weights)?),
            Architecture::Raa3c => Loaded::Raa3c(Box::new(Raa3c::load(&card, &weights)?)),
        };
        Ok(Self { card, network })
    }

    /// The card.
    #[must_use]
    pub fn card(&self) -> &Card {
        &self.card
    }

    /// Another handle on the same weights, without copying them, for another thread: a policy
    /// is `Send` but not `Sync` (libtorch's tensors are not), so threads that run forward
    /// passes at once each hold a replica.
    #[must_use]
    pub fn replica(&self) -> Self {
        let network = match &self.network {
            Loaded::Dqn(dqn) => Loaded::Dqn(dqn.replica()),
            Loaded::Raa3c(net) => Loaded::Raa3c(Box::new(net.replica())),
        };
        Self {
            card: self.card.clone(),
            network,
        }
    }

    /// The RAA3C, if the policy is one.
    #[must_use]
    pub fn raa3c(&self) -> Option<&Raa3c> {
        match &self.network {
            Loaded::Raa3c(net) => Some(net),
            Loaded::Dqn(_) => None,
        }
    }

    /// The Q-values of `observations` (rows of 11 distance observations), row-major
    /// `(rows, n_actions)`.
    ///
    /// # Panics
    /// If the policy is not a DQN, or the length of `observations` is not a multiple of 11.
    #[must_use]
    pub fn q_values(&self, observations: &[f32]) -> Vec<f32> {
        let Loaded::Dqn(dqn) = &self.network else {
            panic!(
                "q_values needs a DQN policy, not {}",
                self.card.architecture.name()
            );
        };
        assert_eq!(
            observations.len() % DISTANCE_DIM,
            0,
            "observations come in rows of {DISTANCE_DIM}"
        );
        let rows = (observations.len() / DISTANCE_DIM) as i64;
        let _no_grad = tch::no_grad_guard();
        let input = Tensor::from_slice(observations).view([rows, DISTANCE_DIM as i64]);
        let q = dqn.forward(&input).contiguous().view([-1]);
        Vec::<f32>::try_from(&q).expect("the network's output is float32")
    }

    /// The greedy actions of `observations` (rows of 11), one forward pass for all rows:
    /// per row the argmax of the Q-values over the actions its mask allows (`masks`, rows of
    /// `n_actions`), see [`greedy_action`].
    ///
    /// # Panics
    /// If the policy is not a DQN, or the lengths of `observations` and `masks` disagree on
    /// the number of rows.
    #[must_use]
    pub fn greedy(&self, observations: &[f32], masks: &[bool]) -> Vec<u32> {
        let n = self.card.n_actions;
        let q = self.q_values(observations);
        assert_eq!(
            q.len(),
            masks.len(),
            "one mask of {n} actions per observation"
        );
        q.chunks(n)
            .zip(masks.chunks(n))
            .map(|(q, mask)| greedy_action(q, mask) as u32)
            .collect()
    }
}

/// The action with the largest Q-value among those `mask` allows (the valid actions A(s)),
/// ties to the lowest index; in a dead end (no action allowed) among all actions.
#[must_use]
pub fn greedy_action(q: &[f32], mask: &[bool]) -> usize {
    let any_allowed = mask.contains(&true);
    let mut best: Option<usize> = None;
    for (a, &value) in q.iter().enumerate() {
        if any_allowed && !mask[a] {
            continue;
        }
        if best.is_none_or(|b| value > q[b]) {
            best = Some(a);
        }
    }
    best.unwrap_or(0)
}

/// libtorch's number of intra-op threads (each forward pass's parallelism) for the calling
/// thread and for threads that have not run a forward pass yet.
pub fn set_threads(threads: usize) {
    tch::set_num_threads(i32::try_from(threads).unwrap_or(i32::MAX));
}

/// `dir/policy` when it holds a card, else `dir` when it does.
fn policy_dir(dir: &Path) -> Result<PathBuf, PolicyError> {
    [dir.join("policy"), dir.to_owned()]
        .into_iter()
        .find(|d| d.join(CARD_FILE).is_file())
        .ok_or_else(|| PolicyError::NotFound {
            dir: dir.to_owned(),
        })
}
