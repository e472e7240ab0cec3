//! Skill transfer with a scaffolded curriculum (dissertation §7, §10; Alg. 1–3).
//!
//! Before the target task, a learner solves easier source tasks of the same domain inside the
//! same learning run; a [`Curriculum`] decides, episode by episode, which source task comes
//! next and when the run switches to the target task:
//!
//! - [`Strategy::RandomTasks`] (Strategy 1): a random source task each episode until
//!   `n_source` have been solved;
//! - [`Strategy::RandomSet`] (Strategy 2): a fixed random set C; solved tasks leave it;
//! - [`Strategy::ClusteredSet`] (Strategy 3): C from K-Means [`prototypes`] of many sampled
//!   tasks in sensor space;
//! - [`Strategy::ScaffoldedSet`] (Strategy 4): that set, each next task the unsolved one most
//!   similar to a randomly chosen solved one.
//!
//! Similarity is the cosine (eq. 7.1) or the Pearson correlation (eq. 7.2), [`Similarity`].
//! The crate is generic over a [`TaskSpace`] (how to draw a source task and how the learner
//! perceives it); it runs no environment and no learner, and counts no steps: the caller
//! resets its environment to the task handed out and reports whether the episode succeeded.
//!
//! # Choices and their reasons
//!
//! - **Prototypes are cluster members.** "For the prototype within each cluster, the task
//!   configuration c_r with the most similar representation s … is chosen" (§7.1.2): the
//!   member most similar to the cluster's centroid, by the chosen metric; K-Means itself is
//!   Euclidean (infotheory's). So C holds `n_source` distinct sampled tasks, one per cluster.
//!   A cluster that ends without members (possible only with duplicate samples) takes the most
//!   similar sample not chosen yet.
//! - **Strategy 4's first task, and after a failure.** Alg. 3 draws uniformly from C while
//!   nothing is solved; afterwards every episode draws a solved task k anew and takes the
//!   unsolved task most similar to k (lowest index on ties), so a failed task may come again.
//! - **Strategy 1 counts solved episodes**, not distinct tasks: its tasks are fresh draws.
//! - **Degenerate vectors.** A vector with zero norm (or, for Pearson, constant components)
//!   has similarity 0 to everything, so no result is NaN.
//! - **Determinism.** Everything is drawn from the seed of [`Curriculum::new`] (the K-Means
//!   seed included); infotheory's K-Means is bitwise independent of the rayon thread count,
//!   so the curriculum is too.
#![warn(missing_docs)]

mod error;
mod similarity;
mod strategy;

pub use error::Error;
pub use similarity::Similarity;
pub use strategy::{Curriculum, CurriculumConfig, Episode, Strategy, TaskSpace, prototypes};
