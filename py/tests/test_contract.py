"""The contract every registered environment keeps: Gymnasium's and Stable-Baselines3's
environment checkers pass without a warning, same seeds give bitwise-equal rollouts,
different seeds differ, pickling keeps the future, and the documented spaces and infos."""

from __future__ import annotations

import copy
import inspect
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import scaffolding
import scaffolding.vector
from conftest import ENV_IDS, OBS_MODES, same


@pytest.mark.parametrize("obs", OBS_MODES)
def test_gymnasium_check_env(env_id: str, obs: str) -> None:
    env = gym.make(env_id, obs=obs, render_mode="rgb_array")
    gym_check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("obs", OBS_MODES)
def test_sb3_check_env(env_id: str, obs: str) -> None:
    from stable_baselines3.common.env_checker import check_env

    check_env(gym.make(env_id, obs=obs).unwrapped, warn=True)


def test_normalized_image_passes_gymnasium_check_env(env_id: str) -> None:
    env = gym.make(env_id, obs="both", normalize_image=True)
    gym_check_env(env.unwrapped)
    obs, _ = env.reset(seed=0)
    assert obs["image"].dtype == np.float32
    byte_env = gym.make(env_id, obs="image")
    raw, _ = byte_env.reset(seed=0)
    assert np.array_equal(obs["image"], raw.astype(np.float32) / 255)


def rollout(env: gym.Env[Any, Any], seed: int, steps: int) -> list[Any]:
    """`steps` random steps (actions from a seeded generator), resetting at episode ends."""
    actions = np.random.default_rng(seed + 1000).integers(0, env.action_space.n, size=steps)  # type: ignore[attr-defined]
    out: list[Any] = [env.reset(seed=seed)]
    for a in actions:
        result = env.step(int(a))
        out.append(result)
        if result[2] or result[3]:
            out.append(env.reset())
    return out


@pytest.mark.parametrize("obs", ["distance", "both"])
def test_same_seed_same_rollout(env_id: str, obs: str) -> None:
    steps = 1000 if obs == "distance" else 200
    kwargs = {"obs": obs, "max_steps": 60, "contact_reward": True}
    a = rollout(gym.make(env_id, **kwargs), seed=5, steps=steps)
    b = rollout(gym.make(env_id, **kwargs), seed=5, steps=steps)
    assert same(a, b)
    # A random policy does end episodes, so the rollouts went through resets.
    assert sum(1 for r in a if len(r) == 2) > 1


def test_different_seeds_differ(env_id: str) -> None:
    a = rollout(gym.make(env_id), seed=1, steps=50)
    b = rollout(gym.make(env_id), seed=2, steps=50)
    assert not same(a[0], b[0])
    assert not same(a, b)


def test_reseeding_an_env_restarts_its_stream(env_id: str) -> None:
    env = gym.make(env_id)
    first = rollout(env, seed=9, steps=100)
    assert same(first, rollout(env, seed=9, steps=100))


@pytest.mark.parametrize("obs", OBS_MODES)
def test_pickle_round_trip_keeps_the_future(env_id: str, obs: str) -> None:
    env = gym.make(env_id, obs=obs)
    rollout(env, seed=3, steps=37)
    clone = pickle.loads(pickle.dumps(env))
    deep = copy.deepcopy(env)
    actions = np.random.default_rng(0).integers(0, env.action_space.n, size=150)  # type: ignore[attr-defined]
    for a in actions:
        results = [e.step(int(a)) for e in (env, clone, deep)]
        assert same(results[0], results[1]) and same(results[0], results[2])
        if results[0][2] or results[0][3]:
            resets = [e.reset() for e in (env, clone, deep)]
            assert same(resets[0], resets[1]) and same(resets[0], resets[2])


@pytest.mark.parametrize("obs", OBS_MODES)
def test_state_dict_round_trip_keeps_the_future(env_id: str, obs: str) -> None:
    """The state as data (no pickle) restores into a fresh environment of the same
    arguments, which then continues exactly as the original, its resets included."""
    env = gym.make(env_id, obs=obs)
    rollout(env, seed=3, steps=37)
    restored = gym.make(env_id, obs=obs)
    restored.reset()  # for gym.make's order-enforcing wrapper
    restored.unwrapped.load_state_dict(env.unwrapped.state_dict())  # type: ignore[attr-defined]
    actions = np.random.default_rng(0).integers(0, env.action_space.n, size=150)  # type: ignore[attr-defined]
    for a in actions:
        results = [e.step(int(a)) for e in (env, restored)]
        assert same(results[0], results[1])
        if results[0][2] or results[0][3]:
            assert same(env.reset(), restored.reset())


def test_a_state_of_other_arguments_or_bad_data_is_refused_and_changes_nothing(
    env_id: str,
) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=1)
    before = env.state_dict()  # type: ignore[attr-defined]
    other = gym.make(env_id, goal_reward=3.0).unwrapped.state_dict()  # type: ignore[attr-defined]
    bad: list[object] = [
        other,
        {**before, "world": before["world"][:-3]},
        {**before, "np_random": {"bit_generator": "MT19937"}},
        {"world": 7},
        b"not a dict",
    ]
    for state in bad:
        with pytest.raises(scaffolding.InvalidStateError):
            env.load_state_dict(state)  # type: ignore[attr-defined]
        assert env.state_dict() == before  # type: ignore[attr-defined]


