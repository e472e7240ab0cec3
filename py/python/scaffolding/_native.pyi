"""The Rust extension (crate ``scaffolding-py``); use the Gymnasium classes instead."""

import os
from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "AGENT_SIZE",
    "DEFAULT_SCENARIO",
    "DISTANCE_DIM",
    "DOMAIN_HALF",
    "ENV_DEFAULTS",
    "ESTIMATORS",
    "FRAMES",
    "GOAL_RADIUS",
    "MAX_ENVS",
    "RANGE_RADIUS",
    "RANKING_DEFAULTS",
    "RENDER_SIZE",
    "SCENARIOS",
    "UNITS",
    "Batch",
    "BufferLengthError",
    "CheckpointError",
    "CorruptRecordingError",
    "CurriculumSampler",
    "InvalidActionError",
    "InvalidConfigError",
    "InvalidDataError",
    "InvalidPoseError",
    "InvalidStateError",
    "InvalidTaskError",
    "NoEstimableCellsError",
    "NoGlancesError",
    "NonFiniteInputError",
    "NonFiniteStateError",
    "PolicyError",
    "PoseIndex",
    "RecordingError",
    "RecordingFileError",
    "RecordingSchemaError",
    "Report",
    "ScaffoldingError",
    "SimulatorError",
    "Table9Config",
    "Table10Config",
    "TactileSimulator",
    "TooManyClustersError",
    "TransitionsFileError",
    "TruncatedRecordingError",
    "TuneConfig",
    "UnknownNameError",
    "World",
    "assign",
    "bench_batch",
    "eval_steps",
    "kmeans",
    "mutual_information",
    "num_threads",
    "rank_actions",
    "rank_logged",
    "rank_logged_file",
    "read_glances",
    "score_curve",
    "set_num_threads",
    "train_linear",
    "write_glances",
]

MAX_ENVS: int
ENV_DEFAULTS: dict[str, Any]
RANKING_DEFAULTS: dict[str, Any]
DEFAULT_SCENARIO: str
DISTANCE_DIM: int
AGENT_SIZE: int
RENDER_SIZE: int
DOMAIN_HALF: float
GOAL_RADIUS: float
RANGE_RADIUS: float
SCENARIOS: list[str]
FRAMES: list[str]
ESTIMATORS: list[str]
UNITS: list[str]

class ScaffoldingError(Exception):
    """Base class of every error raised by scaffolding."""

class UnknownNameError(ScaffoldingError, ValueError):
    """A scenario, frame, estimator or unit name that does not exist."""

class InvalidActionError(ScaffoldingError, ValueError):
    """An action that is not an integer in the action space, or actions of the wrong shape or
    dtype."""

class InvalidTaskError(ScaffoldingError, ValueError):
    """A start task that is malformed, non-finite, overlapping or outside the walls."""

class InvalidConfigError(ScaffoldingError, ValueError):
    """An environment argument or reset option outside its domain."""

class BufferLengthError(ScaffoldingError, ValueError):
    """A buffer of the wrong length."""

class InvalidStateError(ScaffoldingError, ValueError):
    """A pickled state that cannot be decoded."""

class NonFiniteInputError(ScaffoldingError, ValueError):
    """A NaN or infinite observation or reward handed to a learner, reported at the step where it
    entered."""

class CheckpointError(ScaffoldingError, ValueError):
    """A training checkpoint that cannot be read: truncated, corrupted or not a checkpoint."""

class PolicyError(ScaffoldingError, ValueError):
    """An exported policy directory that is not one this package writes, or whose weights do not
    match its card."""

class NonFiniteStateError(ScaffoldingError, RuntimeError):
    """The physics produced a non-finite state; the episode cannot continue, reset the world."""

class InvalidDataError(ScaffoldingError, ValueError):
    """Input data (points, centroids, transitions) of the wrong shape, dtype or length, with NaN or
    infinite values, or with ids out of range."""

class TooManyClustersError(ScaffoldingError, ValueError):
    """More K-Means clusters requested than there are points."""

class NoEstimableCellsError(ScaffoldingError, ValueError):
    """No state has enough visits for a mutual-information estimate, so the mean is undefined."""

class TransitionsFileError(ScaffoldingError, OSError):
    """A transitions file that cannot be read (missing, or not a valid .npz archive)."""

class InvalidPoseError(ScaffoldingError, ValueError):
    """A tactile glance pose outside x ∈ [−1, 1], φ ∈ [−0.3π, 0.3π], or not finite."""

class SimulatorError(ScaffoldingError, RuntimeError):
    """The tactile simulator failed inside a glance, an internal error at that pose; the message
    names the object, the pose and what failed."""

