//! The crate's one error type.

/// Everything that can go wrong in this crate. Every public function validates its input and
/// returns one of these instead of panicking.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input that needs at least one element has none.
    #[error("{what} is empty")]
    Empty {
        /// Which input.
        what: &'static str,
    },
    /// A dimension or count that must be positive is zero.
    #[error("{what} must be positive")]
    Zero {
        /// Which parameter.
        what: &'static str,
    },
    /// A flat row-major buffer whose length is not a multiple of the dimension.
    #[error("{what} has {len} values, not a multiple of dim = {dim}")]
    DimMismatch {
        /// Which input.
        what: &'static str,
        /// Its length in values.
        len: usize,
        /// The expected dimension.
        dim: usize,
    },
    /// Two inputs that must have the same length do not.
    #[error("{what} has length {found}, expected {expected}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// The length it should have.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// More clusters requested than there are points.
    #[error("k = {k} clusters requested from only {n} points")]
    TooManyClusters {
        /// Requested number of clusters.
        k: usize,
        /// Number of points.
        n: usize,
    },
    /// An index (state, action or cell) outside its range.
    #[error("{what}[{position}] = {value} is out of range 0..{bound}")]
    IndexOutOfRange {
        /// Which input.
        what: &'static str,
        /// Position of the offending entry.
        position: usize,
        /// The offending value.
        value: u64,
        /// The exclusive upper bound.
        bound: u64,
    },
    /// A NaN or infinite value where only finite values make sense.
    #[error("{what}[{position}] is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Position of the offending value.
        position: usize,
    },
    /// A configuration value outside its documented range.
    #[error("invalid {what}: {reason}")]
    InvalidConfig {
        /// Which parameter.
        what: &'static str,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// `n_states² · n_actions` does not fit the 64-bit transition key.
    #[error("{n_states} states x {n_actions} actions is too large to count")]
    TooLarge {
        /// Number of states.
        n_states: usize,
        /// Number of actions.
        n_actions: usize,
    },
    /// No cell was visited at least `min_visits` times, so `⟨M⟩` is undefined.
    #[error("no cell has at least {min_visits} visits; the mean is undefined")]
    NoEstimableCells {
        /// The configured minimum.
        min_visits: u64,
    },
    /// A name that does not denote a known estimator or unit.
    #[error("unknown {what} '{name}' (expected one of: {expected})")]
    UnknownName {
        /// Estimator or unit.
        what: &'static str,
        /// The name given.
        name: String,
        /// The accepted names.
        expected: &'static str,
    },
}

/// Checks that `values` is a non-empty row-major buffer of finite `dim`-vectors and returns the
/// number of rows.
pub(crate) fn check_rows(values: &[f32], dim: usize, what: &'static str) -> Result<usize, Error> {
    if dim == 0 {
        return Err(Error::Zero { what: "dim" });
    }
    if values.is_empty() {
        return Err(Error::Empty { what });
    }
    if !values.len().is_multiple_of(dim) {
        return Err(Error::DimMismatch {
            what,
            len: values.len(),
            dim,
        });
    }
    check_finite(values, what)?;
    Ok(values.len() / dim)
}

/// Checks that all values are finite.
pub(crate) fn check_finite(values: &[f32], what: &'static str) -> Result<(), Error> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(position) => Err(Error::NonFinite { what, position }),
        None => Ok(()),
    }
}
