//! Keyword arguments to [`WorldConfig`], and what an observation contains.
//!
//! Arguments arrive as arbitrary Python objects and are validated here, so that a wrong type or
//! an out-of-range number raises `InvalidConfigError`/`UnknownNameError` rather than a bare
//! `TypeError` or `OverflowError`. Nothing is clamped: a value that does not fit is rejected.

use pyo3::prelude::*;
use pyo3::types::PyBool;
use world2d::{Frame, Scenario, WorldConfig};

use crate::errors::{Kind, error, from_world};

/// What an observation holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) enum Obs {
    /// The 11-dimensional distance vector.
    Distance,
    /// The 84 × 84 × 1 agent image.
    Image,
    /// Both, as a dict `{"distance", "image"}`.
    Both,
}

impl Obs {
    pub(crate) fn parse(obs: &Bound<'_, PyAny>) -> PyResult<Self> {
        match obs.extract::<&str>().ok() {
            Some("distance") => Ok(Obs::Distance),
            Some("image") => Ok(Obs::Image),
            Some("both") => Ok(Obs::Both),
            _ => Err(error(
                Kind::InvalidConfig,
                format!(
                    "obs must be one of 'distance', 'image', 'both'; got {}",
                    repr(obs)
                ),
            )),
        }
    }

    pub(crate) fn has_image(self) -> bool {
        self != Obs::Distance
    }
}

/// How observations are encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Encoding {
    /// Which sensors.
    pub obs: Obs,
    /// Images as `float32` in [0, 1] (byte / 255) instead of `uint8`.
    pub normalize_image: bool,
}

pub(crate) fn repr(obj: &Bound<'_, PyAny>) -> String {
    let text = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unprintable>".into());
    if text.chars().count() > 80 {
        format!("{}…", text.chars().take(80).collect::<String>())
    } else {
        text
    }
}

fn name<T: std::str::FromStr<Err = world2d::Error>>(
    what: &str,
    value: &Bound<'_, PyAny>,
) -> PyResult<T> {
    let text: &str = value.extract().map_err(|_| {
        error(
            Kind::UnknownName,
            format!("{what} must be a string, got {}", repr(value)),
        )
    })?;
    text.parse().map_err(from_world)
}

fn number(what: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    if value.is_instance_of::<PyBool>() {
        return Err(error(
            Kind::InvalidConfig,
            format!("{what} must be a number, got a bool"),
        ));
    }
    value.extract::<f64>().map_err(|_| {
        error(
            Kind::InvalidConfig,
            format!("{what} must be a real number, got {}", repr(value)),
        )
    })
}

pub(crate) fn flag(what: &str, value: &Bound<'_, PyAny>) -> PyResult<bool> {
    value.extract::<bool>().map_err(|_| {
        error(
            Kind::InvalidConfig,
            format!("{what} must be a bool, got {}", repr(value)),
        )
    })
}

/// Converts the keyword arguments shared by the single and the vector environment.
pub(crate) fn world_config(
    scenario: &Bound<'_, PyAny>,
    frame: &Bound<'_, PyAny>,
    goal_reward: &Bound<'_, PyAny>,
    contact_reward: &Bound<'_, PyAny>,
    action_noise: &Bound<'_, PyAny>,
    max_steps: &Bound<'_, PyAny>,
) -> PyResult<WorldConfig> {
    let goal = number("goal_reward", goal_reward)?;
    // f64 → f32 rounds; a value beyond f32's range becomes infinite and is rejected below.
    let goal_reward = goal as f32;
    if goal.is_finite() && !goal_reward.is_finite() {
        return Err(error(
            Kind::InvalidConfig,
            format!("goal_reward {goal} does not fit in a 32-bit float"),
        ));
    }
    let max_steps = if max_steps.is_instance_of::<PyBool>() {
        None
    } else {
        max_steps.extract::<u32>().ok()
    }
    .ok_or_else(|| {
        error(
            Kind::InvalidConfig,
            format!(
                "max_steps must be an integer in [1, 2**32 - 1], got {}",
                repr(max_steps)
            ),
        )
    })?;
    let config = WorldConfig {
        scenario: name::<Scenario>("scenario", scenario)?,
        frame: name::<Frame>("frame", frame)?,
        goal_reward,
        contact_reward: flag("contact_reward", contact_reward)?,
        action_noise: number("action_noise", action_noise)?,
        max_steps,
        ..WorldConfig::default()
    };
    config.validate().map_err(from_world)?;
    Ok(config)
}
