"""What the experiment tables share: the HAM tables' flags and cells, output checks, the
comparison with the thesis' setup, mean ± SEM, Markdown, the accuracy plot. Their runs go
through the executor of :mod:`scaffolding.experiments._executor`.

A table prints the thesis' numbers only beside runs of the thesis' setup: each table names its
settings in a ``*_SETUP`` of :mod:`scaffolding.thesis`, :func:`setup_differences`
lists where a run departs from them, and :func:`results_table` then leaves the thesis' columns
out and says why. A cell of one run shows its value alone (``n`` is a column of every table),
never a standard error of 0; an error below the last digit shows one significant figure.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import tyro

from scaffolding import _cli
from scaffolding._common import atomic_write
from scaffolding.agents import ham
from scaffolding.experiments import _executor

#: What a table writes into ``--out``.
OUTPUTS = ("table.md", "results.json", "accuracy.png")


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
class TableArgs(_executor.ExecutionArgs):
    """The arguments every HAM table takes."""

    glances: GlanceCounts
    """comma-separated glance counts, one row each"""
    repeats: int = 3
    """runs per cell (thesis: 10)"""
    dataset: str = "synthetic"
    """glance data: an MCAP file, an .npz of its arrays, or synthetic"""
    out: Path | None = None
    """directory for the runs, table.md, results.json and the plot"""
    force: bool = False
    """replace the results of an earlier table in --out"""
    steps: int = 10_000
    """training steps per run"""
    seed: int = 1
    """seed of the first repeat (repeat r uses seed + r)"""
    threads: int = 0
    """torch intra-op threads per run (0: leave torch's default)"""
    eval_every: int = 500
    """steps between the accuracy points of the curve"""
    eval_batches: int = 100
    """fresh batches per accuracy evaluation (thesis: 100)"""


def parse_table_args(
    argv: Sequence[str] | None, prog: str, doc: str | None, glances: Sequence[int]
) -> TableArgs:
    """The flags of a table's CLI, parsed by tyro; ``glances`` is the table's default rows.
    Counts below 1 and an ``--out`` that cannot take the results raise
    :class:`scaffolding._cli.UsageError`."""
    default = TableArgs(glances=tuple(glances))
    options = tyro.cli(
        TableArgs, args=argv, prog=prog, description=_cli.description(doc), default=default
    )
    _cli.at_least_one(
        repeats=options.repeats, steps=options.steps, eval_batches=options.eval_batches
    )
    if options.eval_every < 0 or options.threads < 0:
        raise _cli.UsageError("--eval-every and --threads must not be negative")
    _executor.check(options, options.out, OUTPUTS, force=options.force)
    return options


@dataclass(frozen=True)
class Cell:
    """One cell of a table: ``--repeats`` runs with ``glances`` glances."""

    glances: int
    tag: str
    overrides: dict[str, Any] = field(default_factory=dict)


def run_cells(options: TableArgs, cells: Sequence[Cell]) -> list[list[dict[str, Any]]]:
    """The runs of every cell (repeat ``r`` with seed ``seed + r``) through the executor; the
    results do not depend on how many run at once or where."""
    plan = []
    for c in cells:
        for r in range(options.repeats):
            key = f"{c.tag}-g{c.glances}-r{r}"
            args = ham.Args(
                dataset=options.dataset,
                glances=c.glances,
                steps=options.steps,
                seed=options.seed + r,
                logdir=None if options.out is None else str(options.out / key),
                threads=options.threads,
                eval_every=options.eval_every,
                eval_batches=options.eval_batches,
                progress=False,
                **c.overrides,
            )
            label = f"{c.tag}: {c.glances} glances, repeat {r}"
            plan.append(_executor.Run(key, label, args, cpus=max(options.threads, 1)))
    results = _executor.execute(ham.train, plan, options, out=options.out, describe=_accuracy)
    n = options.repeats
    return [results[i * n : (i + 1) * n] for i in range(len(cells))]


def _accuracy(result: dict[str, Any]) -> str:
    live = result["accuracy_live"]
    return f"accuracy {result['accuracy']:.3f}" + ("" if live is None else f", live {live:.3f}")


def mean_sem(values: Sequence[float]) -> tuple[float, float | None]:
    """Mean and standard error of the mean (``None`` for a single value: it has none)."""
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, None
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(var / n)


def ratio_interval(
    numerator: Sequence[float],
    denominator: Sequence[float],
    *,
    level: float = 0.95,
    resamples: int = 10_000,
    seed: int = 0,
) -> tuple[float, float, float]:
    """The ratio of the means of two independent sets of runs, and its percentile bootstrap
    interval at ``level``: each set resampled with replacement on its own, ``resamples``
    times from a generator seeded with ``seed``, so the interval is reproducible. The
    denominator's values must be positive (a ratio to a mean of zero has no value)."""
    import numpy as np

    a, b = np.asarray(numerator, dtype=float), np.asarray(denominator, dtype=float)
    if not (len(a) and len(b) and (b > 0).all()):
        raise ValueError("a ratio interval needs runs on both sides, the denominator's positive")
    rng = np.random.default_rng(seed)
    means_a = a[rng.integers(len(a), size=(resamples, len(a)))].mean(axis=1)
    means_b = b[rng.integers(len(b), size=(resamples, len(b)))].mean(axis=1)
    tail = (1 - level) / 2
    low, high = np.quantile(means_a / means_b, [tail, 1 - tail])
    return float(a.mean() / b.mean()), float(low), float(high)


def cell(values: Sequence[float | None], digits: int = 3) -> str:
    """``mean ± sem`` of the values, the value alone for one, ``—`` if there are none."""
    present = [v for v in values if v is not None]
    if not present:
        return "—"
    m, s = mean_sem(present)
    if s is None:
        return f"{m:.{digits}f}"
    # A small error is not none: down to its first significant digit, not ± 0.000.
    decimals = digits if s == 0 else max(digits, -int(f"{s:.0e}".split("e")[1]))
    return f"{m:.{digits}f} ± {s:.{decimals}f}"


def thesis_cell(table: Mapping[int, tuple[float, float]], key: int, digits: int = 3) -> str:
    """The thesis' entry, ``—`` where it has none."""
    if key not in table:
        return "—"
    m, s = table[key]
    return f"{m:.{digits}f} ± {s:.{digits}f}"


def setup_differences(thesis: Mapping[str, object], ours: Mapping[str, object]) -> list[str]:
    """Where a run's setup departs from the thesis' (a table's ``*_SETUP``), one entry per
    setting: ``--steps 30 (thesis: 10000)``. Empty when the thesis' numbers compare."""
    return [
        f"{name} {ours.get(name)} (thesis: {value})"
        for name, value in thesis.items()
        if ours.get(name) != value
    ]


def ham_differences(
    setup: Mapping[str, object], options: TableArgs, runs: Sequence[Sequence[Mapping[str, Any]]]
) -> list[str]:
    """:func:`setup_differences` of a HAM table: its steps, evaluation batches and the dataset
    its runs trained on, as the thesis' setups name theirs (``arm sensor, 6724 glances``; see
    :func:`scaffolding.agents.ham.dataset_setup`)."""
    trained_on = " / ".join(sorted({str(r["dataset_setup"]) for cell in runs for r in cell}))
    ours = {"--steps": options.steps, "--eval-batches": options.eval_batches}
    return setup_differences(setup, ours | {"--dataset": trained_on})


def values(runs: Sequence[Sequence[Mapping[str, Any]]], key: str) -> list[list[Any]]:
    """The value ``key`` of every run, cell by cell."""
    return [[r[key] for r in cell] for cell in runs]


@dataclass(frozen=True)
class Column:
    """A measured column of a results table: the runs' values of each row and, where the
    thesis has the column, its (mean, SEM) per row key."""

    label: str
    values: Sequence[Sequence[float | None]]
    thesis: Mapping[int, tuple[float, float]] | None = None


def results_table(
    key: str,
    keys: Sequence[int],
    columns: Sequence[Column],
    differences: Sequence[str],
    table_name: str,
) -> str:
    """The Markdown table: the row key, ``n`` (runs per row), then each column as ours and,
    when the setup is the thesis' (``differences`` empty), the thesis'. Otherwise the thesis'
    columns are left out and a note below the table says which settings differ."""
    compare = not differences
    header = [key, "n"]
    for c in columns:
        if compare and c.thesis is not None:
            header += [f"{c.label} (ours)", f"{c.label} (thesis)"]
        else:
            header.append(c.label)
    rows = []
    for i, k in enumerate(keys):
        row = [str(k), str(len(columns[0].values[i]))]
        for c in columns:
            row.append(cell(c.values[i]))
            if compare and c.thesis is not None:
                row.append(thesis_cell(c.thesis, k))
        rows.append(row)
    table = markdown(header, rows)
    if differences:
        table += (
            f"\nNo thesis column: this run differs from the setup of the thesis' {table_name} "
            f"in {'; '.join(differences)}.\n"
        )
    return table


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
