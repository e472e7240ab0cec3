"""The native vector environment equals SyncVectorEnv of the single environments step for
step (observations, rewards, flags, infos and their masks), through autoresets; its reset
tasks, pickling and action masks."""

from __future__ import annotations

import copy
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import scaffolding
from conftest import ENV_IDS, same


def pair(env_id: str, n: int, **kwargs: Any) -> tuple[Any, Any]:
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kwargs)
    return native, sync


@pytest.mark.parametrize(
    ("env_id", "obs", "n", "steps"),
    [(env_id, "distance", 5, 400) for env_id in ENV_IDS]
    + [
        ("scaffolding/ToolCentered-v0", "both", 3, 60),
        ("scaffolding/SingleObject-v0", "image", 2, 40),
    ],
)
def test_native_equals_sync(env_id: str, obs: str, n: int, steps: int) -> None:
    # Short episodes and a contact reward, so that resets and contacts happen often.
    kwargs = {"obs": obs, "max_steps": 15, "contact_reward": True}
    native, sync = pair(env_id, n, **kwargs)
    assert native.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert native.observation_space == sync.observation_space
    assert native.action_space == sync.action_space
    assert same(native.reset(seed=11), sync.reset(seed=11))
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(steps):
        actions = rng.integers(0, native.single_action_space.n, size=n)
        a, b = native.step(actions), sync.step(actions)
        assert same(a, b)
        ends += int(np.sum(a[2] | a[3]))
    assert ends > n
    # Reseeding mid-run, with a list of seeds, also matches.
    seeds = [3, None, *list(range(100, 100 + n - 2))]
    assert same(native.reset(seed=seeds), sync.reset(seed=seeds))
    for _ in range(20):
        actions = rng.integers(0, native.single_action_space.n, size=n)
        assert same(native.step(actions), sync.step(actions))


def test_one_world_ends_every_episode_with_a_reset_step() -> None:
    native, sync = pair("scaffolding/SingleObject-v0", 1, max_steps=2)
    native.reset(seed=0)
    sync.reset(seed=0)
    infos = []
    for _ in range(6):
        a, b = native.step(np.array([0])), sync.step(np.array([0]))
        assert same(a, b)
        infos.append(a[4])
    # Steps 1, 2 step the world; step 3 resets it: no executed_action key at all.
    assert ["executed_action" in info for info in infos] == [True, True, False] * 2


def test_native_vector_env_is_deterministic_and_thread_count_free() -> None:
    def run() -> list[Any]:
        envs = gym.make_vec(
            "scaffolding/ExtensionOfReach-v0", num_envs=8, vectorization_mode="vector_entry_point"
        )
        out = [envs.reset(seed=4)]
        rng = np.random.default_rng(1)
        out += [envs.step(rng.integers(0, 11, size=8)) for _ in range(100)]
        return out

    reference = run()
    try:
        scaffolding.set_num_threads(1)
        assert scaffolding.num_threads() == 1
        single = run()
    finally:
        scaffolding.set_num_threads(None)
    assert same(reference, single)
    assert same(reference, run())


def test_copy_false_returns_the_preallocated_buffers() -> None:
    envs = gym.make_vec(
        "scaffolding/SingleObject-v0",
        num_envs=4,
        vectorization_mode="vector_entry_point",
        copy=False,
    )
    obs, _ = envs.reset(seed=0)
    obs2, *_ = envs.step(np.zeros(4, dtype=np.int64) + 2)
    assert obs2 is obs  # the same array, rewritten in place
    assert obs[:, 8].tolist() == [1.0] * 4  # M1 selected
    copied = gym.make_vec(
        "scaffolding/SingleObject-v0", num_envs=4, vectorization_mode="vector_entry_point"
    )
    first, _ = copied.reset(seed=0)
    second, *_ = copied.step(np.zeros(4, dtype=np.int64) + 2)
    assert first is not second and first[:, 6].tolist() == [1.0] * 4


