//! Information-theoretic ranking of action sets (dissertation §4, §9.1).
//!
//! The pipeline of the "perceptive acting" scaffold, minus anything that knows about a
//! particular world:
//!
//! 1. [`kmeans`] clusters sampled sensor vectors into K cells (k-means++ seeding, then Lloyd's
//!    iterations);
//! 2. a [`Voronoi`] assigner maps any sensor vector to its cell, exactly and fast;
//! 3. [`TransitionCounts`] counts the discretised transitions `(s, a, s')` of a random walk,
//!    and [`mutual_information`] estimates, per cell, `H_s(S')`, `H_s(S'|A)` and
//!    `M_s = H_s(S') − H_s(S'|A)` (eq. 4.7) and their mean `⟨M⟩` over cells (eq. 4.8);
//! 4. [`rank`] orders action sets by mean `⟨M⟩` over repeats, with standard errors.
//!
//! The crate does not sample sensor vectors or run random walks; the caller does.
//!
//! # Choices and their reasons
//!
//! - **Determinism.** Every result is bitwise independent of the rayon thread count: work is
//!   split into fixed-size chunks and floating-point partial results are combined in chunk
//!   order. The only randomness is k-means++, seeded by [`KMeansConfig::seed`].
//! - **Lloyd, accelerated exactly.** The assignment step uses Hamerly's bounds, sharpened per
//!   cluster by the drift of nearby centroids only, and, when a bound fails, searches only the
//!   centroids within twice the point's distance of its centroid (sorted centroid–centroid
//!   distances, triangle inequality). Bounds are
//!   widened by a rounding margin, so every assignment equals the brute-force nearest centroid
//!   (lowest index on ties) and the iterates are Lloyd's own. Distances are computed in `f32`,
//!   sums and inertia in `f64`.
//! - **Convergence.** Iterations stop when no assignment changes, when the total squared
//!   centroid shift is at most `tolerance` × (mean per-dimension variance of the data), as in
//!   scikit-learn, or after `max_iterations` updates.
//! - **Empty clusters** take, in index order, the point farthest from its centroid among
//!   clusters that keep at least one point (deterministic; the inertia still never grows).
//! - **Cells with few or no visits.** `M_s` of an unvisited cell is undefined, so such cells
//!   are excluded from `⟨M⟩` instead of counting as 0; the thesis' `1/|S|` becomes one over the
//!   number of estimated cells. [`MiConfig::min_visits`] (default 1) excludes more;
//!   [`MiReport`] says how many cells were visited and how many were excluded. A single-visit
//!   cell gives `M_s = 0` under every estimator (one sample carries no information about a
//!   dependence; the jackknife has nothing to leave out).
//! - **Estimators.** [`Estimator::PlugIn`] is the thesis' maximum-likelihood estimate; its
//!   mutual information is biased upwards by about `(|A_s| − 1)(|S'_s| − 1) / 2N` nats.
//!   [`Estimator::MillerMadow`] adds `(m − 1)/2N` to each entropy (`m` = occupied bins), which
//!   subtracts that bias from `M_s`; [`Estimator::Jackknife`] applies the leave-one-out
//!   correction, computed in closed form per occupied bin. Both corrected estimates can be
//!   slightly negative when the action has no effect; plug-in values are clamped at 0, below
//!   which only rounding can take them.
//! - **Units.** Bits by default: the thesis writes `ln`, but its 1000-cell values exceed
//!   `ln 11`, the largest possible plug-in value with 11 actions, so they must be bits.
#![warn(missing_docs)]

mod counts;
mod distance;
mod error;
mod estimate;
mod kmeans;
mod ranking;
mod voronoi;

pub use counts::{TransitionCounts, mutual_information};
pub use error::Error;
pub use estimate::{CellEstimate, Estimator, MiConfig, MiReport, Unit};
pub use kmeans::{KMeans, KMeansConfig, kmeans, kmeans_from_centroids};
pub use ranking::{Ranked, rank};
pub use voronoi::Voronoi;
