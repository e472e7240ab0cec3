//! `scaffolding.tactile`: the tactile simulator of the `tactile` crate, one glance a call, and
//! its nearest-recorded-pose lookup for batches of queries.

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;
use scaffolding::tactile::{
    ControllerConfig, Model, PoseIndex, STIMULI, SensorConfig, SensorPose, Simulator, catch_panic,
    object_index,
};

use crate::errors::{Kind, error, from_tactile};

/// The tactile simulator with the default Myrmex sensor and controller.
#[pyclass(name = "TactileSimulator", module = "scaffolding._native", frozen)]
pub(crate) struct PyTactileSimulator {
    sim: Simulator,
}

#[pymethods]
impl PyTactileSimulator {
    #[new]
    #[pyo3(signature = (*, model, noise))]
    fn new(model: &str, noise: bool) -> PyResult<Self> {
        let model: Model = model.parse().map_err(from_tactile)?;
        let defaults = SensorConfig::default();
        let sensor = SensorConfig {
            model,
            noise: if noise { defaults.noise } else { 0.0 },
            quantise: noise,
            ..defaults
        };
        let sim = Simulator::new(sensor, ControllerConfig::default()).map_err(from_tactile)?;
        Ok(Self { sim })
    }

    /// One haptic glance: the reading as a `(taxels, taxels)` float32 array and the event; a
    /// panic inside the simulator raises `SimulatorError` naming the pose.
    #[pyo3(signature = (object, x, phi, *, seed))]
    fn glance<'py>(
        &self,
        py: Python<'py>,
        object: &str,
        x: f32,
        phi: f32,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, &'static str)> {
        let object = object_index(object).map_err(from_tactile)?;
        let pose = SensorPose::new(x, phi).map_err(from_tactile)?;
        let glance = py
            .detach(|| catch_panic(object, pose, || self.sim.glance(object, pose, seed)))
            .map_err(from_tactile)?;
        let n = self.sim.sensor().taxels;
        let image = Array2::from_shape_vec((n, n), glance.pressure).expect("n × n taxels");
        Ok((image.into_pyarray(py), glance.event.name()))
    }

    /// The stimulus names, in zone order.
    #[getter]
    fn objects(&self) -> Vec<&'static str> {
        STIMULI.iter().map(|p| p.name).collect()
    }

    /// The contact model's name.
    #[getter]
    fn model(&self) -> &'static str {
        self.sim.sensor().model.name()
    }
}

/// Nearest recorded pose of the same object, for batches of queries.
///
/// `poses` `(N, 2)` `[x, phi]` and `labels` `(N,)` (object indices below `n_objects`)
/// describe the recorded glances. `nearest` measures Euclidean distance in the normalised
/// pose `(x, phi / 0.3π)` and gives ties to the first recorded glance. An object recorded on a
/// full grid (every `x` with every `phi`, as `scaffolding tactile record` writes) is looked up
/// per axis, whatever its size; any other by comparing with each of its glances. Shapes that
/// do not match, negative labels and objects without glances raise `InvalidDataError`, labels
/// past `n_objects` `InvalidConfigError`, poses that are not finite `InvalidPoseError`.
#[pyclass(name = "PoseIndex", module = "scaffolding._native", frozen)]
pub(crate) struct PyPoseIndex {
    index: PoseIndex,
}

/// `labels` `(N,)` and `poses` `(N, 2)` as `(object, x, phi)` triples, or the `InvalidDataError`
/// that says which shape or label is wrong.
fn glances(
    labels: &PyArrayLike1<'_, i64, AllowTypeChange>,
    poses: &PyArrayLike2<'_, f64, AllowTypeChange>,
) -> PyResult<Vec<(usize, f64, f64)>> {
    let (labels, poses) = (labels.as_array(), poses.as_array());
    if poses.ncols() != 2 || poses.nrows() != labels.len() {
        return Err(error(
            Kind::InvalidData,
            format!(
                "labels must be (N,) and poses (N, 2), got ({},) and {:?}",
                labels.len(),
                poses.shape()
            ),
        ));
    }
    labels
        .iter()
        .zip(poses.rows())
        .map(|(&label, pose)| {
            let object = usize::try_from(label).map_err(|_| {
                error(
                    Kind::InvalidData,
                    format!("labels must be object indices, got {label}"),
                )
            })?;
            Ok((object, pose[0], pose[1]))
        })
        .collect()
}

#[pymethods]
impl PyPoseIndex {
    #[new]
    fn new(
        poses: PyArrayLike2<'_, f64, AllowTypeChange>,
        labels: PyArrayLike1<'_, i64, AllowTypeChange>,
        n_objects: usize,
    ) -> PyResult<Self> {
        let index = PoseIndex::new(n_objects, glances(&labels, &poses)?).map_err(from_tactile)?;
        Ok(Self { index })
    }

    /// The row of the recorded glance nearest to each query `(labels[i], poses[i])`.
    fn nearest<'py>(
        &self,
        py: Python<'py>,
        labels: PyArrayLike1<'py, i64, AllowTypeChange>,
        poses: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let queries = glances(&labels, &poses)?;
        let rows = py
            .detach(|| {
                queries
                    .iter()
                    .map(|&(object, x, phi)| self.index.nearest(object, x, phi))
                    .collect::<Result<Vec<usize>, scaffolding::tactile::Error>>()
            })
            .map_err(from_tactile)?;
        let rows: Vec<i64> = rows.iter().map(|&r| r as i64).collect();
        Ok(rows.into_pyarray(py))
    }
}
