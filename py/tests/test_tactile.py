"""scaffolding.tactile.Simulator: readings, events, seeding and typed errors for bad input."""

from __future__ import annotations

import doctest
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import scaffolding
import scaffolding.tactile
from scaffolding.tactile import PHI_MAX, Simulator


def test_doctests() -> None:
    result = doctest.testmod(scaffolding.tactile, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_objects_and_model() -> None:
    sim = Simulator()
    assert sim.objects == ["flat", "edge", "cylinder", "groove"]
    assert sim.model == "patch"
    assert Simulator(model="point").model == "point"


def test_level_glance_onto_the_edge_images_a_line() -> None:
    pressure, event = Simulator(seed=3).glance("edge", 0.0, 0.0)
    assert event == "tactile"
    assert pressure.shape == (16, 16) and pressure.dtype == np.float32
    active = pressure >= 0.25 * pressure.max()
    # The edge runs along y between the two centre columns.
    assert set(np.nonzero(active.any(axis=0))[0]) == {7, 8}
    assert active[:, 7].sum() >= 8
    # Readings are 12-bit levels of the full scale.
    levels = pressure * 4095
    assert np.allclose(levels, np.round(levels), atol=1e-3)


def test_point_model_images_the_edge_as_blobs_not_a_line() -> None:
    pressure, event = Simulator(model="point").glance("edge", 0.0, 0.0)
    assert event == "tactile"
    active = pressure >= 0.25 * pressure.max()
    assert active.sum(axis=0).max() < 8


def test_noise_free_flat_glance_is_symmetric() -> None:
    pressure, event = Simulator(noise=False).glance("flat", 0.0, 0.0)
    assert event == "tactile"
    np.testing.assert_allclose(pressure, pressure[:, ::-1], atol=1e-6)
    np.testing.assert_allclose(pressure, pressure[::-1, :], atol=1e-6)


def test_steep_tilt_onto_the_plane_fails_with_a_deviation() -> None:
    _, event = Simulator().glance("flat", 0.0, PHI_MAX)
    assert event == "deviation"


def test_same_seed_same_readings_and_glances_differ_within_a_stream() -> None:
    a, b = Simulator(seed=9), Simulator(seed=9)
    first, second = a.glance("cylinder", 0.3, -0.2)[0], a.glance("cylinder", 0.3, -0.2)[0]
    np.testing.assert_array_equal(first, b.glance("cylinder", 0.3, -0.2)[0])
    assert not np.array_equal(first, second)
    assert not np.array_equal(first, Simulator(seed=10).glance("cylinder", 0.3, -0.2)[0])


@pytest.mark.parametrize(
    ("args", "error"),
    [
        (("sphere", 0.0, 0.0), scaffolding.UnknownNameError),
        ((3, 0.0, 0.0), scaffolding.UnknownNameError),
        (("edge", 1.01, 0.0), scaffolding.InvalidPoseError),
        (("edge", 0.0, -1.0), scaffolding.InvalidPoseError),
        (("edge", float("nan"), 0.0), scaffolding.InvalidPoseError),
        (("edge", 0.0, float("inf")), scaffolding.InvalidPoseError),
        (("edge", "0", 0.0), scaffolding.InvalidPoseError),
        (("edge", True, 0.0), scaffolding.InvalidPoseError),
        (("edge", 10**400, 0.0), scaffolding.InvalidPoseError),
    ],
)
def test_bad_glances_raise_typed_errors(args: tuple[Any, Any, Any], error: type) -> None:
    with pytest.raises(error):
        Simulator().glance(*args)
    assert issubclass(error, ValueError) and issubclass(error, scaffolding.ScaffoldingError)


def test_a_failed_simulator_call_has_its_own_error_class() -> None:
    # Raised when a panic inside a glance is caught (crate `tactile`, `catch_panic`, tested
    # there); the one known pose that panicked now glances.
    error = scaffolding.SimulatorError
    assert issubclass(error, scaffolding.ScaffoldingError) and issubclass(error, RuntimeError)
    assert error.__module__ == "scaffolding" and "SimulatorError" in scaffolding.__all__
    pose = (-0.6785242557525635, 0.8684793268636724)
    for model in ("patch", "point"):
        assert Simulator(model=model).glance("cylinder", *pose)[1] == "tactile"


def test_bad_options_raise_typed_errors() -> None:
    with pytest.raises(scaffolding.UnknownNameError):
        Simulator(model="mesh")
    with pytest.raises(scaffolding.InvalidConfigError):
        Simulator(noise="yes")  # type: ignore[arg-type]
    with pytest.raises(scaffolding.InvalidConfigError):
        Simulator(seed=-1)


@settings(max_examples=100, deadline=None)
@given(
    x=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-3, 3)),
    phi=st.floats(allow_nan=True, allow_infinity=True),
)
def test_any_pose_succeeds_or_raises_invalid_pose(x: float, phi: float) -> None:
    sim = Simulator(noise=False)
    try:
        pressure, event = sim.glance("groove", x, phi)
    except scaffolding.InvalidPoseError:
        # Poses are checked in float32: allow its rounding at the ends of the ranges.
        assert not (abs(x) <= 1 - 1e-6 and abs(phi) <= PHI_MAX - 1e-6)
        return
    assert abs(x) <= 1 + 1e-6 and abs(phi) <= PHI_MAX + 1e-6
    assert event in {"tactile", "no-contact", "over-force", "deviation"}
    assert np.isfinite(pressure).all() and (pressure >= 0).all() and (pressure <= 1).all()


