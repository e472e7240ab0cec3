//! The one place where Rust errors become Python exceptions.
//!
//! Every exception derives from `scaffolding.ScaffoldingError`; those that mean "you passed a
//! bad value" also derive from `ValueError`, a broken physics state from `RuntimeError`, an
//! unreadable transitions file from `OSError`. The classes are created once, when the module is
//! imported (`type(name, bases, namespace)`, since a PyO3 exception type can have only one
//! base), and are importable from `scaffolding` so that pickled exceptions (e.g. from an
//! `AsyncVectorEnv` worker) unpickle.

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The exception classes, created at import.
struct Classes {
    base: Py<PyType>,
    unknown_name: Py<PyType>,
    invalid_action: Py<PyType>,
    invalid_task: Py<PyType>,
    invalid_config: Py<PyType>,
    buffer_length: Py<PyType>,
    non_finite: Py<PyType>,
    invalid_state: Py<PyType>,
    invalid_data: Py<PyType>,
    too_many_clusters: Py<PyType>,
    no_estimable_cells: Py<PyType>,
    transitions_file: Py<PyType>,
    invalid_pose: Py<PyType>,
    recording: Py<PyType>,
    recording_file: Py<PyType>,
    truncated_recording: Py<PyType>,
    corrupt_recording: Py<PyType>,
    recording_schema: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

/// Which exception a failure raises.
#[derive(Clone, Copy)]
pub(crate) enum Kind {
    /// `ScaffoldingError` itself (failures with no more specific meaning).
    Base,
    /// `UnknownNameError(ScaffoldingError, ValueError)`.
    UnknownName,
    /// `InvalidActionError(ScaffoldingError, ValueError)`.
    InvalidAction,
    /// `InvalidTaskError(ScaffoldingError, ValueError)`.
    InvalidTask,
    /// `InvalidConfigError(ScaffoldingError, ValueError)`.
    InvalidConfig,
    /// `BufferLengthError(ScaffoldingError, ValueError)`.
    BufferLength,
    /// `NonFiniteStateError(ScaffoldingError, RuntimeError)`.
    NonFinite,
    /// `InvalidStateError(ScaffoldingError, ValueError)`.
    InvalidState,
    /// `InvalidDataError(ScaffoldingError, ValueError)`.
    InvalidData,
    /// `TooManyClustersError(ScaffoldingError, ValueError)`.
    TooManyClusters,
    /// `NoEstimableCellsError(ScaffoldingError, ValueError)`.
    NoEstimableCells,
    /// `TransitionsFileError(ScaffoldingError, OSError)`.
    TransitionsFile,
    /// `InvalidPoseError(ScaffoldingError, ValueError)`.
    InvalidPose,
    /// `RecordingError(ScaffoldingError)`: other failures of the MCAP library.
    Recording,
    /// `RecordingFileError(RecordingError, OSError)`.
    RecordingFile,
    /// `TruncatedRecordingError(RecordingError, ValueError)`.
    TruncatedRecording,
    /// `CorruptRecordingError(RecordingError, ValueError)`.
    CorruptRecording,
    /// `RecordingSchemaError(RecordingError, ValueError)`.
    RecordingSchema,
}

/// A Python exception of the given kind with a message.
pub(crate) fn error(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| match CLASSES.get(py) {
        Some(c) => {
            let class = match kind {
                Kind::Base => &c.base,
                Kind::UnknownName => &c.unknown_name,
                Kind::InvalidAction => &c.invalid_action,
                Kind::InvalidTask => &c.invalid_task,
                Kind::InvalidConfig => &c.invalid_config,
                Kind::BufferLength => &c.buffer_length,
                Kind::NonFinite => &c.non_finite,
                Kind::InvalidState => &c.invalid_state,
                Kind::InvalidData => &c.invalid_data,
                Kind::TooManyClusters => &c.too_many_clusters,
                Kind::NoEstimableCells => &c.no_estimable_cells,
                Kind::TransitionsFile => &c.transitions_file,
                Kind::InvalidPose => &c.invalid_pose,
                Kind::Recording => &c.recording,
                Kind::RecordingFile => &c.recording_file,
                Kind::TruncatedRecording => &c.truncated_recording,
                Kind::CorruptRecording => &c.corrupt_recording,
                Kind::RecordingSchema => &c.recording_schema,
            };
            PyErr::from_type(class.bind(py).clone(), message)
        }
        // Unreachable: the classes are created before any function of the module can run.
        None => pyo3::exceptions::PyRuntimeError::new_err(message),
    })
}

