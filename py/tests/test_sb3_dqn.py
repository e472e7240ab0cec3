"""Stable-Baselines3 DQN runs on the world (a smoke test, not a learning test)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest


def test_dqn_trains_a_few_thousand_steps() -> None:
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import DQN

    torch.set_num_threads(1)
    env = gym.make("scaffolding/ExtensionOfReach-v0")
    model = DQN(
        "MlpPolicy",
        env,
        learning_starts=500,
        buffer_size=5000,
        batch_size=32,
        train_freq=4,
        target_update_interval=200,
        policy_kwargs={"net_arch": [64, 64]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=3000)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(int(action))
    assert model.num_timesteps == 3000
    assert np.isfinite(model.replay_buffer.rewards[: model.replay_buffer.size()]).all()  # type: ignore[union-attr]
