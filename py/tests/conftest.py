"""Shared helpers: the registered ids, the observation modes, exact comparison, a small
Stable-Baselines3 DQN."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest

import scaffolding

# Windows of render_mode="human" opened in this process (Gymnasium's check_env opens one for
# every declared render mode) go to SDL's headless driver; test_human_render.py opens a real
# one on Xvfb in a child process.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
# No test may attach to a Ray cluster of the machine's by accident: the Ray tests name their
# own loopback cluster's address.
os.environ.pop("RAY_ADDRESS", None)

ENV_IDS = sorted(scaffolding.ENV_IDS.values())
OBS_MODES = ["distance", "image", "both"]


def same(a: Any, b: Any) -> bool:
    """Exact equality of observations, infos and step tuples: arrays must agree in dtype,
    shape and every bit."""
    if isinstance(a, dict) or isinstance(b, dict):
        return (
            isinstance(a, dict)
            and isinstance(b, dict)
            and a.keys() == b.keys()
            and all(same(a[k], b[k]) for k in a)
        )
    if isinstance(a, (tuple, list)) or isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


@pytest.fixture(params=ENV_IDS)
def env_id(request: pytest.FixtureRequest) -> str:
    return str(request.param)


def train_small_dqn(env: Any, steps: int = 3000) -> Any:
    """Stable-Baselines3's DQN with a small seeded setup, trained ``steps`` steps on ``env`` on
    one CPU thread (the test is skipped without Stable-Baselines3)."""
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import DQN

    torch.set_num_threads(1)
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
    model.learn(total_timesteps=steps)
    return model
