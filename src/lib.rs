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
//! - [`curriculum`]: the four skill-transfer strategies; [`skill_transfer`] runs them on the
//!   world (Tab. 10.1/10.2).
//!
//! - [`seeding`]: the seeds of every random stream, derived from one master seed.
//!
//! [`recording`] owns the MCAP format of tactile datasets and world episodes; every file the
//! package writes goes through [`atomic`].
#![warn(missing_docs)]

pub use curriculum;
pub use infotheory;
pub use linear_rl;
pub use seeding;
pub use tactile;
pub use world2d;

pub mod atomic;
pub mod image;
pub mod linear;
pub mod logged;
pub mod ranking;
pub mod recording;
pub mod rollout;
pub mod skill_transfer;
