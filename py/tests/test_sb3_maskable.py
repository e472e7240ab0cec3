"""sb3-contrib's MaskablePPO trains on the environments as they are: it finds their
``action_masks()`` through Gymnasium's wrappers (a smoke test, not a learning test)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest


def test_maskable_ppo_trains_a_few_hundred_steps_on_the_unmodified_env() -> None:
    pytest.importorskip("sb3_contrib")
    import torch
    from sb3_contrib import MaskablePPO
    from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported

    torch.set_num_threads(1)
    env = gym.make("scaffolding/SingleObject-v0")
    assert is_masking_supported(env)
    model = MaskablePPO(
        "MlpPolicy",
        env,
        n_steps=128,
        batch_size=64,
        n_epochs=2,
        policy_kwargs={"net_arch": [32, 32]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256
    # The rollouts used the env's masks: every stored action was valid when it was taken
    # (outside dead ends, where no action is).
    buffer = model.rollout_buffer
    masks = buffer.action_masks.reshape(-1, env.action_space.n)  # type: ignore[attr-defined]
    actions = buffer.actions.reshape(-1).astype(int)
    taken = masks[np.arange(len(actions)), actions]
    assert masks.min() == 0 and (taken[masks.any(axis=1)] == 1).all()
    vec = model.get_env()
    assert vec is not None
    obs = vec.reset()
    (mask,) = get_action_masks(vec)
    action, _ = model.predict(obs, action_masks=mask, deterministic=True)
    assert mask[int(action[0])]
