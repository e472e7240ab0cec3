"""What the package's modules share: the environments' keyword arguments, spaces, argument
checks and seeding of the single and the vector environment, and the one way the package writes
a file."""

from __future__ import annotations

import contextlib
import inspect
import math
import os
import tempfile
import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Annotated, Any, Literal, TypedDict, TypeVar, get_type_hints

import numpy as np
from gymnasium import spaces

from scaffolding._native import (
    AGENT_SIZE,
    DISTANCE_DIM,
    DOMAIN_HALF,
    ENV_DEFAULTS,
    FRAMES,
    InvalidConfigError,
)

#: Metadata of the single environments; the vector environments render ``rgb_array`` only
#: and add ``autoreset_mode``.
METADATA: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 4}


class EnvArguments(TypedDict, total=False):
    """The keyword arguments of every environment with their documentation; the names and
    validation are the extension's, the defaults ``scaffolding._native.ENV_DEFAULTS``
    (the Rust world's defaults)."""

    frame: Annotated[
        str,
        "the action set, i.e. the coordinate frame the four move actions refer to: "
        + ", ".join(f"``{name!r}``" for name in FRAMES)
        + ".",
    ]
    obs: Annotated[
        str,
        "``'distance'`` (the 11-vector), ``'image'`` (the 84 × 84 × 1 agent image) or "
        "``'both'`` (a Dict space with keys ``'distance'`` and ``'image'``).",
    ]
    goal_reward: Annotated[
        float,
        "r_goal, paid when the target reaches the goal (the thesis uses 10 for the linear "
        "and DQN learners, 1 for RAA3C).",
    ]
    contact_reward: Annotated[
        bool, "also pay 0.1 · r_goal for the first tool–target contact of an episode."
    ]
    action_noise: Annotated[
        float,
        "in [0, 1], the probability that a uniformly random action is executed instead of "
        "the chosen one.",
    ]
    max_steps: Annotated[int, "≥ 1, episodes are truncated after this many steps."]
    normalize_image: Annotated[
        bool,
        "images as float32 in [0, 1] (the thesis' normalised image, byte / 255) instead of uint8.",
    ]


_ARGUMENTS = get_type_hints(EnvArguments, include_extras=True)


def arguments_doc() -> str:
    """The ``## Arguments`` entries of :class:`EnvArguments`, defaults included."""
    return "\n".join(
        textwrap.fill(
            f"``{name}`` ({hint.__origin__.__name__}, default ``{ENV_DEFAULTS[name]!r}``): "
            f"{hint.__metadata__[0]}",
            width=92,
            initial_indent="    * ",
            subsequent_indent="      ",
        )
        for name, hint in _ARGUMENTS.items()
    )


F = TypeVar("F", bound=Callable[..., None])


def with_env_arguments(init: F) -> F:
    """Gives an ``__init__(..., **arguments: Unpack[EnvArguments])`` the signature it
    behaves as: every argument keyword-only, with its type and default, before the
    function's own keyword-only parameters."""
    signature = inspect.signature(init)
    parameters = signature.parameters.values()
    positional = [p for p in parameters if p.kind < p.KEYWORD_ONLY]
    keyword = [p for p in parameters if p.kind is p.KEYWORD_ONLY]
    spelled = [
        inspect.Parameter(
            name,
            inspect.Parameter.KEYWORD_ONLY,
            default=ENV_DEFAULTS[name],
            annotation=hint.__origin__,
        )
        for name, hint in _ARGUMENTS.items()
    ]
    init.__signature__ = signature.replace(parameters=[*positional, *spelled, *keyword])  # type: ignore[attr-defined]
    return init


def distance_space() -> spaces.Box:
    """The distance sensor: |MiT| (i = 1..3) ≤ the walled domain's diagonal, |MiO| ≤ its
    half-diagonal, then the one-hot selected location (home, target, M1, M2, M3)."""
    diagonal = 2.0 * DOMAIN_HALF * math.sqrt(2.0)
    high = np.array([diagonal] * 3 + [diagonal / 2.0] * 3 + [1.0] * 5, dtype=np.float32)
    assert high.shape == (DISTANCE_DIM,)
    return spaces.Box(low=np.zeros(DISTANCE_DIM, dtype=np.float32), high=high, dtype=np.float32)


def image_space(normalize_image: bool) -> spaces.Box:
    """The agent image, ``(84, 84, 1)``: bytes (the Atari/SB3 convention) or, normalised,
    float32 in [0, 1]."""
    shape = (AGENT_SIZE, AGENT_SIZE, 1)
    if normalize_image:
        return spaces.Box(low=0.0, high=1.0, shape=shape, dtype=np.float32)
    return spaces.Box(low=0, high=255, shape=shape, dtype=np.uint8)


def observation_space(arguments: dict[str, Any]) -> spaces.Space[Any]:
    """The observation space of one environment, from its native world's (validated)
    ``arguments``."""
    obs, normalize_image = arguments["obs"], arguments["normalize_image"]
    if obs == "distance":
        return distance_space()
    if obs == "image":
        return image_space(normalize_image)
    return spaces.Dict({"distance": distance_space(), "image": image_space(normalize_image)})


def check_render_mode(render_mode: object, modes: list[str]) -> str | None:
    """``None`` or one of ``modes`` (the environment's ``metadata["render_modes"]``)."""
    if render_mode is None or (isinstance(render_mode, str) and render_mode in modes):
        return render_mode
    raise InvalidConfigError(
        f"render_mode must be None or one of {', '.join(map(repr, modes))}, got {render_mode!r}"
    )


def rust_seed(rng: np.random.Generator) -> int:
    """The seed of a Rust world, drawn from an environment's ``np_random``.

    The single environment draws it right after ``super().reset(seed=seed)``; the vector
    environment draws it, for world ``i``, from ``gymnasium.utils.seeding.np_random(seed_i)``
    — the same generator — so both give the same worlds for the same seeds.
    """
    return int(rng.integers(0, 2**64, dtype=np.uint64))


def check_options(options: object) -> object:
    """Returns the ``task`` reset option (or ``None``); rejects anything else."""
    if options is None:
        return None
    if not isinstance(options, dict):
        raise InvalidConfigError(f"reset options must be a dict, got {options!r}")
    unknown = set(options) - {"task"}
    if unknown:
        raise InvalidConfigError(
            f"unknown reset option(s) {sorted(map(repr, unknown))}; the only option is 'task'"
        )
    return options.get("task")


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike[str], mode: Literal["w", "wb"] = "wb"
) -> Iterator[IO[Any]]:
    """Opens a new temporary file beside ``path`` (a unique name in the same directory) for
    writing; when the block ends without an error the file is flushed, fsynced and renamed
    onto ``path`` with ``os.replace``, and the directory is fsynced. A crash at any point
    leaves either the old or the new file, whole; on an error the temporary file is removed.
    ``mode`` ``"w"`` writes UTF-8 text."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, encoding="utf-8" if mode == "w" else None) as f:
            # mkstemp creates the file for its owner only; give it the usual permissions.
            umask = os.umask(0)
            os.umask(umask)
            os.fchmod(f.fileno(), 0o666 & ~umask)
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    directory = os.open(target.parent, os.O_RDONLY)
    try:
        os.fsync(directory)
    finally:
        os.close(directory)
