"""The single Gymnasium environments (one world each).

Three classes, one per scenario of §8.4, registered as ``scaffolding/SingleObject-v0``,
``scaffolding/ExtensionOfReach-v0`` and ``scaffolding/ToolCentered-v0``. They share
:class:`ScaffoldingEnv`; the physics, rules and sensors are the Rust ``world2d`` crate's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from scaffolding._common import (
    METADATA,
    EnvArguments,
    arguments_doc,
    check_options,
    check_render_mode,
    observation_space,
    rust_seed,
    with_env_arguments,
)
from scaffolding._native import RENDER_SIZE, InvalidStateError, World
from scaffolding._window import Window

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["ExtensionOfReachEnv", "ScaffoldingEnv", "SingleObjectEnv", "ToolCenteredEnv"]

Observation = Any
"""An ``np.ndarray`` (``obs="distance"`` or ``"image"``) or a dict of two (``"both"``)."""


class ScaffoldingEnv(gym.Env[Observation, np.int64]):
    __doc__ = f"""Base class of the three scenario environments; use one of the subclasses.

    ## Arguments

{arguments_doc()}
    * ``render_mode`` (``None``, ``"human"`` or ``"rgb_array"``): the 300 × 300 × 3 view for
      people, returned by ``render()`` or, ``"human"``, shown in a pygame window after every
      reset and step at ``metadata["render_fps"]`` frames per second (as Gymnasium's Box2D
      environments do).

    Every argument is keyword-only. Invalid arguments raise
    :class:`scaffolding.InvalidConfigError` (unknown frame names
    :class:`scaffolding.UnknownNameError`), both ``ValueError`` subclasses.
    """

    metadata: dict[str, Any] = dict(METADATA)  # noqa: RUF012 (Gymnasium's convention)
    scenario: ClassVar[str] = ""

    @with_env_arguments
    def __init__(
        self, *, render_mode: str | None = None, **arguments: Unpack[EnvArguments]
    ) -> None:
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self._window: Window | None = None
        self._world = World(
            scenario=self.scenario,
            # Until the first seeded reset, the world follows an unseeded `np_random`.
            seed=rust_seed(self.np_random),
            **arguments,
        )
        self.observation_space = observation_space(self._world.arguments)
        self.action_space = spaces.Discrete(self._world.n_actions)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Starts an episode.

        With ``seed``, ``np_random`` is re-seeded and the world's random stream (start
        states and action noise) is re-seeded from it; without, both streams continue.
        ``options={"task": t}`` starts from the task t = (x_target, y_target, φ_target,
        x_tool, y_tool, φ_tool) instead of drawing one; a malformed, non-finite, overlapping
        or out-of-walls task raises :class:`scaffolding.InvalidTaskError`.

        ``info`` has ``"task"`` (the current poses as a float32 array of six) and
        ``"action_mask"`` (see :meth:`action_masks`).
        """
        super().reset(seed=seed)
        task = check_options(options)
        if seed is not None:
            self._world.reseed(rust_seed(self.np_random))
        result = self._world.reset() if task is None else self._world.reset_to(task)
        if self.render_mode == "human":
            self.render()
        return result

    def step(self, action: Any) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        """One action (an integer in the action space; anything else raises
        :class:`scaffolding.InvalidActionError`).

        ``info`` has ``"executed_action"`` (int, the action executed after action noise),
        ``"first_contact"`` (bool, tool and target touched for the first time in this
        episode), ``"task"`` (float32 array of six, the current poses) and ``"action_mask"``
        (see :meth:`action_masks`).
        """
        result = self._world.step(action)
        if self.render_mode == "human":
            self.render()
        return result

    def action_masks(self) -> np.ndarray[Any, np.dtype[np.bool_]]:
        """The valid actions now, the thesis' A(s) ⊆ A (§8.3.1): a bool array of
        ``action_space.n``, true for the actions that can change the state — selecting a
        reachable location other than the selected one, and moving or rotating the selected
        object (not while home is selected; the target, a disc, does not rotate). The other
        actions are allowed but leave the state as it is. All false in a dead end (home
        selected and nothing within reach). ``info["action_mask"]`` holds the same values as
        int8, the dtype of Gymnasium's ``Discrete.sample(mask=...)``; this method's name is
        the one ``sb3_contrib.MaskablePPO`` looks for (it takes either dtype).
        """
        return self._world.action_mask

    def render(self) -> np.ndarray[Any, np.dtype[np.uint8]] | None:
        """The 300 × 300 × 3 RGB view (with ``render_mode="rgb_array"``); with
        ``render_mode="human"`` it is drawn into the window (opened on the first call)."""
        if self.render_mode == "rgb_array":
            return self._world.render_rgb()
        if self.render_mode == "human":
            if self._window is None:
                title = self.spec.id if self.spec is not None else type(self).__name__
                self._window = Window(RENDER_SIZE, self.metadata["render_fps"], title)
            self._window.show(self._world.render_rgb())
            return None
        gym.logger.warn(
            "You are calling render method without specifying any render mode. "
            'Pass render_mode="rgb_array" or "human" when making the environment.'
        )
        return None

    def close(self) -> None:
        """Closes the window of ``render_mode="human"``, if one is open."""
        if self._window is not None:
            self._window.close()
            self._window = None

    def state_dict(self) -> dict[str, Any]:
        """The whole state as plain data, for checkpoints that hold no pickle: the native
        world's :meth:`~scaffolding._native.World.state` bytes and the state of
        ``np_random``. :meth:`load_state_dict` continues from it exactly."""
        return {"world": self._world.state(), "np_random": self.np_random.bit_generator.state}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continues from :meth:`state_dict`'s data, taken from an environment of the same
        scenario and arguments. Anything else raises :class:`scaffolding.InvalidStateError`
        and leaves the environment as it was."""
        if not isinstance(state, Mapping) or not isinstance(state.get("world"), bytes):
            raise InvalidStateError("not the state of an environment of this package")
        world = World.from_state(state["world"])
        if (world.scenario, world.arguments) != (self._world.scenario, self._world.arguments):
            raise InvalidStateError(
                f"the state is of a {world.scenario} world with the arguments "
                f"{world.arguments}, not of this environment's"
            )
        # Checked on a fresh generator of the same kind, so that a bad state changes nothing.
        generator = self.np_random.bit_generator
        try:
            type(generator)().state = state["np_random"]
        except (TypeError, ValueError, KeyError) as e:
            raise InvalidStateError(f"not the state of a {type(generator).__name__}: {e}") from e
        generator.state = state["np_random"]
        self._world = world

    @property
    def world(self) -> World:
        """The native world (for inspection: ``distances``, ``current_task``, ``selected``…)."""
        return self._world


class SingleObjectEnv(ScaffoldingEnv):
    """Single-Object interaction: bring the target into the goal area, with or without the tool.

    ## Description

    The mediated-interaction world of §8: a top-down, walled 30 × 30 plane with a disc-shaped
    target (radius 0.5), an L-shaped tool with three picking locations M1, M2, M3, a goal
    area (radius 3) and an interaction range (radius 10), both centred on the origin O. The
    agent acts by selecting a picking location and moving or rotating the selected object;
    motions are simulated physically (rapier2d), so objects push and drag each other. In this
    scenario tool and target both start inside the interaction range and the agent may pick
    both: the source tasks of the curriculum (§10).

    ## Action Space

    ``Discrete(11)``: 0 select home (at O, absorbing: manipulations do nothing), 1 select the
    target, 2–4 select M1–M3 (only locations inside the interaction range can be selected),
    5 rotate the selected object by −π/4 and 6 by +π/4 about the selected location, 7/8 move
    it one unit along +axis1/−axis1, 9/10 along +axis2/−axis2 of the active frame. The
    selected location never leaves the interaction range.

    ## Observation Space

    ``obs="distance"``: ``Box(0, high, (11,), float32)``, s_dist = (|M1T|, |M2T|, |M3T|,
    |M1O|, |M2O|, |M3O|, L) with L the one-hot selected location (home, target, M1, M2, M3).
    ``obs="image"``: ``Box(0, 255, (84, 84, 1), uint8)``, the inverted grayscale view (empty
    space 0) with a bright ring round the selected location; float32 in [0, 1] with
    ``normalize_image=True``. ``obs="both"``: a Dict of the two.

    ## Rewards

    ``goal_reward`` on the step the target's centre enters the goal area;
    optionally 0.1 · ``goal_reward`` for the first tool–target contact of an episode
    (``contact_reward=True``); 0 otherwise.

    ## Starting State

    Home selected; tool centroid uniform in the interaction range with uniform rotation and at
    least one picking location inside the range; target uniform between the goal border and
    the range border; overlapping draws are rejected. ``reset(options={"task": t})`` starts
    from a given task instead.

    ## Episode End

    Terminated when the target is in the goal area; truncated after ``max_steps`` steps.

    ## Arguments

    ``frame``, ``obs``, ``goal_reward``, ``contact_reward``, ``action_noise``, ``max_steps``,
    ``normalize_image``, ``render_mode``: see :class:`ScaffoldingEnv`.

    ## Example

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import scaffolding
    >>> env = gym.make("scaffolding/SingleObject-v0", frame="world")
    >>> obs, info = env.reset(seed=42)
    >>> obs.shape, obs.dtype
    ((11,), dtype('float32'))
    >>> obs[6:]  # home is selected
    array([1., 0., 0., 0., 0.], dtype=float32)
    >>> again, _ = gym.make("scaffolding/SingleObject-v0", frame="world").reset(seed=42)
    >>> bool(np.array_equal(obs, again))  # the same seed gives the same start
    True
    >>> obs, reward, terminated, truncated, info = env.step(1)  # select the target
    >>> sorted(info)
    ['action_mask', 'executed_action', 'first_contact', 'task']
    >>> info["action_mask"]  # target selected: select home or a tool location, move it
    array([1, 0, 1, 1, 1, 0, 0, 1, 1, 1, 1], dtype=int8)
    >>> int(env.action_space.sample(mask=info["action_mask"])) in (0, 2, 3, 4, 7, 8, 9, 10)
    True
    """

    scenario: ClassVar[str] = "single-object"


class ExtensionOfReachEnv(ScaffoldingEnv):
    """Extension of reach: pull a target from outside the interaction range with the tool.

    ## Description

    The mediated-interaction world of §8 (see :class:`SingleObjectEnv`), in the thesis' main
    tool-use task: the target starts slightly outside the interaction range, where it cannot
    be selected, so the agent has to hook it with the L-shaped tool and pull it in before it
    can bring it to the goal.

    ## Action Space

    ``Discrete(11)``: 0 select home, 1 select the target (only once it is inside the range),
    2–4 select M1–M3, 5/6 rotate by −π/4/+π/4 about the selected location, 7/8 move one unit
    along ±axis1, 9/10 along ±axis2 of the active frame.

    ## Observation Space

    As :class:`SingleObjectEnv`: the 11-dimensional distance vector, the 84 × 84 × 1 image, or
    both as a Dict.

    ## Rewards

    ``goal_reward`` when the target reaches the goal area; optionally
    0.1 · ``goal_reward`` for the first tool–target contact of an episode.

    ## Starting State

    Home selected; tool as in every scenario (centroid uniform in the range, at least one
    picking location inside it); target at a distance in [10.5, 12] from O, i.e. just outside
    the range; no overlap. ``reset(options={"task": t})`` starts from a given task.

    ## Episode End

    Terminated when the target is in the goal area; truncated after ``max_steps`` steps.

    ## Arguments

    ``frame``, ``obs``, ``goal_reward``, ``contact_reward``, ``action_noise``, ``max_steps``,
    ``normalize_image``, ``render_mode``: see :class:`ScaffoldingEnv`.

    ## Example

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import scaffolding
    >>> env = gym.make("scaffolding/ExtensionOfReach-v0", obs="both")
    >>> obs, info = env.reset(seed=7)
    >>> obs["distance"].shape, obs["image"].shape, obs["image"].dtype
    ((11,), (84, 84, 1), dtype('uint8'))
    >>> x, y = info["task"][:2]  # the target starts outside the interaction range
    >>> bool(10.0 < np.hypot(x, y) <= 12.0)
    True
    >>> _ = env.step(1)  # so selecting it does nothing: home stays selected
    >>> env.unwrapped.world.selected
    0
    """

    scenario: ClassVar[str] = "extension-of-reach"


class ToolCenteredEnv(ScaffoldingEnv):
    """Tool-centred interaction: bring the target into the goal area by moving only the tool.

    ## Description

    The mediated-interaction world of §8 (see :class:`SingleObjectEnv`) with start states as
    in Single-Object, but the target cannot be picked: every motion of the target is caused by
    the tool. This is the RAA3C task of §11 (which uses ``goal_reward=1`` and
    ``contact_reward=True``, usually with ``obs="image"``).

    ## Action Space

    ``Discrete(10)``: 0 select home, 1–3 select M1–M3, 4/5 rotate by −π/4/+π/4 about the
    selected location, 6/7 move one unit along ±axis1, 8/9 along ±axis2 of the active frame.

    ## Observation Space

    As :class:`SingleObjectEnv`; the one-hot part of the distance vector keeps its five
    entries (home, target, M1, M2, M3), the target entry is always 0.

    ## Rewards

    ``goal_reward`` when the target reaches the goal area; optionally
    0.1 · ``goal_reward`` for the first tool–target contact of an episode.

    ## Starting State

    As Single-Object: tool and target inside the range, target outside the goal, no overlap;
    home selected. ``reset(options={"task": t})`` starts from a given task.

    ## Episode End

    Terminated when the target is in the goal area; truncated after ``max_steps`` steps.

    ## Arguments

    ``frame``, ``obs``, ``goal_reward``, ``contact_reward``, ``action_noise``, ``max_steps``,
    ``normalize_image``, ``render_mode``: see :class:`ScaffoldingEnv`.

    ## Example

    >>> import gymnasium as gym
    >>> import scaffolding
    >>> env = gym.make("scaffolding/ToolCentered-v0", obs="image", normalize_image=True,
    ...                goal_reward=1.0, contact_reward=True)
    >>> env.action_space
    Discrete(10)
    >>> obs, info = env.reset(seed=3, options={"task": [6.0, -6.0, 0.0, 0.0, 5.0, 0.0]})
    >>> obs.shape, obs.dtype, bool(obs.max() <= 1.0)
    ((84, 84, 1), dtype('float32'), True)
    >>> info["task"].tolist()
    [6.0, -6.0, 0.0, 0.0, 5.0, 0.0]
    """

    scenario: ClassVar[str] = "tool-centered"
