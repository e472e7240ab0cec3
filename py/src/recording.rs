//! Glance datasets in MCAP, behind `scaffolding.tactile.GlanceFile` and
//! `scaffolding.tactile.write_glances`: the Rust reader and writer of
//! `scaffolding::recording`, so Python reads exactly what the CLI writes.
//!
//! Files are read and written with the GIL released; arrays are copied first.

use std::path::PathBuf;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use scaffolding::recording::{
    ChunkLimits, Glance, Provenance, Recording, RecordingWriter, TACTILE_SIDE, TACTILE_TAXELS,
    WORLD_STEP_SCHEMA,
};

use crate::errors::{Kind, error, from_recording};

/// A glance file as arrays: `(pressure (n, 16, 16), poses (n, 2) as [x, phi], depths (n,),
/// objects, events, metadata, schemas, damage)`; `damage` says what ended a recovery read
/// early, or is `None`.
type GlanceArrays<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
    Vec<String>,
    Vec<String>,
    Bound<'py, PyDict>,
    Vec<String>,
    Option<String>,
);

/// Why a complete recording without glances is no glance dataset.
fn no_glances(path: &std::path::Path, schemas: &[String]) -> PyErr {
    let path = path.display();
    let message = if schemas.iter().any(|s| s == WORLD_STEP_SCHEMA) {
        format!(
            "{path} is a recording of world episodes, not a tactile glance dataset \
             (record one with `scaffolding tactile record`)"
        )
    } else {
        format!(
            "{path} holds no tactile glances (its schemas: {})",
            schemas.join(", ")
        )
    };
    error(Kind::NoGlances, message)
}

/// Reads the glances of an MCAP file, strictly or (with `recover`) up to its last intact chunk;
/// a complete file without glances raises `NoGlancesError`.
#[pyfunction]
#[pyo3(signature = (path, *, recover = false))]
pub(crate) fn read_glances(
    py: Python<'_>,
    path: PathBuf,
    recover: bool,
) -> PyResult<GlanceArrays<'_>> {
    let (recording, glances, damage) = py
        .detach(|| {
            let (recording, damage) = if recover {
                let recovered = Recording::recover(&path)?;
                (recovered.recording, recovered.damage.map(|d| d.to_string()))
            } else {
                (Recording::open(&path)?, None)
            };
            let glances = recording.glances()?;
            Ok((recording, glances, damage))
        })
        .map_err(from_recording)?;
    if glances.is_empty() && !recover {
        return Err(no_glances(&path, &recording.schemas()));
    }
    let n = glances.len();
    let pressure: Vec<f32> = glances.iter().flat_map(|g| g.pressure).collect();
    let poses: Vec<f32> = glances.iter().flat_map(|g| [g.x, g.phi]).collect();
    let depths: Vec<f32> = glances.iter().map(|g| g.depth).collect();
    let metadata = PyDict::new(py);
    for (key, value) in recording.metadata() {
        metadata.set_item(key, value)?;
    }
    Ok((
        Array3::from_shape_vec((n, TACTILE_SIDE, TACTILE_SIDE), pressure)
            .expect("n × 16 × 16 taxels")
            .into_pyarray(py),
        Array2::from_shape_vec((n, 2), poses)
            .expect("n × 2 poses")
            .into_pyarray(py),
        Array1::from_vec(depths).into_pyarray(py),
        glances.iter().map(|g| g.object.clone()).collect(),
        glances.into_iter().map(|g| g.event).collect(),
        metadata,
        recording.schemas(),
        damage,
    ))
}

/// Writes glances into a new MCAP file (as `path.partial`, renamed when complete); returns
/// the number of messages written.
#[pyfunction]
#[pyo3(signature = (path, *, objects, poses, events, depths, pressure, command, seed))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `write_glances`, one per field
pub(crate) fn write_glances(
    py: Python<'_>,
    path: PathBuf,
    objects: Vec<String>,
    poses: PyReadonlyArray2<'_, f32>,
    events: Vec<String>,
    depths: PyReadonlyArray1<'_, f32>,
    pressure: PyReadonlyArray3<'_, f32>,
    command: String,
    seed: u64,
) -> PyResult<u64> {
    let n = objects.len();
    let (poses, depths, pressure) = (poses.as_array(), depths.as_array(), pressure.as_array());
    let shapes_ok = poses.dim() == (n, 2)
        && events.len() == n
        && depths.len() == n
        && pressure.dim() == (n, TACTILE_SIDE, TACTILE_SIDE);
    if !shapes_ok {
        return Err(error(
            Kind::InvalidData,
            format!(
                "for {n} objects expected poses ({n}, 2), {n} events, depths ({n},) and \
                 pressure ({n}, 16, 16); got poses {:?}, {} events, depths {:?}, pressure {:?}",
                poses.shape(),
                events.len(),
                depths.shape(),
                pressure.shape()
            ),
        ));
    }
    let glances: Vec<Glance> = (0..n)
        .map(|i| {
            let mut taxels = [0.0f32; TACTILE_TAXELS];
            for (out, v) in taxels
                .iter_mut()
                .zip(pressure.index_axis(numpy::ndarray::Axis(0), i))
            {
                *out = *v;
            }
            Glance {
                object: objects[i].clone(),
                x: poses[[i, 0]],
                phi: poses[[i, 1]],
                event: events[i].clone(),
                depth: depths[i],
                pressure: taxels,
            }
        })
        .collect();
    py.detach(|| {
        let provenance = Provenance {
            command,
            seed,
            ..Provenance::default()
        };
        let mut writer = RecordingWriter::create(&path, &provenance, ChunkLimits::default())?;
        for glance in &glances {
            writer.write_glance(glance)?;
        }
        writer.finish()
    })
    .map_err(from_recording)
}
