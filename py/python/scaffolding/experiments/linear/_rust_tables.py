"""What the tables and the search built by the Rust package (``table-9``, ``table-10``,
``tune-linear``) share when Python's executor runs them: the flags of their protocol, their
comma-separated flags, a table's plan of runs by row, the command line their reports name,
and the tables' files in ``--out`` (``table-N….md``, ``.json`` and the figure), written as
``scaffolding experiment … --out`` writes them."""

from __future__ import annotations

import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from scaffolding import _cli, _native
from scaffolding._common import atomic_write
from scaffolding.experiments import _executor

A = TypeVar("A")

#: The protocol's defaults, the Rust package's (those of every table and of the search).
PROTOCOL = _native.Table9Config().arguments()


@dataclass
class RunArgs(_executor.ExecutionArgs):
    """The protocol flags of the linear learners' runs, and how to run them."""

    runs: int = PROTOCOL["runs"]
    """independent runs of every row (of every trial of a search)"""
    steps: int = PROTOCOL["steps"]
    """learning steps per run (source-task steps included)"""
    eval_points: int = PROTOCOL["eval_points"]
    """evaluation points"""
    eval_episodes: int = PROTOCOL["eval_episodes"]
    """greedy evaluation episodes per point"""
    seed: int = PROTOCOL["seed"]
    """master seed"""


@dataclass
class ProtocolArgs(RunArgs):
    """The protocol flags of `scaffolding experiment table-9/10`, and how to run them."""

    preset: str = PROTOCOL["preset"]
    """parameters of every run (see scaffolding train-linear --help)"""


def protocol(options: RunArgs) -> dict[str, Any]:
    """The protocol's keyword arguments of a table's or search's settings (with the
    parameters' preset of a table)."""
    names = ("steps", "eval_points", "eval_episodes", "runs", "seed", "preset")
    return {name: getattr(options, name) for name in names if hasattr(options, name)}


def below_one(options: object, *names: str) -> str | None:
    """The first of the protocol's and the ``names`` flags below 1, as a message."""
    for name in ("runs", "steps", "eval_points", "eval_episodes", *names):
        if getattr(options, name) < 1:
            return f"--{name.replace('_', '-')} must be at least 1"
    return None


def names(text: str) -> list[str]:
    """The entries of a comma-separated flag (``a,b``; empty entries dropped)."""
    return [n.strip() for n in text.split(",") if n.strip()]


def counts(flag: str, text: str) -> list[int]:
    """The positive counts of a comma-separated flag; :class:`scaffolding._cli.UsageError`
    otherwise."""
    try:
        values = [int(n) for n in names(text)]
    except ValueError as e:
        raise _cli.UsageError(f"{flag} takes comma-separated counts: {e}") from e
    if any(v < 1 for v in values):
        raise _cli.UsageError(f"{flag} counts must be at least 1")
    return values


def row_runs(
    rows: Sequence[str], runs: int, job: Callable[[int, int], A]
) -> list[_executor.Run[A]]:
    """A table's plan: ``runs`` runs of every row (``rows``: their keys, in order), run ``r``
    of row ``row`` the job ``job(row, r)``."""
    return [
        _executor.Run(f"{key}-r{r}", f"{key}, run {r}", job(row, r))
        for row, key in enumerate(rows)
        for r in range(runs)
    ]


def by_row(results: Sequence[Any], rows: Sequence[str], runs: int) -> list[list[Any]]:
    """The results of :func:`row_runs`' plan (in its order), row by row."""
    return [list(results[i * runs : (i + 1) * runs]) for i in range(len(rows))]


def command(table: str, argv: Sequence[str]) -> str:
    """The command line a report names."""
    return f"python -m scaffolding.experiments {table} {shlex.join(argv)}".strip()


def outputs(stem: str) -> tuple[str, str, str]:
    """A table's files in ``--out``."""
    return (f"{stem}.md", f"{stem}.json", f"{stem}.png")


def write(out: Path | None, stem: str, report: _native.Report) -> None:
    """Prints the report; with ``out``, writes it, its JSON document and the figure
    (:func:`scaffolding.plots.figure_from`; skipped with a message without matplotlib)."""
    print(report.text)
    if out is None:
        return
    with atomic_write(out / f"{stem}.json", "w") as f:
        f.write(report.json)
    with atomic_write(out / f"{stem}.md", "w") as f:
        f.write(report.text)
    from scaffolding import plots

    try:
        plots.save(plots.figure_from(report.value), out / f"{stem}.png")
    except ImportError as e:
        print(f"{e}: no plot", file=sys.stderr)
