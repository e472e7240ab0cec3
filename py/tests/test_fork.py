"""Forking after the rayon pool has run must not deadlock: the child builds its own pool."""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numpy as np
import pytest


def step_a_few(envs: gym.vector.VectorEnv) -> bytes:  # type: ignore[type-arg]
    """The bytes of 20 steps' observations."""
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    return b"".join(
        envs.step(rng.integers(0, 11, size=envs.num_envs))[0].tobytes() for _ in range(20)
    )


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
@pytest.mark.filterwarnings("ignore:This process .* is multi-threaded:DeprecationWarning")
def test_fork_after_rayon_use() -> None:
    envs = gym.make_vec(
        "scaffolding/ExtensionOfReach-v0", num_envs=32, vectorization_mode="vector_entry_point"
    )
    expected = step_a_few(envs)  # the pool is running now
    pid = os.fork()
    if pid == 0:  # the child: step the inherited env and a new one, then leave at once
        code = 1
        try:
            fresh = gym.make_vec(
                "scaffolding/ExtensionOfReach-v0",
                num_envs=32,
                vectorization_mode="vector_entry_point",
            )
            if step_a_few(envs) == expected and step_a_few(fresh) == expected:
                code = 0
        finally:
            os._exit(code)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            assert os.waitstatus_to_exitcode(status) == 0
            break
        time.sleep(0.05)
    else:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        pytest.fail("the forked child deadlocked")
    assert step_a_few(envs) == expected  # and the parent still works
