//! Many worlds stepped in one call, for the native Gymnasium vector environment.
//!
//! [`PyBatch`] wraps [`world2d::Batch`] (whose next-step autoreset is Gymnasium 1.x's
//! `AutoresetMode.NEXT_STEP`) and owns the numpy arrays it writes: observations, rewards,
//! flags and the per-world info (executed action and first contact with their "this world
//! stepped" mask, current task, valid actions). Python reads those arrays; a step allocates
//! nothing. The stepping runs with the GIL released on the fork-safe rayon pool of
//! [`crate::pool`]. A batch pickles through serde with its whole future, like a world.

use std::time::Instant;

use numpy::{
    Element, PyArray1, PyArray2, PyArray3, PyArray4, PyArrayMethods, PyReadonlyArray2,
    PyReadwriteArray1, PyReadwriteArray2, PyReadwriteArray4, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyType};
use world2d::{AGENT_SIZE, Batch, BatchBuffers, DISTANCE_DIM, RENDER_SIZE, Task};

use crate::config::{Encoding, EnvSpec, count};
use crate::errors::{Kind, error, from_world};
use crate::pool;
use crate::world::task_from;

/// Version of the pickled batch layout; bump when `State` changes.
const STATE_VERSION: u32 = 1;

/// What a pickled batch holds (after the version, see [`world2d::state`]): the worlds, the
/// encoding, which worlds reset at the next step, and the last step's outputs that are not
/// observations (those are observed again).
#[derive(serde::Serialize, serde::Deserialize)]
struct State {
    batch: Batch,
    encoding: Encoding,
    pending: Vec<bool>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    executed: Vec<i64>,
    stepped: Vec<bool>,
    first_contact: Vec<bool>,
}

impl world2d::state::Restore for State {
    fn check(&self) -> Result<(), world2d::Error> {
        self.batch.check()?;
        let n = self.batch.len();
        if n > MAX_ENVS {
            return Err(world2d::Error::InvalidState(format!(
                "a batch of {n} worlds, more than {MAX_ENVS}"
            )));
        }
        let lengths = [
            self.pending.len(),
            self.rewards.len(),
            self.terminated.len(),
            self.truncated.len(),
            self.executed.len(),
            self.stepped.len(),
            self.first_contact.len(),
        ];
        if lengths.iter().any(|&len| len != n) {
            return Err(world2d::Error::InvalidState(format!(
                "a batch of {n} worlds has buffers of lengths {lengths:?}"
            )));
        }
        Ok(())
    }
}

const PIXELS: usize = AGENT_SIZE * AGENT_SIZE;
/// Most worlds in one batch: far more than any use needs, few enough that the buffers of
/// a batch (about 30 KB a world with images) can always be allocated.
pub(crate) const MAX_ENVS: usize = 1 << 20;
const TASK_DIM: usize = 6;

/// The arrays a batch writes, owned here and shared with Python.
struct Buffers {
    distances: Py<PyArray2<f32>>,
    images: Option<Py<PyArray4<u8>>>,
    images_f32: Option<Py<PyArray4<f32>>>,
    rewards: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    executed: Py<PyArray1<i64>>,
    stepped: Py<PyArray1<bool>>,
    first_contact: Py<PyArray1<bool>>,
    task: Py<PyArray2<f32>>,
    action_mask: Py<PyArray2<bool>>,
}

/// A vector of worlds with next-step autoreset.
#[pyclass(name = "Batch", module = "scaffolding._native")]
pub(crate) struct PyBatch {
    batch: Batch,
    encoding: Encoding,
    n_actions: usize,
    /// World `i` ended its episode in the previous step, so this step resets it.
    pending: Vec<bool>,
    actions: Vec<u32>,
    rewards: Vec<f32>,
    executed: Vec<u32>,
    /// Byte images before normalisation (only with `normalize_image`).
    pixels: Vec<u8>,
    out: Buffers,
}

fn numpy_error(e: impl std::fmt::Display) -> PyErr {
    error(Kind::Base, e.to_string())
}

