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

from collections.abc import Mapping
from typing import Any, Protocol, SupportsFloat, cast

import gymnasium as gym
import numpy as np
from gymnasium.core import ActType, ObsType

from scaffolding import _native
from scaffolding._native import InvalidStateError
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

    def state_dict(self) -> dict[str, Any]:
        """The curriculum's whole state and the wrapped environment's (its own
        ``state_dict``) as plain data, for checkpoints that hold no pickle;
        :meth:`load_state_dict` continues from it exactly."""
        return {
            "env": _state_of(self.env).state_dict(),
            "settings": dict(self._settings),
            "curriculum_seed": self._curriculum_seed,
            "source": self._source,
            "solved": self._solved,
            "source_episodes": self._source_episodes,
            "outcomes": list(self._outcomes),
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continues from :meth:`state_dict`'s data, taken from a curriculum with the same
        settings over the same environment. Anything else raises
        :class:`scaffolding.InvalidStateError` and leaves the curriculum as it was."""
        if not isinstance(state, Mapping) or state.get("settings") != self._settings:
            raise InvalidStateError(f"not the state of a curriculum with {self._settings}")
        try:
            seed, episodes, outcomes = (
                state[k] for k in ("curriculum_seed", "source_episodes", "outcomes")
            )
            source, solved = state["source"], state["solved"]
        except KeyError as e:
            raise InvalidStateError(f"a curriculum state without {e}") from e
        if not (
            _is_int(seed, 2**64)
            and _is_int(episodes, 2**63)
            and isinstance(outcomes, list)
            and all(isinstance(b, bool) for b in [*outcomes, source, solved])
        ):
            raise InvalidStateError("a curriculum state with a malformed field")
        sampler = self._replayed(seed, outcomes, source)
        _state_of(self.env).load_state_dict(state["env"])
        self._sampler, self._curriculum_seed = sampler, seed
        self._source, self._solved = source, solved
        self._source_episodes, self._outcomes = episodes, list(outcomes)

    def __getstate__(self) -> dict[str, Any]:
        # The native sampler does not pickle; its seed and the outcomes rebuild it.
        return {k: v for k, v in self.__dict__.items() if k != "_sampler"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._sampler = self._replayed(self._curriculum_seed, self._outcomes, self._source)

    def _replayed(self, seed: int, outcomes: list[bool], source: bool) -> _native.CurriculumSampler:
        """A sampler from ``seed`` that has seen the source episodes ``outcomes`` and, if
        ``source``, started the next."""
        sampler = _native.CurriculumSampler(**self._settings, seed=seed)
        for solved in outcomes:
            sampler.next_task()
            sampler.report(solved)
        if source:
            sampler.next_task()
        return sampler

    def step(self, action: ActType) -> tuple[ObsType, SupportsFloat, bool, bool, dict[str, Any]]:
        """A step of the wrapped environment; ``terminated`` marks the task solved."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._solved = self._solved or bool(terminated)
        return obs, reward, terminated, truncated, {**info, "source_task": self._source}


class _Stateful(Protocol):
    def state_dict(self) -> dict[str, Any]: ...
    def load_state_dict(self, state: Mapping[str, Any]) -> None: ...


def _state_of(env: object) -> _Stateful:
    """``env`` if it has ``state_dict`` and ``load_state_dict`` (the environments of this
    package do), else a :class:`TypeError`."""
    if not (hasattr(env, "state_dict") and hasattr(env, "load_state_dict")):
        raise TypeError(
            f"{type(env).__name__} has no state_dict: wrap an environment of this package"
        )
    return cast(_Stateful, env)


def _is_int(value: object, bound: int) -> bool:
    """Whether ``value`` is an ``int`` (not a ``bool``) in [0, ``bound``)."""
    return type(value) is int and 0 <= value < bound