/// The Python exception for a `world2d` error; each variant has exactly one class.
pub(crate) fn from_world(err: world2d::Error) -> PyErr {
    let kind = match &err {
        world2d::Error::UnknownName { .. } => Kind::UnknownName,
        world2d::Error::InvalidAction { .. } => Kind::InvalidAction,
        world2d::Error::InvalidTask(_) => Kind::InvalidTask,
        world2d::Error::InvalidConfig(_) => Kind::InvalidConfig,
        world2d::Error::BufferLength { .. } => Kind::BufferLength,
        world2d::Error::NonFinite => Kind::NonFinite,
    };
    error(kind, err.to_string())
}

/// The Python exception for an `infotheory` error; each variant has exactly one class.
pub(crate) fn from_info(err: infotheory::Error) -> PyErr {
    use infotheory::Error as E;
    let kind = match &err {
        E::Empty { .. }
        | E::DimMismatch { .. }
        | E::LengthMismatch { .. }
        | E::IndexOutOfRange { .. }
        | E::NonFinite { .. } => Kind::InvalidData,
        E::TooManyClusters { .. } => Kind::TooManyClusters,
        E::Zero { .. } | E::InvalidConfig { .. } | E::TooLarge { .. } => Kind::InvalidConfig,
        E::NoEstimableCells { .. } => Kind::NoEstimableCells,
        E::UnknownName { .. } => Kind::UnknownName,
        // `infotheory::Error` is non-exhaustive: a variant added later is at least a
        // `ScaffoldingError` until it gets its own class here.
        _ => Kind::Base,
    };
    error(kind, err.to_string())
}

/// The Python exception for a `curriculum` error.
pub(crate) fn from_curriculum(err: scaffolding::curriculum::Error) -> PyErr {
    use scaffolding::curriculum::Error as E;
    let kind = match &err {
        E::UnknownName { .. } => Kind::UnknownName,
        E::TooFewSamples { .. } => Kind::TooManyClusters,
        E::Clustering(err) => return from_info(err.clone()),
        E::LengthMismatch { .. } | E::NonFinite { .. } | E::EmptyEmbedding => Kind::InvalidData,
        // Non-exhaustive: a later variant is at least a `ScaffoldingError`.
        _ => Kind::Base,
    };
    error(kind, err.to_string())
}

/// The Python exception for a failure of the ranking pipeline.
pub(crate) fn from_ranking(err: scaffolding::ranking::RankingError) -> PyErr {
    use scaffolding::ranking::RankingError as E;
    match err {
        E::InvalidConfig(message) => error(
            Kind::InvalidConfig,
            format!("invalid ranking configuration: {message}"),
        ),
        E::Info(err) => from_info(err),
        E::World(err) => from_world(err),
    }
}

/// The Python exception for a failure to rank logged transitions.
pub(crate) fn from_logged(err: scaffolding::logged::LoggedError) -> PyErr {
    use scaffolding::logged::LoggedError as E;
    match err {
        E::Io { .. } => error(Kind::TransitionsFile, err.to_string()),
        E::Missing { .. } | E::Invalid { .. } => error(Kind::InvalidData, err.to_string()),
        E::Info(err) => from_info(err),
    }
}

/// The Python exception for a failure to read or write a recording.
pub(crate) fn from_recording(err: scaffolding::recording::RecordingError) -> PyErr {
    use scaffolding::recording::RecordingError as E;
    let kind = match &err {
        E::Io { .. } => Kind::RecordingFile,
        E::Truncated { .. } => Kind::TruncatedRecording,
        E::Corrupt { .. } => Kind::CorruptRecording,
        E::Schema { .. } => Kind::RecordingSchema,
        E::Mcap(_) => Kind::Recording,
    };
    error(kind, err.to_string())
}

fn class<'py>(
    py: Python<'py>,
    name: &str,
    doc: &str,
    bases: &[Bound<'py, PyType>],
) -> PyResult<Py<PyType>> {
    let namespace = PyDict::new(py);
    namespace.set_item("__doc__", doc)?;
    namespace.set_item("__module__", "scaffolding")?;
    let class = py
        .get_type::<PyType>()
        .call1((name, PyTuple::new(py, bases)?, namespace))?;
    Ok(class.cast_into::<PyType>()?.unbind())
}

