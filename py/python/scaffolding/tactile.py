"""Tactile glance datasets: MCAP files of haptic glances, as numpy arrays.

A dataset file holds one message pair per glance (see ``docs/recording.md``): a 16 × 16
pressure image as ``foxglove.RawImage`` (``32FC1``) on ``/tactile/pressure``, and its pose,
object, event and contact depth as ``scaffolding.Glance`` on ``/tactile/glance``. The files open
in Foxglove and with the plain ``mcap`` package; :class:`Dataset` reads them through the Rust
reader, which checks every CRC.

Units: ``x`` is the position across the object's exploration zone, normalised to [-1, 1];
``phi`` the tilt about the zone's y axis in radians, in [-0.3π, 0.3π]; ``depths`` millimetres
moved after first contact; pressure per taxel in units of the sensor's full scale (0 to 1).

Errors: a file that cannot be read raises :class:`scaffolding.RecordingFileError` (an
``OSError``); one that ends before its footer :class:`scaffolding.TruncatedRecordingError`,
damaged bytes :class:`scaffolding.CorruptRecordingError`, messages that do not follow the
schema :class:`scaffolding.RecordingSchemaError` (all three ``ValueError``). Every one derives
from :class:`scaffolding.RecordingError`. ``Dataset(path, recover=True)`` reads a damaged or
unfinished file (e.g. the ``.partial`` of a killed recording) up to its last intact chunk.

>>> import numpy as np, tempfile, pathlib
>>> from scaffolding import tactile
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = pathlib.Path(tmp) / "glances.mcap"
...     written = tactile.write_glances(
...         path, objects=["edge", "flat"], poses=[[0.0, 0.1], [0.5, -0.2]],
...         events=["contact", "no_contact"], depths=[0.8, 0.0],
...         pressure=np.full((2, 16, 16), 0.25, dtype=np.float32))
...     data = tactile.Dataset(path)
>>> written, len(data), data.objects, data.labels.tolist(), data.pressure.shape
(4, 2, ['edge', 'flat'], [0, 1], (2, 16, 16))
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from scaffolding import _native

__all__ = ["Dataset", "write_glances"]


class Dataset:
    """The glances of an MCAP dataset file, as arrays.

    Attributes:
        pressure: ``(N, 16, 16)`` float32, pressure per taxel (full scale = 1).
        poses: ``(N, 2)`` float32, ``[x, phi]`` of each glance.
        depths: ``(N,)`` float32, contact depth in millimetres.
        object_names: ``(N,)`` the object name of each glance.
        objects: the distinct object names, sorted; ``labels`` index into it.
        labels: ``(N,)`` int64, the index of each glance's object in ``objects``.
        events: ``(N,)`` how each glance ended (``contact``, ``no_contact``, ...).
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

    def __len__(self) -> int:
        return len(self.object_names)

    def __repr__(self) -> str:
        return f"Dataset({len(self)} glances, objects={self.objects})"

    def to_numpy(self) -> dict[str, npt.NDArray[np.generic]]:
        """The dataset as plain arrays (strings as fixed-width unicode, no pickling needed):
        ``pressure``, ``poses``, ``depths``, ``labels``, ``objects``, ``events``."""
        return {
            "pressure": self.pressure,
            "poses": self.poses,
            "depths": self.depths,
            "labels": self.labels,
            "objects": np.array(self.objects, dtype=np.str_),
            "events": np.array(self.events, dtype=np.str_),
        }

    def save_npz(self, path: str | os.PathLike[str]) -> None:
        """Writes :meth:`to_numpy` into a compressed ``.npz`` file."""
        arrays = self.to_numpy()
        np.savez_compressed(
            path,
            pressure=arrays["pressure"],
            poses=arrays["poses"],
            depths=arrays["depths"],
            labels=arrays["labels"],
            objects=arrays["objects"],
            events=arrays["events"],
        )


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
