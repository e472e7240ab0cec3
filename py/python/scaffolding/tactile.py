"""The tactile simulator (§12.1 of the thesis): haptic glances of a 16 × 16 taxel array.

The simulation runs in Rust (crate ``tactile`` on parry3d): a Myrmex-like array on a probe
explores four stimulus objects (``flat``, ``edge``, ``cylinder``, ``groove``), each in its own
exploration zone. A glance at pose ``(x, phi)`` (``x`` in [-1, 1] across the zone, ``phi`` in
[-0.3π, 0.3π] about the y axis) approaches above the pose, descends slowly and stops on the
first event: ``"tactile"`` (a taxel passed the threshold; the glance succeeded),
``"no-contact"``, ``"over-force"`` or ``"deviation"`` (the housing touched first).

Glance datasets are MCAP files with one message pair per glance (see ``docs/recording.md``):
a 16 × 16 pressure image as ``foxglove.RawImage`` (``32FC1``) on ``/tactile/pressure``, and its
pose, object, event and contact depth as ``scaffolding.Glance`` on ``/tactile/glance``. The files
open in Foxglove and with the plain ``mcap`` package; :class:`GlanceFile` reads them through the
Rust reader, which checks every CRC.

Units: ``x`` is the position across the object's exploration zone, normalised to [-1, 1];
``phi`` the tilt about the zone's y axis in radians, in [-0.3π, 0.3π]; ``depths`` millimetres
moved after first contact; pressure per taxel in units of the sensor's full scale (0 to 1).

Errors: a file that cannot be read raises :class:`scaffolding.RecordingFileError` (an
``OSError``); one that ends before its footer :class:`scaffolding.TruncatedRecordingError`,
damaged bytes :class:`scaffolding.CorruptRecordingError`, messages that do not follow the
schema :class:`scaffolding.RecordingSchemaError`, a complete file without glances (a
recording of world episodes, say) :class:`scaffolding.NoGlancesError` (all four
``ValueError``). Every one derives from :class:`scaffolding.RecordingError`.
``GlanceFile(path, recover=True)`` reads a damaged or unfinished file (e.g. the ``.partial``
of a killed recording) up to its last intact chunk.

>>> import numpy as np, tempfile, pathlib
>>> from scaffolding import tactile
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = pathlib.Path(tmp) / "glances.mcap"
...     written = tactile.write_glances(
...         path, objects=["edge", "flat"], poses=[[0.0, 0.1], [0.5, -0.2]],
...         events=["tactile", "no-contact"], depths=[0.8, 0.0],
...         pressure=np.full((2, 16, 16), 0.25, dtype=np.float32))
...     data = tactile.GlanceFile(path)
>>> written, len(data), data.objects, data.labels.tolist(), data.pressure.shape
(4, 2, ['edge', 'flat'], [0, 1], (2, 16, 16))
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffolding import _native
from scaffolding._common import atomic_write
from scaffolding._native import InvalidConfigError, InvalidPoseError
from scaffolding.infotheory import _name, _seed

__all__ = ["PHI_MAX", "GlanceFile", "PoseIndex", "Simulator", "normalised_pose", "write_glances"]

#: The largest tilt about the y axis (rad), 0.3π.
PHI_MAX = 0.3 * np.pi


def _coordinate(name: str, value: object) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise InvalidPoseError(f"{name} must be a real number, got {value!r:.80}")
    try:
        return float(value)
    except OverflowError:
        raise InvalidPoseError(f"{name} must be finite, got {value}") from None


class Simulator:
    """Haptic glances onto the stimulus objects with the Myrmex sensor's defaults.

    ``model`` is ``"patch"`` (every taxel follows its own penetration, so an edge images as a
    line) or ``"point"`` (the thesis' Gaussians around two contact points). With
    ``noise=False`` readings are noise-free and not quantised; otherwise each glance gets a
    few levels of Gaussian noise and is quantised to 4096 levels, drawn from a stream seeded
    by ``seed``: the same seed gives the same sequence of readings.

    >>> sim = Simulator(seed=0)
    >>> sim.objects
    ['flat', 'edge', 'cylinder', 'groove']
    >>> pressure, event = sim.glance("edge", 0.0, 0.0)
    >>> pressure.shape, pressure.dtype, event
    ((16, 16), dtype('float32'), 'tactile')
    """

    def __init__(self, *, model: str = "patch", noise: bool = True, seed: int = 0) -> None:
        if not isinstance(noise, (bool, np.bool_)):
            raise InvalidConfigError(f"noise must be a bool, got {noise!r:.80}")
        self._native = _native.TactileSimulator(model=_name("model", model), noise=bool(noise))
        self._rng = np.random.default_rng(_seed(seed))

    @property
    def objects(self) -> list[str]:
        """The stimulus names, in zone order."""
        return self._native.objects

    @property
    def model(self) -> str:
        """The contact model, ``"patch"`` or ``"point"``."""
        return self._native.model

    def glance(self, object: str, x: float, phi: float) -> tuple[npt.NDArray[np.float32], str]:
        """Executes one haptic glance onto ``object`` at ``(x, phi)``.

        Returns the reading when the glance stopped, a ``(16, 16)`` float32 array in units of
        the sensor's full scale (rows along y, columns along x), and the event's name. Raises
        ``UnknownNameError`` for an unknown object, ``InvalidPoseError`` for a pose outside
        its range or not finite, and ``SimulatorError`` (a ``RuntimeError``) if the simulator
        fails inside the glance, naming the pose.
        """
        name = _name("object", object)
        pose = (_coordinate("x", x), _coordinate("phi", phi))
        noise_seed = int(self._rng.integers(2**63))
        return self._native.glance(name, *pose, seed=noise_seed)


def normalised_pose(poses: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """``[x, phi]`` → ``[x, phi / 0.3π]``, both in [-1, 1] (the metric of nearest poses)."""
    out = np.asarray(poses, dtype=np.float64).reshape(-1, 2).copy()
    out[:, 1] /= PHI_MAX
    return out


#: Nearest recorded pose of the same object, for batches of queries (crate ``tactile``'s
#: lookup; its docstring says how distance and ties are defined).
PoseIndex = _native.PoseIndex


class GlanceFile:
    """The glances of an MCAP dataset file, as arrays.

    Attributes:
        pressure: ``(N, 16, 16)`` float32, pressure per taxel (full scale = 1).
        poses: ``(N, 2)`` float32, ``[x, phi]`` of each glance.
        depths: ``(N,)`` float32, contact depth in millimetres.
        object_names: ``(N,)`` the object name of each glance.
        objects: the distinct object names, sorted; ``labels`` index into it.
        labels: ``(N,)`` int64, the index of each glance's object in ``objects``.
        events: ``(N,)`` how each glance ended (``tactile``, ``no-contact``, ...).
        metadata: what produced the file (``command``, ``seed``, ``version``, ``producer``).
        schemas: the schema names of the file's channels.
        damage: with ``recover=True``, what ended the read early (``None`` if nothing).
    """

    pressure: npt.NDArray[np.float32]
    poses: npt.NDArray[np.float32]
    depths: npt.NDArray[np.float32]
    object_names: list[str]
    objects: list[str]
    labels: npt.NDArray[np.int64]
    events: list[str]
    metadata: dict[str, str]
    schemas: list[str]
    damage: str | None

    def __init__(self, path: str | os.PathLike[str], *, recover: bool = False) -> None:
        (
            self.pressure,
            self.poses,
            self.depths,
            self.object_names,
            self.events,
            self.metadata,
            self.schemas,
            self.damage,
        ) = _native.read_glances(os.fspath(path), recover=recover)
        self.objects = sorted(set(self.object_names))
        index = {name: i for i, name in enumerate(self.objects)}
        self.labels = np.array([index[n] for n in self.object_names], dtype=np.int64)
        self._index: PoseIndex | None = None

    def __len__(self) -> int:
        return len(self.object_names)

    def nearest(self, labels: npt.ArrayLike, poses: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Index of the glance of object ``labels[i]`` recorded nearest to ``poses[i]`` (see
        :class:`PoseIndex`), for a whole batch at once."""
        if self._index is None:
            self._index = PoseIndex(self.poses, self.labels, len(self.objects))
        return self._index.nearest(labels, poses)

    def __repr__(self) -> str:
        return f"GlanceFile({len(self)} glances, objects={self.objects})"

    def to_numpy(self) -> dict[str, npt.NDArray[np.generic]]:
        """The dataset as plain arrays (strings as fixed-width unicode, no pickling needed):
        ``pressure``, ``poses``, ``depths``, ``labels``, ``objects``, ``events`` and, when the
        file names them, the contact ``model`` and the ``sensor``."""
        arrays: dict[str, npt.NDArray[np.generic]] = {
            "pressure": self.pressure,
            "poses": self.poses,
            "depths": self.depths,
            "labels": self.labels,
            "objects": np.array(self.objects, dtype=np.str_),
            "events": np.array(self.events, dtype=np.str_),
        }
        for key in ("model", "sensor"):
            if key in self.metadata:
                arrays[key] = np.array(self.metadata[key], dtype=np.str_)
        return arrays

    def save_npz(self, path: str | os.PathLike[str]) -> None:
        """Writes :meth:`to_numpy` into the compressed ``.npz`` file ``path``, atomically."""
        # Typed loosely: numpy's stub would match a keyword array against `allow_pickle`.
        arrays: dict[str, Any] = self.to_numpy()
        with atomic_write(path) as f:
            np.savez_compressed(f, **arrays)


def write_glances(
    path: str | os.PathLike[str],
    *,
    objects: Sequence[str],
    poses: npt.ArrayLike,
    events: Sequence[str],
    depths: npt.ArrayLike,
    pressure: npt.ArrayLike,
    command: str = "scaffolding.tactile.write_glances",
    seed: int = 0,
) -> int:
    """Writes glances into a new MCAP dataset file (through ``path.partial``, renamed when
    complete) and returns the number of messages written (two per glance).

    ``poses`` is ``(N, 2)`` ``[x, phi]``, ``depths`` ``(N,)``, ``pressure`` ``(N, 16, 16)``;
    all are stored as float32 and must be finite. ``command`` and ``seed`` go into the file's
    metadata. Shapes that do not match raise :class:`scaffolding.InvalidDataError`.
    """
    return _native.write_glances(
        os.fspath(path),
        objects=list(objects),
        poses=np.ascontiguousarray(poses, dtype=np.float32),
        events=list(events),
        depths=np.ascontiguousarray(depths, dtype=np.float32),
        pressure=np.ascontiguousarray(pressure, dtype=np.float32),
        command=command,
        seed=seed,
    )
