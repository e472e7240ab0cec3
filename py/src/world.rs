//! One world behind a Gymnasium single environment.
//!
//! `step` validates the action and returns the complete `(obs, reward, terminated, truncated,
//! info)` tuple built here, so that the Python `Env.step` is one call and the per-step
//! overhead stays a small fraction of the physics.

use std::hint::black_box;
use std::time::Instant;

use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray1};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyType};
use world2d::{AGENT_SIZE, RENDER_SIZE, World};

use crate::config::{Encoding, EnvSpec, Obs, repr};
use crate::errors::{Kind, error, from_world};

/// Version of the pickled state layout; bump when `State` changes.
const STATE_VERSION: u32 = 1;

/// What a pickled world holds (after the version, see [`world2d::state`]).
#[derive(serde::Serialize, serde::Deserialize)]
struct State {
    world: World,
    encoding: Encoding,
}

impl world2d::state::Restore for State {
    fn check(&self) -> Result<(), world2d::Error> {
        self.world.check()
    }
}

/// A single world with its observation encoding.
#[pyclass(name = "World", module = "scaffolding._native")]
pub(crate) struct PyWorld {
    world: World,
    encoding: Encoding,
}

/// An action index from an arbitrary Python object: an `int` or numpy integer (scalar or 0-d
/// array) in `[0, n_actions)`; bools, floats and everything else are rejected.
pub(crate) fn action_index(action: &Bound<'_, PyAny>, n_actions: usize) -> PyResult<usize> {
    let invalid = || {
        error(
            Kind::InvalidAction,
            format!(
                "an action must be an integer in [0, {n_actions}), got {}",
                repr(action)
            ),
        )
    };
    if action.is_instance_of::<PyBool>() {
        return Err(invalid());
    }
    match action.extract::<i64>() {
        Ok(value) if value >= 0 && (value as u64) < n_actions as u64 => Ok(value as usize),
        Ok(value) => Err(from_world(world2d::Error::InvalidAction {
            action: value,
            n_actions,
        })),
        Err(_) => Err(invalid()),
    }
}

/// The six numbers of a task from any sequence of six reals.
pub(crate) fn task_from(task: &Bound<'_, PyAny>) -> PyResult<world2d::Task> {
    let invalid = |why: &str| {
        error(
            Kind::InvalidTask,
            format!(
                "a task is six real numbers (x_target, y_target, phi_target, x_tool, y_tool, \
                 phi_tool); {why}, got {}",
                repr(task)
            ),
        )
    };
    if task.is_instance_of::<pyo3::types::PyString>() {
        return Err(invalid("not a string"));
    }
    let values: Vec<f64> = task
        .extract()
        .map_err(|_| invalid("not a sequence of reals"))?;
    world2d::Task::from_reals(&values).map_err(|e| match e {
        world2d::Error::InvalidTask(why) => invalid(&why),
        e => from_world(e),
    })
}

impl PyWorld {
    fn observation<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self.encoding.obs {
            Obs::Distance => self.distance_array(py).into_any(),
            Obs::Image => self.image(py)?,
            Obs::Both => {
                let obs = PyDict::new(py);
                obs.set_item(intern!(py, "distance"), self.distance_array(py))?;
                obs.set_item(intern!(py, "image"), self.image(py)?)?;
                obs.into_any()
            }
        })
    }

    fn distance_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.world.distances())
    }

    fn image<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let shape = [AGENT_SIZE, AGENT_SIZE, 1];
        let bytes = PyArray3::<u8>::zeros(py, shape, false);
        {
            let mut view = bytes.readwrite();
            let out = view
                .as_slice_mut()
                .map_err(|e| error(Kind::Base, e.to_string()))?;
            self.world.render_agent(out).map_err(from_world)?;
        }
        if !self.encoding.normalize_image {
            return Ok(bytes.into_any());
        }
        let floats = PyArray3::<f32>::zeros(py, shape, false);
        {
            let src = bytes.readonly();
            let mut dst = floats.readwrite();
            let src = src
                .as_slice()
                .map_err(|e| error(Kind::Base, e.to_string()))?;
            let dst = dst
                .as_slice_mut()
                .map_err(|e| error(Kind::Base, e.to_string()))?;
            for (d, s) in dst.iter_mut().zip(src) {
                *d = f32::from(*s) / 255.0;
            }
        }
        Ok(floats.into_any())
    }

    /// The valid actions A(s) as a bool array of `n_actions`.
    fn mask_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let n = self.world.config().n_actions();
        PyArray1::from_slice(py, &self.world.action_mask()[..n])
    }

    /// The valid actions A(s) as `info["action_mask"]`: an int8 array of `n_actions`, the
    /// dtype Gymnasium's `Discrete.sample(mask=...)` takes.
    fn info_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        let n = self.world.config().n_actions();
        PyArray1::from_iter(
            py,
            self.world.action_mask()[..n].iter().map(|&m| i8::from(m)),
        )
    }

    fn task_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.world.current_task().to_array())
    }

    fn reset_result<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let obs = self.observation(py)?;
        let info = PyDict::new(py);
        info.set_item(intern!(py, "task"), self.task_array(py))?;
        info.set_item(intern!(py, "action_mask"), self.info_mask(py))?;
        Ok((obs, info))
    }
}

#[pymethods]
impl PyWorld {
    #[new]
    #[pyo3(signature = (*, scenario, seed, **arguments))]
    fn new(
        scenario: &Bound<'_, PyAny>,
        seed: u64,
        arguments: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let spec = EnvSpec::parse(scenario, arguments)?;
        Ok(Self {
            world: World::new(spec.world, seed).map_err(from_world)?,
            encoding: spec.encoding,
        })
    }

