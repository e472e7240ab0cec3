"""Greedy evaluation of a Q-network, and the episode bookkeeping every batched evaluation
shares: the DQN's own (:func:`scaffolding.agents.dqn.evaluate`), ``scaffolding evaluate``'s
(:func:`evaluate_greedy`) and the RAA3C reference of the Rust runtime's equality test.

:func:`play` runs the episodes of a batch of worlds under next-step autoreset, one action per
world and step: world ``i`` plays episodes ``i, i + width, …`` one after the other, and a world
whose episode ended idles by selecting home (which runs no physics) through its reset step,
and to the end once its episodes are done. The greedy action is :func:`greedy`: the best valid
action, ties to the lowest index, the best of all in a dead end.

The Rust policy runtime (``scaffolding evaluate --policy DIR``, cargo feature ``torch``) and
:func:`evaluate_greedy` run the same episodes: ``min(episodes, WIDTH)`` worlds of
``scaffolding._native.Batch(n=width, seed=seed)``, reset once with their streams continuing,
their observations through the network in :data:`LANES` chunks (:func:`in_chunks`).
The DQN's own evaluation plays one episode per world of the Gymnasium vector environment,
whose worlds Gymnasium seeds through numpy; :func:`evaluate_greedy` seeds them from the Rust
batch's seed, which the Rust runtime can reproduce.

Both print the same digest for the same policy, seed and episode count: SHA-256 (first 16 hex
digits) over the episodes in index order, each its action count (``uint32``, little-endian)
and its chosen actions, one byte each.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import torch

from scaffolding._native import Batch, InvalidConfigError
from scaffolding.agents.masks import masked_argmax

__all__ = [
    "LANES",
    "WIDTH",
    "Episode",
    "action_digest",
    "batch_step",
    "chunks",
    "evaluate_greedy",
    "greedy",
    "in_chunks",
    "play",
    "summary",
]

WIDTH = 256
"""Worlds stepped together (the Rust runtime's ``evaluation::WIDTH``)."""

LANES = 4
"""Forward passes per step (the Rust runtime's ``evaluation::LANES``, whose threads run them at
once): the worlds' rows in chunks of ``⌈width / LANES⌉``. The reference takes the same chunks,
so that every row sees the same products."""

IDLE_ACTION = 0
"""What a world without a running episode does: select home, which runs no physics."""

Actions = npt.NDArray[np.int64]
Outcome = tuple[npt.NDArray[Any], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]
"""Every world's reward, ``terminated`` and ``truncated`` after a step."""
Step = Callable[[Actions], Outcome]
"""Steps every world with its action."""
Choose = Callable[[npt.NDArray[np.int64], npt.NDArray[np.int64]], Actions]
"""Every world's action, given the episode each world plays and the steps it took in it (a
policy that draws from a counter-based stream needs both)."""


class Episode(NamedTuple):
    """One finished episode."""

    actions: bytes
    """the chosen actions, one byte each"""
    reward: float
    """the sum of its rewards"""
    terminated: bool
    """whether it ended by termination (in our worlds: the goal reached), not the step limit"""


def greedy(
    q_network: Callable[[torch.Tensor], torch.Tensor],
    obs: npt.NDArray[np.float32],
    mask: npt.NDArray[np.bool_],
    device: torch.device | None = None,
) -> Actions:
    """The greedy actions of ``q_network`` (on ``device``) for observations ``(n, size)`` with
    their action masks ``(n, n_actions)``, in one forward pass."""
    q = q_network(torch.from_numpy(obs).to(device))
    actions: Actions = masked_argmax(q, torch.from_numpy(mask).to(device)).cpu().numpy()
    return actions


def chunks(width: int) -> list[slice]:
    """The rows of ``width`` worlds in :data:`LANES` chunks (fewer for fewer worlds)."""
    size = -(-width // LANES)
    return [slice(start, start + size) for start in range(0, width, size)]


def in_chunks(
    q_network: Callable[[torch.Tensor], torch.Tensor],
) -> Callable[[torch.Tensor], torch.Tensor]:
    """``q_network`` over :func:`chunks` of its rows, one forward pass each, joined again."""
    return lambda x: torch.cat([q_network(x[rows]) for rows in chunks(len(x))])


def play(step: Step, choose: Choose, *, width: int, episodes: int) -> list[Episode]:
    """Runs episodes ``0 … episodes − 1`` in ``width`` worlds under next-step autoreset (see the
    module docs), one call of ``choose`` and ``step`` per step; returns them in index order."""
    episode = np.arange(width)
    steps = np.zeros(width, dtype=np.int64)
    resetting = np.zeros(width, dtype=bool)
    actions: list[list[int]] = [[] for _ in range(width)]
    returns = np.zeros(width)
    finished: dict[int, Episode] = {}
    while (episode < episodes).any():
        chosen = choose(episode, steps)
        idle = resetting | (episode >= episodes)
        chosen[idle] = IDLE_ACTION
        rewards, terminated, truncated = step(chosen)
        running = ~idle
        returns[running] += rewards[running]
        for i in np.flatnonzero(running):
            actions[i].append(int(chosen[i]))
        steps[running] += 1
        ended = running & (terminated | truncated)
        for i in np.flatnonzero(ended):
            finished[int(episode[i])] = Episode(
                bytes(actions[i]), float(returns[i]), bool(terminated[i])
            )
            actions[i] = []
            returns[i] = 0.0
        episode[ended] += width
        steps[ended] = 0
        resetting = ended
    return [finished[e] for e in range(episodes)]


def batch_step(batch: Batch) -> Step:
    """:func:`play`'s ``step`` for a native batch."""

    def step(actions: Actions) -> Outcome:
        batch.step(actions)
        return batch.rewards, batch.terminated, batch.truncated

    return step


def action_digest(episodes: Sequence[bytes]) -> str:
    """The digest of action sequences, one ``bytes`` of actions per episode, in order."""
    digest = hashlib.sha256()
    for actions in episodes:
        digest.update(len(actions).to_bytes(4, "little"))
        digest.update(actions)
    return digest.hexdigest()[:16]


def summary(runs: Sequence[Episode], width: int, wall: float) -> dict[str, Any]:
    """The summary ``scaffolding evaluate --json`` prints (the same keys) of episodes played in
    ``width`` worlds in ``wall`` seconds."""
    episodes = len(runs)
    rets = np.array([run.reward for run in runs])
    steps = sum(len(run.actions) for run in runs)
    return {
        "episodes": episodes,
        "worlds": width,
        "steps": steps,
        "success_rate": sum(run.terminated for run in runs) / episodes,
        "mean_return": float(rets.mean()),
        "sem_return": float(rets.std(ddof=1) / math.sqrt(episodes)) if episodes > 1 else 0.0,
        "mean_episode_length": steps / episodes,
        "episodes_per_s": episodes / max(wall, 1e-9),
        "wall_seconds": wall,
        "digest": action_digest([run.actions for run in runs]),
    }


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
    environment arguments ``env``; returns their :func:`summary`. Fewer than one episode is
    an :class:`scaffolding.InvalidConfigError`."""
    if episodes < 1:
        raise InvalidConfigError(f"episodes must be at least 1, got {episodes}")
    start = time.perf_counter()
    width = min(episodes, WIDTH)
    batch = Batch(n=width, scenario=scenario, seed=seed, **{**env, "obs": "distance"})
    batch.reset([None] * width)
    with torch.no_grad():
        runs = play(
            batch_step(batch),
            lambda _episode, _steps: greedy(
                in_chunks(q_network), batch.distances, batch.action_mask
            ),
            width=width,
            episodes=episodes,
        )
    return summary(runs, width, time.perf_counter() - start)