/// Copies integer actions of any integer dtype into `out`, checking the range.
fn convert<T>(
    array: &Bound<'_, PyUntypedArray>,
    n_actions: usize,
    out: &mut [u32],
) -> PyResult<bool>
where
    T: Element + Copy + TryInto<i64>,
{
    let Ok(array) = array.cast::<PyArray1<T>>() else {
        return Ok(false);
    };
    let view = array.try_readonly().map_err(numpy_error)?;
    for (dst, &a) in out.iter_mut().zip(view.as_array().iter()) {
        let value: i64 = a.try_into().unwrap_or(i64::MAX);
        if value < 0 || value as u64 >= n_actions as u64 {
            return Err(from_world(world2d::Error::InvalidAction {
                action: value,
                n_actions,
            }));
        }
        *dst = value as u32;
    }
    Ok(true)
}

/// Validates a numpy array of actions (shape `(n,)`, an integer dtype, every value in range)
/// into `out`.
fn parse_actions(actions: &Bound<'_, PyAny>, n_actions: usize, out: &mut [u32]) -> PyResult<()> {
    let n = out.len();
    let array = actions.cast::<PyUntypedArray>().map_err(|_| {
        error(
            Kind::InvalidAction,
            format!(
                "actions must be a numpy array, got {}",
                crate::config::repr(actions)
            ),
        )
    })?;
    if array.shape() != [n] {
        return Err(error(
            Kind::InvalidAction,
            format!("actions must have shape ({n},), got {:?}", array.shape()),
        ));
    }
    let done = convert::<i64>(array, n_actions, out)?
        || convert::<i32>(array, n_actions, out)?
        || convert::<i16>(array, n_actions, out)?
        || convert::<i8>(array, n_actions, out)?
        || convert::<u64>(array, n_actions, out)?
        || convert::<u32>(array, n_actions, out)?
        || convert::<u16>(array, n_actions, out)?
        || convert::<u8>(array, n_actions, out)?;
    if done {
        Ok(())
    } else {
        let dtype = array
            .dtype()
            .str()
            .map(|s| s.to_string())
            .unwrap_or_else(|_| "?".into());
        Err(error(
            Kind::InvalidAction,
            format!("actions must have an integer dtype, got {dtype}"),
        ))
    }
}

fn slice_mut<'a, T: Element>(
    view: &'a mut numpy::PyReadwriteArray<'_, T, impl numpy::ndarray::Dimension>,
) -> PyResult<&'a mut [T]> {
    view.as_slice_mut().map_err(numpy_error)
}

/// The buffers, borrowed for writing through numpy's borrow checking (so that no other
/// borrow can alias them meanwhile).
struct Borrowed<'py> {
    distances: PyReadwriteArray2<'py, f32>,
    images: Option<PyReadwriteArray4<'py, u8>>,
    images_f32: Option<PyReadwriteArray4<'py, f32>>,
    rewards: PyReadwriteArray1<'py, f64>,
    terminated: PyReadwriteArray1<'py, bool>,
    truncated: PyReadwriteArray1<'py, bool>,
    executed: PyReadwriteArray1<'py, i64>,
    stepped: PyReadwriteArray1<'py, bool>,
    first_contact: PyReadwriteArray1<'py, bool>,
    task: PyReadwriteArray2<'py, f32>,
    action_mask: PyReadwriteArray2<'py, bool>,
}

/// The borrowed buffers as slices, to be written with the GIL released.
struct Slices<'a> {
    distances: &'a mut [f32],
    images: Option<&'a mut [u8]>,
    images_f32: Option<&'a mut [f32]>,
    rewards: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    executed: &'a mut [i64],
    stepped: &'a mut [bool],
    first_contact: &'a mut [bool],
    task: &'a mut [f32],
    action_mask: &'a mut [bool],
}

