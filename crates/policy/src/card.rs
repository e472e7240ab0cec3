//! The JSON card beside a policy's weights: what network it is and which world it acts in.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use serde_json::Value;
use world2d::{AGENT_SIZE, DISTANCE_DIM, Frame, NoiseActions, Scenario, WorldConfig};

use crate::error::PolicyError;

/// The value of the card's `format` field.
pub const FORMAT: &str = "scaffolding-policy";
/// The card version this runtime reads.
pub const VERSION: u32 = 1;

/// The continuous part of the distance observation: the six distances of eq. 8.1.
pub const CONTINUOUS: usize = 6;
/// The one-hot part: the selected location (home, target, M1, M2, M3).
pub const ONE_HOT: usize = DISTANCE_DIM - CONTINUOUS;

/// The networks this runtime can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Architecture {
    /// The DQN of Fig. 8.8 on the distance observation.
    Dqn,
    /// The RAA3C of §5.1 (Fig. 5.1) on the agent image, through glimpses.
    Raa3c,
}

impl Architecture {
    const ALL: [Architecture; 2] = [Architecture::Dqn, Architecture::Raa3c];

    /// The card's name of the architecture.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Architecture::Dqn => "dqn",
            Architecture::Raa3c => "raa3c",
        }
    }
}

/// The observation a DQN policy was trained on, as its card states it.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observation {
    /// `distance` (the 11-vector s_dist) for the DQN.
    pub kind: String,
    /// Length of the vector.
    pub size: usize,
    /// Its leading continuous entries.
    pub continuous: usize,
    /// Its trailing one-hot entries.
    pub one_hot: usize,
}

impl Observation {
    /// The world's distance observation (eq. 8.1).
    #[must_use]
    pub fn distance() -> Self {
        Self {
            kind: "distance".into(),
            size: DISTANCE_DIM,
            continuous: CONTINUOUS,
            one_hot: ONE_HOT,
        }
    }
}

/// The image observation an RAA3C card states: `[84, 84, 1]` float32 in [0, 1] (byte / 255).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ImageObservation {
    shape: Vec<usize>,
    dtype: String,
    range: [f64; 2],
}

/// The DQN's card as written in JSON.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDqnCard {
    format: String,
    version: u32,
    architecture: String,
    scenario: String,
    frame: String,
    env: BTreeMap<String, Value>,
    observation: Observation,
    hidden: Vec<usize>,
    n_actions: usize,
    actions: Vec<String>,
}

/// The RAA3C's `env`: the Gymnasium id, the scenario and the environment's arguments.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRaa3cEnv {
    #[allow(
        dead_code,
        reason = "the id names the Python environment; the scenario is read"
    )]
    id: String,
    scenario: String,
    arguments: BTreeMap<String, Value>,
}

/// The RAA3C's card as written in JSON (`scaffolding.agents.raa3c.card`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRaa3cCard {
    format: String,
    version: u32,
    architecture: String,
    env: RawRaa3cEnv,
    frame: String,
    observation: ImageObservation,
    n_actions: usize,
    #[serde(default)]
    actions: Vec<String>,
    glimpses: usize,
    glimpse_size: usize,
    coarse_factor: usize,
    eta: f64,
    context_size: usize,
    context_init: usize,
    random_locations: bool,
    sigma_min: f64,
    first_glimpse: String,
    location_distribution: String,
    glimpse_units: [usize; 2],
    lstm_units: [usize; 3],
    location_units: usize,
    tensors: BTreeMap<String, Vec<i64>>,
}

/// The RAA3C's hyper-parameters, as its card states them: what rebuilds the network.
#[derive(Clone, Debug, PartialEq)]
pub struct Raa3cShape {
    /// Glimpses S per environment step (the first at a uniformly random location).
    pub glimpses: usize,
    /// Side k of the fine patch (the thesis' 10).
    pub glimpse_size: usize,
    /// The coarse patch covers `coarse_factor`·k pixels, averaged down to k × k (2).
    pub coarse_factor: usize,
    /// Range factor η of the glimpse centres (§5.1).
    pub eta: f64,
    /// Side of the context image (0: no context network).
    pub context_size: usize,
    /// The LSTM (1, 2 or 3) whose initial state the context network sets.
    pub context_init: usize,
    /// Every glimpse at a uniformly random location (π_rloc of Tab. 11.1).
    pub random_locations: bool,
    /// Added to the softplus of σ.
    pub sigma_min: f64,
    /// Widths of the glimpse network: the patch and location layers, the two merged layers.
    pub glimpse_units: [usize; 2],
    /// Units of the three LSTM cells.
    pub lstm_units: [usize; 3],
    /// Width of the location network's hidden layer.
    pub location_units: usize,
    /// Every tensor's shape as the card lists it.
    pub tensors: BTreeMap<String, Vec<i64>>,
}

