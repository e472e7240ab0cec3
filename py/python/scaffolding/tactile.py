"""The tactile simulator (§12.1 of the thesis): haptic glances of a 16 × 16 taxel array.

The simulation runs in Rust (crate ``tactile`` on parry3d): a Myrmex-like array on a probe
explores four stimulus objects (``flat``, ``edge``, ``cylinder``, ``groove``), each in its own
exploration zone. A glance at pose ``(x, phi)`` (``x`` in [-1, 1] across the zone, ``phi`` in
[-0.3π, 0.3π] about the y axis) approaches above the pose, descends slowly and stops on the
first event: ``"tactile"`` (a taxel passed the threshold; the glance succeeded),
``"no-contact"``, ``"over-force"`` or ``"deviation"`` (the housing touched first).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from scaffolding import _native
from scaffolding._native import InvalidConfigError, InvalidPoseError
from scaffolding.infotheory import _name, _seed

__all__ = ["PHI_MAX", "Simulator"]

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
    line) or ``"point"`` (the thesis' Gaussians around a few contact points). With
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

    def glance(
        self, object: str, x: float, phi: float
    ) -> tuple[npt.NDArray[np.float32], str]:
        """Executes one haptic glance onto ``object`` at ``(x, phi)``.

        Returns the reading when the glance stopped, a ``(16, 16)`` float32 array in units of
        the sensor's full scale (rows along y, columns along x), and the event's name. Raises
        ``UnknownNameError`` for an unknown object and ``InvalidPoseError`` for a pose outside
        its range or not finite.
        """
        name = _name("object", object)
        pose = (_coordinate("x", x), _coordinate("phi", phi))
        noise_seed = int(self._rng.integers(2**63))
        return self._native.glance(name, *pose, seed=noise_seed)
