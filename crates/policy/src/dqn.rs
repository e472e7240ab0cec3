//! The DQN of Fig. 8.8 on the distance observation, defined again with `tch::nn`.
//!
//! The six distances pass through the hidden layers (ReLU after each); the one-hot selected
//! location joins the last hidden layer's output for the linear head, which gives one Q-value
//! per action: `q = head([h(x[:, :6]), x[:, 6:11]])`.

use std::path::Path;

use tch::{Device, Tensor, nn, nn::Module};

use crate::card::{CONTINUOUS, Card, ONE_HOT};
use crate::error::PolicyError;
use crate::weights::{load_checked, share};

/// The DQN with the weights of a policy directory.
#[derive(Debug)]
pub struct Dqn {
    hidden: Vec<nn::Linear>,
    head: nn::Linear,
}

impl Dqn {
    /// The network the card describes, with the weights of the safetensors file `weights`.
    pub fn load(card: &Card, weights: &Path) -> Result<Self, PolicyError> {
        let store = nn::VarStore::new(Device::Cpu);
        let root = store.root();
        let mut width = CONTINUOUS as i64;
        let hidden = card
            .hidden()
            .iter()
            .enumerate()
            .map(|(k, &out)| {
                let layer = nn::linear(&root / "hidden" / k, width, out as i64, Default::default());
                width = out as i64;
                layer
            })
            .collect();
        let head = nn::linear(
            &root / "head",
            width + ONE_HOT as i64,
            card.n_actions as i64,
            Default::default(),
        );
        load_checked(&store, weights, "dqn")?;
        Ok(Self { hidden, head })
    }

    /// Another handle on the same weights (see [`crate::Policy::replica`]).
    pub(crate) fn replica(&self) -> Self {
        Self {
            hidden: self.hidden.iter().map(share).collect(),
            head: share(&self.head),
        }
    }

    /// Q-values `(rows, n_actions)` of observations `(rows, 11)`.
    pub fn forward(&self, observations: &Tensor) -> Tensor {
        let distances = observations.narrow(1, 0, CONTINUOUS as i64);
        let location = observations.narrow(1, CONTINUOUS as i64, ONE_HOT as i64);
        let h = self
            .hidden
            .iter()
            .fold(distances, |h, layer| layer.forward(&h).relu());
        self.head.forward(&Tensor::cat(&[h, location], 1))
    }
}
