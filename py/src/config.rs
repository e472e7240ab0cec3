//! The environments' keyword arguments, declared once: their names, how each is read from
//! Python, and their defaults, which are [`WorldConfig::default`]'s.
//!
//! Arguments arrive as arbitrary Python objects and are validated here, so that a wrong type or
//! an out-of-range number raises `InvalidConfigError`/`UnknownNameError` rather than a bare
//! `TypeError` or `OverflowError`. Nothing is clamped: a value that does not fit is rejected.
//! The Python package reads the defaults from `ENV_DEFAULTS` and builds the environments'
//! signatures and documentation from them.

use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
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
    const ALL: [Obs; 3] = [Obs::Distance, Obs::Image, Obs::Both];

    fn name(self) -> &'static str {
        match self {
            Obs::Distance => "distance",
            Obs::Image => "image",
            Obs::Both => "both",
        }
    }

    fn parse(obs: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = obs.extract::<&str>().ok();
        Self::ALL
            .into_iter()
            .find(|mode| Some(mode.name()) == text)
            .ok_or_else(|| {
                error(
                    Kind::InvalidConfig,
                    format!(
                        "obs must be one of 'distance', 'image', 'both'; got {}",
                        repr(obs)
                    ),
                )
            })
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

impl Default for Encoding {
    fn default() -> Self {
        Self {
            // The linear learners' sensor (§9); the image is for the deep learners.
            obs: Obs::Distance,
            // Bytes, the Atari/SB3 convention; the thesis' byte / 255 is opt-in.
            normalize_image: false,
        }
    }
}

/// Everything an environment's keyword arguments set.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct EnvSpec {
    /// The world.
    pub world: WorldConfig,
    /// Its observations.
    pub encoding: Encoding,
}

/// One keyword argument: how it is read into a spec, and how a spec's value looks in Python.
struct Argument {
    name: &'static str,
    set: fn(&mut EnvSpec, &Bound<'_, PyAny>) -> PyResult<()>,
    get: for<'py> fn(&EnvSpec, Python<'py>) -> PyResult<Bound<'py, PyAny>>,
}

/// The keyword arguments of every environment (the scenario is the environment's own).
const ARGUMENTS: [Argument; 7] = [
    Argument {
        name: "frame",
        set: |spec, value| {
            spec.world.frame = name::<Frame>("frame", value)?;
            Ok(())
        },
        get: |spec, py| spec.world.frame.name().into_bound_py_any(py),
    },
    Argument {
        name: "obs",
        set: |spec, value| {
            spec.encoding.obs = Obs::parse(value)?;
            Ok(())
        },
        get: |spec, py| spec.encoding.obs.name().into_bound_py_any(py),
    },
    Argument {
        name: "goal_reward",
        set: |spec, value| {
            spec.world.goal_reward = real32("goal_reward", value)?;
            Ok(())
        },
        get: |spec, py| f64::from(spec.world.goal_reward).into_bound_py_any(py),
    },
    Argument {
        name: "contact_reward",
        set: |spec, value| {
            spec.world.contact_reward = flag("contact_reward", value)?;
            Ok(())
        },
        get: |spec, py| spec.world.contact_reward.into_bound_py_any(py),
    },
    Argument {
        name: "action_noise",
        set: |spec, value| {
            spec.world.action_noise = number("action_noise", value)?;
            Ok(())
        },
        get: |spec, py| spec.world.action_noise.into_bound_py_any(py),
    },
    Argument {
        name: "max_steps",
        set: |spec, value| {
            spec.world.max_steps = count("max_steps", value, u32::MAX.into())? as u32;
            Ok(())
        },
        get: |spec, py| spec.world.max_steps.into_bound_py_any(py),
    },
    Argument {
        name: "normalize_image",
        set: |spec, value| {
            spec.encoding.normalize_image = flag("normalize_image", value)?;
            Ok(())
        },
        get: |spec, py| spec.encoding.normalize_image.into_bound_py_any(py),
    },
];

impl EnvSpec {
    /// The spec of `scenario` with the given keyword arguments, the others at their defaults.
    pub(crate) fn parse(
        scenario: &Bound<'_, PyAny>,
        arguments: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut spec = Self::default();
        spec.world.scenario = name::<Scenario>("scenario", scenario)?;
        for (key, value) in arguments.into_iter().flatten() {
            let argument = ARGUMENTS
                .iter()
                .find(|a| key.extract::<&str>().is_ok_and(|key| key == a.name))
                .ok_or_else(|| {
                    let names: Vec<_> = ARGUMENTS.iter().map(|a| a.name).collect();
                    error(
                        Kind::InvalidConfig,
                        format!(
                            "unknown argument {}; the arguments are {}",
                            repr(&key),
                            names.join(", ")
                        ),
                    )
                })?;
            (argument.set)(&mut spec, &value)?;
        }
        spec.world.validate().map_err(from_world)?;
        Ok(spec)
    }

    /// The keyword arguments that give this spec, as a dict.
    pub(crate) fn arguments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for argument in &ARGUMENTS {
            dict.set_item(argument.name, (argument.get)(self, py)?)?;
        }
        Ok(dict)
    }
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

pub(crate) fn number(what: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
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

/// A real that fits in an `f32`: f64 → f32 rounds, and a finite value beyond f32's range
/// (which would become infinite) is rejected.
fn real32(what: &str, value: &Bound<'_, PyAny>) -> PyResult<f32> {
    let wide = number(what, value)?;
    let narrow = wide as f32;
    if wide.is_finite() && !narrow.is_finite() {
        return Err(error(
            Kind::InvalidConfig,
            format!("{what} {wide} does not fit in a 32-bit float"),
        ));
    }
    Ok(narrow)
}

/// An integer in `[1, max]` (not a bool).
pub(crate) fn count(what: &str, value: &Bound<'_, PyAny>, max: u64) -> PyResult<u64> {
    let n = if value.is_instance_of::<PyBool>() {
        None
    } else {
        value
            .extract::<u64>()
            .ok()
            .filter(|n| (1..=max).contains(n))
    };
    n.ok_or_else(|| {
        error(
            Kind::InvalidConfig,
            format!(
                "{what} must be an integer in [1, {max}], got {}",
                repr(value)
            ),
        )
    })
}

/// A whole number in `[0, u64::MAX]` (not a bool): a count that may be 0, or a seed.
pub(crate) fn whole(what: &str, value: &Bound<'_, PyAny>) -> PyResult<u64> {
    let n = if value.is_instance_of::<PyBool>() {
        None
    } else {
        value.extract::<u64>().ok()
    };
    n.ok_or_else(|| {
        error(
            Kind::InvalidConfig,
            format!(
                "{what} must be a whole number (0 or more), got {}",
                repr(value)
            ),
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
