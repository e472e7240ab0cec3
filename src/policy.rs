//! Linear policies a user keeps: the weights of a trained Q(λ) learner and a card that says
//! how to run them, saved as a directory of two files.
//!
//! - `weights.npy`: float32, shape (actions, features per action), one row per action, the
//!   Q-function's weights (`numpy.load` reads it);
//! - `policy.json`: the card, `{"format": "scaffolding-policy", "version": 1, "architecture":
//!   "linear", "features", "frame", "params", "env", "use_action_mask", "weights",
//!   "weights_shape", "weights_xxh3", "run", "steps", "final_reward", "final_success",
//!   "command"}`: the feature map, the learning parameters, the world it was trained in, and
//!   which run of the job the weights are (the one with the best last evaluation).
//!
//! Each file is written atomically, the weights first and the card last; the card holds the
//! digest of the weights it belongs to, so a card never describes other weights than those
//! beside it. The policy acts greedily on s_dist (ties broken at random) among the valid
//! actions A(s) when it was trained with them.

use std::path::Path;

use npyz::WriterBuilder;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::atomic;
use crate::linear::TrainReport;
use crate::linear_rl::{self, Agent, FeatureConfig, Params};
use crate::world2d::{self, World, WorldConfig};

/// The card's `format`.
pub const FORMAT: &str = "scaffolding-policy";
/// The card's `version`.
pub const VERSION: u32 = 1;
/// The card's file name inside a policy directory.
pub const CARD_FILE: &str = "policy.json";
/// The weights' file name inside a policy directory.
pub const WEIGHTS_FILE: &str = "weights.npy";

/// Errors saving or loading a policy.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A file is not a policy of this format.
    #[error("{path}: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The report holds no run to take the weights from.
    #[error("the job has no run to save")]
    NoRun,
    /// The learner rejected the card's features, parameters or weights.
    #[error(transparent)]
    Learner(#[from] linear_rl::Error),
    /// The world rejected the card's configuration or failed.
    #[error(transparent)]
    World(#[from] world2d::Error),
}

/// The card of a saved policy (`policy.json`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PolicyCard {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// Always `linear`.
    pub architecture: String,
    /// The feature map φ(s) over s_dist.
    pub features: FeatureConfig,
    /// The frame (action set) the actions refer to.
    pub frame: String,
    /// The learning parameters of the run.
    pub params: Params,
    /// The world it was trained in (scenario, frame, rewards, noise, step limit).
    pub env: WorldConfig,
    /// Whether it chooses among the valid actions A(s) only.
    pub use_action_mask: bool,
    /// The weights' file name, beside the card.
    pub weights: String,
    /// (actions, features per action).
    pub weights_shape: [usize; 2],
    /// XXH3-64 of the weights' little-endian bytes, in hex.
    pub weights_xxh3: String,
    /// The run of the job the weights come from.
    pub run: usize,
    /// Its learning steps.
    pub steps: u64,
    /// Its ⟨R⟩ at the last evaluation point.
    pub final_reward: f64,
    /// Its success rate at the last evaluation point.
    pub final_success: f64,
    /// The command that trained it.
    pub command: String,
}

/// A saved linear policy, ready to act.
#[derive(Clone, Debug)]
pub struct LinearPolicy {
    card: PolicyCard,
    agent: Agent,
}

