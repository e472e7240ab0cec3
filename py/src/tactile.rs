//! `scaffolding.tactile`: the tactile simulator of the `tactile` crate, one glance a call.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use scaffolding::tactile::{
    ControllerConfig, Model, STIMULI, SensorConfig, SensorPose, Simulator, object_index,
};

use crate::errors::from_tactile;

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

    /// One haptic glance: the reading as a `(taxels, taxels)` float32 array and the event.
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
            .detach(|| self.sim.glance(object, pose, seed))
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
