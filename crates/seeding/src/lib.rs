//! Seeds of independent random streams, derived from one master seed.
//!
//! Every random stream of the workspace (a world of a batch, a learning run, the placements of
//! one ranking repeat, …) is named by a *path* of indices under the seed of the run it belongs
//! to, outermost first: `[repeat, KMEANS, k]` reads "repeat `repeat`, the K-Means stream, its
//! `k`-th clustering". Callers name their streams with `u64` constants and put every further
//! index in its own component, so no two streams share a seed however large the indices grow
//! (an offset scheme such as `500 + i` next to `c` collides once `c` reaches 500).
//!
//! ```
//! use seeding::derive_seed;
//!
//! const PLACEMENTS: u64 = 0;
//! const KMEANS: u64 = 1;
//! let repeat = derive_seed(42, &[3]);
//! assert_ne!(derive_seed(repeat, &[PLACEMENTS, 500]), derive_seed(repeat, &[KMEANS, 0]));
//! // A derived seed handed down names the same streams as the longer path.
//! assert_eq!(derive_seed(repeat, &[KMEANS, 0]), derive_seed(42, &[3, KMEANS, 0]));
//! ```
//!
//! # Choices and their reasons
//!
//! - **The SplitMix64 finaliser, folded over the path.** One component `i` under `seed` mixes
//!   `seed ^ (i + 1)·γ` (γ the golden-ratio increment of SplitMix64, Steele, Lea and Flood
//!   2014) through SplitMix64's finaliser; a longer path applies the same mix once per
//!   component. It is tiny, fast and well tested, and a one-component path keeps the values
//!   that earlier versions of this workspace gave to `(seed, index)`, so results pinned at
//!   fixed seeds stay valid.
//! - **What is guaranteed.** For a fixed index the mix is a bijection of the seed, and for a
//!   fixed seed a bijection of the index. Hence two paths of the same length that differ in
//!   one component never give the same seed; any other two distinct paths collide only by
//!   chance, with probability about 2⁻⁶⁴.
//!
//! What this crate does not do: generate random numbers. Its seeds feed the generators of the
//! other crates (`rand_pcg`).
#![warn(missing_docs)]

/// The seed of the stream at `path` under `seed` (see the crate docs). An empty path gives
/// `seed` itself, and `derive_seed(derive_seed(seed, a), b)` equals `derive_seed(seed, a ++ b)`.
#[must_use]
pub fn derive_seed(seed: u64, path: &[u64]) -> u64 {
    path.iter().fold(seed, |seed, &index| mix(seed, index))
}

/// One step of the path: `seed ^ (index + 1)·γ` through the SplitMix64 finaliser (for seed 0,
/// the `index`-th output of SplitMix64 started at 0).
fn mix(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
