//! The JSON card beside a policy's weights: what network it is and which world it acts in.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use serde_json::Value;
use world2d::{DISTANCE_DIM, Frame, NoiseActions, Scenario, WorldConfig};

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
}

impl Architecture {
    const ALL: [Architecture; 1] = [Architecture::Dqn];

    /// The card's name of the architecture.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Architecture::Dqn => "dqn",
        }
    }
}

/// The observation a policy was trained on, as its card states it.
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

/// The card as written in JSON.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCard {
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

/// A checked card: a known architecture on the world's observation, in a valid world whose
/// action space has the policy's number of actions.
#[derive(Clone, Debug, PartialEq)]
pub struct Card {
    /// The network.
    pub architecture: Architecture,
    /// The world it was trained in (scenario, frame and every environment argument).
    pub world: WorldConfig,
    /// Widths of the hidden layers.
    pub hidden: Vec<usize>,
    /// Number of Q-values, one per action.
    pub n_actions: usize,
    /// The actions' names, in index order.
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

    /// Checks the card `text`, read from `path` (named in the errors).
    fn parse(text: &str, path: &Path) -> Result<Self, PolicyError> {
        let malformed = |message: String| PolicyError::Card {
            path: path.to_owned(),
            message,
        };
        let raw: RawCard = serde_json::from_str(text).map_err(|e| malformed(e.to_string()))?;
        if raw.format != FORMAT {
            return Err(malformed(format!(
                "format is `{}`, expected `{FORMAT}`",
                raw.format
            )));
        }
        if raw.version != VERSION {
            return Err(malformed(format!(
                "version {} is not supported (this runtime reads version {VERSION})",
                raw.version
            )));
        }
        let architecture = Architecture::ALL
            .into_iter()
            .find(|a| a.name() == raw.architecture)
            .ok_or_else(|| PolicyError::Architecture {
                found: raw.architecture.clone(),
            })?;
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
        let world = world_config(&raw)?;
        if raw.actions.len() != raw.n_actions || world.n_actions() != raw.n_actions {
            return Err(PolicyError::Actions {
                n_actions: raw.n_actions,
                names: raw.actions.len(),
                world: world.n_actions(),
            });
        }
        Ok(Self {
            architecture,
            world,
            hidden: raw.hidden,
            n_actions: raw.n_actions,
            actions: raw.actions,
        })
    }
}

/// The world of a card: its scenario and frame, and the environment arguments (the Python
/// environments' keyword arguments) on top of the world's defaults.
fn world_config(raw: &RawCard) -> Result<WorldConfig, PolicyError> {
    let env_error = |message: String| PolicyError::Env { message };
    let mut world = WorldConfig {
        scenario: raw.scenario.parse::<Scenario>()?,
        frame: raw.frame.parse::<Frame>()?,
        ..WorldConfig::default()
    };
    for (name, value) in &raw.env {
        let wrong = || env_error(format!("`{name}` has the wrong type: {value}"));
        match name.as_str() {
            "frame" => {
                if value.as_str() != Some(raw.frame.as_str()) {
                    return Err(env_error(format!(
                        "`frame` is {value}, but the card's frame is `{}`",
                        raw.frame
                    )));
                }
            }
            "obs" => {
                if value.as_str() != Some("distance") {
                    return Err(env_error(format!(
                        "`obs` is {value}; the policy reads the distance observation"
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
            // Only changes the image observation, which the policy does not read.
            "normalize_image" => {
                value.as_bool().ok_or_else(wrong)?;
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
        assert_eq!(card.hidden, [8, 4]);
    }

    #[test]
    fn bad_cards_are_typed_errors() {
        let err = card(|c| c["architecture"] = "raa3c".into()).unwrap_err();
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