/// What network a card describes, with its hyper-parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum Network {
    /// The DQN: widths of its hidden layers.
    Dqn {
        /// Widths of the hidden layers.
        hidden: Vec<usize>,
    },
    /// The RAA3C.
    Raa3c(Raa3cShape),
}

/// A checked card: a known architecture on the world's observation, in a valid world whose
/// action space has the policy's number of actions.
#[derive(Clone, Debug, PartialEq)]
pub struct Card {
    /// The network.
    pub architecture: Architecture,
    /// The world it was trained in (scenario, frame and every environment argument).
    pub world: WorldConfig,
    /// The network's hyper-parameters.
    pub network: Network,
    /// Number of actions (Q-values, or the policy's logits).
    pub n_actions: usize,
    /// The actions' names, in index order (empty where the card lists none: the RAA3C's).
    pub actions: Vec<String>,
}

impl Card {
    /// Reads and checks the card at `path`.
    pub fn read(path: &Path) -> Result<Self, PolicyError> {
        let text = std::fs::read_to_string(path).map_err(|source| PolicyError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// The DQN's hidden layer widths (empty for another network).
    #[must_use]
    pub fn hidden(&self) -> &[usize] {
        match &self.network {
            Network::Dqn { hidden } => hidden,
            Network::Raa3c(_) => &[],
        }
    }

    /// Checks the card `text`, read from `path` (named in the errors).
    fn parse(text: &str, path: &Path) -> Result<Self, PolicyError> {
        let malformed = |message: String| PolicyError::Card {
            path: path.to_owned(),
            message,
        };
        let value: Value = serde_json::from_str(text).map_err(|e| malformed(e.to_string()))?;
        let field = |name: &str| value.get(name).cloned().unwrap_or(Value::Null);
        if field("format").as_str() != Some(FORMAT) {
            return Err(malformed(format!(
                "format is {}, expected `{FORMAT}`",
                field("format")
            )));
        }
        if field("version").as_u64() != Some(u64::from(VERSION)) {
            return Err(malformed(format!(
                "version {} is not supported (this runtime reads version {VERSION})",
                field("version")
            )));
        }
        let name = field("architecture");
        let architecture = Architecture::ALL
            .into_iter()
            .find(|a| Some(a.name()) == name.as_str())
            .ok_or_else(|| PolicyError::Architecture {
                found: name
                    .as_str()
                    .map_or_else(|| name.to_string(), str::to_owned),
            })?;
        match architecture {
            Architecture::Dqn => {
                let raw: RawDqnCard =
                    serde_json::from_value(value).map_err(|e| malformed(e.to_string()))?;
                Self::dqn(raw, &malformed)
            }
            Architecture::Raa3c => {
                let raw: RawRaa3cCard =
                    serde_json::from_value(value).map_err(|e| malformed(e.to_string()))?;
                Self::raa3c(raw, &malformed)
            }
        }
    }

    fn dqn(
        raw: RawDqnCard,
        malformed: &dyn Fn(String) -> PolicyError,
    ) -> Result<Self, PolicyError> {
        debug_assert_eq!((raw.format.as_str(), raw.version), (FORMAT, VERSION));
        debug_assert_eq!(raw.architecture, "dqn");
        let expected = Observation::distance();
        if raw.observation != expected {
            return Err(PolicyError::Observation {
                found: raw.observation,
                expected,
            });
        }
        if raw.hidden.is_empty() || raw.hidden.contains(&0) {
            return Err(malformed(format!(
                "hidden must list positive layer widths, got {:?}",
                raw.hidden
            )));
        }
        let world = world_config(&raw.scenario, &raw.frame, &raw.env, "distance")?;
        check_actions(raw.n_actions, &raw.actions, &world)?;
        Ok(Self {
            architecture: Architecture::Dqn,
            world,
            network: Network::Dqn { hidden: raw.hidden },
            n_actions: raw.n_actions,
            actions: raw.actions,
        })
    }

    fn raa3c(
        raw: RawRaa3cCard,
        malformed: &dyn Fn(String) -> PolicyError,
    ) -> Result<Self, PolicyError> {
        debug_assert_eq!((raw.format.as_str(), raw.version), (FORMAT, VERSION));
        debug_assert_eq!(raw.architecture, "raa3c");
        let image = &raw.observation;
        if image.shape != [AGENT_SIZE, AGENT_SIZE, 1]
            || image.dtype != "float32"
            || image.range != [0.0, 1.0]
        {
            return Err(PolicyError::ImageObservation {
                found: format!(
                    "shape {:?}, {}, range {:?}",
                    image.shape, image.dtype, image.range
                ),
            });
        }
        let positive = [
            ("glimpses", raw.glimpses),
            ("glimpse_size", raw.glimpse_size),
            ("coarse_factor", raw.coarse_factor),
            ("location_units", raw.location_units),
        ];
        let widths = raw.glimpse_units.iter().chain(&raw.lstm_units);
        if let Some((name, _)) = positive.iter().find(|(_, v)| *v == 0) {
            return Err(malformed(format!("`{name}` must be at least 1")));
        }
        if widths.clone().any(|&w| w == 0) {
            return Err(malformed(
                "`glimpse_units` and `lstm_units` must be positive".into(),
            ));
        }
        if !(raw.eta > 0.0 && raw.eta <= 1.0) {
            return Err(malformed(format!(
                "`eta` must lie in (0, 1], got {}",
                raw.eta
            )));
        }
        if !(raw.sigma_min.is_finite() && raw.sigma_min >= 0.0) {
            return Err(malformed(format!(
                "`sigma_min` must be finite and ≥ 0, got {}",
                raw.sigma_min
            )));
        }
        if raw.context_size > AGENT_SIZE || !(1..=3).contains(&raw.context_init) {
            return Err(malformed(format!(
                "`context_size` must lie in [0, {AGENT_SIZE}] and `context_init` in 1–3, got {} and {}",
                raw.context_size, raw.context_init
            )));
        }
        if raw.first_glimpse != "uniform" {
            return Err(malformed(format!(
                "`first_glimpse` is `{}`; this runtime places the first glimpse uniformly",
                raw.first_glimpse
            )));
        }
        if raw.location_distribution != LOCATION_DISTRIBUTION {
            return Err(malformed(format!(
                "`location_distribution` is `{}`; this runtime draws from the `{LOCATION_DISTRIBUTION}`",
                raw.location_distribution
            )));
        }
        let world = world_config(&raw.env.scenario, &raw.frame, &raw.env.arguments, "image")?;
        if !raw.actions.is_empty() {
            check_actions(raw.n_actions, &raw.actions, &world)?;
        } else if world.n_actions() != raw.n_actions {
            return Err(PolicyError::Actions {
                n_actions: raw.n_actions,
                names: raw.n_actions,
                world: world.n_actions(),
            });
        }
        Ok(Self {
            architecture: Architecture::Raa3c,
            world,
            network: Network::Raa3c(Raa3cShape {
                glimpses: raw.glimpses,
                glimpse_size: raw.glimpse_size,
                coarse_factor: raw.coarse_factor,
                eta: raw.eta,
                context_size: raw.context_size,
                context_init: raw.context_init,
                random_locations: raw.random_locations,
                sigma_min: raw.sigma_min,
                glimpse_units: raw.glimpse_units,
                lstm_units: raw.lstm_units,
                location_units: raw.location_units,
                tensors: raw.tensors,
            }),
            n_actions: raw.n_actions,
            actions: raw.actions,
        })
    }
}

/// The RAA3C card's `location_distribution`: the Gaussian restricted to [-1, 1]².
pub const LOCATION_DISTRIBUTION: &str = "normal truncated to [-1, 1]";

fn check_actions(
    n_actions: usize,
    names: &[String],
    world: &WorldConfig,
) -> Result<(), PolicyError> {
    if names.len() != n_actions || world.n_actions() != n_actions {
        return Err(PolicyError::Actions {
            n_actions,
            names: names.len(),
            world: world.n_actions(),
        });
    }
    Ok(())
}

/// The world of a card: its scenario and frame, and the environment arguments (the Python
/// environments' keyword arguments) on top of the world's defaults. `obs` is the observation
/// the network reads (`distance` or `image`).
fn world_config(
    scenario: &str,
    frame: &str,
    env: &BTreeMap<String, Value>,
    obs: &str,
) -> Result<WorldConfig, PolicyError> {
    let env_error = |message: String| PolicyError::Env { message };
    let mut world = WorldConfig {
        scenario: scenario.parse::<Scenario>()?,
        frame: frame.parse::<Frame>()?,
        ..WorldConfig::default()
    };
    for (name, value) in env {
        let wrong = || env_error(format!("`{name}` has the wrong type: {value}"));
        match name.as_str() {
            "frame" => {
                if value.as_str() != Some(frame) {
                    return Err(env_error(format!(
                        "`frame` is {value}, but the card's frame is `{frame}`"
                    )));
                }
            }
            "obs" => {
                if value.as_str() != Some(obs) {
                    return Err(env_error(format!(
                        "`obs` is {value}; the policy reads the {obs} observation"
                    )));
                }
            }
            "goal_reward" => world.goal_reward = value.as_f64().ok_or_else(wrong)? as f32,
            "contact_reward" => world.contact_reward = value.as_bool().ok_or_else(wrong)?,
            "action_noise" => world.action_noise = value.as_f64().ok_or_else(wrong)?,
            "max_steps" => {
                world.max_steps = value
                    .as_u64()
                    .and_then(|v| u32::try_from(v).ok())
                    .ok_or_else(wrong)?;
            }
            "noise_actions" => {
                world.noise_actions = value.as_str().ok_or_else(wrong)?.parse::<NoiseActions>()?;
            }
            "outside_max" => world.outside_max = value.as_f64().ok_or_else(wrong)? as f32,
            "normalize_image" => {
                let normalized = value.as_bool().ok_or_else(wrong)?;
                // The image network reads byte / 255; the distance network no image at all.
                if obs == "image" && !normalized {
                    return Err(env_error(
                        "`normalize_image` is false; the network reads the image as byte / 255"
                            .into(),
                    ));
                }
            }
            _ => return Err(env_error(format!("unknown environment argument `{name}`"))),
        }
    }
    world.validate()?;
    Ok(world)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn card(edit: impl FnOnce(&mut Value)) -> Result<Card, PolicyError> {
        let mut value = serde_json::json!({
            "format": "scaffolding-policy", "version": 1, "architecture": "dqn",
            "scenario": "extension-of-reach", "frame": "target-tool-goal",
            "env": {"action_noise": 0.0, "max_steps": 50, "obs": "distance"},
            "observation": {"kind": "distance", "size": 11, "continuous": 6, "one_hot": 5},
            "hidden": [8, 4], "n_actions": 11,
            "actions": ["a0", "a1", "a2", "a3", "a4", "a5", "a6", "a7", "a8", "a9", "a10"],
        });
        edit(&mut value);
        Card::parse(&value.to_string(), Path::new("card.json"))
    }

    #[test]
    fn a_valid_card_sets_the_world() {
        let card = card(|_| {}).unwrap();
        assert_eq!(card.architecture, Architecture::Dqn);
        assert_eq!(card.world.frame, Frame::TargetToolGoal);
        assert_eq!(card.world.action_noise, 0.0);
        assert_eq!(card.world.max_steps, 50);
        assert_eq!(card.world.goal_reward, WorldConfig::default().goal_reward);
        assert_eq!(card.hidden(), [8, 4]);
    }

    #[test]
    fn bad_cards_are_typed_errors() {
        let err = card(|c| c["architecture"] = "ppo".into()).unwrap_err();
        assert!(matches!(err, PolicyError::Architecture { .. }), "{err}");
        let err = card(|c| c["observation"]["size"] = 12.into()).unwrap_err();
        assert!(matches!(err, PolicyError::Observation { .. }), "{err}");
        let err = card(|c| c["scenario"] = "tool-centered".into()).unwrap_err();
        assert!(
            matches!(err, PolicyError::Actions { world: 10, .. }),
            "{err}"
        );
        let err = card(|c| c["frame"] = "polar".into()).unwrap_err();
        assert!(matches!(err, PolicyError::World(_)), "{err}");
        let err = card(|c| c["env"]["action_noise"] = 2.0.into()).unwrap_err();
        assert!(matches!(err, PolicyError::World(_)), "{err}");
        let err = card(|c| c["env"]["gravity"] = 1.0.into()).unwrap_err();
        assert!(err.to_string().contains("gravity"), "{err}");
        let err = card(|c| c["env"]["obs"] = "image".into()).unwrap_err();
        assert!(matches!(err, PolicyError::Env { .. }), "{err}");
        let err = card(|c| c["version"] = 2.into()).unwrap_err();
        assert!(matches!(err, PolicyError::Card { .. }), "{err}");
        let err = card(|c| c["hidden"] = serde_json::json!([])).unwrap_err();
        assert!(matches!(err, PolicyError::Card { .. }), "{err}");
        let err = card(|c| {
            c.as_object_mut().unwrap().remove("n_actions");
        })
        .unwrap_err();
        assert!(err.to_string().contains("n_actions"), "{err}");
    }
}
