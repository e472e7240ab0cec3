"""Greedy evaluation of a Q-network on the native world batch, as ``scaffolding evaluate`` runs it.

The Rust policy runtime (``scaffolding evaluate --policy DIR``, cargo feature ``torch``) and
:func:`evaluate_greedy` run the same episodes: ``min(episodes, WIDTH)`` worlds of
``scaffolding._native.Batch(n=width, seed=seed)``, reset once with their streams continuing,
world ``i`` running episodes ``i, i + width, …`` one after the other under next-step
autoreset; a world whose episodes are done idles by selecting home. Every step takes one
forward pass over all worlds; the greedy action is :func:`scaffolding.agents.dqn.masked_argmax`
(the best valid action, ties to the lowest index; the best of all in a dead end).

The DQN's own evaluation (:mod:`scaffolding.agents.dqn`) plays one episode per world of the
vector environment, whose worlds Gymnasium seeds through numpy; this one seeds them from the
Rust batch's seed, which the Rust runtime can reproduce.

Both print the same digest for the same policy, seed and episode count: SHA-256 (first 16 hex
digits) over the episodes in index order, each its action count (``uint32``, little-endian)
and its chosen actions, one byte each.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import torch

from scaffolding._native import Batch
from scaffolding.agents.dqn import masked_argmax

__all__ = ["WIDTH", "action_digest", "evaluate_greedy"]

WIDTH = 256
"""Worlds stepped together (the Rust runtime's ``evaluation::WIDTH``)."""

_IDLE_ACTION = 0  # select home: runs no physics


def action_digest(episodes: list[bytes]) -> str:
    """The digest of action sequences, one ``bytes`` of actions per episode, in order."""
    digest = hashlib.sha256()
    for actions in episodes:
        digest.update(len(actions).to_bytes(4, "little"))
        digest.update(actions)
    return digest.hexdigest()[:16]


def evaluate_greedy(
    q_network: Callable[[torch.Tensor], torch.Tensor],
    *,
    scenario: str,
    env: Mapping[str, Any],
    episodes: int,
    seed: int,
) -> dict[str, Any]:
    """Runs ``episodes`` greedy episodes of ``q_network`` (distance observations
    ``(n, 11)`` float32 → Q-values ``(n, n_actions)``) in worlds of ``scenario`` with the
    environment arguments ``env``; returns the summary ``scaffolding evaluate --json``
    prints (the same keys)."""
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    start = time.perf_counter()
    width = min(episodes, WIDTH)
    batch = Batch(n=width, scenario=scenario, seed=seed, **{**env, "obs": "distance"})
    batch.reset([None] * width)
    distances = torch.from_numpy(batch.distances)
    mask = torch.from_numpy(batch.action_mask)
    episode = np.arange(width)
    resetting = np.zeros(width, dtype=bool)
    actions: list[list[int]] = [[] for _ in range(width)]
    returns = np.zeros(width)
    finished: dict[int, tuple[bytes, float, bool]] = {}
    with torch.no_grad():
        while (episode < episodes).any():
            chosen = masked_argmax(q_network(distances), mask).numpy()
            idle = resetting | (episode >= episodes)
            chosen[idle] = _IDLE_ACTION
            batch.step(chosen)
            running = ~idle
            returns[running] += batch.rewards[running]
            for i in np.flatnonzero(running):
                actions[i].append(int(chosen[i]))
            ended = running & (batch.terminated | batch.truncated)
            for i in np.flatnonzero(ended):
                finished[int(episode[i])] = (
                    bytes(actions[i]),
                    float(returns[i]),
                    bool(batch.terminated[i]),
                )
                actions[i] = []
                returns[i] = 0.0
            episode[ended] += width
            resetting = ended
    wall = time.perf_counter() - start
    runs = [finished[e] for e in range(episodes)]
    rets = np.array([r for _, r, _ in runs])
    steps = sum(len(a) for a, _, _ in runs)
    return {
        "episodes": episodes,
        "worlds": width,
        "steps": steps,
        "success_rate": sum(s for _, _, s in runs) / episodes,
        "mean_return": float(rets.mean()),
        "sem_return": float(rets.std(ddof=1) / math.sqrt(episodes)) if episodes > 1 else 0.0,
        "mean_episode_length": steps / episodes,
        "episodes_per_s": episodes / max(wall, 1e-9),
        "wall_seconds": wall,
        "digest": action_digest([a for a, _, _ in runs]),
    }