impl Buffers {
    fn borrow<'py>(&self, py: Python<'py>) -> PyResult<Borrowed<'py>> {
        fn write<'py, T: Element, D: numpy::ndarray::Dimension>(
            array: &Py<numpy::PyArray<T, D>>,
            py: Python<'py>,
        ) -> PyResult<numpy::PyReadwriteArray<'py, T, D>> {
            array.bind(py).try_readwrite().map_err(numpy_error)
        }
        Ok(Borrowed {
            distances: write(&self.distances, py)?,
            images: self.images.as_ref().map(|a| write(a, py)).transpose()?,
            images_f32: self.images_f32.as_ref().map(|a| write(a, py)).transpose()?,
            rewards: write(&self.rewards, py)?,
            terminated: write(&self.terminated, py)?,
            truncated: write(&self.truncated, py)?,
            executed: write(&self.executed, py)?,
            stepped: write(&self.stepped, py)?,
            first_contact: write(&self.first_contact, py)?,
            task: write(&self.task, py)?,
            action_mask: write(&self.action_mask, py)?,
        })
    }
}

impl Borrowed<'_> {
    fn slices(&mut self) -> PyResult<Slices<'_>> {
        Ok(Slices {
            distances: slice_mut(&mut self.distances)?,
            images: self.images.as_mut().map(slice_mut).transpose()?,
            images_f32: self.images_f32.as_mut().map(slice_mut).transpose()?,
            rewards: slice_mut(&mut self.rewards)?,
            terminated: slice_mut(&mut self.terminated)?,
            truncated: slice_mut(&mut self.truncated)?,
            executed: slice_mut(&mut self.executed)?,
            stepped: slice_mut(&mut self.stepped)?,
            first_contact: slice_mut(&mut self.first_contact)?,
            task: slice_mut(&mut self.task)?,
            action_mask: slice_mut(&mut self.action_mask)?,
        })
    }
}

impl PyBatch {
    /// Wraps a batch, allocating its output arrays.
    fn with_batch(py: Python<'_>, batch: Batch, encoding: Encoding) -> Self {
        let n = batch.len();
        let n_actions = batch.worlds()[0].config().n_actions();
        let image_shape = [n, AGENT_SIZE, AGENT_SIZE, 1];
        let has_image = encoding.obs.has_image();
        let out = Buffers {
            distances: PyArray2::zeros(py, [n, DISTANCE_DIM], false).unbind(),
            images: (has_image && !encoding.normalize_image)
                .then(|| PyArray4::zeros(py, image_shape, false).unbind()),
            images_f32: (has_image && encoding.normalize_image)
                .then(|| PyArray4::zeros(py, image_shape, false).unbind()),
            rewards: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            executed: PyArray1::zeros(py, n, false).unbind(),
            stepped: PyArray1::zeros(py, n, false).unbind(),
            first_contact: PyArray1::zeros(py, n, false).unbind(),
            task: PyArray2::zeros(py, [n, TASK_DIM], false).unbind(),
            action_mask: PyArray2::zeros(py, [n, n_actions], false).unbind(),
        };
        Self {
            batch,
            encoding,
            n_actions,
            pending: vec![false; n],
            actions: vec![0; n],
            rewards: vec![0.0; n],
            executed: vec![0; n],
            pixels: if has_image && encoding.normalize_image {
                vec![0; n * PIXELS]
            } else {
                Vec::new()
            },
            out,
        }
    }

    /// Writes the observation buffers, `task` and `action_mask` from the worlds' current
    /// state; `before` runs first, on the pool with the GIL released.
    fn observe_all(
        &mut self,
        py: Python<'_>,
        before: impl FnOnce(&mut Batch) -> Result<(), world2d::Error> + Send,
    ) -> PyResult<()> {
        let pool = pool::get(py)?;
        let Self {
            batch, pixels, out, ..
        } = self;
        let mut borrowed = out.borrow(py)?;
        let Slices {
            distances,
            images,
            images_f32,
            task,
            action_mask: mask,
            ..
        } = borrowed.slices()?;
        let result = py.detach(|| {
            pool.install(|| {
                before(batch)?;
                match images_f32 {
                    Some(floats) => {
                        batch.observe(distances, Some(pixels))?;
                        normalize(pixels, floats);
                    }
                    None => batch.observe(distances, images)?,
                }
                write_tasks(batch, task);
                write_masks(batch, mask);
                Ok(())
            })
        });
        result.map_err(from_world)
    }
}