def test_corrupt_pickled_state_is_rejected() -> None:
    world = gym.make("scaffolding/SingleObject-v0").unwrapped.world  # type: ignore[attr-defined]
    constructor, (state,) = world.__reduce__()
    with pytest.raises(scaffolding.InvalidStateError):
        constructor(state[:-3])
    with pytest.raises(scaffolding.InvalidStateError):
        constructor(b"")


def test_spaces_and_infos(env_id: str) -> None:
    env = gym.make(env_id, obs="both")
    n = 10 if env_id == "scaffolding/ToolCentered-v0" else 11
    assert env.action_space == gym.spaces.Discrete(n)
    obs, info = env.reset(seed=0)
    assert set(info) == {"task", "action_mask"}
    assert info["task"].dtype == np.float32 and info["task"].shape == (6,)
    # int8, what Gymnasium's Discrete.sample(mask=...) takes; action_masks() stays bool.
    assert info["action_mask"].dtype == np.int8 and info["action_mask"].shape == (n,)
    # Home selected: only selections can change the state.
    assert not info["action_mask"][0] and not info["action_mask"][5:].any()
    assert obs["distance"][6:].tolist() == [1, 0, 0, 0, 0]  # home selected
    assert obs["image"].shape == (84, 84, 1) and obs["image"].dtype == np.uint8
    assert obs["image"].max() > 0
    obs, reward, terminated, truncated, info = env.step(0)
    assert set(info) == {"executed_action", "first_contact", "task", "action_mask"}
    assert np.array_equal(info["action_mask"], env.unwrapped.action_masks())  # type: ignore[attr-defined]
    assert info["action_mask"].dtype == np.int8
    assert type(info["executed_action"]) is int and 0 <= info["executed_action"] < n
    assert type(info["first_contact"]) is bool
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool


def test_masked_out_actions_do_not_change_the_state(env_id: str) -> None:
    env = gym.make(env_id, obs="both", action_noise=0.0, max_steps=1000, frame="world")
    world_env = env.unwrapped
    env.reset(seed=1)
    rng = np.random.default_rng(2)
    masked = 0
    for _ in range(60):
        mask = world_env.action_masks()  # type: ignore[attr-defined]
        assert mask.dtype == np.bool_ and mask.shape == (env.action_space.n,)  # type: ignore[attr-defined]
        before = (world_env.world.current_task, world_env.world.selected, world_env.world.observe())  # type: ignore[attr-defined]
        for action in np.flatnonzero(~mask):
            probe = copy.deepcopy(world_env)
            obs, reward, terminated, _, info = probe.step(int(action))
            # Every pose but the target's angle: rotating the selected target (a disc) turns its
            # angle, which nothing observes (world2d's concern, reported).
            poses = [0, 1, 3, 4, 5]
            assert same(probe.world.current_task[poses], before[0][poses])  # type: ignore[attr-defined]
            assert probe.world.selected == before[1]  # type: ignore[attr-defined]
            assert same(obs, before[2]) and reward == 0.0 and not terminated
            assert same(info["action_mask"], mask.astype(np.int8))
            masked += 1
        valid = np.flatnonzero(mask)
        if len(valid) == 0:  # a dead end: nothing can change any more
            break
        *_, terminated, _, info = env.step(int(rng.choice(valid)))
        if terminated:
            env.reset()
    assert masked > 60


def test_action_masks_reach_sb3_through_the_wrappers() -> None:
    # sb3_contrib's MaskablePPO asks every environment of its VecEnv for `action_masks()`.
    from stable_baselines3.common.vec_env import DummyVecEnv

    vec = DummyVecEnv([lambda: gym.make("scaffolding/SingleObject-v0")])
    vec.reset()
    (mask,) = vec.env_method("action_masks")
    # Home selected at the start: only selecting the target or a tool location does anything.
    assert mask.dtype == np.bool_ and mask[1] and not mask[0] and not mask[5:].any()


def test_the_action_space_samples_with_the_info_mask(env_id: str) -> None:
    env = gym.make(env_id, action_noise=0.0)
    env.action_space.seed(0)
    _, info = env.reset(seed=3)
    sampled = 0
    for _ in range(40):
        mask = info["action_mask"]
        if not mask.any():  # a dead end: Gymnasium samples the no-op start action then
            break
        action = env.action_space.sample(mask=mask)
        assert mask[action] == 1
        sampled += 1
        *_, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            _, info = env.reset()
    assert sampled > 10


def test_action_noise_shows_in_executed_action() -> None:
    env = gym.make("scaffolding/SingleObject-v0", action_noise=1.0)
    env.reset(seed=0)
    executed = [env.step(0)[4]["executed_action"] for _ in range(60)]
    assert len(set(executed)) > 3
    env = gym.make("scaffolding/SingleObject-v0", action_noise=0.0)
    env.reset(seed=0)
    assert {env.step(0)[4]["executed_action"] for _ in range(60)} == {0}


