//! Linear Q(λ) learners of the dissertation (§2.4, §8.5.1, Alg. 4, App. B.1) and the
//! evaluation protocol of its experiments (§9.1, §10.1.1).
//!
//! - [`FeatureMap`]: state features φ(s) — the Fixed Sparse Representation ([`FsrConfig`],
//!   310 features for the thesis sensor) and hybrid normalised Gaussian RBFs
//!   ([`RbfConfig`]).
//! - [`Agent`]: Watkins ε-greedy Q(λ) over per-action feature blocks (eq. 2.12) with
//!   accumulating traces cut on exploratory actions and Boyan learning-rate decay.
//! - [`train`]: independent runs in parallel, greedy evaluation at fixed points, ⟨R⟩ curves,
//!   R_global (eq. 9.1), time to an 80 % success rate, mean ± standard error ([`Summary`]).
//! - [`random_search`] over the ranges of Tab. B.1; [`thesis_preset`] holds Tab. B.2–B.7.
//!
//! The crate runs on any [`Environment`]; it knows nothing about the tool-use world (the root
//! package adapts it) and does no I/O: presets from files, plots and tables live in the root.
//!
//! # Choices and their reasons
//!
//! - **Alg. 4 by default, RLPy's semantics as options.** ε is the probability of a uniformly
//!   random action (Alg. 4: "if random uniform ≤ ε then random action"); an exploratory
//!   action cuts the trace (e ← 0) even if it happens to be greedy, a greedy one decays it by
//!   γλ; then Φ(s, a) is added (accumulating). The end of an episode — goal *or* step limit —
//!   is terminal: δ = r without bootstrapping, as Alg. 4 writes. The thesis' names and search
//!   ranges are RLPy's, so [`Params`] can also read its presets as RLPy ran them:
//!   [`TraceMode::Rlpy`] (never cut, clipped at 1), [`Truncation::Bootstrap`] (a cut episode
//!   bootstraps) and [`BoyanClock::Rlpy`] (t = (terminal episodes + 1)^1.1). The update uses
//!   the action the agent chose; an environment that executes another one (the world's action
//!   noise) is, to the learner, stochastic dynamics.
//! - **Valid actions.** Greedy and random choices, and the max of the TD target, range over
//!   the environment's mask A(s) ([`Environment::action_mask`], all actions by default); a
//!   mask with no valid action counts as all valid. Greedy ties are broken uniformly at random
//!   (all weights start at 0, so a fixed tie-break would freeze the first policy).
//! - **Step size per feature.** The Boyan rate α(t) = α₀(α_B + 1)/(α_B + t), t counted from 1,
//!   is divided by ‖φ(s)‖₁ (11 for the thesis FSR, 6 for its RBFs), as in RLPy, whose names
//!   (FSR, Boyan decay) the thesis uses: without it the thesis' α₀ ≈ 0.9 on 11 active binary
//!   features overshoots every target tenfold and diverges. t counts updates over the whole
//!   run, as §8.5.1 says; [`BoyanClock::Episodes`] counts episodes started instead.
//! - **RBF grid.** The continuous components span a grid of centres (5 per tool–target and 3
//!   per tool–origin distance: 5³ · 3³ = 3375 Gaussians) normalised to sum 1, plus 2 binary
//!   features per binary component: 3385 features per action block, 37 235 weights for 11
//!   actions. The thesis' count of 13 829 cannot be rebuilt from its description (neither
//!   3375 nor 24 independent kernels, with or without action blocks, gives it).
//! - **Out-of-range inputs** fall into the end FSR bins; RBF kernels are computed as a softmax,
//!   so no input underflows to 0/0. Non-finite observations are rejected with an error.
//! - **Divergence is contained.** An update whose TD step is not finite is skipped and
//!   counted ([`RunResult::skipped_updates`]); NaN Q-values count as −∞ in the argmax.
//! - **Determinism.** Each run derives its streams (learning environment, evaluation
//!   environment, agent, evaluation tie-breaks) from the master seed and its index; results
//!   are bitwise independent of the rayon thread count.
#![warn(missing_docs)]

mod agent;
mod env;
mod error;
mod features;
mod presets;
mod protocol;
mod search;

pub use agent::{Agent, BoyanClock, Params, TraceMode, Truncation};
pub use env::{Environment, Outcome};
pub use error::{Error, RunError};
pub use features::{Dimension, FeatureConfig, FeatureMap, FsrConfig, RbfConfig, Repr};
pub use presets::{thesis_preset, thesis_preset_names};
pub use protocol::{
    Protocol, RunResult, Summary, mean_sem, r_global, run, run_seed, run_split, summarise, train,
    train_split,
};
pub use search::{SearchConfig, SearchResult, SearchSpace, Trial, random_search};
