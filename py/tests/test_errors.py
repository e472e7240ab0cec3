"""Bad input at every Python entry point: each call succeeds or raises the documented
exception (a ScaffoldingError subclass; never PanicException, never a crash, never a value
silently clamped)."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import scaffolding
from scaffolding.envs import SingleObjectEnv, ToolCenteredEnv
from scaffolding.vector import SingleObjectVectorEnv, ToolCenteredVectorEnv

DTYPES = st.sampled_from(
    [
        "int8",
        "int16",
        "int32",
        "int64",
        "uint8",
        "uint16",
        "uint32",
        "uint64",
        "float16",
        "float32",
        "float64",
        "complex64",
        "bool",
        "U3",
        "S2",
        "O",
        "datetime64[s]",
    ]
)

scalars = st.one_of(
    st.integers(min_value=-(2**80), max_value=2**80),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.none(),
    st.text(max_size=3),
    st.complex_numbers(),
    st.integers(-3, 14).map(np.int64),
    st.integers(0, 14).map(np.uint8),
    st.floats(-3, 14).map(np.float32),
    st.lists(st.integers(0, 10), max_size=3),
)


def arrays(shape: Any = hnp.array_shapes(min_dims=0, max_dims=3, max_side=4)) -> Any:
    def build(dtype: str) -> Any:
        if dtype == "O":
            return hnp.arrays(object, shape, elements=scalars)
        return hnp.arrays(np.dtype(dtype), shape)

    return DTYPES.flatmap(build)


SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def valid_action(action: Any, n: int) -> bool:
    if isinstance(action, (bool, np.bool_)) or (
        isinstance(action, np.ndarray) and action.dtype == bool
    ):
        return False
    if isinstance(action, np.ndarray) and (action.shape != () or action.dtype.kind not in "iu"):
        return False
    if isinstance(action, (int, np.integer, np.ndarray)):
        return 0 <= int(action) < n
    return False


@SETTINGS
@given(action=st.one_of(scalars, arrays()))
def test_single_env_step(action: Any) -> None:
    env = SingleObjectEnv()
    env.reset(seed=0)
    before = env.world.current_task.copy()
    if valid_action(action, 11):
        obs, *_ = env.step(action)
        assert env.observation_space.contains(obs)
    else:
        with pytest.raises(scaffolding.InvalidActionError):
            env.step(action)
        # A rejected action changes nothing.
        assert np.array_equal(env.world.current_task, before) and env.world.steps == 0


@SETTINGS
@given(action=st.one_of(scalars, arrays()))
def test_made_env_step(action: Any) -> None:
    env = gym.make("scaffolding/ToolCentered-v0")
    env.reset(seed=0)
    if valid_action(action, 10):
        env.step(action)
    else:
        with pytest.raises(scaffolding.InvalidActionError):
            env.step(action)


@SETTINGS
@given(actions=st.one_of(scalars, arrays(), arrays(st.just((3,)))))
def test_vector_env_step(actions: Any) -> None:
    envs = SingleObjectVectorEnv(num_envs=3)
    envs.reset(seed=0)
    array = None
    with contextlib.suppress(Exception):
        array = np.asarray(actions)
    ok = (
        array is not None
        and array.shape == (3,)
        and array.dtype.kind in "iu"
        and bool(np.all((array >= 0) & (array < 11)))
    )
    if ok:
        envs.step(actions)
    else:
        with pytest.raises(scaffolding.InvalidActionError):
            envs.step(actions)


@SETTINGS
@given(
    task=st.one_of(
        scalars, arrays(), arrays(st.just((6,))), st.lists(st.floats(), min_size=6, max_size=6)
    )
)
def test_reset_task(task: Any) -> None:
    env = ToolCenteredEnv()
    if task is None:  # {"task": None} means no task: one is drawn
        env.reset(seed=0, options={"task": None})
        return
    try:
        obs, info = env.reset(seed=0, options={"task": task})
    except scaffolding.InvalidTaskError:
        return
    # Accepted: six finite reals, reproduced as float32.
    assert np.array_equal(info["task"], np.asarray(task, dtype=np.float64).astype(np.float32))
    assert env.observation_space.contains(obs)


@SETTINGS
@given(
    task=st.one_of(
        scalars,
        arrays(),
        arrays(st.just((2, 6))),
        st.lists(
            st.one_of(st.none(), st.lists(st.floats(-12, 12), min_size=6, max_size=6)),
            min_size=2,
            max_size=2,
        ),
        st.sampled_from(
            [
                [6.0, -6.0, 0.0, 0.0, 5.0, 0.0],
                [None, [6.0, -6.0, 0.0, 0.0, 5.0, 0.0]],
                np.zeros((2, 6)),
            ]
        ),
    )
)
def test_vector_reset_task(task: Any) -> None:
    envs = ToolCenteredVectorEnv(num_envs=2)
    _, before = envs.reset(seed=0)
    try:
        _, info = envs.reset(seed=0, options={"task": task})
    except scaffolding.InvalidTaskError:
        # Rejected before any world changed.
        assert np.array_equal(envs._batch.task, before["task"])
        return
    if task is None:  # {"task": None} means no task: every world draws one
        return
    per_world = (
        isinstance(task, list) and any(t is None or isinstance(t, list) for t in task)
    ) or (isinstance(task, np.ndarray) and task.ndim == 2)
    expected = list(task) if per_world else [task, task]
    for row, t in zip(info["task"], expected, strict=True):
        if t is not None:  # accepted: six finite reals, reproduced as float32
            assert np.array_equal(row, np.asarray(t, dtype=np.float64).astype(np.float32))


config_values = st.one_of(scalars, arrays(st.just(())))


@SETTINGS
@given(
    key=st.sampled_from(
        [
            "frame",
            "obs",
            "goal_reward",
            "contact_reward",
            "action_noise",
            "max_steps",
            "normalize_image",
            "render_mode",
        ]
    ),
    value=config_values,
)
def test_constructor_arguments(key: str, value: Any) -> None:
    try:
        env = SingleObjectEnv(**{key: value})
    except scaffolding.ScaffoldingError as error:
        assert isinstance(error, ValueError)
        return
    # Accepted values are used as given, never clamped.
    if key == "goal_reward":
        assert np.isfinite(float(value))
    if key == "action_noise":
        assert 0.0 <= float(value) <= 1.0
    if key == "max_steps":
        assert 1 <= int(value) < 2**32
    env.reset(seed=0)
    env.step(0)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"frame": "polar"}, scaffolding.UnknownNameError),
        ({"frame": 3}, scaffolding.UnknownNameError),
        ({"obs": "pixels"}, scaffolding.InvalidConfigError),
        ({"goal_reward": float("nan")}, scaffolding.InvalidConfigError),
        ({"goal_reward": 1e39}, scaffolding.InvalidConfigError),
        ({"action_noise": 1.5}, scaffolding.InvalidConfigError),
        ({"action_noise": float("nan")}, scaffolding.InvalidConfigError),
        ({"max_steps": 0}, scaffolding.InvalidConfigError),
        ({"max_steps": 2**32}, scaffolding.InvalidConfigError),
        ({"max_steps": 10.0}, scaffolding.InvalidConfigError),
        ({"contact_reward": 1}, scaffolding.InvalidConfigError),
        ({"render_mode": "ansi"}, scaffolding.InvalidConfigError),
    ],
)
def test_documented_config_errors(kwargs: dict[str, Any], error: type[Exception]) -> None:
    # (The classes, not gym.make: gym.make itself warns about unknown render modes first.)
    with pytest.raises(error):
        SingleObjectEnv(**kwargs)
    with pytest.raises(error):
        SingleObjectVectorEnv(num_envs=2, **kwargs)
    if "render_mode" not in kwargs:
        with pytest.raises(error):
            gym.make("scaffolding/SingleObject-v0", **kwargs)
        with pytest.raises(error):
            gym.make_vec(
                "scaffolding/SingleObject-v0",
                num_envs=2,
                vectorization_mode="vector_entry_point",
                **kwargs,
            )


def test_hierarchy() -> None:
    value_errors = [
        scaffolding.UnknownNameError,
        scaffolding.InvalidActionError,
        scaffolding.InvalidTaskError,
        scaffolding.InvalidConfigError,
        scaffolding.BufferLengthError,
        scaffolding.InvalidStateError,
        scaffolding.InvalidDataError,
        scaffolding.TooManyClustersError,
        scaffolding.NoEstimableCellsError,
    ]
    for cls in value_errors:
        assert issubclass(cls, scaffolding.ScaffoldingError) and issubclass(cls, ValueError)
        assert cls.__module__ == "scaffolding" and cls.__doc__
    assert issubclass(scaffolding.TransitionsFileError, scaffolding.ScaffoldingError)
    assert issubclass(scaffolding.TransitionsFileError, OSError)
    assert issubclass(scaffolding.NonFiniteStateError, scaffolding.ScaffoldingError)
    assert issubclass(scaffolding.NonFiniteStateError, RuntimeError)
    assert issubclass(scaffolding.ScaffoldingError, Exception)


def test_exceptions_pickle() -> None:
    import pickle

    try:
        SingleObjectEnv().step(99)
    except scaffolding.InvalidActionError as error:
        again = pickle.loads(pickle.dumps(error))
        assert type(again) is scaffolding.InvalidActionError and str(again) == str(error)


def test_every_exception_class_is_documented_importable_and_pickles() -> None:
    import pickle

    from scaffolding import _native

    classes = [
        value
        for value in vars(_native).values()
        if isinstance(value, type) and issubclass(value, scaffolding.ScaffoldingError)
    ]
    assert len(classes) == 23
    for cls in classes:
        assert cls.__module__ == "scaffolding" and getattr(scaffolding, cls.__name__) is cls
        assert cls.__doc__ and cls.__doc__.endswith(".") and "  " not in cls.__doc__
        again = pickle.loads(pickle.dumps(cls("message")))
        assert type(again) is cls and str(again) == "message"
    assert scaffolding.RecordingFileError.__bases__ == (scaffolding.RecordingError, OSError)


def test_bad_seeds_raise_gymnasiums_error() -> None:
    env = SingleObjectEnv()
    for seed in (-1, 1.5, "1"):
        with pytest.raises(gym.error.Error):
            env.reset(seed=seed)  # type: ignore[arg-type]
    envs = SingleObjectVectorEnv(num_envs=2)
    with pytest.raises(gym.error.Error):
        envs.reset(seed=-1)
    with pytest.raises(scaffolding.InvalidConfigError):
        envs.reset(seed=[1, 2, 3])
    with pytest.raises(scaffolding.InvalidConfigError):
        envs.reset(seed=1.5)  # type: ignore[arg-type]


@pytest.mark.parametrize("agent", ["dqn", "ham", "raa3c"])
def test_an_agents_bad_arguments_are_scaffolding_errors(agent: str) -> None:
    """What ``check_args`` refuses, :func:`train` refuses too, as an error of the package's
    table (the command lines print it in one line, exit status 2)."""
    pytest.importorskip("torch")
    import dataclasses
    import importlib

    module = importlib.import_module(f"scaffolding.agents.{agent}")
    count = "episodes" if agent == "raa3c" else "steps"
    for changes, message in [({count: 0}, "must be at least 1"), ({"resume": True}, "--logdir")]:
        args = dataclasses.replace(module.Args(), **changes)
        with pytest.raises(scaffolding.InvalidConfigError, match=message):
            module.train(args)


def test_the_agents_helpers_refuse_bad_arguments_as_scaffolding_errors(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    from scaffolding.agents import devices
    from scaffolding.agents.evaluation import evaluate_greedy
    from scaffolding.agents.raa3c import write_video

    with pytest.raises(scaffolding.InvalidConfigError, match="episodes must be at least 1"):
        evaluate_greedy(lambda x: x, scenario="extension-of-reach", env={}, episodes=0, seed=1)
    with pytest.raises(scaffolding.InvalidConfigError, match="--device must be"):
        devices.resolve("tpu")  # type: ignore[arg-type]
    with pytest.raises(scaffolding.InvalidConfigError, match="the video must be one of"):
        write_video([], tmp_path / "video.avi", 1)
