"""The native vector environment: all worlds stepped in one call into Rust.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` returns one
of these. A step validates the actions, releases the GIL and steps every world in parallel
(rayon) into numpy arrays allocated once, when the environment is made; with ``copy=False``
the observations returned are those arrays themselves (overwritten by the next step), with
the default ``copy=True`` they are copies, as in Gymnasium's own vector environments.

It behaves exactly like ``SyncVectorEnv`` of the same single environments — same seeds,
same observations, rewards, flags and infos, step for step, resets included:

* ``metadata["autoreset_mode"]`` is ``AutoresetMode.NEXT_STEP``: the step after an episode
  ended resets that world (its action is ignored, reward 0, flags false, and its info holds
  only ``"task"``, as the single environment's reset info does);
* ``reset(seed=s)`` seeds world i as ``SyncVectorEnv`` seeds its i-th environment, with
  ``s + i`` (or ``s[i]`` for a list), deriving the Rust seed from
  ``gymnasium.utils.seeding.np_random(s + i)`` as the single environment does from its
  ``np_random``;
* infos are Gymnasium's vector infos: ``"executed_action"`` (int64), ``"first_contact"``
  (bool), ``"task"`` (float32, ``(N, 6)``) and ``"action_mask"`` (int8, ``(N, n_actions)``,
  the valid actions A(s) of every world, the dtype ``Discrete.sample(mask=...)`` takes),
  each with its ``"_key"`` mask;
* pickling (and ``copy.deepcopy``) keeps the whole future: the copy steps exactly as the
  original does.

One difference: ``reset(options={"task": ...})`` starts worlds from the given tasks, but a
world started so has drawn (and discarded) one random start state first, so its random stream
— action noise, later start states — is not the one a single environment reset to the same
task would have. With ``action_noise=0`` the episode itself is the same.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from scaffolding._common import (
    METADATA,
    EnvArguments,
    check_options,
    check_render_mode,
    observation_space,
    rust_seed,
    with_env_arguments,
)
from scaffolding._native import (
    Batch,
    InvalidActionError,
    InvalidConfigError,
    InvalidTaskError,
)

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = [
    "ExtensionOfReachVectorEnv",
    "ScaffoldingVectorEnv",
    "SingleObjectVectorEnv",
    "ToolCenteredVectorEnv",
]


class ScaffoldingVectorEnv(VectorEnv[Any, np.ndarray[Any, Any], np.ndarray[Any, Any]]):
    """``num_envs`` worlds of one scenario, stepped together in Rust.

    ## Arguments

    * ``num_envs`` (int, 1 ≤ num_envs ≤ 2**20): the number of worlds.
    * ``frame``, ``obs``, ``goal_reward``, ``contact_reward``, ``action_noise``,
      ``max_steps``, ``normalize_image``, ``render_mode``: as for the single environment
      (:class:`scaffolding.envs.ScaffoldingEnv`), keyword-only.
    * ``copy`` (bool, default True, keyword-only): return copies of the observation arrays;
      ``False`` returns the preallocated arrays themselves, which the next call overwrites.

    Actions are an integer array of shape ``(num_envs,)``; anything else (another shape, a
    float or bool dtype, a value outside the action space) raises
    :class:`scaffolding.InvalidActionError`.

    ## Example

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import scaffolding
    >>> envs = gym.make_vec("scaffolding/ExtensionOfReach-v0", num_envs=4,
    ...                     vectorization_mode="vector_entry_point")
    >>> obs, info = envs.reset(seed=1)
    >>> obs.shape, info["task"].shape
    ((4, 11), (4, 6))
    >>> obs, rewards, terminated, truncated, info = envs.step(np.array([2, 3, 4, 0]))
    >>> rewards.dtype, terminated.dtype, info["executed_action"].dtype
    (dtype('float64'), dtype('bool'), dtype('int64'))
    >>> envs.metadata["autoreset_mode"]
    <AutoresetMode.NEXT_STEP: 'NextStep'>
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 (Gymnasium's convention)
        **METADATA,
        "render_modes": ["rgb_array"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    scenario: ClassVar[str] = ""

    @with_env_arguments
    def __init__(
        self,
        num_envs: int = 1,
        *,
        render_mode: str | None = None,
        copy: bool = True,
        **arguments: Unpack[EnvArguments],
    ) -> None:
        if not isinstance(copy, (bool, np.bool_)):
            raise InvalidConfigError(f"copy must be a bool, got {copy!r}")
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.copy = bool(copy)
        self._batch = Batch(
            n=num_envs, scenario=self.scenario, seed=rust_seed(self.np_random), **arguments
        )
        self.num_envs = len(self._batch)
        self.single_observation_space = observation_space(self._batch.arguments)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.single_action_space = spaces.Discrete(self._batch.n_actions)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs_mode = self._batch.arguments["obs"]
        self._bind_buffers()
        self._all = np.ones(self.num_envs, dtype=np.bool_)

    _BUFFERS: ClassVar[tuple[str, ...]] = (
        "_distances",
        "_images",
        "_rewards",
        "_terminated",
        "_truncated",
        "_executed",
        "_stepped",
        "_first_contact",
        "_task",
        "_mask",
    )

    def _bind_buffers(self) -> None:
        """Refers to the native batch's arrays (after construction and unpickling)."""
        batch = self._batch
        self._distances = batch.distances
        self._images = batch.images
        self._rewards = batch.rewards
        self._terminated = batch.terminated
        self._truncated = batch.truncated
        self._executed = batch.executed_action
        self._stepped = batch.stepped
        self._first_contact = batch.first_contact
        self._task = batch.task
        self._mask = batch.action_mask

    def __getstate__(self) -> dict[str, Any]:
        # The arrays belong to the batch, which pickles them itself.
        return {k: v for k, v in self.__dict__.items() if k not in self._BUFFERS}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind_buffers()

    def _infos(self) -> dict[str, Any]:
        """The infos every call reports for every world: ``task`` and ``action_mask``."""
        return {
            "task": self._task.copy(),
            "_task": self._all.copy(),
            "action_mask": self._mask.astype(np.int8),
            "_action_mask": self._all.copy(),
        }

    def _tasks(self, task: object) -> list[object] | None:
        """Per-world tasks from the ``task`` reset option: one task (six numbers) for every
        world, as ``SyncVectorEnv`` passes the same options to each environment, or one entry
        per world, a task or ``None`` (draw one)."""
        if task is None:
            return None
        if isinstance(task, np.ndarray) and task.ndim == 2:
            rows: list[object] = list(task)
        elif isinstance(task, (list, tuple)) and any(
            t is None or isinstance(t, (list, tuple, np.ndarray)) for t in task
        ):
            rows = list(task)
        else:
            return [task] * self.num_envs
        if len(rows) != self.num_envs:
            raise InvalidTaskError(
                f"the task option must be one task or num_envs={self.num_envs} tasks, "
                f"got {len(rows)}"
            )
        return rows

    def _observation(self) -> Any:
        if self._obs_mode == "distance":
            obs: Any = self._distances
        elif self._obs_mode == "image":
            obs = self._images
        else:
            obs = {"distance": self._distances, "image": self._images}
        if not self.copy:
            return obs
        if isinstance(obs, dict):
            return {key: value.copy() for key, value in obs.items()}
        return obs.copy()

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Any, dict[str, Any]]:
        """Starts new episodes in every world.

        ``seed``: ``None`` (every world continues its random stream), an int s (world i is
        seeded with s + i) or a list of ``num_envs`` ints or ``None``. Bad seeds raise
        Gymnasium's ``gymnasium.error.Error``, a wrong list length ``InvalidConfigError``.

        ``options={"task": t}``: ``t`` is one task (six numbers, see the single environment),
        used by every world, or a sequence of ``num_envs`` entries (an ``(num_envs, 6)``
        array, or a list of tasks and ``None``), world ``i`` starting from ``t[i]`` or, where
        that is ``None``, from a drawn task. A malformed or invalid task raises
        :class:`scaffolding.InvalidTaskError` before any world changes.

        ``info`` has ``"task"`` (``(num_envs, 6)``), ``"action_mask"``
        (``(num_envs, n_actions)``) and their masks.
        """
        tasks = self._tasks(check_options(options))
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int) and not isinstance(seed, bool):
            super().reset(seed=seed)
            seeds = [seed + i for i in range(self.num_envs)]
        elif isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise InvalidConfigError(
                    f"a list of seeds must have num_envs={self.num_envs} entries, got {len(seed)}"
                )
            seeds = list(seed)
        else:
            raise InvalidConfigError(f"seed must be None, an int or a list of ints, got {seed!r}")
        native = [None if s is None else rust_seed(seeding.np_random(s)[0]) for s in seeds]
        self._batch.reset(native, tasks)
        return self._observation(), self._infos()

    def step(
        self, actions: Any
    ) -> tuple[
        Any, np.ndarray[Any, Any], np.ndarray[Any, Any], np.ndarray[Any, Any], dict[str, Any]
    ]:
        """Steps every world (a world whose episode ended in the previous step is reset
        instead, see the module docs)."""
        if type(actions) is not np.ndarray:
            try:
                actions = np.asarray(actions)
            except Exception as error:  # numpy raises many kinds for ragged or odd input
                raise InvalidActionError(
                    f"actions must be an integer array of shape ({self.num_envs},)"
                ) from error
        any_stepped = self._batch.step(actions)
        info = self._infos()
        if any_stepped:
            stepped = self._stepped
            info["executed_action"] = self._executed.copy()
            info["_executed_action"] = stepped.copy()
            info["first_contact"] = self._first_contact.copy()
            info["_first_contact"] = stepped.copy()
        return (
            self._observation(),
            self._rewards.copy(),
            self._terminated.copy(),
            self._truncated.copy(),
            info,
        )

    def render(self) -> tuple[np.ndarray[Any, np.dtype[np.uint8]], ...] | None:
        """One 300 × 300 × 3 RGB view per world (with ``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._batch.render_rgb(i) for i in range(self.num_envs))


class SingleObjectVectorEnv(ScaffoldingVectorEnv):
    """Native vector environment of ``scaffolding/SingleObject-v0``."""

    scenario: ClassVar[str] = "single-object"


class ExtensionOfReachVectorEnv(ScaffoldingVectorEnv):
    """Native vector environment of ``scaffolding/ExtensionOfReach-v0``."""

    scenario: ClassVar[str] = "extension-of-reach"


class ToolCenteredVectorEnv(ScaffoldingVectorEnv):
    """Native vector environment of ``scaffolding/ToolCentered-v0``."""

    scenario: ClassVar[str] = "tool-centered"
