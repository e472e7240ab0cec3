//! The environment interface the learner and the protocol run on.

/// What one step of an [`Environment`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Reward of the step.
    pub reward: f32,
    /// The goal was reached: the episode ends and counts as a success.
    pub terminated: bool,
    /// The episode was cut off (step limit) without success.
    pub truncated: bool,
}

/// An episodic environment with discrete actions and a real-valued observation vector.
///
/// The observation is laid out as the feature maps expect: the continuous components first,
/// then the binary (0/1) components. Episodes must end by themselves (through `terminated` or
/// `truncated`); the protocol never cuts an episode short, so an environment without a step
/// limit can make an evaluation run forever.
pub trait Environment {
    /// What can go wrong in [`Environment::step`] or in building the environment; a run
    /// reports it as [`crate::RunError::Environment`].
    type Error;
    /// Number of actions; actions are `0..n_actions()`.
    fn n_actions(&self) -> usize;
    /// Length of the observation vector.
    fn observation_len(&self) -> usize;
    /// Starts a new episode (start state drawn from the environment's own random stream).
    fn reset(&mut self);
    /// Writes the current observation into `out` (length [`Environment::observation_len`]).
    fn observe(&self, out: &mut [f32]);
    /// Writes the valid actions A(s) of the current state into `mask` (length
    /// [`Environment::n_actions`]). The learner chooses — greedily and at random — only among
    /// valid actions; a mask with no valid action counts as all valid. The default marks
    /// every action valid.
    fn action_mask(&self, mask: &mut [bool]) {
        mask.fill(true);
    }
    /// Whether the episode just started by [`Environment::reset`] is a source task of a
    /// curriculum rather than the task being learned; the protocol reports the learning
    /// steps spent in such episodes ([`crate::RunResult::source_steps`]). The default: never.
    fn is_source_episode(&self) -> bool {
        false
    }
    /// Executes an action.
    fn step(&mut self, action: usize) -> Result<Outcome, Self::Error>;
}