def test_max_steps_truncates() -> None:
    env = gym.make("scaffolding/SingleObject-v0", max_steps=3, action_noise=0.0)
    env.reset(seed=0)
    flags = [env.step(0)[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_reset_to_task() -> None:
    env = gym.make("scaffolding/SingleObject-v0", frame="world", action_noise=0.0)
    task = [6.0, -6.0, 0.0, 0.0, 5.0, 0.0]
    obs, info = env.reset(seed=0, options={"task": task})
    assert info["task"].tolist() == task
    assert np.array_equal(env.unwrapped.world.start_task, np.float32(task))  # type: ignore[attr-defined]
    # A task given as a numpy array of another dtype is the same task.
    again, _ = env.reset(options={"task": np.array(task, dtype=np.float64)})
    assert same(obs, again)
    # Starting from the goal terminates at the first step.
    _, reward, terminated, _, _ = env.step(0)
    assert not terminated and reward == 0.0
    env.reset(options={"task": [1.0, 0.0, 0.0, 0.0, 6.0, 0.0]})
    _, reward, terminated, _, _ = env.step(0)
    assert terminated and reward == 10.0


@pytest.mark.parametrize(
    "task",
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # overlapping
        [20.0, 0.0, 0.0, 0.0, 5.0, 0.0],  # target outside the walls
        [6.0, -6.0, 0.0, 0.0, 16.0, 0.0],  # tool outside the walls
        [float("nan"), 0.0, 0.0, 0.0, 5.0, 0.0],
        [float("inf"), 0.0, 0.0, 0.0, 5.0, 0.0],
        [1e300, 0.0, 0.0, 0.0, 5.0, 0.0],  # does not fit in a float32
        [6.0, -6.0, 0.0, 0.0, 5.0],  # five numbers
        [[6.0, -6.0, 0.0, 0.0, 5.0, 0.0]],
        "6 -6 0 0 5 0",
        {"x": 1.0},
    ],
)
def test_invalid_tasks_are_rejected(task: Any) -> None:
    env = gym.make("scaffolding/SingleObject-v0")
    with pytest.raises(scaffolding.InvalidTaskError):
        env.reset(seed=0, options={"task": task})


def test_unknown_reset_option_is_rejected() -> None:
    env = gym.make("scaffolding/SingleObject-v0")
    with pytest.raises(scaffolding.InvalidConfigError):
        env.reset(options={"tsak": [6.0, -6.0, 0.0, 0.0, 5.0, 0.0]})


def test_render_rgb_array(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.shape == (300, 300, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 2


def test_record_video(tmp_path: Any) -> None:
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = gym.make("scaffolding/ToolCentered-v0", render_mode="rgb_array", max_steps=10)
    folder = tmp_path / "videos"  # a folder that does not exist yet, or RecordVideo warns
    env = RecordVideo(env, str(folder), episode_trigger=lambda episode: True, disable_logger=True)
    env.reset(seed=0)
    for _ in range(10):
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 0


def test_registered_ids() -> None:
    assert ENV_IDS == [
        "scaffolding/ExtensionOfReach-v0",
        "scaffolding/SingleObject-v0",
        "scaffolding/ToolCentered-v0",
    ]
    for env_id in ENV_IDS:
        spec = gym.spec(env_id)
        assert isinstance(spec.entry_point, str) and isinstance(spec.vector_entry_point, str)
        assert spec.max_episode_steps is None  # the env truncates itself (max_steps)


def test_arguments_are_declared_once() -> None:
    """Every environment takes exactly the extension's keyword arguments, with its defaults,
    and documents each of them."""
    from scaffolding import _native
    from scaffolding._common import EnvArguments
    from scaffolding.envs import ScaffoldingEnv
    from scaffolding.vector import ScaffoldingVectorEnv

    defaults = _native.ENV_DEFAULTS
    assert set(EnvArguments.__annotations__) == set(defaults)
    for cls in (ScaffoldingEnv, ScaffoldingVectorEnv):
        parameters = inspect.signature(cls).parameters
        for name, default in defaults.items():
            assert parameters[name].kind is inspect.Parameter.KEYWORD_ONLY
            assert parameters[name].default == default
            assert f"``{name}``" in (ScaffoldingEnv.__doc__ or "")
    env = gym.make("scaffolding/ToolCentered-v0", max_steps=7).unwrapped
    assert env.world.arguments == {**defaults, "max_steps": 7}  # type: ignore[attr-defined]


def test_unknown_argument_is_rejected() -> None:
    with pytest.raises(scaffolding.InvalidConfigError, match="unknown argument 'max_step'"):
        gym.make("scaffolding/SingleObject-v0", max_step=7)
    with pytest.raises(scaffolding.InvalidConfigError, match="unknown argument"):
        scaffolding.vector.SingleObjectVectorEnv(num_envs=2, goal=1.0)  # type: ignore[call-arg]