class RecordingError(ScaffoldingError):
    """Base class of the errors reading or writing an MCAP recording."""

class RecordingFileError(RecordingError, OSError):
    """A recording that cannot be opened, read, written or renamed."""

class TruncatedRecordingError(RecordingError, ValueError):
    """A recording that ends before its footer (a killed writer or a cut copy); open it with
    recover=True to read its intact chunks."""

class CorruptRecordingError(RecordingError, ValueError):
    """A recording whose bytes are damaged: a bad magic, a failed CRC, a malformed record."""

class RecordingSchemaError(RecordingError, ValueError):
    """A recording whose messages do not follow their schema."""

class NoGlancesError(RecordingError, ValueError):
    """A complete recording that holds no tactile glances where a glance dataset is expected (a
    recording of world episodes, say)."""

def set_num_threads(n: int | None = None) -> None: ...
def num_threads() -> int: ...
def bench_batch(
    actions: npt.NDArray[np.int64], *, scenario: object, seed: int, **arguments: object
) -> float: ...
def kmeans(
    points: npt.NDArray[np.float32],
    *,
    k: int,
    seed: int,
    max_iterations: int,
    tolerance: float,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int64], npt.NDArray[np.float64], int, bool]: ...
def assign(
    points: npt.NDArray[np.float32], centroids: npt.NDArray[np.float32]
) -> npt.NDArray[np.int64]: ...
def mutual_information(
    states: npt.NDArray[np.uint32],
    actions: npt.NDArray[np.uint32],
    next_states: npt.NDArray[np.uint32],
    *,
    n_states: int,
    n_actions: int,
    estimator: str,
    unit: str,
    min_visits: int,
) -> tuple[
    float,
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint64],
    int,
    int,
    str,
    str,
]: ...
def rank_actions(
    *,
    scenario: str,
    frames: list[str] | None,
    cells: list[int],
    samples: int,
    transitions: int,
    repeats: int,
    estimator: str,
    unit: str,
    seed: int,
    placements: str,
    states: str,
    tool_axis: str,
) -> dict[str, Any]: ...
def rank_logged(
    state: npt.NDArray[np.float32] | npt.NDArray[np.uint32],
    action: npt.NDArray[np.uint32],
    next_state: npt.NDArray[np.float32] | npt.NDArray[np.uint32],
    action_set: npt.NDArray[np.uint32],
    *,
    cells: list[int],
    repeats: int,
    estimator: str,
    unit: str,
    seed: int,
) -> dict[str, Any]: ...
def rank_logged_file(
    path: str | os.PathLike[str],
    *,
    cells: list[int],
    repeats: int,
    estimator: str,
    unit: str,
    seed: int,
) -> dict[str, Any]: ...
def read_glances(
    path: str | os.PathLike[str], *, recover: bool = False
) -> tuple[
    npt.NDArray[np.float32],
    npt.NDArray[np.float32],
    npt.NDArray[np.float32],
    list[str],
    list[str],
    dict[str, str],
    list[str],
    str | None,
]: ...
def write_glances(
    path: str | os.PathLike[str],
    *,
    objects: list[str],
    poses: npt.NDArray[np.float32],
    events: list[str],
    depths: npt.NDArray[np.float32],
    pressure: npt.NDArray[np.float32],
    command: str,
    seed: int,
) -> int: ...
def train_linear(
    *,
    scenario: str,
    frame: str,
    repr: str,
    preset: str,
    steps: int,
    eval_points: int,
    eval_episodes: int,
    runs: int,
    seed: int,
) -> dict[str, Any]: ...
def eval_steps(*, steps: int, eval_points: int) -> list[int]: ...
def score_curve(
    *,
    steps: int,
    eval_points: int,
    reward: list[float],
    success: list[float],
    success_threshold: float,
) -> tuple[float, int | None]: ...

@final
class Report:
    @property
    def value(self) -> dict[str, Any]: ...
    @property
    def json(self) -> str: ...
    @property
    def text(self) -> str: ...

@final
class Table9Config:
    def __new__(cls, **arguments: object) -> Table9Config: ...
    def arguments(self) -> dict[str, Any]: ...
    def rows(self) -> list[str]: ...
    def run(self, row: int, run: int) -> dict[str, Any]: ...
    def ranking(self) -> dict[str, Any] | None: ...
    def report(
        self,
        rows: list[list[dict[str, Any]]],
        ranking: dict[str, Any] | None,
        wall_seconds: float,
        command: str,
    ) -> Report: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    @classmethod
    def _from_json(cls, text: str) -> Table9Config: ...

