"""scaffolding.curriculum.SkillTransfer: source tasks first, success from `terminated`, any
agent on top."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import scaffolding
from conftest import train_small_dqn
from scaffolding import _native
from scaffolding.curriculum import METRICS, STRATEGIES, SkillTransfer


class ScriptedTasks(gym.Env[np.ndarray, np.int64]):
    """Records the task of every reset; a step terminates exactly when `solve` is set."""

    observation_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    action_space = gym.spaces.Discrete(2)

    def __init__(self) -> None:
        self.tasks: list[list[float] | None] = []
        self.solve = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.tasks.append(None if options is None else options.get("task"))
        return np.zeros(1, np.float32), {}

    def step(self, action: np.int64) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        return np.zeros(1, np.float32), 0.0, self.solve, not self.solve, {}


def play(env: SkillTransfer[Any, Any], inner: ScriptedTasks, solved: list[bool]) -> None:
    """One episode per entry of `solved`, each one step long."""
    for s in solved:
        env.reset()
        inner.solve = s
        env.step(np.int64(0))


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_source_tasks_come_first_and_leave_when_terminated(strategy: str) -> None:
    inner = ScriptedTasks()
    env = SkillTransfer(inner, strategy=strategy, n_source=3, cluster_samples=100, seed=1)
    play(env, inner, [False, True, False, True, True, False, False])
    tasks = inner.tasks
    # Five source episodes (two failed), then the target task of the wrapped env.
    assert all(t is not None and len(t) == 6 for t in tasks[:5])
    assert tasks[5:] == [None, None]
    assert env.sampler.solved == 3 and env.sampler.remaining == 0
    assert env.source_episodes == 5
    if strategy in ("strategy-2", "strategy-3"):
        # A failed task may come again, a solved one never does.
        solved = {tuple(tasks[i]) for i in (1, 3, 4)}  # type: ignore[arg-type]
        assert len(solved) == 3
        assert {tuple(t) for t in tasks[:5]} <= {tuple(t) for t in env.sampler.task_set or []}  # type: ignore[arg-type]


def test_source_tasks_are_single_object_starts() -> None:
    env = SkillTransfer(gym.make("scaffolding/ExtensionOfReach-v0"), strategy="strategy-1")
    _, info = env.reset(seed=4)
    assert info["source_task"] and info["source_remaining"] == 25
    x, y = info["task"][:2]
    assert np.hypot(x, y) < _native.RANGE_RADIUS  # the target is within reach


def test_a_seeded_reset_restarts_the_curriculum() -> None:
    env = SkillTransfer(
        gym.make("scaffolding/ExtensionOfReach-v0"),
        strategy="strategy-3",
        n_source=5,
        cluster_samples=200,
    )
    first = [env.reset(seed=9)[1]["task"].tolist()]
    first += [env.reset()[1]["task"].tolist() for _ in range(3)]
    again = [env.reset(seed=9)[1]["task"].tolist()]
    again += [env.reset()[1]["task"].tolist() for _ in range(3)]
    assert first == again


def test_state_dict_round_trip_keeps_the_curriculums_future() -> None:
    def make() -> SkillTransfer[Any, Any]:
        world = scaffolding.envs.ExtensionOfReachEnv()
        return SkillTransfer(world, strategy="strategy-4", n_source=3, cluster_samples=200)

    env = make()
    env.reset(seed=5)
    for step in range(400):  # into the source tasks, some solved, some cut short
        _, _, terminated, truncated, _ = env.step(np.int64(step % 11))
        if terminated or truncated:
            env.reset()
    restored = make()
    restored.load_state_dict(env.state_dict())
    assert restored.state_dict() == env.state_dict()
    for step in range(600):
        a, b = env.step(np.int64(step % 7)), restored.step(np.int64(step % 7))
        assert np.array_equal(a[0], b[0]) and a[1:4] == b[1:4]
        if a[2] or a[3]:
            (obs_a, info_a), (obs_b, info_b) = env.reset(), restored.reset()
            assert np.array_equal(obs_a, obs_b)
            assert info_a["source_remaining"] == info_b["source_remaining"]


def test_a_curriculum_state_of_other_settings_or_bad_data_is_refused() -> None:
    world = scaffolding.envs.ExtensionOfReachEnv()
    env = SkillTransfer(world, strategy="strategy-2", n_source=3)
    env.reset(seed=1)
    before = env.state_dict()
    other = SkillTransfer(scaffolding.envs.ExtensionOfReachEnv(), strategy="strategy-1")
    for bad in (
        other.state_dict(),
        {**before, "outcomes": [1, 0]},
        {**before, "curriculum_seed": -1},
        {k: v for k, v in before.items() if k != "solved"},
        {**before, "env": {"world": b"\x00"}},
    ):
        with pytest.raises(scaffolding.InvalidStateError):
            env.load_state_dict(bad)
        assert env.state_dict() == before


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
@pytest.mark.parametrize("metric", METRICS)
def test_gymnasium_check_env(metric: str) -> None:
    env = SkillTransfer(
        gym.make("scaffolding/ExtensionOfReach-v0").unwrapped,
        strategy="strategy-4",
        metric=metric,
        n_source=3,
        cluster_samples=200,
    )
    check_env(env)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"strategy": "strategy-5"}, scaffolding.UnknownNameError),
        ({"metric": "euclid"}, scaffolding.UnknownNameError),
        ({"n_source": -1}, scaffolding.InvalidConfigError),
        (
            {"strategy": "strategy-3", "n_source": 50, "cluster_samples": 10},
            scaffolding.TooManyClustersError,
        ),
        ({"seed": 2**64}, scaffolding.InvalidConfigError),
    ],
)
def test_bad_settings_raise_value_errors(kwargs: dict[str, Any], error: type[Exception]) -> None:
    with pytest.raises(error):
        SkillTransfer(ScriptedTasks(), **kwargs)
    assert issubclass(error, ValueError)


def test_dqn_learns_through_the_curriculum() -> None:
    env = SkillTransfer(
        gym.make("scaffolding/ExtensionOfReach-v0"), strategy="strategy-2", n_source=5
    )
    model = train_small_dqn(env)
    assert model.num_timesteps == 3000
    # The first episodes were source tasks; every source episode was counted or is running.
    assert env.source_episodes > 0
    assert env.sampler.solved + env.sampler.remaining == 5


def test_doctests() -> None:
    import doctest

    import scaffolding.curriculum

    result = doctest.testmod(scaffolding.curriculum)
    assert result.failed == 0 and result.attempted > 0
