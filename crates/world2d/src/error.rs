//! The crate's error type.

/// Everything that can go wrong when configuring or driving a world.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// A scenario or frame name that does not exist.
    #[error("unknown {kind} `{name}`; expected one of: {expected}")]
    UnknownName {
        /// What was being named (`scenario`, `frame`).
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names, comma-separated.
        expected: String,
    },
    /// An action index outside the scenario's action space.
    #[error("action {action} is out of range: this scenario has {n_actions} actions")]
    InvalidAction {
        /// The index given.
        action: i64,
        /// Size of the action space.
        n_actions: usize,
    },
    /// A start task that is not physically valid.
    #[error("invalid task: {0}")]
    InvalidTask(String),
    /// A configuration value outside its domain.
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    /// A buffer handed to a batch call has the wrong length.
    #[error("buffer `{name}` has length {got}, expected {expected}")]
    BufferLength {
        /// Which buffer.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The length required.
        expected: usize,
    },
    /// Decoded state bytes (a pickled world or batch) that are damaged or inconsistent.
    #[error("invalid state: {0}")]
    InvalidState(String),
    /// The physics produced a non-finite state; the episode cannot continue.
    #[error("the physics produced a non-finite state; reset the world")]
    NonFinite,
}
