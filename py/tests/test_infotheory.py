"""scaffolding.infotheory: mutual information on distributions with known values, K-Means and
exact nearest-centroid assignment, the two ranking pipelines, determinism (same seed, any
thread count: the same bits), and the boundary (every call succeeds or raises the documented
exception)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import scaffolding
from scaffolding import infotheory

ESTIMATORS = ["plug-in", "miller-madow", "jackknife"]


def balanced(n_states: int, n_actions: int, repeat: int) -> tuple[Any, Any]:
    """Every (state, action) pair exactly `repeat` times."""
    s = np.repeat(np.arange(n_states), n_actions * repeat)
    a = np.tile(np.repeat(np.arange(n_actions), repeat), n_states)
    return s, a


# --- mutual information ----------------------------------------------------------------------


@pytest.mark.parametrize(("unit", "log"), [("bits", math.log2), ("nats", math.log)])
def test_deterministic_distinct_effects_give_log_of_the_action_count(unit: str, log: Any) -> None:
    # Each action leads to its own next state: the action decides S', M_s = log |A|.
    s, a = balanced(7, 5, 12)
    mi = infotheory.mutual_information(s, a, (s + a) % 7, unit=unit)
    assert mi.unit == unit and mi.estimator == "plug-in"
    assert mi.per_state.shape == (7,) and mi.per_state.dtype == np.float64
    np.testing.assert_allclose(mi.per_state, log(5), rtol=0, atol=1e-12)
    np.testing.assert_allclose(mi.entropy, log(5), rtol=0, atol=1e-12)
    np.testing.assert_allclose(mi.conditional_entropy, 0.0, rtol=0, atol=1e-12)
    assert abs(mi.mean - log(5)) < 1e-12
    assert (mi.visited, mi.excluded) == (7, 0)
    assert mi.visits.tolist() == [60] * 7


def test_bias_corrected_estimators_stay_near_log_of_the_action_count() -> None:
    s, a = balanced(3, 4, 50)
    for estimator in ESTIMATORS:
        mi = infotheory.mutual_information(s, a, a, estimator=estimator)
        assert mi.estimator == estimator
        assert abs(mi.mean - 2.0) < 0.05


def test_independent_transitions_give_about_zero() -> None:
    rng = np.random.default_rng(0)
    n = 200_000
    s, a, s2 = rng.integers(0, 4, n), rng.integers(0, 4, n), rng.integers(0, 4, n)
    plug_in = infotheory.mutual_information(s, a, s2)
    # The plug-in bias is about (|A| − 1)(|S'| − 1) / (2 N_s ln 2) ≈ 1.3e-4 bits.
    assert 0 <= plug_in.mean < 1e-3
    assert (plug_in.per_state >= 0).all()
    miller_madow = infotheory.mutual_information(s, a, s2, estimator="miller-madow")
    assert abs(miller_madow.mean) < plug_in.mean


def test_states_with_too_few_visits_are_nan_and_left_out() -> None:
    # State 0: 40 transitions that the action decides; state 1: one; states 2, 3: none.
    s = np.array([0] * 40 + [1])
    a = np.array([0, 1] * 20 + [0])
    mi = infotheory.mutual_information(s, a, s + a, n_states=4)
    assert mi.visits.tolist() == [40, 1, 0, 0]
    np.testing.assert_allclose(mi.per_state[:2], [1.0, 0.0], atol=1e-12)  # one visit: 0
    assert np.isnan(mi.per_state[2:]).all() and np.isnan(mi.entropy[2:]).all()
    assert (mi.visited, mi.excluded) == (2, 2) and abs(mi.mean - 0.5) < 1e-12
    strict = infotheory.mutual_information(s, a, s + a, n_states=4, min_visits=2)
    assert np.isnan(strict.per_state[1:]).all() and strict.excluded == 3
    assert strict.mean == mi.per_state[0]
    with pytest.raises(scaffolding.NoEstimableCellsError):
        infotheory.mutual_information(s, a, s + a, min_visits=41)


@settings(max_examples=60, deadline=None)
@given(
    n_states=st.integers(1, 5),
    n_actions=st.integers(1, 6),
    data=st.data(),
)
def test_plug_in_lies_between_zero_and_log_of_the_action_count(
    n_states: int, n_actions: int, data: st.DataObject
) -> None:
    n = data.draw(st.integers(1, 200))
    ids = lambda bound: hnp.arrays(np.int64, n, elements=st.integers(0, bound - 1))  # noqa: E731
    s, a, s2 = data.draw(ids(n_states)), data.draw(ids(n_actions)), data.draw(ids(n_states))
    mi = infotheory.mutual_information(s, a, s2, n_states=n_states, n_actions=n_actions)
    estimated = mi.per_state[~np.isnan(mi.per_state)]
    assert len(estimated) == mi.visited == n_states - mi.excluded
    assert (estimated >= 0).all() and (estimated <= math.log2(n_actions) + 1e-9).all()


# --- K-Means and assignment ------------------------------------------------------------------


@pytest.mark.parametrize(("n", "dim", "k"), [(500, 4, 1), (500, 4, 7), (2000, 11, 50), (64, 2, 64)])
def test_kmeans_inertia_never_increases(n: int, dim: int, k: int) -> None:
    points = np.random.default_rng(n + k).normal(size=(n, dim)) * [10.0] + [1.0] * dim
    fit = infotheory.kmeans(points, k, seed=3)
    history = fit.inertia_history
    assert len(history) >= 1 and fit.inertia == history[-1]
    assert (np.diff(history) <= 0).all(), history
    assert fit.centroids.shape == (k, dim) and fit.centroids.dtype == np.float32
    assert fit.labels.shape == (n,) and fit.labels.dtype == np.int64
    assert set(fit.labels.tolist()) <= set(range(k))
    assert 0 <= fit.iterations <= 300
    # The inertia is that of the final centroids and labels.
    rows = points.astype(np.float32).astype(np.float64)
    direct = ((rows - fit.centroids[fit.labels]) ** 2).sum()
    assert math.isclose(fit.inertia, direct, rel_tol=1e-4, abs_tol=1e-6)


def test_kmeans_separates_clear_clusters() -> None:
    rng = np.random.default_rng(1)
    centres = np.array([[0.0, 0.0], [50.0, 0.0], [0.0, 50.0]])
    points = np.concatenate([c + rng.normal(size=(100, 2)) for c in centres])
    fit = infotheory.kmeans(points, 3)
    assert fit.converged
    groups = fit.labels.reshape(3, 100)
    assert all(len(set(g.tolist())) == 1 for g in groups)
    assert len({int(g[0]) for g in groups}) == 3


def test_max_iterations_stops_lloyd() -> None:
    points = np.random.default_rng(2).normal(size=(3000, 3))
    fit = infotheory.kmeans(points, 40, max_iterations=2, tolerance=0.0)
    assert fit.iterations == 2 and not fit.converged
    seeding_only = infotheory.kmeans(points, 40, max_iterations=0)
    assert seeding_only.iterations == 0


def brute_force(points: Any, centroids: Any) -> Any:
    d2 = ((points[:, None, :].astype(np.float64) - centroids[None].astype(np.float64)) ** 2).sum(-1)
    return d2.argmin(axis=1)  # the first minimum: lowest index on ties


def brute_force_f32(points: Any, centroids: Any) -> Any:
    """The crate's own arithmetic: f32 squares summed in dimension order. Where two squared
    distances round to the same f32 (262144 − (−2⁻⁶) is 262144), the lowest index wins, which
    a float64 oracle would not see as a tie."""
    squares = np.square(points[:, None, :].astype(np.float32) - centroids[None].astype(np.float32))
    d2 = np.zeros(squares.shape[:2], dtype=np.float32)
    for d in range(squares.shape[2]):
        d2 += squares[:, :, d]
    return d2.argmin(axis=1)


def test_assign_equals_brute_force() -> None:
    rng = np.random.default_rng(4)
    for n, k, dim in [(5000, 300, 11), (1000, 3, 2), (50, 1, 5)]:
        points = rng.normal(size=(n, dim)).astype(np.float32)
        centroids = rng.normal(size=(k, dim)).astype(np.float32)
        labels = infotheory.assign(points, centroids)
        assert labels.dtype == np.int64 and labels.shape == (n,)
        assert np.array_equal(labels, brute_force(points, centroids))
    fit = infotheory.kmeans(points, 5)
    assert np.array_equal(
        infotheory.assign(points, fit.centroids), brute_force(points, fit.centroids)
    )


def test_assign_ties_go_to_the_lowest_index_and_no_points_give_no_labels() -> None:
    centroids = np.array([[1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [-1.0, -1.0]])
    assert infotheory.assign([[0.1, 0.0], [0.0, 0.0], [9.0, 9.0]], centroids).tolist() == [1, 1, 0]
    assert infotheory.assign(np.zeros((0, 2)), centroids).shape == (0,)


def test_same_seed_same_bits_different_seed_differs() -> None:
    points = np.random.default_rng(5).normal(size=(3000, 6))
    a, b = infotheory.kmeans(points, 30, seed=9), infotheory.kmeans(points, 30, seed=9)
    assert a.centroids.tobytes() == b.centroids.tobytes()
    assert a.labels.tobytes() == b.labels.tobytes()
    assert a.inertia_history.tobytes() == b.inertia_history.tobytes()
    c = infotheory.kmeans(points, 30, seed=10)
    assert c.centroids.tobytes() != a.centroids.tobytes()


# --- the rankings ----------------------------------------------------------------------------

TINY = {"samples": 300, "cells": (5, 20), "transitions": 160, "repeats": 2}


def check_ranking(ranking: Any, names: list[str], cells: list[int], repeats: int) -> None:
    # Our world's rankings say their readings; logged transitions have none.
    assert set(ranking) - {"readings"} == {"unit", "estimator", "results"}
    results = ranking["results"]
    assert [r["cells"] for r in results] == [k for k in cells for _ in names]
    for k in cells:
        at_k = [r for r in results if r["cells"] == k]
        assert sorted(r["frame"] for r in at_k) == sorted(names)
        assert [r["rank"] for r in at_k] == list(range(1, len(names) + 1))
        means = [r["mean"] for r in at_k]
        assert means == sorted(means, reverse=True)
    for r in results:
        assert set(r) == {
            "frame",
            "cells",
            "mean",
            "sem",
            "rank",
            "values",
            "visited",
            "transitions",
        }
        assert len(r["values"]) == repeats == len(r["visited"])
        assert math.isclose(r["mean"], float(np.mean(r["values"])), rel_tol=1e-12)
        if repeats == 1:
            assert r["sem"] is None
        else:
            sem = float(np.std(r["values"], ddof=1) / math.sqrt(repeats))
            assert math.isclose(r["sem"], sem, rel_tol=1e-9, abs_tol=1e-15)


def test_rank_actions_ranks_every_frame_at_every_k() -> None:
    ranking = infotheory.rank_actions(**TINY)  # type: ignore[arg-type]
    assert ranking["unit"] == "bits" and ranking["estimator"] == "plug-in"
    check_ranking(ranking, list(scaffolding.FRAMES), [5, 20], 2)
    assert all(0 < r["mean"] < math.log2(11) for r in ranking["results"])
    assert infotheory.rank_actions(**TINY) == ranking  # type: ignore[arg-type]
    assert infotheory.rank_actions(**TINY, seed=1) != ranking  # type: ignore[arg-type]


def test_rank_actions_options() -> None:
    ranking = infotheory.rank_actions(
        scenario="tool-centered",
        frames=["world", "target-tool"],
        cells=8,
        samples=200,
        transitions=64,
        repeats=1,
        estimator="miller-madow",
        unit="nats",
        seed=3,
    )
    assert (ranking["unit"], ranking["estimator"]) == ("nats", "miller-madow")
    check_ranking(ranking, ["world", "target-tool"], [8], 1)
    assert ranking["readings"] == {"placements": "visited", "states": "joint", "tool_axis": "m1-m3"}


def test_rank_actions_readings() -> None:
    small = {"cells": [4], "samples": 400, "transitions": 400, "repeats": 1}
    for placements in infotheory.PLACEMENTS:
        for states in infotheory.STATE_SPACES:
            for tool_axis in infotheory.TOOL_AXES:
                ranking = infotheory.rank_actions(
                    **small,  # type: ignore[arg-type]
                    placements=placements,
                    states=states,
                    tool_axis=tool_axis,
                )
                readings = {"placements": placements, "states": states, "tool_axis": tool_axis}
                assert ranking["readings"] == readings
                bound = 4 * 5 if states == "crossed" else 4
                assert all(1 <= r["visited"][0] <= bound for r in ranking["results"])
    # Crossed, four distance cells are 20 states, and a walk visits more than four of them.
    crossed = infotheory.rank_actions(**small, states="crossed")  # type: ignore[arg-type]
    assert max(r["visited"][0] for r in crossed["results"]) > 4
    for key in ("placements", "states", "tool_axis"):
        with pytest.raises(scaffolding.UnknownNameError):
            infotheory.rank_actions(**small, **{key: "disc"})  # type: ignore[arg-type]


def test_results_do_not_depend_on_the_thread_count() -> None:
    points = np.random.default_rng(6).normal(size=(20_000, 11))

    def run() -> Any:
        fit = infotheory.kmeans(points, 100, seed=1)
        return (fit.centroids.tobytes(), fit.labels.tobytes(), infotheory.rank_actions(**TINY))  # type: ignore[arg-type]

    reference = run()
    try:
        scaffolding.set_num_threads(1)
        single = run()
    finally:
        scaffolding.set_num_threads(None)
    assert single == reference


def logged(rng: np.random.Generator, n: int) -> dict[str, Any]:
    """Action set 0: the action decides the next cell; action set 1: it does not."""
    state = rng.integers(0, 6, n)
    action = rng.integers(0, 3, n)
    action_set = rng.integers(0, 2, n)
    next_state = np.where(action_set == 0, (state + action) % 6, rng.integers(0, 6, n))
    return {"state": state, "action": action, "next_state": next_state, "action_set": action_set}


def test_rank_logged_with_cell_ids() -> None:
    arrays = logged(np.random.default_rng(7), 5000)
    ranking = infotheory.rank_logged(**arrays)
    assert [(r["frame"], r["cells"], r["rank"], r["sem"]) for r in ranking["results"]] == [
        ("0", 6, 1, None),
        ("1", 6, 2, None),
    ]
    assert ranking["results"][0]["mean"] > 1.4 > 0.1 > ranking["results"][1]["mean"]
    # Exactly what the same arrays give the file route (the CLI's --transitions).
    again = infotheory.rank_logged(**{k: list(v) for k, v in arrays.items()})
    assert again == ranking


def test_rank_logged_with_sensor_vectors(tmp_path: Any) -> None:
    rng = np.random.default_rng(8)
    arrays = logged(rng, 4000)
    centres = rng.normal(size=(6, 3)) * 20
    for key in ("state", "next_state"):
        arrays[key] = centres[arrays[key]] + rng.normal(size=(4000, 3))
    ranking = infotheory.rank_logged(**arrays, cells=(6, 12), repeats=3, seed=1)
    check_ranking(ranking, ["0", "1"], [6, 12], 3)
    assert [r["frame"] for r in ranking["results"] if r["rank"] == 1] == ["0", "0"]
    path = tmp_path / "transitions.npz"
    np.savez(path, **arrays)
    assert infotheory.rank_logged_file(path, cells=(6, 12), repeats=3, seed=1) == ranking
    assert infotheory.rank_logged(**arrays, cells=(6, 12), repeats=3, seed=1) == ranking


def test_rank_logged_file_errors(tmp_path: Any) -> None:
    with pytest.raises(scaffolding.TransitionsFileError) as missing:
        infotheory.rank_logged_file(tmp_path / "absent.npz")
    assert isinstance(missing.value, OSError)
    path = tmp_path / "partial.npz"
    np.savez(path, state=np.zeros(3, dtype=int), action=np.zeros(3, dtype=int))
    with pytest.raises(scaffolding.InvalidDataError, match="action_set"):
        infotheory.rank_logged_file(path)
    with pytest.raises(scaffolding.TooManyClustersError):
        infotheory.rank_logged(np.zeros((3, 2)), [0, 1, 0], np.ones((3, 2)), [0, 0, 0], cells=[7])


# --- the boundary ----------------------------------------------------------------------------

DTYPES = st.sampled_from(
    [
        "int8",
        "int64",
        "uint8",
        "uint64",
        "float16",
        "float32",
        "float64",
        "complex64",
        "bool",
        "U3",
        "O",
        "datetime64[s]",
    ]
)
SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def arrays(shape: Any = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5)) -> Any:
    def build(dtype: str) -> Any:
        if dtype == "O":
            return hnp.arrays(
                object, shape, elements=st.one_of(st.none(), st.floats(), st.text(max_size=2))
            )
        return hnp.arrays(np.dtype(dtype), shape)

    return DTYPES.flatmap(build)


# Mostly well-formed two-column arrays, some with NaN, infinite or huge values.
two_columns = st.sampled_from(["float16", "float32", "float64", "int32", "uint64"]).flatmap(
    lambda dtype: hnp.arrays(np.dtype(dtype), st.tuples(st.integers(0, 8), st.just(2)))
)
finite_two_columns = hnp.arrays(
    np.float64, st.tuples(st.integers(1, 8), st.just(2)), elements=st.floats(-1e6, 1e6)
)

anything = st.one_of(
    finite_two_columns,
    finite_two_columns,
    two_columns,
    arrays(),
    st.lists(st.floats(), max_size=4),
    st.lists(st.lists(st.floats(), min_size=2, max_size=2), max_size=4),
    st.lists(st.lists(st.integers(-5, 5), max_size=3), max_size=3),  # ragged, too
    st.none(),
    st.text(max_size=3),
)
counts = st.one_of(
    st.integers(-2, 12),
    st.integers(1, 4),
    st.integers(1, 4),
    st.just(2**70),
    st.floats(),
    st.booleans(),
    st.none(),
    st.text(max_size=2),
)


def points_error(points: Any, allow_no_rows: bool = False) -> type[Exception] | None:
    """The exception `points` must raise, or None when they are valid."""
    try:
        array = np.asarray(points)
    except Exception:
        return scaffolding.InvalidDataError
    if array.dtype.kind not in "fiu" or array.ndim != 2 or array.shape[1] == 0:
        return scaffolding.InvalidDataError
    if array.shape[0] == 0 and not allow_no_rows:
        return scaffolding.InvalidDataError
    with np.errstate(over="ignore"):
        if not np.isfinite(array.astype(np.float32)).all():
            return scaffolding.InvalidDataError
    return None


def is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


@SETTINGS
@given(
    points=anything,
    k=counts,
    seed=st.one_of(st.integers(-1, 2**64), st.integers(0, 9), st.floats()),
)
def test_kmeans_boundary(points: Any, k: Any, seed: Any) -> None:
    expected = points_error(points)
    if expected is None and not (
        is_count(k) and 1 <= k < 2**63 and is_count(seed) and 0 <= seed < 2**64
    ):
        expected = scaffolding.InvalidConfigError
    if expected is None and k > len(np.asarray(points)):
        expected = scaffolding.TooManyClustersError
    event(expected.__name__ if expected else "fitted")
    if expected is not None:
        with pytest.raises(expected):
            infotheory.kmeans(points, k, seed=seed)
        return
    fit = infotheory.kmeans(points, k, seed=seed)
    n, dim = np.asarray(points).shape
    assert fit.centroids.shape == (k, dim) and fit.labels.shape == (n,)
    assert ((fit.labels >= 0) & (fit.labels < k)).all()


@SETTINGS
@given(points=anything, centroids=anything)
def test_assign_boundary(points: Any, centroids: Any) -> None:
    bad = points_error(points, allow_no_rows=True) or points_error(centroids)
    if bad is None and np.asarray(points).shape[1] != np.asarray(centroids).shape[1]:
        bad = scaffolding.InvalidDataError
    event(bad.__name__ if bad else "assigned")
    if bad is not None:
        with pytest.raises(bad):
            infotheory.assign(points, centroids)
        return
    labels = infotheory.assign(points, centroids)
    rows, centres = np.asarray(points, dtype=np.float32), np.asarray(centroids, dtype=np.float32)
    assert labels.shape == (len(rows),) and ((labels >= 0) & (labels < len(centres))).all()
    values = np.abs(np.concatenate([rows.ravel(), centres.ravel()]))
    # Exactness is defined in f32 arithmetic; compare where the squared distances neither
    # overflow nor underflow in f32.
    if values.max(initial=0) < 1e15 and values[values > 0].min(initial=1.0) >= 1e-10:
        assert np.array_equal(labels, brute_force_f32(rows, centres))


def test_a_tie_in_f32_goes_to_the_lowest_index() -> None:
    points, centroids = np.array([[262144.0, 262144.0]]), np.array([[-0.015625, 0.0], [0.0, 0.0]])
    assert brute_force(points, centroids)[0] == 1  # apart in float64
    assert infotheory.assign(points, centroids)[0] == brute_force_f32(points, centroids)[0] == 0


ids = st.one_of(
    arrays(hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=6)),
    hnp.arrays(np.int64, 6, elements=st.integers(-1, 8)),
    hnp.arrays(np.int64, 6, elements=st.integers(0, 5)),
    hnp.arrays(np.uint8, 6, elements=st.integers(0, 5)),
    hnp.arrays(np.uint64, 6, elements=st.integers(0, 2**33)),
)


def ids_ok(value: Any) -> bool:
    try:
        array = np.asarray(value)
    except Exception:
        return False
    return (
        array.ndim == 1
        and array.size > 0
        and array.dtype.kind in "iu"
        and int(array.min()) >= 0
        and int(array.max()) < 2**32
    )


@SETTINGS
@given(
    states=ids,
    actions=ids,
    next_states=ids,
    n_states=st.one_of(st.none(), counts),
    n_actions=st.one_of(st.none(), counts),
    estimator=st.sampled_from([*ESTIMATORS, "mle", None]),
    unit=st.sampled_from(["bits", "nats", "bans", 2]),
    min_visits=st.one_of(st.just(1), counts),
)
def test_mutual_information_boundary(
    states: Any,
    actions: Any,
    next_states: Any,
    n_states: Any,
    n_actions: Any,
    estimator: Any,
    unit: Any,
    min_visits: Any,
) -> None:
    valid = (
        all(ids_ok(x) for x in (states, actions, next_states))
        and len(states) == len(actions) == len(next_states)
        and estimator in ESTIMATORS
        and unit in ("bits", "nats")
        and is_count(min_visits)
        and min_visits >= 1
    )
    # Inferred counts whose transition key n_s² · n_a overflows 64 bits are refused too.
    fits = valid and (
        (int(max(np.max(states), np.max(next_states))) + 1) ** 2 * (int(np.max(actions)) + 1)
        < 2**64
    )
    must_succeed = fits and n_states is None and n_actions is None and min_visits == 1
    try:
        mi = infotheory.mutual_information(
            states,
            actions,
            next_states,
            n_states=n_states,
            n_actions=n_actions,
            estimator=estimator,
            unit=unit,
            min_visits=min_visits,
        )
    except (
        scaffolding.InvalidDataError,
        scaffolding.InvalidConfigError,
        scaffolding.UnknownNameError,
        scaffolding.NoEstimableCellsError,
    ) as error:
        assert isinstance(error, ValueError) and not must_succeed
        event(type(error).__name__)
        return
    event("estimated")
    assert valid
    assert mi.visits.sum() == len(states) and len(mi.per_state) == len(mi.visits)
    assert np.isfinite(mi.mean) and mi.visited + mi.excluded == len(mi.visits)


@SETTINGS
@given(
    key=st.sampled_from(
        [
            "scenario",
            "frames",
            "cells",
            "samples",
            "transitions",
            "repeats",
            "estimator",
            "unit",
            "seed",
            "placements",
            "states",
            "tool_axis",
        ]
    ),
    value=st.one_of(
        counts,
        st.lists(counts, max_size=3),
        st.sampled_from(
            ["world", "plug-in", "bits", "extension-of-reach", "visited", "crossed", "m1-m2"]
        ),
    ),
)
def test_rank_actions_boundary(key: str, value: Any) -> None:
    kwargs: dict[str, Any] = {
        "samples": 40,
        "cells": (4,),
        "transitions": 16,
        "repeats": 1,
        "frames": ["world"],
    }
    kwargs[key] = value
    try:
        ranking = infotheory.rank_actions(**kwargs)
    except scaffolding.ScaffoldingError as error:
        assert isinstance(error, ValueError)
        return
    assert ranking["results"] and all(r["rank"] >= 1 for r in ranking["results"])


def test_documented_errors() -> None:
    with pytest.raises(scaffolding.InvalidDataError):
        infotheory.kmeans([[0.0, float("nan")]], 1)
    with pytest.raises(scaffolding.InvalidDataError):
        infotheory.kmeans([[1e39, 0.0]], 1)  # does not fit in a float32
    with pytest.raises(scaffolding.InvalidDataError):
        infotheory.kmeans(np.zeros(4), 1)
    with pytest.raises(scaffolding.TooManyClustersError):
        infotheory.kmeans(np.zeros((3, 2)), 4)
    with pytest.raises(scaffolding.InvalidConfigError):
        infotheory.kmeans(np.zeros((3, 2)), 0)
    with pytest.raises(scaffolding.InvalidConfigError):
        infotheory.kmeans(np.zeros((3, 2)), 1, tolerance=-1.0)
    with pytest.raises(scaffolding.InvalidDataError):
        infotheory.assign(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(scaffolding.InvalidDataError):
        infotheory.mutual_information([0, 1], [0, 1], [0])
    with pytest.raises(scaffolding.InvalidDataError):
        infotheory.mutual_information([0, 5], [0, 1], [0, 1], n_states=3)
    with pytest.raises(scaffolding.UnknownNameError):
        infotheory.mutual_information([0], [0], [0], estimator="mle")
    with pytest.raises(scaffolding.UnknownNameError):
        infotheory.rank_actions(frames=["polar"])
    with pytest.raises(scaffolding.UnknownNameError):
        infotheory.rank_actions(scenario="maze")
    with pytest.raises(scaffolding.InvalidConfigError):
        infotheory.rank_actions(cells=[10], samples=5)


def test_rank_logged_reports_each_action_sets_visited_cells() -> None:
    # Issue 39: integer states gave every set the file-wide count of state ids.
    arrays = logged(np.random.default_rng(9), 3000)
    arrays["state"] = np.where(arrays["action_set"] == 0, arrays["state"] % 2, arrays["state"])
    ranking = infotheory.rank_logged(**arrays)
    rows = {r["frame"]: r for r in ranking["results"]}
    assert {r["cells"] for r in rows.values()} == {6}
    assert rows["0"]["visited"] == [2]
    assert rows["1"]["visited"] == [6]
    assert rows["0"]["transitions"] + rows["1"]["transitions"] == 3000


def test_rank_logged_refuses_an_action_set_that_misses_actions() -> None:
    # Issue 39: one damaged row (a bogus set id) was ranked as an action set of its own.
    arrays = logged(np.random.default_rng(10), 600)
    arrays["action_set"][17] = 4194304001
    with pytest.raises(scaffolding.InvalidDataError, match="action set 4194304001 never logs"):
        infotheory.rank_logged(**arrays)
