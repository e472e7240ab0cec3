//! The crate's error type: every way a policy directory can be unusable.

use std::path::PathBuf;

use crate::card::Observation;

/// Why a policy cannot be loaded or run. Every message is one line naming the problem.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// Neither `DIR/policy/card.json` nor `DIR/card.json` exists.
    #[error("no policy in {}: expected {}/policy/card.json or {}/card.json", .dir.display(), .dir.display(), .dir.display())]
    NotFound {
        /// The directory given.
        dir: PathBuf,
    },
    /// A file could not be read.
    #[error("cannot read {}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The card is not valid JSON of the policy format.
    #[error("malformed policy card {}: {message}", .path.display())]
    Card {
        /// The card.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The card names a network this runtime does not define.
    #[error("unknown policy architecture `{found}`; this runtime runs: dqn, raa3c")]
    Architecture {
        /// The card's architecture.
        found: String,
    },
    /// The DQN reads another observation than the world's distance vector.
    #[error("the policy reads the observation {found:?}, but the world gives {expected:?}")]
    Observation {
        /// The card's observation.
        found: Observation,
        /// The world's.
        expected: Observation,
    },
    /// The RAA3C's card states another image than the world's agent image.
    #[error(
        "the policy reads the image observation {found}, but the world gives [84, 84, 1] float32 in [0, 1]"
    )]
    ImageObservation {
        /// The card's observation.
        found: String,
    },
    /// The card lists the weights' tensors, and they are not those its hyper-parameters make.
    #[error("the card's tensor list disagrees with its network: {message}")]
    CardTensors {
        /// The first disagreement.
        message: String,
    },
    /// The card's action count disagrees with its action names or its world.
    #[error(
        "the policy has {n_actions} actions and {names} action names; its world has {world} actions"
    )]
    Actions {
        /// The card's `n_actions`.
        n_actions: usize,
        /// Length of its `actions`.
        names: usize,
        /// The action count of the card's world.
        world: usize,
    },
    /// An environment argument of the card that the world does not have or cannot take.
    #[error("invalid environment argument in the policy card: {message}")]
    Env {
        /// What is wrong.
        message: String,
    },
    /// The card's world is invalid (unknown scenario or frame, a value out of range).
    #[error("the policy's world: {0}")]
    World(#[from] world2d::Error),
    /// The weights file is not a readable safetensors file (truncated, corrupt).
    #[error("cannot read the weights {}: {message}", .path.display())]
    Weights {
        /// The weights file.
        path: PathBuf,
        /// libtorch's or safetensors' message.
        message: String,
    },
    /// A hyper-parameter that shapes no tensor (the glimpse count, η, …) differs between the
    /// card and the weights file's metadata, which the export writes beside the tensors.
    #[error("the card says {key} = {card}, but the weights were exported with {key} = {weights}")]
    CardWeights {
        /// The hyper-parameter.
        key: &'static str,
        /// The card's value.
        card: String,
        /// The value in the weights' metadata.
        weights: String,
    },
    /// A tensor the network needs is not in the weights file.
    #[error("the weights lack the tensor `{name}` of the {architecture} network")]
    MissingTensor {
        /// The architecture.
        architecture: &'static str,
        /// The tensor's name.
        name: String,
    },
    /// The weights file holds a tensor the network does not have.
    #[error("the weights hold the tensor `{name}`, which the {architecture} network does not have")]
    UnexpectedTensor {
        /// The architecture.
        architecture: &'static str,
        /// The tensor's name.
        name: String,
    },
    /// A tensor of the wrong shape (the card's layer widths disagree with the weights).
    #[error("tensor `{name}` has shape {found:?}, but the card's network needs {expected:?}")]
    Shape {
        /// The tensor's name.
        name: String,
        /// Its shape in the file.
        found: Vec<i64>,
        /// The shape the network needs.
        expected: Vec<i64>,
    },
    /// A tensor that is not float32.
    #[error("tensor `{name}` is {found}, expected float32")]
    Dtype {
        /// The tensor's name.
        name: String,
        /// Its element type.
        found: String,
    },
    /// A tensor with NaN or infinite entries.
    #[error("tensor `{name}` has non-finite entries")]
    NonFinite {
        /// The tensor's name.
        name: String,
    },
}