fn digest(weights: &[f32]) -> String {
    let bytes: Vec<u8> = weights.iter().flat_map(|w| w.to_le_bytes()).collect();
    format!("{:016x}", xxhash_rust::xxh3::xxh3_64(&bytes))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> PolicyError + '_ {
    move |source| PolicyError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Saves the run of `report` with the best ⟨R⟩ at its last evaluation point into `dir`
/// (created if missing), trained in `env` with `features`; returns the card.
pub fn save(
    dir: &Path,
    report: &TrainReport,
    env: WorldConfig,
    features: &FeatureConfig,
    command: &str,
) -> Result<PolicyCard, PolicyError> {
    let last = |r: &linear_rl::RunResult| r.reward.last().copied().unwrap_or(f64::NEG_INFINITY);
    let (run, best) = report
        .runs
        .iter()
        .enumerate()
        .max_by(|(_, a), (_, b)| last(a).total_cmp(&last(b)))
        .ok_or(PolicyError::NoRun)?;
    let shape = [env.n_actions(), report.features_per_action];
    let card = PolicyCard {
        format: FORMAT.into(),
        version: VERSION,
        architecture: "linear".into(),
        features: features.clone(),
        frame: env.frame.name().into(),
        params: report.params,
        env,
        use_action_mask: report.use_action_mask,
        weights: WEIGHTS_FILE.into(),
        weights_shape: shape,
        weights_xxh3: digest(&best.weights),
        run,
        steps: report.protocol.steps,
        final_reward: last(best),
        final_success: best.success.last().copied().unwrap_or(0.0),
        command: command.into(),
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let weights_path = dir.join(WEIGHTS_FILE);
    atomic::write_with(&weights_path, |out| {
        let mut npy = npyz::WriteOptions::<f32>::new()
            .default_dtype()
            .shape(&[shape[0] as u64, shape[1] as u64])
            .writer(out)
            .begin_nd()?;
        npy.extend(best.weights.iter().copied())?;
        npy.finish()
    })
    .map_err(io(&weights_path))?;
    let card_path = dir.join(CARD_FILE);
    let text = serde_json::to_string_pretty(&card).expect("a card serialises") + "\n";
    atomic::write(&card_path, text.as_bytes()).map_err(io(&card_path))?;
    Ok(card)
}

impl LinearPolicy {
    /// Loads the policy saved in `dir`, checking the card's format and the weights' shape
    /// and digest.
    pub fn load(dir: &Path) -> Result<Self, PolicyError> {
        let card_path = dir.join(CARD_FILE);
        let invalid = |path: &Path, reason: String| PolicyError::Invalid {
            path: path.display().to_string(),
            reason,
        };
        let text = std::fs::read_to_string(&card_path).map_err(io(&card_path))?;
        let card: PolicyCard = serde_json::from_str(&text)
            .map_err(|e| invalid(&card_path, format!("not a policy card: {e}")))?;
        if card.format != FORMAT || card.version != VERSION || card.architecture != "linear" {
            return Err(invalid(
                &card_path,
                format!(
                    "a {} version {} {} policy; expected {FORMAT} version {VERSION}, linear",
                    card.format, card.version, card.architecture
                ),
            ));
        }
        card.env.validate()?;
        let weights_path = dir.join(&card.weights);
        let file = std::fs::File::open(&weights_path).map_err(io(&weights_path))?;
        let npy = npyz::NpyFile::new(std::io::BufReader::new(file)).map_err(io(&weights_path))?;
        let shape: Vec<u64> = npy.shape().to_vec();
        let expected = card.weights_shape.map(|n| n as u64);
        if shape != expected {
            return Err(invalid(
                &weights_path,
                format!("shape {shape:?}, the card says {expected:?}"),
            ));
        }
        let weights: Vec<f32> = npy
            .into_vec()
            .map_err(|e| invalid(&weights_path, format!("not float32 weights: {e}")))?;
        if digest(&weights) != card.weights_xxh3 {
            return Err(invalid(
                &weights_path,
                "not the weights the card describes (digest differs)".into(),
            ));
        }
        let n_actions = card.env.n_actions();
        if n_actions != card.weights_shape[0] {
            return Err(invalid(
                &card_path,
                format!(
                    "{} weight rows for {n_actions} actions",
                    card.weights_shape[0]
                ),
            ));
        }
        let agent = Agent::with_weights(n_actions, &card.features, card.params, weights, 0)?;
        Ok(Self { card, agent })
    }

    /// The card.
    #[must_use]
    pub fn card(&self) -> &PolicyCard {
        &self.card
    }

    /// The greedy action in `world`'s current state (ties broken with `rng`).
    pub fn act<R: Rng + ?Sized>(
        &mut self,
        world: &World,
        rng: &mut R,
    ) -> Result<usize, PolicyError> {
        let mask = if self.card.use_action_mask {
            world.action_mask()[..self.card.weights_shape[0]].to_vec()
        } else {
            vec![true; self.card.weights_shape[0]]
        };
        Ok(self.agent.greedy_action(&world.distances(), &mask, rng)?)
    }
}
