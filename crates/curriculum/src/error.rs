//! The crate's one error type.

/// Everything that can go wrong in this crate; every public function returns one of these
/// instead of panicking.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Two vectors compared by a similarity metric differ in length.
    #[error("cannot compare vectors of lengths {left} and {right}")]
    LengthMismatch {
        /// Length of the first vector.
        left: usize,
        /// Length of the second vector.
        right: usize,
    },
    /// A NaN or infinite value in a vector or a task embedding.
    #[error("{what} holds a value that is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// The task space embeds tasks into vectors of length zero.
    #[error("the task embedding has dimension 0")]
    EmptyEmbedding,
    /// More prototypes requested than tasks are sampled for the clustering.
    #[error("n_source = {n_source} prototypes requested from only {samples} sampled tasks")]
    TooFewSamples {
        /// The requested number of source tasks (clusters).
        n_source: usize,
        /// The number of sampled tasks.
        samples: usize,
    },
    /// K-Means rejected its input.
    #[error("clustering the sampled tasks: {0}")]
    Clustering(#[from] infotheory::Error),
    /// A strategy or metric name that is not known.
    #[error("unknown {what} `{name}` (expected one of: {expected})")]
    UnknownName {
        /// Strategy or metric.
        what: &'static str,
        /// The name given.
        name: String,
        /// The accepted names.
        expected: &'static str,
    },
}