def test_accepted_action_dtypes() -> None:
    envs = gym.make_vec(
        "scaffolding/SingleObject-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    envs.reset(seed=0)
    for dtype in (np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64):
        envs.step(np.array([0, 1, 10], dtype=dtype))
    envs.step([0, 1, 2])
    envs.step(np.array([[0, 1, 2]])[0])
    envs.step(np.arange(6)[::2])  # not contiguous


def test_render_returns_one_frame_per_world() -> None:
    envs = gym.make_vec(
        "scaffolding/SingleObject-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
    )
    envs.reset(seed=0)
    frames = envs.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    assert all(f.shape == (300, 300, 3) and f.dtype == np.uint8 for f in frames)


TASK = [6.0, -6.0, 0.0, 0.0, 5.0, 0.0]
OTHER_TASK = [-5.0, 7.0, 0.0, 1.0, -4.0, 1.5]


def test_one_task_for_every_world_equals_sync() -> None:
    # Without action noise the episodes from the same task are the same (the native worlds
    # drew one start state more, which only the noise and later starts would show).
    native, sync = pair("scaffolding/SingleObject-v0", 3, action_noise=0.0, max_steps=100)
    assert same(
        native.reset(seed=1, options={"task": TASK}), sync.reset(seed=1, options={"task": TASK})
    )
    assert native.reset(seed=1, options={"task": TASK})[1]["task"].tolist() == [TASK] * 3
    sync.reset(seed=1, options={"task": TASK})
    rng = np.random.default_rng(2)
    for _ in range(30):
        actions = rng.integers(0, 11, size=3)
        a, b = native.step(actions), sync.step(actions)
        assert same(a, b)
        if (a[2] | a[3]).any():
            break


def test_per_world_tasks() -> None:
    envs = gym.make_vec(
        "scaffolding/ToolCentered-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    drawn, drawn_info = envs.reset(seed=4)
    obs, info = envs.reset(seed=4, options={"task": [TASK, None, OTHER_TASK]})
    assert info["task"][0].tolist() == TASK and info["task"][2].tolist() == OTHER_TASK
    # A world without a task draws the same start as without the option.
    assert same(obs[1], drawn[1]) and same(info["task"][1], drawn_info["task"][1])
    _, again = envs.reset(options={"task": np.array([OTHER_TASK, TASK, TASK], dtype=np.float32)})
    assert again["task"].tolist() == [OTHER_TASK, TASK, TASK]


@pytest.mark.parametrize(
    "task",
    [
        [TASK, [0.0] * 6, None],  # world 1 overlaps
        [TASK, TASK],  # two tasks for three worlds
        np.zeros((3, 5)),
        [TASK, "task", None],
        "6 -6 0 0 5 0",
        [float("nan")] * 6,
    ],
)
def test_invalid_tasks_change_no_world(task: Any) -> None:
    envs = gym.make_vec(
        "scaffolding/SingleObject-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    obs, info = envs.reset(seed=0)
    with pytest.raises(scaffolding.InvalidTaskError):
        envs.reset(options={"task": task})
    batch = envs.unwrapped._batch  # type: ignore[attr-defined]
    assert same(batch.task, info["task"]) and same(batch.distances, obs)
    with pytest.raises(scaffolding.InvalidConfigError):
        envs.reset(options={"tasks": TASK})


@pytest.mark.parametrize("obs", ["distance", "both"])
def test_pickle_round_trip_keeps_the_future(obs: str) -> None:
    envs = gym.make_vec(
        "scaffolding/ExtensionOfReach-v0",
        num_envs=5,
        vectorization_mode="vector_entry_point",
        obs=obs,
        max_steps=4,
        contact_reward=True,
    )
    envs.reset(seed=3)
    rng = np.random.default_rng(5)
    # Stop right after some episode ended, so that the copies must also reset those worlds next.
    while True:
        result = envs.step(rng.integers(0, 11, size=5))
        if (result[2] | result[3]).any():
            break
    clone = pickle.loads(pickle.dumps(envs))
    deep = copy.deepcopy(envs)
    for _ in range(40):
        actions = rng.integers(0, 11, size=5)
        results = [e.step(actions) for e in (envs, clone, deep)]
        assert same(results[0], results[1]) and same(results[0], results[2])
    assert same(envs.reset(), clone.reset())
    # A copy with copy=False still hands out its own preallocated arrays.
    raw = gym.make_vec(
        "scaffolding/SingleObject-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        copy=False,
    )
    raw_copy = pickle.loads(pickle.dumps(raw))
    a, _ = raw_copy.reset(seed=0)
    assert same(a, raw.reset(seed=0)[0])
    b, *_ = raw_copy.step(np.zeros(2, dtype=np.int64))
    assert a is b


def test_corrupt_pickled_batch_is_rejected() -> None:
    envs = gym.make_vec(
        "scaffolding/SingleObject-v0", num_envs=2, vectorization_mode="vector_entry_point"
    )
    constructor, (state,) = envs.unwrapped._batch.__reduce__()  # type: ignore[attr-defined]
    for bad in (state[:-3], b"", b"\x00" * 8):
        with pytest.raises(scaffolding.InvalidStateError):
            constructor(bad)


def test_vector_action_mask_is_the_single_envs() -> None:
    envs = gym.make_vec(
        "scaffolding/SingleObject-v0", num_envs=4, vectorization_mode="vector_entry_point"
    )
    _, info = envs.reset(seed=0)
    assert info["action_mask"].shape == (4, 11) and info["action_mask"].dtype == np.int8
    assert info["_action_mask"].all()
    _, *_, info = envs.step(np.array([1, 2, 3, 0]))
    single = gym.make("scaffolding/SingleObject-v0")
    single.reset(seed=2)
    _, *_, single_info = single.step(3)
    assert same(info["action_mask"][2], single_info["action_mask"])
    # Each row is a mask Discrete.sample takes.
    space = envs.single_action_space
    for row in info["action_mask"]:
        if row.any():
            assert row[space.sample(mask=row)] == 1


@pytest.mark.parametrize("num_envs", [0, -1, 2**20 + 1, 2**70, 2.0, True, "4", None])
def test_invalid_num_envs(num_envs: Any) -> None:
    with pytest.raises(scaffolding.InvalidConfigError):
        scaffolding.vector.SingleObjectVectorEnv(num_envs=num_envs)


def test_native_equals_sync_with_normalized_images() -> None:
    kwargs = {"obs": "image", "normalize_image": True, "max_steps": 5}
    native, sync = pair("scaffolding/ExtensionOfReach-v0", 2, **kwargs)
    assert same(native.reset(seed=2), sync.reset(seed=2))
    rng = np.random.default_rng(3)
    for _ in range(12):
        actions = rng.integers(0, 11, size=2)
        assert same(native.step(actions), sync.step(actions))