    /// The keyword arguments this world was made with (every one, defaults included).
    #[getter]
    fn arguments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let spec = EnvSpec {
            world: *self.world.config(),
            encoding: self.encoding,
        };
        spec.arguments(py)
    }

    /// Re-seeds the world's random stream (start states and action noise).
    fn reseed(&mut self, seed: u64) {
        self.world.reseed(seed);
    }

    /// Starts an episode from a task drawn with the world's own random stream.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        self.world.reset();
        self.reset_result(py)
    }

    /// Starts an episode from the given task.
    fn reset_to<'py>(
        &mut self,
        py: Python<'py>,
        task: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let task = task_from(task)?;
        self.world.reset_to(task).map_err(from_world)?;
        self.reset_result(py)
    }

    /// One step: `(obs, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)] // the Gymnasium step tuple
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>)> {
        let action = action_index(action, self.world.config().n_actions())?;
        let step = self.world.step(action).map_err(from_world)?;
        let obs = self.observation(py)?;
        let info = PyDict::new(py);
        info.set_item(intern!(py, "executed_action"), step.executed_action)?;
        info.set_item(intern!(py, "first_contact"), step.first_contact)?;
        info.set_item(intern!(py, "task"), self.task_array(py))?;
        info.set_item(intern!(py, "action_mask"), self.info_mask(py))?;
        Ok((
            obs,
            f64::from(step.reward),
            step.terminated,
            step.truncated,
            info,
        ))
    }

    /// The current observation.
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.observation(py)
    }

    /// The 300 × 300 × 3 RGB view.
    fn render_rgb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let image = PyArray3::<u8>::zeros(py, [RENDER_SIZE, RENDER_SIZE, 3], false);
        {
            let mut view = image.readwrite();
            let out = view
                .as_slice_mut()
                .map_err(|e| error(Kind::Base, e.to_string()))?;
            self.world.render_rgb(out).map_err(from_world)?;
        }
        Ok(image)
    }

    /// Size of the action space.
    #[getter]
    fn n_actions(&self) -> usize {
        self.world.config().n_actions()
    }

    /// The actions that can change the state now (the thesis' A(s)), a bool array of
    /// `n_actions`; the others are allowed but do nothing.
    #[getter]
    fn action_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.mask_array(py)
    }

    /// The distance sensor vector.
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        self.distance_array(py)
    }

    /// The current poses as a task.
    #[getter]
    fn current_task<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        self.task_array(py)
    }

    /// The task the episode started from.
    #[getter]
    fn start_task<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.world.start_task().to_array())
    }

    /// Steps taken in this episode.
    #[getter]
    fn steps(&self) -> u32 {
        self.world.steps()
    }

    /// Whether tool and target touched in this episode.
    #[getter]
    fn contacted(&self) -> bool {
        self.world.contacted()
    }

    /// Index of the selected location in the one-hot part (home, target, M1, M2, M3).
    #[getter]
    fn selected(&self) -> usize {
        self.world.selected().one_hot_index()
    }

    /// The scenario name.
    #[getter]
    fn scenario(&self) -> &'static str {
        self.world.config().scenario.name()
    }

    /// The frame name.
    #[getter]
    fn frame(&self) -> &'static str {
        self.world.config().frame.name()
    }

    /// Runs `actions` through the world in Rust (step, read the sensors the observation mode
    /// needs, reset at episode ends) with the GIL released and returns the seconds taken: the
    /// baseline for the Python overhead of `Env.step`.
    fn bench_steps(&mut self, py: Python<'_>, actions: PyReadonlyArray1<'_, i64>) -> PyResult<f64> {
        let n_actions = self.world.config().n_actions();
        let actions = actions
            .as_array()
            .iter()
            .map(|&a| {
                usize::try_from(a).ok().filter(|&a| a < n_actions).ok_or(
                    world2d::Error::InvalidAction {
                        action: a,
                        n_actions,
                    },
                )
            })
            .collect::<Result<Vec<usize>, _>>()
            .map_err(from_world)?;
        let world = &mut self.world;
        let image = self.encoding.obs.has_image();
        let result = py.detach(|| {
            let mut pixels = vec![0u8; AGENT_SIZE * AGENT_SIZE];
            let start = Instant::now();
            for &a in &actions {
                let step = world.step(a)?;
                black_box(world.distances());
                if image {
                    world.render_agent(&mut pixels)?;
                }
                black_box(&pixels);
                if step.terminated || step.truncated {
                    world.reset();
                }
            }
            Ok(start.elapsed().as_secs_f64())
        });
        result.map_err(from_world)
    }

    /// The whole state as bytes (versioned, through serde): [`World::from_state`] rebuilds a
    /// world with exactly the same future. Data, not a pickle: checkpoints hold these bytes.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let state = State {
            world: self.world.clone(),
            encoding: self.encoding,
        };
        let bytes = world2d::state::encode(&state, STATE_VERSION).map_err(from_world)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Rebuilds a world from [`World::state`]'s bytes; bytes that are not such a state raise
    /// `InvalidStateError`.
    #[classmethod]
    fn from_state(_cls: &Bound<'_, PyType>, state: &[u8]) -> PyResult<Self> {
        let state: State =
            world2d::state::decode(state, STATE_VERSION, "world").map_err(from_world)?;
        Ok(Self {
            world: state.world,
            encoding: state.encoding,
        })
    }

    /// Pickling through [`World::state`], so the copy has exactly the same future.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let py = slf.py();
        let constructor = slf.get_type().getattr(intern!(py, "from_state"))?;
        Ok((constructor, (slf.borrow().state(py)?,)))
    }
}
