"""Ranking action sets by the mutual information between action and next state (§4, §9.1).

The "perceptive acting" scaffold on numpy arrays, in Rust (crates ``infotheory`` and
``scaffolding``; the same code as ``scaffolding rank-actions``):

* :func:`kmeans` clusters sensor vectors into K cells (k-means++ seeding, Lloyd's
  iterations), and :func:`assign` maps any vector to its cell (its nearest centroid, exactly);
* :func:`mutual_information` counts discrete transitions ``(s, a, s')`` and estimates, per
  state, ``M_s = H_s(S') − H_s(S'|A)`` and their mean ``⟨M⟩``;
* :func:`rank_actions` runs the whole ranking of our world's six frames, and
  :func:`rank_logged` (or :func:`rank_logged_file`) ranks the action sets of *any* environment
  from logged transitions.

Every function releases the GIL and runs on the package's thread pool
(:func:`scaffolding.set_num_threads`); results do not depend on the number of threads, and the
same seed gives bitwise the same result.

Errors: arrays of the wrong dtype, shape or length, with NaN or infinite values, or with ids
out of range raise :class:`scaffolding.InvalidDataError`; ``k`` larger than the number of
points :class:`scaffolding.TooManyClustersError`; a ``min_visits`` that no state reaches
:class:`scaffolding.NoEstimableCellsError`; other arguments outside their domain
:class:`scaffolding.InvalidConfigError`; unknown estimator, unit, scenario or frame names
:class:`scaffolding.UnknownNameError`. All are ``ValueError`` subclasses;
:func:`rank_logged_file` raises :class:`scaffolding.TransitionsFileError` (an ``OSError``)
for a file it cannot read.

Example: in state 0 each of four actions always leads to its own next state, so the action
decides the next state and ``M_0 = log2 4 = 2`` bits:

>>> import numpy as np
>>> from scaffolding import infotheory
>>> actions = np.arange(400) % 4
>>> mi = infotheory.mutual_information(np.zeros(400, dtype=int), actions, actions)
>>> round(mi.mean, 12), mi.per_state.round(12).tolist(), (mi.visited, mi.excluded)
(2.0, [2.0, nan, nan, nan], (1, 3))
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from typing import Any, TypedDict, cast

import numpy as np
import numpy.typing as npt
from typing_extensions import NotRequired

from scaffolding import _native
from scaffolding._native import (
    ESTIMATORS,
    UNITS,
    InvalidConfigError,
    InvalidDataError,
    UnknownNameError,
)

__all__ = [
    "ESTIMATORS",
    "PLACEMENTS",
    "STATE_SPACES",
    "TOOL_AXES",
    "UNITS",
    "KMeansResult",
    "MutualInformation",
    "RankedActionSet",
    "Ranking",
    "Readings",
    "assign",
    "kmeans",
    "mutual_information",
    "rank_actions",
    "rank_logged",
    "rank_logged_file",
]

_U32 = 2**32

PLACEMENTS = ("visited", "square", "reach")
"""Where :func:`rank_actions` draws the placements that build the cells (``placements``)."""
STATE_SPACES = ("joint", "crossed")
"""How :func:`rank_actions` turns a sensor vector into a state (``states``)."""
TOOL_AXES = ("m1-m3", "m1-m2")
"""The second axis of Target-Tool and Goal-Tool in :func:`rank_actions` (``tool_axis``)."""


@dataclasses.dataclass(frozen=True, eq=False)
class KMeansResult:
    """A fitted clustering (:func:`kmeans`)."""

    centroids: npt.NDArray[np.float32]
    """``(K, D)`` float32 cluster centres."""
    labels: npt.NDArray[np.int64]
    """``(N,)`` int64 cluster of every point (its nearest centroid, lowest index on ties)."""
    inertia: float
    """Sum of squared distances of the points to their centroids, at the end."""
    inertia_history: npt.NDArray[np.float64]
    """Inertia after the seeding and after every Lloyd update; never increases."""
    iterations: int
    """Lloyd updates run."""
    converged: bool
    """Whether the iterations stopped by the tolerance (or no assignment changed) rather than
    by ``max_iterations``."""


@dataclasses.dataclass(frozen=True, eq=False)
class MutualInformation:
    """Per-state estimates and their mean (:func:`mutual_information`).

    A state visited fewer than ``min_visits`` times (in particular an unvisited one) has no
    estimate: its entries of ``per_state``, ``entropy`` and ``conditional_entropy`` are NaN,
    and it is left out of ``mean`` rather than counted as 0. A state visited once has
    ``M_s = 0`` under every estimator.
    """

    mean: float
    """``⟨M⟩``: the mean of ``M_s`` over the states that have an estimate."""
    per_state: npt.NDArray[np.float64]
    """``(n_states,)`` ``M_s = H_s(S') − H_s(S'|A)``, NaN where a state has no estimate."""
    entropy: npt.NDArray[np.float64]
    """``(n_states,)`` ``H_s(S')``, NaN where a state has no estimate."""
    conditional_entropy: npt.NDArray[np.float64]
    """``(n_states,)`` ``H_s(S'|A)``, NaN where a state has no estimate."""
    visits: npt.NDArray[np.uint64]
    """``(n_states,)`` transitions that start in each state."""
    visited: int
    """States with at least one transition."""
    excluded: int
    """States without an estimate (unvisited or below ``min_visits``)."""
    estimator: str
    """The estimator used."""
    unit: str
    """``"bits"`` or ``"nats"``, the unit of every value."""


class RankedActionSet(TypedDict):
    """One action set at one number of cells K, as in the CLI's JSON."""

    frame: str
    """The frame (action set) name; for logged transitions, the action-set id as a string."""
    cells: int
    """K, the number of cells."""
    mean: float
    """Mean ``⟨M⟩`` over the repeats."""
    sem: float | None
    """Standard error of the mean, ``None`` for one repeat."""
    rank: int
    """Rank among the action sets at this K (1 = most mutual information)."""
    values: list[float]
    """``⟨M⟩`` of every repeat."""
    visited: list[int]
    """Cells visited in every repeat (beside ``values``): those of the K in which at least one
    of the action set's counted transitions starts, the cells that have an estimate. For
    logged cell ids, K is the file's state space and ``visited`` the action set's own part."""
    transitions: int
    """Transitions counted per repeat; ``transitions / mean(visited)`` is the mean number of
    visits of a visited cell."""


class Readings(TypedDict):
    """The readings of a ranking of our world (:func:`rank_actions`)."""

    placements: str
    states: str
    tool_axis: str


class Ranking(TypedDict):
    """The result of :func:`rank_actions` and :func:`rank_logged`: the CLI's JSON."""

    unit: str
    """``"bits"`` or ``"nats"``, the unit of every value."""
    estimator: str
    """The estimator used."""
    results: list[RankedActionSet]
    """Grouped by K in the order asked for, ranked within each K."""
    readings: NotRequired[Readings]
    """The readings of :func:`rank_actions` (absent for logged transitions)."""


# --- argument checks -------------------------------------------------------------------------


def _array(name: str, value: object) -> np.ndarray[Any, Any]:
    if isinstance(value, np.ndarray):
        return value
    try:
        return np.asarray(value)
    except Exception as error:  # numpy raises many kinds for ragged or odd input
        raise InvalidDataError(f"{name} must be a numeric array, got {value!r:.80}") from error


def _real_rows(name: str, value: object, *, ndim: int = 2) -> npt.NDArray[np.float32]:
    """A C-contiguous float32 array of ``ndim`` dimensions from any real (float or integer)
    array whose values are finite and fit in a float32."""
    array = _array(name, value)
    if array.dtype.kind not in "fiu":
        raise InvalidDataError(f"{name} must have a float or integer dtype, got {array.dtype}")
    if array.ndim != ndim:
        raise InvalidDataError(f"{name} must be a {ndim}-D array, got shape {array.shape}")
    if ndim == 2 and array.shape[1] == 0:
        raise InvalidDataError(f"{name} must have at least one column, got shape {array.shape}")
    if array.dtype.kind == "f" and not np.isfinite(array).all():
        raise InvalidDataError(f"{name} contains NaN or infinite values")
    with np.errstate(over="ignore"):
        converted = np.ascontiguousarray(array, dtype=np.float32)
    if not np.isfinite(converted).all():
        raise InvalidDataError(f"{name} has values that do not fit in a 32-bit float")
    return converted


def _ids(name: str, value: object) -> npt.NDArray[np.uint32]:
    """A C-contiguous uint32 array of non-negative integer ids below 2**32."""
    array = _array(name, value)
    if array.ndim != 1:
        raise InvalidDataError(f"{name} must be a 1-D array, got shape {array.shape}")
    if array.size == 0:
        raise InvalidDataError(f"{name} is empty")
    if array.dtype.kind not in "iu":
        raise InvalidDataError(f"{name} must have an integer dtype, got {array.dtype}")
    low, high = int(array.min()), int(array.max())
    if low < 0 or high >= _U32:
        bad = low if low < 0 else high
        raise InvalidDataError(f"{name} must lie in [0, 2**32), found {bad}")
    return np.ascontiguousarray(array, dtype=np.uint32)


def _count(name: str, value: object, minimum: int, maximum: int = 2**63 - 1) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidConfigError(f"{name} must be an integer, got {value!r:.80}")
    if not minimum <= int(value) <= maximum:
        raise InvalidConfigError(
            f"{name} must be an integer in [{minimum}, {maximum}], got {value}"
        )
    return int(value)


def _seed(value: object) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidConfigError(f"seed must be an integer, got {value!r:.80}")
    if not 0 <= int(value) < 2**64:
        raise InvalidConfigError(f"seed must be in [0, 2**64), got {value}")
    return int(value)


def _real(name: str, value: object) -> float:
    """A Python float from a real number (the native side checks its range)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise InvalidConfigError(f"{name} must be a real number, got {value!r:.80}")
    try:
        return float(value)
    except OverflowError:
        raise InvalidConfigError(f"{name} must be finite, got {value}") from None


def _name(what: str, value: object) -> str:
    if not isinstance(value, str):
        raise UnknownNameError(f"{what} must be a string, got {value!r:.80}")
    return value


def _cells(value: object) -> list[int]:
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        value = [value]
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InvalidConfigError(f"cells must be a sequence of integers, got {value!r:.80}")
    cells = [_count("every cell count", k, 1) for k in value]
    if not cells:
        raise InvalidConfigError("cells must name at least one number of cells")
    return cells


def _frames(value: object) -> list[str] | None:
    if value is None:
        return None
    if isinstance(value, str):
        return [value]
    if not isinstance(value, (Sequence, np.ndarray)):
        raise UnknownNameError(f"frames must be a sequence of frame names, got {value!r:.80}")
    return [_name("every frame", f) for f in value]


# --- the functions ---------------------------------------------------------------------------


def kmeans(
    points: npt.ArrayLike,
    k: int,
    *,
    seed: int = 0,
    max_iterations: int = 300,
    tolerance: float = 1e-4,
) -> KMeansResult:
    """Clusters the rows of ``points`` into ``k`` clusters.

    ``points``: a 2-D real array ``(N, D)`` (any float or integer dtype, converted to
    float32; NaN, infinite values or values beyond float32's range raise
    :class:`scaffolding.InvalidDataError`, as do other dtypes and shapes). ``k``: 1 ≤ k ≤ N
    (more raises :class:`scaffolding.TooManyClustersError`). Seeding is greedy k-means++
    drawn with ``seed``, the only randomness; then Lloyd's iterations, exact (every label is
    the brute-force nearest centroid), until no label changes, the total squared centroid
    shift of an update is at most ``tolerance`` × the mean per-dimension variance of the data
    (scikit-learn's rule), or ``max_iterations`` updates. Distances are computed in float32,
    sums and inertia in float64.
    """
    rows = _real_rows("points", points)
    if rows.shape[0] == 0:
        raise InvalidDataError("points has no rows")
    centroids, labels, history, iterations, converged = _native.kmeans(
        rows,
        k=_count("k", k, 1),
        seed=_seed(seed),
        max_iterations=_count("max_iterations", max_iterations, 0),
        tolerance=_real("tolerance", tolerance),
    )
    return KMeansResult(
        centroids=centroids,
        labels=labels,
        inertia=float(history[-1]) if len(history) else 0.0,
        inertia_history=history,
        iterations=iterations,
        converged=converged,
    )


def assign(points: npt.ArrayLike, centroids: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """The cell of every row of ``points``: the index of its nearest centroid (Euclidean,
    computed in float32; the lowest index on ties), exactly as brute force gives it.

    ``points`` ``(N, D)`` (N may be 0) and ``centroids`` ``(K, D)`` (K ≥ 1) are real arrays
    converted to float32 as in :func:`kmeans`; a different D raises
    :class:`scaffolding.InvalidDataError`.
    """
    rows = _real_rows("points", points)
    centres = _real_rows("centroids", centroids)
    if centres.shape[0] == 0:
        raise InvalidDataError("centroids is empty")
    if rows.shape[1] != centres.shape[1]:
        raise InvalidDataError(
            f"points have {rows.shape[1]} columns but centroids {centres.shape[1]}"
        )
    return _native.assign(rows, centres)


def mutual_information(
    states: npt.ArrayLike,
    actions: npt.ArrayLike,
    next_states: npt.ArrayLike,
    *,
    n_states: int | None = None,
    n_actions: int | None = None,
    estimator: str = "plug-in",
    unit: str = "bits",
    min_visits: int = 1,
) -> MutualInformation:
    """Estimates, for every state s, the mutual information ``M_s`` between the action and the
    next state of the transitions ``(states[i], actions[i], next_states[i])`` that start in s
    (eq. 4.7), and their mean ``⟨M⟩`` (eq. 4.8).

    The three arrays are 1-D integer ids of the same length N ≥ 1; states and next states lie
    in ``[0, n_states)`` (default: the largest id + 1), actions in ``[0, n_actions)``
    (default: the largest action + 1). ``estimator``: ``"plug-in"`` (maximum likelihood, the
    thesis'), ``"miller-madow"`` or ``"jackknife"`` (bias-corrected; these can be slightly
    negative when the action has no effect); ``unit``: ``"bits"`` or ``"nats"``.

    Memory grows with ``n_states`` (about 60 bytes a state), so pass the number of cells,
    not a generous bound; counts whose ``n_states² · n_actions`` exceeds 64 bits (the key of a
    transition) raise :class:`scaffolding.InvalidConfigError`. States with fewer than
    ``min_visits`` (≥ 1) transitions get NaN and are left out of the mean (see
    :class:`MutualInformation`); when no state qualifies, :class:`scaffolding.NoEstimableCellsError`
    is raised.
    """
    s, a, s2 = _ids("states", states), _ids("actions", actions), _ids("next_states", next_states)
    for name, array in (("actions", a), ("next_states", s2)):
        if len(array) != len(s):
            raise InvalidDataError(
                f"{name} has length {len(array)}, expected {len(s)} (the length of states)"
            )
    n_s = (
        int(max(s.max(), s2.max())) + 1
        if n_states is None
        else _count("n_states", n_states, 1, _U32)
    )
    n_a = int(a.max()) + 1 if n_actions is None else _count("n_actions", n_actions, 1, _U32)
    mean, per_state, entropy, conditional, visits, visited, excluded, est, u = (
        _native.mutual_information(
            s,
            a,
            s2,
            n_states=n_s,
            n_actions=n_a,
            estimator=_name("estimator", estimator),
            unit=_name("unit", unit),
            min_visits=_count("min_visits", min_visits, 1),
        )
    )
    return MutualInformation(
        mean=mean,
        per_state=per_state,
        entropy=entropy,
        conditional_entropy=conditional,
        visits=visits,
        visited=visited,
        excluded=excluded,
        estimator=est,
        unit=u,
    )


#: :func:`rank_actions`' defaults: the Rust package's, those of ``scaffolding rank-actions``.
_RANKING = _native.RANKING_DEFAULTS


def rank_actions(
    *,
    scenario: str = _RANKING["scenario"],
    frames: Sequence[str] | None = None,
    cells: Sequence[int] = tuple(_RANKING["cells"]),
    samples: int = _RANKING["samples"],
    transitions: int = _RANKING["transitions"],
    repeats: int = _RANKING["repeats"],
    estimator: str = _RANKING["estimator"],
    unit: str = _RANKING["unit"],
    seed: int = _RANKING["seed"],
    placements: str = _RANKING["placements"],
    states: str = _RANKING["states"],
    tool_axis: str = _RANKING["tool_axis"],
) -> Ranking:
    """Ranks the frames (action sets) of our world, as ``scaffolding rank-actions`` does;
    the defaults are the thesis' setup (Tab. 9.1).

    Per repeat: ``samples`` placements (by default states that random walks visit) → their
    distance sensor vectors, standardised → K-Means into K cells for each K in ``cells`` →
    ``transitions`` random-policy transitions per frame (uniform over the valid actions
    A(s)) → ``⟨M⟩`` per frame and K. Returns the CLI's JSON as a dict (:class:`Ranking`):
    mean ± standard error over ``repeats`` and the rank per K. ``frames``: names from
    :data:`scaffolding.FRAMES` (default all six). The full default run takes a minute or
    more and cannot be interrupted with Ctrl-C.

    The readings the thesis leaves open (``docs/results/rank-actions-readings.md``), as the
    CLI's ``--placements``, ``--states`` and ``--tool-axis``: ``placements`` (one of
    :data:`PLACEMENTS`) is ``"visited"`` (states of random walks; the default), ``"square"``
    (the target anywhere inside the walls, the selected location any of the five) or
    ``"reach"`` (the target where a walk can push it, the selected location one that can be
    selected there);
    ``states`` (:data:`STATE_SPACES`) is ``"joint"`` (the whole vector clustered into K cells)
    or ``"crossed"`` (the distances clustered alone, crossed with the five locations: 5K
    states); ``tool_axis`` (:data:`TOOL_AXES`) is the second axis of Target-Tool and
    Goal-Tool, ``"m1-m3"`` or ``"m1-m2"``. Other names raise
    :class:`scaffolding.UnknownNameError`.
    """
    ranking = _native.rank_actions(
        scenario=_name("scenario", scenario),
        frames=_frames(frames),
        cells=_cells(cells),
        samples=_count("samples", samples, 1),
        transitions=_count("transitions", transitions, 1),
        repeats=_count("repeats", repeats, 1),
        estimator=_name("estimator", estimator),
        unit=_name("unit", unit),
        seed=_seed(seed),
        placements=_name("placements", placements),
        states=_name("states", states),
        tool_axis=_name("tool_axis", tool_axis),
    )
    return cast(Ranking, ranking)


def _states(name: str, value: object, n: int) -> npt.NDArray[Any]:
    array = _array(name, value)
    states: npt.NDArray[Any]
    if array.dtype.kind in "iu" and array.ndim == 1:
        states = _ids(name, array)
    elif array.dtype.kind == "f" and array.ndim == 2:
        states = _real_rows(name, array)
    else:
        raise InvalidDataError(
            f"{name} must be float (N, D) (sensor vectors) or integer (N,) (cell ids), "
            f"got {array.dtype} of shape {array.shape}"
        )
    if states.shape[0] != n:
        raise InvalidDataError(f"{name} has {states.shape[0]} rows, expected N = {n}")
    return states


def rank_logged(
    state: npt.ArrayLike,
    action: npt.ArrayLike,
    next_state: npt.ArrayLike,
    action_set: npt.ArrayLike,
    *,
    cells: Sequence[int] = (100, 1000),
    repeats: int = 10,
    estimator: str = "plug-in",
    unit: str = "bits",
    seed: int = 0,
) -> Ranking:
    """Ranks the action sets of any environment from N logged transitions, with the
    semantics of ``scaffolding rank-actions --transitions FILE.npz``.

    ``action`` and ``action_set`` are integer ``(N,)`` arrays (≥ 0; ``action_set[i]`` says
    which action set transition i was logged with). ``state`` and ``next_state`` are either
    float ``(N, D)`` sensor vectors — clustered with K-Means over all their rows for every K
    in ``cells``, each of ``repeats`` repeats with another seed — or integer ``(N,)`` cell ids,
    used as they are (``cells`` and ``repeats`` are then irrelevant: one value per action set,
    K = the number of distinct ids, the state space the sets share, and each set's
    ``visited`` the cells it visits itself). Action sets are named by their id (``"0"``,
    ``"1"``, …). Every action set must log every action ``0..A`` (A = the largest action + 1),
    as a random policy does; a set that never logs some action (what one damaged row leaves)
    raises :class:`scaffolding.InvalidDataError` naming the set and the actions it misses.
    """
    a = _ids("action", action)
    n = len(a)
    sets = _ids("action_set", action_set)
    if len(sets) != n:
        raise InvalidDataError(f"action_set has {len(sets)} rows, expected N = {n}")
    s, s2 = _states("state", state, n), _states("next_state", next_state, n)
    if s.dtype != s2.dtype or s.shape != s2.shape:
        raise InvalidDataError(
            f"state and next_state must be alike, got {s.dtype} {s.shape} and {s2.dtype} {s2.shape}"
        )
    options = _logged_options(cells, repeats, estimator, unit, seed)
    return cast(Ranking, _native.rank_logged(s, a, s2, sets, **options))


def rank_logged_file(
    path: str | os.PathLike[str],
    *,
    cells: Sequence[int] = (100, 1000),
    repeats: int = 10,
    estimator: str = "plug-in",
    unit: str = "bits",
    seed: int = 0,
) -> Ranking:
    """:func:`rank_logged` on a ``.npz`` file (``numpy.savez``) holding the arrays
    ``state``, ``action``, ``next_state`` and ``action_set``: exactly what ``scaffolding
    rank-actions --transitions FILE.npz`` computes. States must be float32/float64 or an
    integer dtype. A file that cannot be read raises :class:`scaffolding.TransitionsFileError`;
    a missing or malformed array :class:`scaffolding.InvalidDataError`.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidConfigError(f"path must be a str or os.PathLike, got {path!r:.80}")
    options = _logged_options(cells, repeats, estimator, unit, seed)
    return cast(Ranking, _native.rank_logged_file(os.fspath(path), **options))


def _logged_options(
    cells: Sequence[int], repeats: int, estimator: str, unit: str, seed: int
) -> dict[str, Any]:
    """The checked options of :func:`rank_logged` and :func:`rank_logged_file`."""
    return {
        "cells": _cells(cells),
        "repeats": _count("repeats", repeats, 1),
        "estimator": _name("estimator", estimator),
        "unit": _name("unit", unit),
        "seed": _seed(seed),
    }
