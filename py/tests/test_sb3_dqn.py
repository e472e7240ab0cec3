"""Stable-Baselines3 DQN runs on the world (a smoke test, not a learning test)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from conftest import train_small_dqn


def test_dqn_trains_a_few_thousand_steps() -> None:
    env = gym.make("scaffolding/ExtensionOfReach-v0")
    model = train_small_dqn(env)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(int(action))
    assert model.num_timesteps == 3000
    assert np.isfinite(model.replay_buffer.rewards[: model.replay_buffer.size()]).all()  # type: ignore[union-attr]