@final
class Table10Config:
    def __new__(cls, **arguments: object) -> Table10Config: ...
    def arguments(self) -> dict[str, Any]: ...
    def rows(self) -> list[str]: ...
    def run(self, row: int, run: int) -> dict[str, Any]: ...
    def report(
        self, rows: list[list[dict[str, Any]]], wall_seconds: float, command: str
    ) -> Report: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    @classmethod
    def _from_json(cls, text: str) -> Table10Config: ...

@final
class TuneConfig:
    def __new__(cls, **arguments: object) -> TuneConfig: ...
    def arguments(self) -> dict[str, Any]: ...
    def trials(self) -> list[dict[str, Any]]: ...
    def run(self, trial: int, run: int) -> dict[str, Any]: ...
    def report(self, trials: list[list[dict[str, Any]]], wall_seconds: float) -> Report: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    @classmethod
    def _from_json(cls, text: str) -> TuneConfig: ...

@final
class CurriculumSampler:
    def __new__(
        cls,
        *,
        strategy: str,
        metric: str,
        n_source: int,
        cluster_samples: int,
        seed: int,
    ) -> CurriculumSampler: ...
    def next_task(self) -> list[float] | None: ...
    def report(self, solved: bool) -> None: ...
    @property
    def remaining(self) -> int: ...
    @property
    def solved(self) -> int: ...
    @property
    def task_set(self) -> list[list[float]] | None: ...
    @property
    def strategy(self) -> str: ...
    @property
    def metric(self) -> str: ...
    @property
    def n_source(self) -> int: ...

@final
class World:
    def __new__(cls, *, scenario: object, seed: int, **arguments: object) -> World: ...
    def reseed(self, seed: int) -> None: ...
    def reset(self) -> tuple[Any, dict[str, Any]]: ...
    def reset_to(self, task: object) -> tuple[Any, dict[str, Any]]: ...
    def step(self, action: object) -> tuple[Any, float, bool, bool, dict[str, Any]]: ...
    def observe(self) -> Any: ...
    def render_rgb(self) -> npt.NDArray[np.uint8]: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def action_mask(self) -> npt.NDArray[np.bool_]: ...
    @property
    def distances(self) -> npt.NDArray[np.float32]: ...
    @property
    def current_task(self) -> npt.NDArray[np.float32]: ...
    @property
    def start_task(self) -> npt.NDArray[np.float32]: ...
    @property
    def steps(self) -> int: ...
    @property
    def contacted(self) -> bool: ...
    @property
    def selected(self) -> int: ...
    @property
    def scenario(self) -> str: ...
    @property
    def frame(self) -> str: ...
    @property
    def arguments(self) -> dict[str, Any]: ...
    def bench_steps(self, actions: npt.NDArray[np.int64]) -> float: ...
    def state(self) -> bytes: ...
    @classmethod
    def from_state(cls, state: bytes) -> World: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...

@final
class Batch:
    def __new__(cls, *, n: object, scenario: object, seed: int, **arguments: object) -> Batch: ...
    def reset(self, seeds: list[int | None], tasks: list[object | None] | None = None) -> None: ...
    def step(self, actions: object) -> bool: ...
    def render_rgb(self, index: int) -> npt.NDArray[np.uint8]: ...
    def __len__(self) -> int: ...
    @property
    def arguments(self) -> dict[str, Any]: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def distances(self) -> npt.NDArray[np.float32]: ...
    @property
    def images(self) -> npt.NDArray[Any] | None: ...
    @property
    def rewards(self) -> npt.NDArray[np.float64]: ...
    @property
    def terminated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def truncated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def executed_action(self) -> npt.NDArray[np.int64]: ...
    @property
    def stepped(self) -> npt.NDArray[np.bool_]: ...
    @property
    def first_contact(self) -> npt.NDArray[np.bool_]: ...
    @property
    def task(self) -> npt.NDArray[np.float32]: ...
    @property
    def action_mask(self) -> npt.NDArray[np.bool_]: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    @classmethod
    def _from_state(cls, state: bytes) -> Batch: ...

@final
class TactileSimulator:
    def __new__(cls, *, model: str, noise: bool) -> TactileSimulator: ...
    def glance(
        self, object: str, x: float, phi: float, *, seed: int
    ) -> tuple[npt.NDArray[np.float32], str]: ...
    @property
    def objects(self) -> list[str]: ...
    @property
    def model(self) -> str: ...

@final
class PoseIndex:
    def __new__(cls, poses: npt.ArrayLike, labels: npt.ArrayLike, n_objects: int) -> PoseIndex: ...
    def nearest(self, labels: npt.ArrayLike, poses: npt.ArrayLike) -> npt.NDArray[np.int64]: ...
