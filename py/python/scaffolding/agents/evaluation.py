"""Greedy evaluation of a Q-network on the native world batch, as ``scaffolding evaluate`` runs it.

The Rust policy runtime (``scaffolding evaluate --policy DIR``, cargo feature ``torch``) and
:func:`evaluate_greedy` run the same episodes: ``min(episodes, WIDTH)`` worlds of
``scaffolding._native.Batch(n=width, seed=seed)``, reset once with their streams continuing,
world ``i`` running episodes ``i, i + width, …`` one after the other under next-step
autoreset; a world whose episodes are done idles by selecting home. Every step takes one
forward pass over all worlds. The greedy action is the argmax of the Q-values over the valid
actions A(s), ties to the lowest index, and over all actions in a dead end.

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

__all__ = ["WIDTH", "action_digest", "evaluate_greedy", "greedy_actions"]

WIDTH = 256
"""Worlds stepped together (the Rust runtime's ``evaluation::WIDTH``)."""

_IDLE_ACTION = 0  # select home: runs no physics


def greedy_actions(q: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Per row the argmax of ``q`` over the actions ``mask`` allows, ties to the lowest
    index; rows that allow nothing (a dead end) take the argmax over all actions."""
    dead_end = ~mask.any(dim=1, keepdim=True)
    allowed = mask | dead_end
    return q.masked_fill(~allowed, -math.inf).argmax(dim=1)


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
            chosen = greedy_actions(q_network(distances), mask).numpy()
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
