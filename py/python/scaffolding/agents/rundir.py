"""What every trainer does with its ``--logdir`` (checkpoint, result, TensorBoard scalars):
the checks of ``--resume`` and of the directory before any work starts, and the TensorBoard
writer, so that the three agents refuse and log alike."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any, Protocol

from scaffolding import _cli


class RunArgs(Protocol):
    """The arguments of a trainer that has a ``--logdir``."""

    logdir: str | None
    resume: bool
    force: bool


def check_resume(args: RunArgs) -> str | None:
    """What is wrong with ``--resume`` in ``args`` (its checkpoint lives in the logdir), or
    ``None``; for each trainer's ``check_args``."""
    return "--resume needs --logdir" if args.resume and args.logdir is None else None


def check_logdir(args: RunArgs, outputs: Iterable[str]) -> None:
    """Refuses a ``--logdir`` that cannot take the run writing ``outputs`` there (see
    :func:`scaffolding._cli.check_logdir`); no logdir passes."""
    if args.logdir is not None:
        _cli.check_logdir(Path(args.logdir), outputs, force=args.force, resume=args.resume)


def tensorboard(logdir: str | None) -> Any:
    """A TensorBoard ``SummaryWriter`` on ``logdir``, or ``None`` without a logdir or without
    tensorboard (an optional dependency: the scalars are extras, the result is in the
    logdir's JSON)."""
    if logdir is None:
        return None
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(logdir)
