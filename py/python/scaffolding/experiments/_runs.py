"""What the experiments share: the executor of independent runs, mean ± SEM, Markdown; and
the HAM tables' arguments and accuracy plot."""

from __future__ import annotations

import json
import math
import multiprocessing
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, TypeVar

import tyro
from tqdm import tqdm

from scaffolding._common import atomic_write
from scaffolding.agents import ham


def _glance_counts(args: list[str]) -> tuple[int, ...]:
    counts = tuple(int(g) for g in args[0].split(","))
    if not counts or min(counts) < 1:
        raise ValueError(f"glance counts must be at least 1, got {args[0]!r}")
    return counts


#: A comma-separated list of glance counts on the command line: ``--glances 1,2,3``.
GlanceCounts = Annotated[
    tuple[int, ...],
    tyro.constructors.PrimitiveConstructorSpec(
        nargs=1,
        metavar="N,N,...",
        instance_from_str=_glance_counts,
        is_instance=lambda v: isinstance(v, tuple) and all(isinstance(g, int) for g in v),
        str_from_instance=lambda v: [",".join(map(str, v))],
    ),
]


@dataclass
class TableArgs:
    """The arguments every HAM table takes."""

    glances: GlanceCounts
    """comma-separated glance counts, one row each"""
    repeats: int = 3
    """runs per cell (thesis: 10)"""
    dataset: str = "synthetic"
    """glance data: an MCAP file, an ``.npz`` of its arrays, or ``synthetic``"""
    out: Path | None = None
    """directory for the runs, ``table.md``, ``results.json`` and the plot"""
    steps: int = 10_000
    """training steps per run"""
    seed: int = 1
    """seed of the first repeat (repeat ``r`` uses ``seed + r``)"""
    threads: int = 0
    """torch intra-op threads per run (0: leave torch's default)"""
    jobs: int = 1
    """runs at once, each in its own process (use with ``--threads 1``)"""
    eval_every: int = 500
    """steps between the accuracy points of the curve"""
    eval_batches: int = 100
    """fresh batches per accuracy evaluation (thesis: 100)"""
    progress: bool = True
    """show a progress bar over the runs on standard error"""


def parse_table_args(
    argv: Sequence[str] | None, prog: str, doc: str | None, glances: Sequence[int]
) -> TableArgs:
    """The flags of a table's CLI, parsed by tyro; ``glances`` is the table's default rows."""
    description = (doc or "").split("\n\n")[0]
    default = TableArgs(glances=tuple(glances))
    return tyro.cli(TableArgs, args=argv, prog=prog, description=description, default=default)


@dataclass(frozen=True)
class Cell:
    """One cell of a table: ``--repeats`` runs with ``glances`` glances."""

    glances: int
    tag: str
    overrides: dict[str, Any] = field(default_factory=dict)


def run_cells(options: TableArgs, cells: Sequence[Cell]) -> list[list[dict[str, Any]]]:
    """The runs of every cell (repeat ``r`` with seed ``seed + r``), ``--jobs`` at a time; the
    results do not depend on ``--jobs``."""
    plan = [
        ham.Args(
            dataset=options.dataset,
            glances=c.glances,
            steps=options.steps,
            seed=options.seed + r,
            logdir=None if options.out is None else str(options.out / f"{c.tag}-g{c.glances}-r{r}"),
            threads=options.threads,
            eval_every=options.eval_every,
            eval_batches=options.eval_batches,
            progress=False,
            **c.overrides,
        )
        for c in cells
        for r in range(options.repeats)
    ]
    labels = [
        f"{c.tag}: {c.glances} glances, repeat {r}" for c in cells for r in range(options.repeats)
    ]
    results = execute(
        ham.train, plan, labels, jobs=options.jobs, progress=options.progress, describe=_accuracy
    )
    n = options.repeats
    return [results[i * n : (i + 1) * n] for i in range(len(cells))]


def _accuracy(result: dict[str, Any]) -> str:
    live = result["accuracy_live"]
    return f"accuracy {result['accuracy']:.3f}" + ("" if live is None else f", live {live:.3f}")


Args = TypeVar("Args")


def execute(
    train: Callable[[Args], dict[str, Any]],
    plan: Sequence[Args],
    labels: Sequence[str],
    *,
    jobs: int,
    progress: bool,
    describe: Callable[[dict[str, Any]], str],
) -> list[dict[str, Any]]:
    """``train(args)`` for every ``args`` of the plan, in plan order, ``jobs`` at a time, each
    in its own process when ``jobs > 1`` (every run seeds its own streams, so the results do
    not depend on ``jobs``). Each finished run is reported on standard error as ``label:
    describe(result) (wall time)``."""
    bar = tqdm(total=len(plan), desc="runs", disable=not progress, file=sys.stderr)

    def report(label: str, result: dict[str, Any]) -> dict[str, Any]:
        # Above the progress bar, also without one.
        bar.write(f"{label}: {describe(result)} ({result['wall_seconds']:.0f} s)", file=sys.stderr)
        bar.update()
        return result

    with bar:
        if jobs <= 1:
            return [report(label, train(args)) for label, args in zip(labels, plan, strict=True)]
        # Fresh interpreters: a forked torch can deadlock on its thread pools.
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(jobs, mp_context=context) as pool:
            futures = [pool.submit(train, args) for args in plan]
            return [report(label, f.result()) for label, f in zip(labels, futures, strict=True)]


def mean_sem(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error of the mean (0 for a single value)."""
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, 0.0
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(var / n)


def cell(values: Sequence[float | None]) -> str:
    """``mean ± sem`` of the values, ``—`` if there are none."""
    present = [v for v in values if v is not None]
    if not present:
        return "—"
    m, s = mean_sem(present)
    return f"{m:.3f} ± {s:.3f}"


def thesis_cell(table: dict[int, tuple[float, float]], glances: int) -> str:
    """The thesis' entry, ``—`` where it has none."""
    if glances not in table:
        return "—"
    m, s = table[glances]
    return f"{m:.3f} ± {s:.3f}"


def markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_outputs(out: Path | None, table: str, results: dict[str, Any]) -> None:
    """Prints the table; with ``out``, also writes ``table.md`` and ``results.json``."""
    print(table)
    if out is None:
        return
    out.mkdir(parents=True, exist_ok=True)
    with atomic_write(out / "table.md", "w") as f:
        f.write(table)
    with atomic_write(out / "results.json", "w") as f:
        f.write(json.dumps(results, indent=1) + "\n")


def plot(out: Path | None, results: dict[str, Any]) -> None:
    """Draws ``out/accuracy.png`` from the results with :mod:`scaffolding.plots` (Fig. 12.5);
    skipped with a message without matplotlib or ``out``."""
    if out is None:
        return
    from scaffolding import plots

    try:
        plots.save(plots.ham_figure(results), out / "accuracy.png")
    except ImportError as e:
        print(f"{e}: no plot", file=sys.stderr)