#[pymethods]
impl PyBatch {
    #[new]
    #[pyo3(signature = (*, n, scenario, seed, **arguments))]
    fn new(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        scenario: &Bound<'_, PyAny>,
        seed: u64,
        arguments: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let n = count("num_envs", n, MAX_ENVS as u64)? as usize;
        let spec = EnvSpec::parse(scenario, arguments)?;
        let batch = Batch::new(spec.world, n, seed).map_err(from_world)?;
        Ok(Self::with_batch(py, batch, spec.encoding))
    }

    /// The keyword arguments of every world (every one, defaults included).
    #[getter]
    fn arguments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let spec = EnvSpec {
            world: *self.batch.worlds()[0].config(),
            encoding: self.encoding,
        };
        spec.arguments(py)
    }

    /// Starts new episodes everywhere; world `i` is re-seeded first when `seeds[i]` is given,
    /// and starts from `tasks[i]` when that is given (it still draws, and discards, a start
    /// state first). Every task is checked before any world changes. Writes the observation
    /// buffers, `task` and `action_mask`.
    #[pyo3(signature = (seeds, tasks=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: Vec<Option<u64>>,
        tasks: Option<Vec<Option<Bound<'_, PyAny>>>>,
    ) -> PyResult<()> {
        let n = self.batch.len();
        for (what, len) in [
            ("seeds", Some(seeds.len())),
            ("tasks", tasks.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len.filter(|&len| len != n) {
                return Err(error(
                    Kind::InvalidConfig,
                    format!("{what} must have one entry per world ({n}), got {len}"),
                ));
            }
        }
        let tasks: Vec<(usize, Task)> = tasks
            .unwrap_or_default()
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.as_ref().map(|t| (i, t)))
            .map(|(i, t)| {
                let task = task_from(t)?;
                task.validate()
                    .map_err(|e| error(Kind::InvalidTask, format!("the task of world {i}: {e}")))?;
                Ok((i, task))
            })
            .collect::<PyResult<_>>()?;
        self.observe_all(py, |batch| {
            batch.reset(&seeds)?;
            for &(i, task) in &tasks {
                batch.reset_to(i, task)?;
            }
            Ok(())
        })?;
        self.pending.fill(false);
        Ok(())
    }

    /// Steps every world with its action (a numpy integer array of shape `(n,)`); a world
    /// whose episode ended in the previous step is reset instead. Writes every buffer and
    /// returns whether any world stepped (rather than being reset).
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<bool> {
        parse_actions(actions, self.n_actions, &mut self.actions)?;
        let pool = pool::get(py)?;
        let Self {
            batch,
            pending,
            actions,
            rewards: rewards32,
            executed: executed32,
            pixels,
            out,
            ..
        } = self;
        let mut borrowed = out.borrow(py)?;
        let Slices {
            distances,
            images,
            images_f32,
            rewards,
            terminated,
            truncated,
            executed,
            stepped,
            first_contact,
            task,
            action_mask: mask,
        } = borrowed.slices()?;
        let result = py.detach(|| {
            pool.install(|| {
                let images = match images_f32 {
                    Some(_) => Some(pixels.as_mut_slice()),
                    None => images,
                };
                batch.step(
                    actions,
                    BatchBuffers {
                        distances,
                        images,
                        rewards: rewards32,
                        terminated,
                        truncated,
                        executed: executed32,
                        first_contact,
                    },
                )?;
                for i in 0..pending.len() {
                    rewards[i] = f64::from(rewards32[i]);
                    stepped[i] = !pending[i];
                    executed[i] = if pending[i] {
                        0
                    } else {
                        i64::from(executed32[i])
                    };
                    pending[i] = terminated[i] || truncated[i];
                }
                if let Some(floats) = images_f32 {
                    normalize(pixels, floats);
                }
                write_tasks(batch, task);
                write_masks(batch, mask);
                Ok(stepped.contains(&true))
            })
        });
        result.map_err(from_world)
    }

    /// The 300 × 300 × 3 RGB view of world `index`.
    fn render_rgb<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let world = self.batch.worlds().get(index).ok_or_else(|| {
            error(
                Kind::InvalidConfig,
                format!(
                    "world {index} does not exist: the batch has {}",
                    self.batch.len()
                ),
            )
        })?;
        let image = PyArray3::<u8>::zeros(py, [RENDER_SIZE, RENDER_SIZE, 3], false);
        {
            let mut view = image.readwrite();
            world
                .render_rgb(slice_mut(&mut view)?)
                .map_err(from_world)?;
        }
        Ok(image)
    }

    /// Number of worlds.
    fn __len__(&self) -> usize {
        self.batch.len()
    }

    /// Size of each world's action space.
    #[getter]
    fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// `(n, 11)` float32 distance observations.
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.out.distances.bind(py).clone()
    }

    /// `(n, 84, 84, 1)` images (uint8, or float32 with `normalize_image`), or `None`.
    #[getter]
    fn images<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        match (&self.out.images, &self.out.images_f32) {
            (Some(a), _) => Some(a.bind(py).clone().into_any()),
            (_, Some(a)) => Some(a.bind(py).clone().into_any()),
            _ => None,
        }
    }

    /// `(n,)` float64 rewards of the last step.
    #[getter]
    fn rewards<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.out.rewards.bind(py).clone()
    }

    /// `(n,)` termination flags of the last step.
    #[getter]
    fn terminated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.out.terminated.bind(py).clone()
    }

    /// `(n,)` truncation flags of the last step.
    #[getter]
    fn truncated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.out.truncated.bind(py).clone()
    }

    /// `(n,)` int64 executed actions of the last step (0 where the world was reset instead).
    #[getter]
    fn executed_action<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.out.executed.bind(py).clone()
    }

    /// `(n,)` whether world `i` stepped in the last call (false where it was reset).
    #[getter]
    fn stepped<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.out.stepped.bind(py).clone()
    }

    /// `(n,)` first tool–target contact of the episode in the last step.
    #[getter]
    fn first_contact<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.out.first_contact.bind(py).clone()
    }

    /// `(n, 6)` float32 current task (poses) of every world.
    #[getter]
    fn task<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.out.task.bind(py).clone()
    }

    /// `(n, n_actions)` bool: the actions that can change each world's state now (A(s)).
    #[getter]
    fn action_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        self.out.action_mask.bind(py).clone()
    }

    /// Pickling: the worlds and the pending resets through serde, so the copy has exactly the
    /// same future; the observation buffers are observed again when it is rebuilt.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let py = slf.py();
        let this = slf.borrow();
        let mut borrowed = this.out.borrow(py)?;
        let out = borrowed.slices()?;
        let state = State {
            batch: this.batch.clone(),
            encoding: this.encoding,
            pending: this.pending.clone(),
            rewards: out.rewards.to_vec(),
            terminated: out.terminated.to_vec(),
            truncated: out.truncated.to_vec(),
            executed: out.executed.to_vec(),
            stepped: out.stepped.to_vec(),
            first_contact: out.first_contact.to_vec(),
        };
        let bytes = world2d::state::encode(&state, STATE_VERSION).map_err(from_world)?;
        let constructor = slf.get_type().getattr(intern!(py, "_from_state"))?;
        Ok((constructor, (PyBytes::new(py, &bytes),)))
    }

    /// Rebuilds a batch from `__reduce__`'s bytes.
    #[classmethod]
    fn _from_state(cls: &Bound<'_, PyType>, state: &[u8]) -> PyResult<Self> {
        let py = cls.py();
        let state: State =
            world2d::state::decode(state, STATE_VERSION, "batch").map_err(from_world)?;
        let mut this = Self::with_batch(py, state.batch, state.encoding);
        this.pending = state.pending;
        {
            let mut borrowed = this.out.borrow(py)?;
            let out = borrowed.slices()?;
            out.rewards.copy_from_slice(&state.rewards);
            out.terminated.copy_from_slice(&state.terminated);
            out.truncated.copy_from_slice(&state.truncated);
            out.executed.copy_from_slice(&state.executed);
            out.stepped.copy_from_slice(&state.stepped);
            out.first_contact.copy_from_slice(&state.first_contact);
        }
        this.observe_all(py, |_| Ok(()))?;
        Ok(this)
    }
}

