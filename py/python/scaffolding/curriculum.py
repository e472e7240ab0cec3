"""Skill transfer with a scaffolded curriculum (§7, §10 of the thesis), for any agent.

:class:`SkillTransfer` wraps an environment of this package whose own scenario is the target
task (normally ``scaffolding/ExtensionOfReach-v0``). Until ``n_source`` source tasks —
Single-Object start states, where the target is within reach — have been solved, every
``reset`` starts from the source task the strategy picks (through ``reset(options={"task":
t})``); after that, episodes are the wrapped environment's own. The strategies run in Rust
(crate ``curriculum``), the same code as ``scaffolding train-linear --curriculum``:

* ``"strategy-1"``: a random source task every episode;
* ``"strategy-2"``: a fixed random set of ``n_source`` tasks; a solved task leaves it;
* ``"strategy-3"``: the set holds one prototype per K-Means cluster of ``cluster_samples``
  sampled tasks (in the space of the six distances of s_dist), the member most similar to
  its centroid by ``metric``;
* ``"strategy-4"``: that set; once a task is solved, the next is the unsolved task most
  similar to a randomly chosen solved one.

``metric`` is ``"cos"`` (eq. 7.1) or ``"pearson"`` (eq. 7.2). An episode counts as solved
when a step returns ``terminated``; an episode cut short by ``truncated`` or by an early
``reset`` counts as failed. The agent sees nothing of this: the source steps are ordinary
steps of its learning run, so it works with Stable-Baselines3 or any other learner.

>>> import gymnasium as gym
>>> import scaffolding
>>> from scaffolding.curriculum import SkillTransfer
>>> env = SkillTransfer(gym.make("scaffolding/ExtensionOfReach-v0"), strategy="strategy-2",
...                     n_source=3)
>>> obs, info = env.reset(seed=0)
>>> info["source_task"], info["source_remaining"]
(True, 3)
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.core import ActType, ObsType

from scaffolding import _native
from scaffolding.infotheory import _count, _name, _seed

STRATEGIES = ("strategy-1", "strategy-2", "strategy-3", "strategy-4")
"""The strategy names, Strategy 1 … 4 of §7.1."""

METRICS = ("cos", "pearson")
"""The similarity metrics of strategies 3 and 4."""


class SkillTransfer(
    gym.Wrapper[ObsType, ActType, ObsType, ActType], gym.utils.RecordConstructorArgs
):
    """Source tasks chosen by a skill-transfer strategy before the wrapped environment's own.

    Arguments:
        env: an environment of this package (its scenario is the target task).
        strategy: one of :data:`STRATEGIES`.
        metric: one of :data:`METRICS` (used by strategies 3 and 4).
        n_source: source tasks to solve before the target task (0: none).
        cluster_samples: source tasks sampled for the clustering of strategies 3 and 4
            (the thesis: 10⁴); at least ``n_source``.
        seed: seed of the curriculum until the first seeded ``reset``.

    ``reset(seed=s)`` also restarts the curriculum, from a seed drawn from ``s``, so that a
    seeded reset is reproducible; ``reset()`` continues it. ``info`` of ``reset`` and
    ``step`` has ``"source_task"`` (whether the episode is a source task) and ``reset``'s
    also ``"source_remaining"`` (source tasks still to solve). Pickling (and
    ``copy.deepcopy``) keeps the whole future: the copy continues exactly as the original.
    """

    def __init__(
        self,
        env: gym.Env[ObsType, ActType],
        *,
        strategy: str = "strategy-4",
        metric: str = "pearson",
        n_source: int = 25,
        cluster_samples: int = 10_000,
        seed: int = 0,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            strategy=strategy,
            metric=metric,
            n_source=n_source,
            cluster_samples=cluster_samples,
            seed=seed,
        )
        gym.Wrapper.__init__(self, env)
        self._settings: dict[str, Any] = {
            "strategy": _name("strategy", strategy),
            "metric": _name("metric", metric),
            "n_source": _count("n_source", n_source, 0),
            "cluster_samples": _count("cluster_samples", cluster_samples, 1),
        }
        self._curriculum_seed = _seed(seed)
        self._sampler = _native.CurriculumSampler(**self._settings, seed=self._curriculum_seed)
        self._source = False
        self._solved = False
        self._source_episodes = 0
        # The outcomes of the finished source episodes since the sampler was built: they and
        # its seed are its whole state (target episodes leave it as it is), which is how a
        # pickled copy rebuilds it.
        self._outcomes: list[bool] = []

    @property
    def sampler(self) -> _native.CurriculumSampler:
        """The native sampler (``remaining``, ``solved``, ``task_set``, …)."""
        return self._sampler

    @property
    def source_episodes(self) -> int:
        """Episodes started on a source task since the curriculum (re)started."""
        return self._source_episodes

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Reports the last episode's outcome, then starts the next task of the curriculum
        (other ``options`` are passed on; a ``"task"`` of the curriculum replaces the
        caller's)."""
        if seed is not None:
            self._curriculum_seed = int(
                np.random.default_rng(seed).integers(2**64, dtype=np.uint64)
            )
            self._sampler = _native.CurriculumSampler(**self._settings, seed=self._curriculum_seed)
            self._source_episodes = 0
            self._outcomes = []
        else:
            self._sampler.report(self._solved)
            if self._source:
                self._outcomes.append(self._solved)
        self._solved = False
        task = self._sampler.next_task()
        self._source = task is not None
        if task is not None:
            options = {**(options or {}), "task": task}
            self._source_episodes += 1
        obs, info = self.env.reset(seed=seed, options=options)
        info = {
            **info,
            "source_task": self._source,
            "source_remaining": self._sampler.remaining,
        }
        return obs, info

    def __getstate__(self) -> dict[str, Any]:
        # The native sampler does not pickle; its seed and the outcomes rebuild it.
        return {k: v for k, v in self.__dict__.items() if k != "_sampler"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._sampler = _native.CurriculumSampler(**self._settings, seed=self._curriculum_seed)
        for solved in self._outcomes:
            self._sampler.next_task()
            self._sampler.report(solved)
        if self._source:
            self._sampler.next_task()

    def step(self, action: ActType) -> tuple[ObsType, SupportsFloat, bool, bool, dict[str, Any]]:
        """A step of the wrapped environment; ``terminated`` marks the task solved."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._solved = self._solved or bool(terminated)
        return obs, reward, terminated, truncated, {**info, "source_task": self._source}