fn create(py: Python<'_>) -> PyResult<Classes> {
    use pyo3::exceptions::{PyException, PyOSError, PyRuntimeError, PyValueError};
    let base = class(
        py,
        "ScaffoldingError",
        "Base class of every error raised by scaffolding.",
        &[py.get_type::<PyException>()],
    )?;
    let b = base.bind(py).clone();
    let value = py.get_type::<PyValueError>();
    let runtime = py.get_type::<PyRuntimeError>();
    let value_error = |name: &str, doc: &str| class(py, name, doc, &[b.clone(), value.clone()]);
    let recording = class(
        py,
        "RecordingError",
        "Base class of the errors reading or writing an MCAP recording.",
        std::slice::from_ref(&b),
    )?;
    let recording_value_error =
        |name: &str, doc: &str| class(py, name, doc, &[recording.bind(py).clone(), value.clone()]);
    Ok(Classes {
        unknown_name: value_error(
            "UnknownNameError",
            "A scenario, frame, estimator or unit name that does not exist.",
        )?,
        invalid_action: value_error(
            "InvalidActionError",
            "An action that is not an integer in the action space, or actions of the wrong \
             shape or dtype.",
        )?,
        invalid_task: value_error(
            "InvalidTaskError",
            "A start task that is malformed, non-finite, overlapping or outside the walls.",
        )?,
        invalid_config: value_error(
            "InvalidConfigError",
            "An environment argument or reset option outside its domain.",
        )?,
        buffer_length: value_error("BufferLengthError", "A buffer of the wrong length.")?,
        invalid_state: value_error(
            "InvalidStateError",
            "A pickled state that cannot be decoded.",
        )?,
        invalid_data: value_error(
            "InvalidDataError",
            "Input data (points, centroids, transitions) of the wrong shape, dtype or length, \
             with NaN or infinite values, or with ids out of range.",
        )?,
        too_many_clusters: value_error(
            "TooManyClustersError",
            "More K-Means clusters requested than there are points.",
        )?,
        no_estimable_cells: value_error(
            "NoEstimableCellsError",
            "No state has enough visits for a mutual-information estimate, so the mean is \
             undefined.",
        )?,
        invalid_pose: value_error(
            "InvalidPoseError",
            "A tactile glance pose outside x ∈ [−1, 1], φ ∈ [−0.3π, 0.3π], or not finite.",
        )?,
        transitions_file: class(
            py,
            "TransitionsFileError",
            "A transitions file that cannot be read (missing, or not a valid .npz archive).",
            &[b.clone(), py.get_type::<PyOSError>()],
        )?,
        non_finite: class(
            py,
            "NonFiniteStateError",
            "The physics produced a non-finite state; the episode cannot continue, reset the world.",
            &[b.clone(), runtime],
        )?,
        recording_file: class(
            py,
            "RecordingFileError",
            "A recording that cannot be opened, read, written or renamed.",
            &[recording.bind(py).clone(), py.get_type::<PyOSError>()],
        )?,
        truncated_recording: recording_value_error(
            "TruncatedRecordingError",
            "A recording that ends before its footer (a killed writer or a cut copy); \
             open it with recover=True to read its intact chunks.",
        )?,
        corrupt_recording: recording_value_error(
            "CorruptRecordingError",
            "A recording whose bytes are damaged: a bad magic, a failed CRC, a malformed record.",
        )?,
        recording_schema: recording_value_error(
            "RecordingSchemaError",
            "A recording whose messages do not follow their schema.",
        )?,
        recording,
        base,
    })
}

/// Creates the classes and adds them to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = CLASSES.get_or_try_init(py, || create(py))?;
    for class in [
        &c.base,
        &c.unknown_name,
        &c.invalid_action,
        &c.invalid_task,
        &c.invalid_config,
        &c.buffer_length,
        &c.non_finite,
        &c.invalid_state,
        &c.invalid_data,
        &c.too_many_clusters,
        &c.no_estimable_cells,
        &c.transitions_file,
        &c.invalid_pose,
        &c.recording,
        &c.recording_file,
        &c.truncated_recording,
        &c.corrupt_recording,
        &c.recording_schema,
    ] {
        let class = class.bind(py);
        m.add(class.name()?, class)?;
    }
    Ok(())
}
