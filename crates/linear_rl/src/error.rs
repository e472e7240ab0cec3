//! The crate's errors: [`Error`] for its own checks, [`RunError`] for a run, which can also
//! fail in the environment.

/// Everything that can go wrong in this crate. Public functions validate their input and
/// return one of these instead of panicking.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A learning parameter outside its range.
    #[error("{name} = {value} is out of range: expected {expected}")]
    InvalidParameter {
        /// Which parameter (`epsilon`, `alpha0`, …).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range, in words.
        expected: &'static str,
    },
    /// A feature-map configuration that cannot be built.
    #[error("invalid feature configuration: {0}")]
    InvalidFeatures(String),
    /// A protocol or search configuration that cannot be run.
    #[error("invalid protocol: {0}")]
    InvalidProtocol(String),
    /// An observation, mask or Q-value buffer of the wrong length.
    #[error("{what} has length {found}, expected {expected}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// The length it should have.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// An observation component that is NaN or infinite.
    #[error("observation component {index} is not finite ({value})")]
    NonFiniteObservation {
        /// Index into the observation vector.
        index: usize,
        /// The value.
        value: f32,
    },
    /// A reward that is NaN or infinite.
    #[error("the reward is not finite ({value})")]
    NonFiniteReward {
        /// The value.
        value: f32,
    },
    /// An action index outside the action space.
    #[error("action {action} is outside the action space of {n_actions} actions")]
    InvalidAction {
        /// The action.
        action: usize,
        /// Number of actions.
        n_actions: usize,
    },
    /// A call out of order (for example [`crate::Agent::update`] before [`crate::Agent::start`]).
    #[error("{0}")]
    OutOfOrder(&'static str),
    /// No preset of that name.
    #[error("unknown preset `{name}`; expected one of: {expected}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        expected: String,
    },
}

/// What can stop a learning run: the learner or protocol, or the environment (with the
/// environment's own error, [`crate::Environment::Error`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError<E> {
    /// The learner, protocol or search rejected its input or failed.
    #[error(transparent)]
    Learner(#[from] Error),
    /// The environment handed the learner a NaN or infinite observation component or
    /// reward ([`Error::NonFiniteObservation`], [`Error::NonFiniteReward`]).
    #[error("at learning step {step}: {source}")]
    NonFiniteInput {
        /// Environment steps of the run when the value arrived: the reward and the next
        /// observation of step `t` arrive at `t`, an episode's first observation at the steps
        /// taken before it.
        step: u64,
        /// Which input and its value.
        source: Error,
    },
    /// The environment failed to be built or to step.
    #[error("environment: {0}")]
    Environment(E),
}

impl<E> RunError<E> {
    /// A learner error at learning step `step`: non-finite inputs say where they entered.
    pub(crate) fn at_step(step: u64) -> impl Fn(Error) -> Self {
        move |source| match source {
            Error::NonFiniteObservation { .. } | Error::NonFiniteReward { .. } => {
                Self::NonFiniteInput { step, source }
            }
            source => Self::Learner(source),
        }
    }
}
