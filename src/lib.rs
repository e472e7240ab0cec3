//! Scaffolds for reinforcement learning, from the dissertation *Scaffolding for learning from
//! reinforcement: Improving interaction learning*.
//!
//! This package is the one place that knows every crate of the workspace: it re-exports them
//! and wires them into pipelines (random rollouts, action-set ranking) used by the
//! `scaffolding` command-line tool and the Python bindings.
//!
//! - [`world2d`]: the mediated-interaction tool-use world.
//! - [`infotheory`]: K-Means, Voronoi cells, entropies and mutual information.
//! - [`linear_rl`]: linear Q(λ) learners (FSR/RBF), the evaluation protocol and random search.
//! - [`tactile`]: the tactile simulator: taxel array, stimuli, haptic glances, datasets.
//! - [`curriculum`]: the four skill-transfer strategies.
//! - [`seeding`]: the seeds of every random stream, derived from one master seed.
//! - `policy` (feature `torch`): trained agents' networks on libtorch.
//!
//! Its own modules, by layer:
//!
//! - [`envs`]: the world as learning environments (plain, and switching between source and
//!   target tasks for skill transfer);
//! - [`linear`]: training and tuning the linear learners on them (presets, reports);
//! - [`policy`]: a trained linear learner saved with its card, and run greedily;
//! - [`ranking`] and [`logged`]: the action-set ranking on the world and on logged transitions;
//! - [`rollout`]: random rollouts;
//! - `evaluation` (feature `torch`): greedy episodes of a trained policy;
//! - [`experiments`]: the thesis' tables, one module each, beside its values;
//! - [`recording`]: the MCAP format of tactile datasets and world episodes;
//! - [`atomic`]: every file the package writes goes through it.
//!
//! The command-line tool (`src/cli/`, feature `cli`) adds argument parsing, progress bars and
//! PNG output; the library and the Python extension are built without them.
#![warn(missing_docs)]

#[cfg(feature = "torch")]
pub use ::policy as torch_policy;
pub use curriculum;
pub use infotheory;
pub use linear_rl;
pub use seeding;
pub use tactile;
pub use world2d;

pub mod atomic;
pub mod envs;
#[cfg(feature = "torch")]
pub mod evaluation;
pub mod experiments;
pub mod linear;
pub mod logged;
pub mod policy;
pub mod ranking;
pub mod recording;
pub mod rollout;
