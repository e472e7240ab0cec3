"""Where haptic glances come from, behind one small interface.

A glance source knows a list of ``objects`` and answers a batch of glances at once:
``glance(labels, poses)`` takes ``labels`` ``(B,)`` (indices into ``objects``) and ``poses``
``(B, 2)`` ``[x, phi]`` with ``x`` in [-1, 1] and ``phi`` in [-0.3π, 0.3π] (radians), and
returns the pressure images ``(B, 16, 16)`` float32. Three sources:

* :class:`RecordedSource` — a recorded dataset (the thesis' training data, §12.1.4): each glance
  is the recorded one of the same object whose pose is nearest, measured in the normalised
  pose ``(x, phi / 0.3π)``. :meth:`RecordedSource.from_mcap` opens a dataset file through
  :class:`scaffolding.tactile.GlanceFile`.
* :class:`LiveSource` — every glance simulated by a simulator object with ``objects`` and
  ``glance(object, x, phi) -> (pressure, event)``, such as :class:`scaffolding.tactile.Simulator`
  (the thesis' "Simulation" column).
* :class:`SyntheticSource` — analytic imprints of four toy profiles, for tests without the
  simulator. :meth:`SyntheticSource.grid_dataset` records them on the thesis' 41 × 41 grid.

>>> import numpy as np
>>> toy = SyntheticSource()
>>> data = toy.grid_dataset()
>>> data.objects == toy.objects, len(data)
(True, 6724)
>>> poses = np.array([[0.6, 0.0], [-0.6, 0.1]])
>>> data.glance(np.array([1, 3]), poses).shape
(2, 16, 16)
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Sequence
from typing import Any, ClassVar, Protocol

import numpy as np
import numpy.typing as npt

from scaffolding._native import InvalidDataError, RecordingError
from scaffolding.tactile import PHI_MAX, GlanceFile, PoseIndex, normalised_pose

__all__ = [
    "PHI_MAX",
    "TAXELS",
    "GlanceSource",
    "LiveSource",
    "RecordedSource",
    "SyntheticSource",
    "normalised_pose",
]
#: Taxels per side of the Myrmex-like sensor.
TAXELS = 16

FloatArray = npt.NDArray[np.float32]


class GlanceSource(Protocol):
    """Answers batches of haptic glances onto known objects."""

    @property
    def objects(self) -> Sequence[str]:
        """The object names; labels index into this list."""
        ...

    def glance(self, labels: npt.NDArray[np.int64], poses: npt.NDArray[Any]) -> FloatArray:
        """Pressure images ``(B, 16, 16)`` float32 for ``labels`` ``(B,)`` at ``poses``
        ``(B, 2)`` ``[x, phi]``."""
        ...


def _check_batch(labels: npt.NDArray[Any], poses: npt.NDArray[Any], n_objects: int) -> None:
    if labels.ndim != 1 or poses.shape != (labels.shape[0], 2):
        raise InvalidDataError(
            f"labels must be (B,) and poses (B, 2), got {labels.shape} and {poses.shape}"
        )
    if labels.size and (labels.min() < 0 or labels.max() >= n_objects):
        raise InvalidDataError(
            f"labels must index {n_objects} objects, got {labels.min()}..{labels.max()}"
        )


class RecordedSource:
    """A recorded glance dataset; each glance returns the nearest recorded pose's image.

    ``pressure`` is ``(N, 16, 16)``, ``poses`` ``(N, 2)`` ``[x, phi]``, ``labels`` ``(N,)``
    indices into ``objects``. Distances are Euclidean in the normalised pose
    ``(x, phi / 0.3π)``; ties go to the first recorded glance (the lookup is
    :class:`scaffolding.tactile.PoseIndex`). ``model`` and ``sensor`` say what recorded the
    glances (a recording's metadata). Arrays that do not fit raise
    :class:`scaffolding.InvalidDataError`.
    """

    def __init__(
        self,
        pressure: npt.ArrayLike,
        poses: npt.ArrayLike,
        labels: npt.ArrayLike,
        objects: Sequence[str],
        *,
        model: str = "patch",
        sensor: str = "unknown",
    ) -> None:
        pressure_a = np.ascontiguousarray(pressure, dtype=np.float32)
        poses_a = np.asarray(poses, dtype=np.float64)
        labels_a = np.asarray(labels, dtype=np.int64)
        n = labels_a.shape[0] if labels_a.ndim == 1 else -1
        if pressure_a.shape != (n, TAXELS, TAXELS) or poses_a.shape != (n, 2):
            raise InvalidDataError(
                "pressure must be (N, 16, 16), poses (N, 2) and labels (N,), got "
                f"{pressure_a.shape}, {poses_a.shape} and {labels_a.shape}"
            )
        if not (np.isfinite(pressure_a).all() and np.isfinite(poses_a).all()):
            raise InvalidDataError("pressure and poses must be finite")
        if n == 0:
            raise InvalidDataError("the dataset holds no glances")
        self._objects = list(objects)
        missing = sorted(set(range(len(self._objects))) - set(np.unique(labels_a).tolist()))
        if missing or (labels_a.size and labels_a.max() >= len(self._objects)):
            raise InvalidDataError(
                f"every object needs recorded glances and labels must index {len(self._objects)} "
                f"objects (objects without glances: {[self._objects[i] for i in missing]})"
            )
        self._pressure = pressure_a
        self._index = PoseIndex(poses_a, labels_a, len(self._objects))
        self.model = model
        """the contact model that recorded the glances (``patch`` or ``point``)"""
        self.sensor = sensor
        """the sensor that recorded them (``arm``, ``floating``, ``synthetic``)"""

    @property
    def objects(self) -> list[str]:
        """The object names; labels index into this list."""
        return self._objects

    def __len__(self) -> int:
        return len(self._pressure)

    @classmethod
    def from_mcap(cls, path: str | os.PathLike[str]) -> RecordedSource:
        """Opens an MCAP glance file with :class:`scaffolding.tactile.GlanceFile`; a file it
        cannot read raises the same error, with the file's name."""
        try:
            data = GlanceFile(path)
        except RecordingError as e:
            if os.fspath(path) in str(e):
                raise
            raise type(e)(f"{os.fspath(path)}: {e}") from e
        return cls(
            data.pressure,
            data.poses,
            data.labels,
            data.objects,
            model=data.metadata.get("model", "patch"),
            sensor=data.metadata.get("sensor", "unknown"),
        )

    @classmethod
    def from_npz(cls, path: str | os.PathLike[str]) -> RecordedSource:
        """Opens an ``.npz`` with arrays ``pressure``, ``poses``, ``labels``, ``objects`` and
        optionally ``model`` and ``sensor`` (as written by
        ``scaffolding.tactile.GlanceFile.save_npz``), as data only (numpy's
        ``allow_pickle`` stays off). A file that is no such archive raises
        :class:`scaffolding.InvalidDataError`, one that cannot be read ``OSError``."""
        try:
            with np.load(path) as f:
                arrays = [f[name] for name in ("pressure", "poses", "labels", "objects")]
                model = str(f["model"]) if "model" in f else "patch"
                sensor = str(f["sensor"]) if "sensor" in f else "unknown"
        except (KeyError, ValueError, zipfile.BadZipFile, EOFError) as e:
            raise InvalidDataError(f"{os.fspath(path)} is not a glance dataset .npz: {e}") from e
        pressure, poses, labels, objects = arrays
        return cls(pressure, poses, labels, [str(o) for o in objects], model=model, sensor=sensor)

    def nearest(
        self, labels: npt.NDArray[np.int64], poses: npt.NDArray[Any]
    ) -> npt.NDArray[np.int64]:
        """Row of the nearest recorded glance of each label's object."""
        labels = np.asarray(labels, dtype=np.int64)
        poses = np.asarray(poses)
        _check_batch(labels, poses, len(self._objects))
        return self._index.nearest(labels, poses)

    def glance(self, labels: npt.NDArray[np.int64], poses: npt.NDArray[Any]) -> FloatArray:
        """The recorded images nearest to ``poses``, ``(B, 16, 16)`` float32."""
        return self._pressure[self.nearest(labels, poses)]


class LiveSource:
    """Each glance simulated: wraps an object with ``objects`` and
    ``glance(object, x, phi) -> (pressure (16, 16), event)`` (duck-typed, e.g.
    :class:`scaffolding.tactile.Simulator`).

    ``objects`` fixes the label order (pass the training dataset's, so labels mean the same
    objects); by default the simulator's own. The last batch's events are kept in
    :attr:`events`.
    """

    def __init__(self, simulator: Any, objects: Sequence[str] | None = None) -> None:
        self._simulator = simulator
        names = list(simulator.objects)
        self._objects = names if objects is None else list(objects)
        unknown = sorted(set(self._objects) - set(names))
        if unknown:
            raise InvalidDataError(f"the simulator has no objects {unknown}; it has {names}")
        self.events: list[str] = []

    @property
    def objects(self) -> list[str]:
        """The object names; labels index into this list."""
        return self._objects

    def glance(self, labels: npt.NDArray[np.int64], poses: npt.NDArray[Any]) -> FloatArray:
        """One simulated glance per row, ``(B, 16, 16)`` float32."""
        labels = np.asarray(labels, dtype=np.int64)
        poses = np.asarray(poses, dtype=np.float64)
        _check_batch(labels, poses, len(self._objects))
        out = np.empty((labels.shape[0], TAXELS, TAXELS), dtype=np.float32)
        self.events = []
        for i, (label, (x, phi)) in enumerate(zip(labels.tolist(), poses.tolist(), strict=True)):
            pressure, event = self._simulator.glance(self._objects[label], x, phi)
            out[i] = pressure
            self.events.append(str(event))
        return out


class SyntheticSource:
    """Analytic imprints of four toy height profiles along ``x`` (constant along ``y``).

    ``flat``; ``bump-left`` and ``bump-right``, a Gaussian bump at ``x = ∓0.6``; ``two-bumps``,
    both. The sensor covers ``x ± 0.3`` (16 columns), tilted by ``phi``; it is pressed in
    ``depth`` beyond its first contact and each taxel reads its penetration in units of
    ``depth`` (so the peak is 1). Away from the bumps all four look flat: one random glance
    cannot always tell them apart, and where the next glance goes matters. ``noise`` adds
    Gaussian noise (standard deviation ``noise``) drawn from a stream seeded by ``seed``.
    """

    OBJECTS = ("flat", "bump-left", "bump-right", "two-bumps")
    _BUMPS: ClassVar[dict[str, tuple[float, ...]]] = {
        "flat": (),
        "bump-left": (-0.6,),
        "bump-right": (0.6,),
        "two-bumps": (-0.6, 0.6),
    }

    def __init__(
        self, *, noise: float = 0.0, seed: int = 0, half_width: float = 0.3, depth: float = 0.05
    ) -> None:
        self._noise = float(noise)
        self._rng = np.random.default_rng(seed)
        self._half_width = float(half_width)
        self._depth = float(depth)

    @property
    def objects(self) -> list[str]:
        """The object names; labels index into this list."""
        return list(self.OBJECTS)

    def heights(self, label: int, s: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """The profile of object ``label`` at positions ``s``."""
        h = np.zeros_like(s)
        for centre in self._BUMPS[self.OBJECTS[label]]:
            h += 0.15 * np.exp(-0.5 * ((s - centre) / 0.12) ** 2)
        return h

    def glance(self, labels: npt.NDArray[np.int64], poses: npt.NDArray[Any]) -> FloatArray:
        """The imprints ``(B, 16, 16)`` float32 for ``labels`` at ``poses``."""
        labels = np.asarray(labels, dtype=np.int64)
        poses = np.asarray(poses, dtype=np.float64)
        _check_batch(labels, poses, len(self.OBJECTS))
        offsets = self._half_width * np.linspace(-1.0, 1.0, TAXELS)
        s = poses[:, :1] + offsets[None, :]
        h = np.zeros_like(s)
        for o in range(len(self.OBJECTS)):
            rows = labels == o
            h[rows] = self.heights(o, s[rows])
        # Height of the surface above the tilted sensor plane, then pressed in by `depth`.
        gap = h - np.tan(poses[:, 1:]) * offsets[None, :]
        column = np.clip(gap - gap.max(axis=1, keepdims=True) + self._depth, 0.0, None)
        image = np.repeat((column / self._depth)[:, None, :], TAXELS, axis=1)
        if self._noise > 0.0:
            image = image + self._noise * self._rng.standard_normal(image.shape)
        return image.astype(np.float32)

    def grid_dataset(self, per_axis: int = 41) -> RecordedSource:
        """Records every object on a ``per_axis`` × ``per_axis`` grid over
        ``x`` ∈ [-1, 1], ``phi`` ∈ [-0.3π, 0.3π] (41 × 41 as in §12.1.4)."""
        x, phi = np.meshgrid(
            np.linspace(-1.0, 1.0, per_axis), np.linspace(-PHI_MAX, PHI_MAX, per_axis)
        )
        grid = np.stack([x.ravel(), phi.ravel()], axis=1)
        n = len(self.OBJECTS)
        labels = np.repeat(np.arange(n, dtype=np.int64), len(grid))
        poses = np.tile(grid, (n, 1))
        return RecordedSource(
            self.glance(labels, poses), poses, labels, self.objects, sensor="synthetic"
        )
