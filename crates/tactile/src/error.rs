//! The crate's error type.

/// Everything that can go wrong in the tactile simulator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A stimulus name that is not in [`crate::STIMULI`].
    #[error("unknown object {name:?}; expected one of {expected}")]
    UnknownObject {
        /// The name given.
        name: String,
        /// The names that exist, comma-separated.
        expected: String,
    },
    /// An object index past the last stimulus.
    #[error("object index {index} out of range (there are {count} objects)")]
    ObjectIndex {
        /// The index given.
        index: usize,
        /// The number of objects.
        count: usize,
    },
    /// An object without recorded glances, asked for its nearest one.
    #[error("no recorded glances of object {object}")]
    NoGlances {
        /// The object index given.
        object: usize,
    },
    /// A pose component outside its range, or not finite.
    #[error("{what} = {value} is outside [{min}, {max}]")]
    PoseOutOfRange {
        /// `"x"` or `"phi"`.
        what: &'static str,
        /// The value given.
        value: f32,
        /// The lower bound.
        min: f32,
        /// The upper bound.
        max: f32,
    },
    /// A configuration value outside its domain.
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    /// A model name that is not `patch` or `point`.
    #[error("unknown contact model {0:?}; expected patch or point")]
    UnknownModel(String),
    /// A panic inside a glance (a bug of the simulator or of its geometry library), caught by
    /// [`crate::catch_panic`].
    #[error("the simulator failed on {object} at x = {x}, phi = {phi}: {message}")]
    Simulator {
        /// The object's name.
        object: String,
        /// The pose's x.
        x: f32,
        /// The pose's φ.
        phi: f32,
        /// What panicked, and where.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
