"""What the HAM tables share: repeated runs, mean ± SEM, Markdown, the accuracy plot."""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scaffolding.agents import ham


def add_common(parser: argparse.ArgumentParser, glances: Sequence[int]) -> None:
    """The flags every table takes."""
    parser.add_argument("--repeats", type=int, default=3, help="runs per cell (thesis: 10)")
    parser.add_argument("--dataset", default="synthetic",
                        help="MCAP glance file, .npz of its arrays, or synthetic")
    parser.add_argument("--out", type=Path, default=None,
                        help="directory for the runs, table.md, results.json and the plot")
    parser.add_argument("--steps", type=int, default=10_000, help="training steps per run")
    parser.add_argument("--glances", type=lambda s: [int(g) for g in s.split(",")],
                        default=list(glances), help="comma-separated glance counts")
    parser.add_argument("--seed", type=int, default=1, help="seed of the first repeat")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: default)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="runs at once, each in its own process (use with --threads 1)")
    parser.add_argument("--eval-every", type=int, default=500,
                        help="steps between the accuracy points of the curve")
    parser.add_argument("--eval-batches", type=int, default=100,
                        help="fresh batches per accuracy evaluation (thesis: 100)")


@dataclass(frozen=True)
class Cell:
    """One cell of a table: ``--repeats`` runs with ``glances`` glances."""

    glances: int
    tag: str
    overrides: dict[str, Any] = field(default_factory=dict)


def run_cells(options: argparse.Namespace, cells: Sequence[Cell]) -> list[list[dict[str, Any]]]:
    """The runs of every cell (repeat ``r`` with seed ``seed + r``), ``--jobs`` at a time; the
    results do not depend on ``--jobs``."""
    plan = [
        ham.Args(
            dataset=options.dataset, glances=c.glances, steps=options.steps,
            seed=options.seed + r,
            logdir=None if options.out is None else str(options.out / f"{c.tag}-g{c.glances}-r{r}"),
            threads=options.threads, eval_every=options.eval_every,
            eval_batches=options.eval_batches, progress=False, **c.overrides,
        )
        for c in cells for r in range(options.repeats)
    ]
    labels = [f"{c.tag}: {c.glances} glances, repeat {r}" for c in cells for r in range(options.repeats)]
    if options.jobs > 1:
        # Fresh interpreters: a forked torch can deadlock on its thread pools.
        with ProcessPoolExecutor(options.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(ham.train, args) for args in plan]
            results = [_report(label, f.result()) for label, f in zip(labels, futures)]
    else:
        results = [_report(label, ham.train(args)) for label, args in zip(labels, plan)]
    n = options.repeats
    return [results[i * n:(i + 1) * n] for i in range(len(cells))]


def _report(label: str, result: dict[str, Any]) -> dict[str, Any]:
    live = result["accuracy_live"]
    print(f"{label}: accuracy {result['accuracy']:.3f}"
          + ("" if live is None else f", live {live:.3f}")
          + f" ({result['wall_seconds']:.0f} s)", file=sys.stderr, flush=True)
    return result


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
    (out / "table.md").write_text(table)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")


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