def test_dataset_nearest_finds_the_closest_recorded_pose_of_the_same_object(tmp_path: Any) -> None:
    rng = np.random.default_rng(3)
    n = 200
    poses = np.stack([rng.uniform(-1, 1, n), rng.uniform(-PHI_MAX, PHI_MAX, n)], 1)
    objects = [["edge", "flat", "groove"][i] for i in rng.integers(3, size=n)]
    path = tmp_path / "glances.mcap"
    scaffolding.tactile.write_glances(
        path,
        objects=objects,
        poses=poses,
        events=["tactile"] * n,
        depths=np.zeros(n),
        pressure=rng.random((n, 16, 16), dtype=np.float32),
    )
    data = scaffolding.tactile.GlanceFile(path)
    q_labels = rng.integers(3, size=40)
    q_poses = np.stack([rng.uniform(-1, 1, 40), rng.uniform(-PHI_MAX, PHI_MAX, 40)], 1)
    got = data.nearest(q_labels, q_poses)
    normalised = scaffolding.tactile.normalised_pose
    for label, pose, row in zip(q_labels, q_poses, got, strict=True):
        mine = np.flatnonzero(data.labels == label)
        d = ((normalised(data.poses[mine]) - normalised(pose)) ** 2).sum(axis=1)
        assert row == mine[np.argmin(d)]
    with pytest.raises(ValueError):
        data.nearest(np.array([7]), np.zeros((1, 2)))


def test_grid_lookup_agrees_with_the_exhaustive_search() -> None:
    rng = np.random.default_rng(5)
    xs, phis = np.linspace(-1, 1, 7), np.linspace(-PHI_MAX, PHI_MAX, 5)
    grid = np.array([(x, p) for x in xs for p in phis])
    # Object 0 on a shuffled full grid, object 1 on scattered poses (no grid).
    poses = np.concatenate([grid, rng.uniform(-1, 1, (20, 2)) * [1, PHI_MAX]])
    labels = np.array([0] * len(grid) + [1] * 20)
    order = rng.permutation(len(poses))
    index = scaffolding.tactile.PoseIndex(poses[order], labels[order], 2)
    q_labels = rng.integers(2, size=500)
    q_poses = rng.uniform(-1.2, 1.2, (500, 2)) * [1, PHI_MAX]
    normalised = scaffolding.tactile.normalised_pose
    for label, pose, row in zip(q_labels, q_poses, index.nearest(q_labels, q_poses), strict=True):
        mine = np.flatnonzero(labels[order] == label)
        d = ((normalised(poses[order][mine]) - normalised(pose)) ** 2).sum(axis=1)
        assert row == mine[np.argmin(d)]
    # Halfway between two grid poses the first recorded one wins.
    a, b = (
        np.flatnonzero((labels[order] == 0) & np.all(poses[order] == p, axis=1))[0]
        for p in (grid[0], grid[len(phis)])
    )
    midpoint = (grid[0] + grid[len(phis)]) / 2
    assert index.nearest(np.array([0]), midpoint[None])[0] == min(a, b)


def test_npz_copy_holds_the_dataset_arrays(tmp_path: Any) -> None:
    path = tmp_path / "glances.mcap"
    pressure = np.random.default_rng(1).random((2, 16, 16), dtype=np.float32)
    scaffolding.tactile.write_glances(
        path,
        objects=["groove", "edge"],
        poses=[[0.1, 0.2], [-0.3, 0.0]],
        events=["tactile", "deviation"],
        depths=[0.5, 0.0],
        pressure=pressure,
    )
    data = scaffolding.tactile.GlanceFile(path)
    data.save_npz(tmp_path / "glances.npz")
    with np.load(tmp_path / "glances.npz") as saved:
        assert np.array_equal(saved["pressure"], pressure)
        assert saved["labels"].tolist() == [1, 0] and saved["objects"].tolist() == [
            "edge",
            "groove",
        ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["glances.mcap", "glances.npz"]


def test_pose_index_rejects_bad_queries_with_typed_errors() -> None:
    index = scaffolding.tactile.PoseIndex([[0.0, 0.0], [0.5, 0.1]], [0, 2], 3)
    # Any integer labels and real poses are converted, as numpy would.
    rows = index.nearest(np.array([2, 0], dtype=np.int32), np.ones((2, 2), dtype=np.float32))
    assert rows.dtype == np.int64 and rows.tolist() == [1, 0]
    with pytest.raises(scaffolding.InvalidDataError, match="no recorded glances of object 1"):
        index.nearest([1], [[0.0, 0.0]])
    with pytest.raises(scaffolding.InvalidDataError, match="poses"):
        index.nearest([0, 2], [[0.0, 0.0]])
    with pytest.raises(scaffolding.InvalidDataError, match="object indices"):
        index.nearest([-1], [[0.0, 0.0]])
    with pytest.raises(scaffolding.InvalidConfigError, match="out of range"):
        index.nearest([3], [[0.0, 0.0]])
    with pytest.raises(scaffolding.InvalidPoseError):
        index.nearest([0], [[np.nan, 0.0]])
    with pytest.raises(scaffolding.InvalidConfigError):
        scaffolding.tactile.PoseIndex([[0.0, 0.0]], [3], 3)