fn normalize(pixels: &[u8], floats: &mut [f32]) {
    for (d, s) in floats.iter_mut().zip(pixels) {
        *d = f32::from(*s) / 255.0;
    }
}

fn write_masks(batch: &Batch, mask: &mut [bool]) {
    let n_actions = mask.len() / batch.len();
    for (world, row) in batch.worlds().iter().zip(mask.chunks_exact_mut(n_actions)) {
        row.copy_from_slice(&world.action_mask()[..n_actions]);
    }
}

fn write_tasks(batch: &Batch, task: &mut [f32]) {
    for (world, row) in batch.worlds().iter().zip(task.chunks_exact_mut(TASK_DIM)) {
        row.copy_from_slice(&world.current_task().to_array());
    }
}

/// Times `world2d::Batch` alone: `n` worlds (n = `actions.shape[1]`) of the environment with
/// these keyword arguments, seeded with `seed`, reset, then stepped once per row of `actions`
/// into preallocated Rust buffers (images too if `obs` has them), with the GIL released on the
/// same pool the native vector environment uses. Returns the seconds of the stepping loop: the
/// reference rate for the vector environment's overhead.
#[pyfunction]
#[pyo3(signature = (actions, *, scenario, seed, **arguments))]
pub(crate) fn bench_batch(
    py: Python<'_>,
    actions: PyReadonlyArray2<'_, i64>,
    scenario: &Bound<'_, PyAny>,
    seed: u64,
    arguments: Option<&Bound<'_, PyDict>>,
) -> PyResult<f64> {
    let spec = EnvSpec::parse(scenario, arguments)?;
    let config = spec.world;
    let images = spec.encoding.obs.has_image();
    let [steps, n] = [actions.shape()[0], actions.shape()[1]];
    let n_actions = config.n_actions();
    let actions = actions
        .as_array()
        .iter()
        .map(|&a| {
            u32::try_from(a)
                .ok()
                .filter(|&a| (a as usize) < n_actions)
                .ok_or(world2d::Error::InvalidAction {
                    action: a,
                    n_actions,
                })
        })
        .collect::<Result<Vec<u32>, _>>()
        .map_err(from_world)?;
    let mut batch = Batch::new(config, n, seed).map_err(from_world)?;
    let pool = pool::get(py)?;
    let result = py.detach(|| {
        pool.install(|| {
            batch.reset(&vec![None; n])?;
            let mut distances = vec![0.0; n * DISTANCE_DIM];
            let mut pixels = vec![0; if images { n * PIXELS } else { 0 }];
            let mut rewards = vec![0.0; n];
            let mut terminated = vec![false; n];
            let mut truncated = vec![false; n];
            let mut executed = vec![0; n];
            let mut first_contact = vec![false; n];
            let start = Instant::now();
            for row in actions.chunks_exact(n.max(1)).take(steps) {
                batch.step(
                    row,
                    BatchBuffers {
                        distances: &mut distances,
                        images: images.then_some(pixels.as_mut_slice()),
                        rewards: &mut rewards,
                        terminated: &mut terminated,
                        truncated: &mut truncated,
                        executed: &mut executed,
                        first_contact: &mut first_contact,
                    },
                )?;
            }
            Ok(start.elapsed().as_secs_f64())
        })
    });
    result.map_err(from_world)
}
