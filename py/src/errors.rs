//! The one place where Rust errors become Python exceptions.
//!
//! Every exception derives from `scaffolding.ScaffoldingError`; those that mean "you passed a
//! bad value" also derive from `ValueError`, a broken physics state or a failed simulator call
//! from `RuntimeError`, an unreadable transitions file from `OSError`. The classes are created
//! once, when the module is imported (`type(name, bases, namespace)`, since a PyO3 exception
//! type can have only one base), and are importable from `scaffolding` so that pickled
//! exceptions (e.g. from an `AsyncVectorEnv` worker) unpickle.

use pyo3::exceptions::{PyException, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// A base of an exception class: a built-in, or one of ours declared earlier in the table.
#[derive(Clone, Copy)]
enum Parent {
    Exception,
    ValueError,
    OSError,
    RuntimeError,
    Ours(Kind),
}

/// One exception class.
struct Class {
    name: &'static str,
    doc: &'static str,
    bases: &'static [Parent],
}

/// Declares every exception once: [`Kind`] (one variant per class) and [`TABLE`] (its name,
/// bases and docstring, in the order the classes are created, bases first).
macro_rules! exceptions {
    ($($(#[doc = $doc:literal])+ $kind:ident: $name:literal($($base:expr),+);)+) => {
        /// Which exception a failure raises.
        #[derive(Clone, Copy)]
        #[expect(dead_code, reason = "CheckpointError and PolicyError are only raised by the Python agents")]
        pub(crate) enum Kind {
            $($(#[doc = $doc])+ $kind,)+
        }

        const TABLE: &[Class] = &[$(Class {
            name: $name,
            doc: concat!($($doc),+),
            bases: &[$($base),+],
        },)+];
    };
}

exceptions! {
    /// Base class of every error raised by scaffolding.
    Base: "ScaffoldingError"(Parent::Exception);
    /// A scenario, frame, estimator or unit name that does not exist.
    UnknownName: "UnknownNameError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// An action that is not an integer in the action space, or actions of the wrong shape or
    /// dtype.
    InvalidAction: "InvalidActionError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// A start task that is malformed, non-finite, overlapping or outside the walls.
    InvalidTask: "InvalidTaskError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// An environment argument or reset option outside its domain.
    InvalidConfig: "InvalidConfigError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// A buffer of the wrong length.
    BufferLength: "BufferLengthError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// The physics produced a non-finite state; the episode cannot continue, reset the world.
    NonFinite: "NonFiniteStateError"(Parent::Ours(Kind::Base), Parent::RuntimeError);
    /// A pickled state that cannot be decoded.
    InvalidState: "InvalidStateError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// A NaN or infinite observation or reward handed to a learner, reported at the step
    /// where it entered.
    NonFiniteInput: "NonFiniteInputError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// A training checkpoint that cannot be read: truncated, corrupted or not a checkpoint.
    Checkpoint: "CheckpointError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// An exported policy directory that is not one this package writes, or whose weights do
    /// not match its card.
    Policy: "PolicyError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// Input data (points, centroids, transitions) of the wrong shape, dtype or length, with
    /// NaN or infinite values, or with ids out of range.
    InvalidData: "InvalidDataError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// More K-Means clusters requested than there are points.
    TooManyClusters: "TooManyClustersError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// No state has enough visits for a mutual-information estimate, so the mean is
    /// undefined.
    NoEstimableCells: "NoEstimableCellsError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// A transitions file that cannot be read (missing, or not a valid .npz archive).
    TransitionsFile: "TransitionsFileError"(Parent::Ours(Kind::Base), Parent::OSError);
    /// A tactile glance pose outside x ∈ [−1, 1], φ ∈ [−0.3π, 0.3π], or not finite.
    InvalidPose: "InvalidPoseError"(Parent::Ours(Kind::Base), Parent::ValueError);
    /// The tactile simulator failed inside a glance, an internal error at that pose; the
    /// message names the object, the pose and what failed.
    Simulator: "SimulatorError"(Parent::Ours(Kind::Base), Parent::RuntimeError);
    /// Base class of the errors reading or writing an MCAP recording.
    Recording: "RecordingError"(Parent::Ours(Kind::Base));
    /// A recording that cannot be opened, read, written or renamed.
    RecordingFile: "RecordingFileError"(Parent::Ours(Kind::Recording), Parent::OSError);
    /// A recording that ends before its footer (a killed writer or a cut copy); open it with
    /// recover=True to read its intact chunks.
    TruncatedRecording: "TruncatedRecordingError"(Parent::Ours(Kind::Recording), Parent::ValueError);
    /// A recording whose bytes are damaged: a bad magic, a failed CRC, a malformed record.
    CorruptRecording: "CorruptRecordingError"(Parent::Ours(Kind::Recording), Parent::ValueError);
    /// A recording whose messages do not follow their schema.
    RecordingSchema: "RecordingSchemaError"(Parent::Ours(Kind::Recording), Parent::ValueError);
    /// A complete recording that holds no tactile glances where a glance dataset is expected
    /// (a recording of world episodes, say).
    NoGlances: "NoGlancesError"(Parent::Ours(Kind::Recording), Parent::ValueError);
}

/// The classes, in [`TABLE`]'s order, created when the module is imported.
static CLASSES: PyOnceLock<Vec<Py<PyType>>> = PyOnceLock::new();

/// A Python exception of the given kind with a message.
pub(crate) fn error(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| match CLASSES.get(py) {
        Some(classes) => PyErr::from_type(classes[kind as usize].bind(py).clone(), message),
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
        world2d::Error::InvalidState(_) => Kind::InvalidState,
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
        E::Damaged { .. }
        | E::Rows { .. }
        | E::Missing { .. }
        | E::Invalid { .. }
        | E::Inconsistent { .. } => error(Kind::InvalidData, err.to_string()),
        E::Info(err) => from_info(err),
    }
}

/// The Python exception for a `tactile` error; each variant has exactly one class.
pub(crate) fn from_tactile(err: scaffolding::tactile::Error) -> PyErr {
    use scaffolding::tactile::Error as E;
    let kind = match &err {
        E::UnknownObject { .. } | E::UnknownModel(_) => Kind::UnknownName,
        E::PoseOutOfRange { .. } => Kind::InvalidPose,
        E::ObjectIndex { .. } | E::InvalidConfig(_) => Kind::InvalidConfig,
        E::NoGlances { .. } => Kind::InvalidData,
        E::Simulator { .. } => Kind::Simulator,
        // `tactile::Error` is non-exhaustive: a later variant is at least a ScaffoldingError.
        _ => Kind::Base,
    };
    error(kind, err.to_string())
}

/// The Python exception for a `linear_rl` error: an unknown preset, or else a configuration
/// the learner rejects.
pub(crate) fn from_learner(err: scaffolding::linear_rl::Error) -> PyErr {
    use scaffolding::linear_rl::Error as E;
    let kind = match &err {
        E::UnknownPreset { .. } => Kind::UnknownName,
        _ => Kind::InvalidConfig,
    };
    error(kind, err.to_string())
}

/// The Python exception for a representation name that does not parse.
pub(crate) fn from_repr(err: scaffolding::linear_rl::Error) -> PyErr {
    error(Kind::UnknownName, err.to_string())
}

/// The Python exception for a failure of the linear-learner pipeline; a world error raised
/// while learning keeps the world's class.
pub(crate) fn from_linear(err: scaffolding::linear::LinearError) -> PyErr {
    use scaffolding::linear::LinearError as E;
    match err {
        E::Learner(err) => from_learner(err),
        E::NonFiniteInput { .. } => error(Kind::NonFiniteInput, err.to_string()),
        E::Preset { .. } => error(Kind::UnknownName, err.to_string()),
        E::Curriculum(err) => from_curriculum(err),
        E::World(err) => from_world(err),
        E::Ranking(err) => from_ranking(err),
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

/// Creates the classes with `type(name, bases, namespace)`, since a PyO3 exception type can
/// have only one base.
fn create(py: Python<'_>) -> PyResult<Vec<Py<PyType>>> {
    let mut classes: Vec<Py<PyType>> = Vec::with_capacity(TABLE.len());
    for class in TABLE {
        let bases = class
            .bases
            .iter()
            .map(|base| match *base {
                Parent::Exception => py.get_type::<PyException>(),
                Parent::ValueError => py.get_type::<PyValueError>(),
                Parent::OSError => py.get_type::<PyOSError>(),
                Parent::RuntimeError => py.get_type::<PyRuntimeError>(),
                Parent::Ours(kind) => classes[kind as usize].bind(py).clone(),
            })
            .collect::<Vec<_>>();
        let namespace = PyDict::new(py);
        // Each `///` line of the table starts with a space; the lines join into one.
        let doc = class.doc.split_whitespace().collect::<Vec<_>>().join(" ");
        namespace.set_item("__doc__", doc)?;
        namespace.set_item("__module__", "scaffolding")?;
        let created =
            py.get_type::<PyType>()
                .call1((class.name, PyTuple::new(py, bases)?, namespace))?;
        classes.push(created.cast_into::<PyType>()?.unbind());
    }
    Ok(classes)
}

/// Creates the classes and adds them to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    for (class, created) in TABLE
        .iter()
        .zip(CLASSES.get_or_try_init(py, || create(py))?)
    {
        m.add(class.name, created.bind(py))?;
    }
    Ok(())
}
