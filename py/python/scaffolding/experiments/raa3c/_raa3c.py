"""What the RAA3C tables and figures share (§11): their arguments, the runs of their cells
through the shared executor, the best-⟨R⟩ cells and the report files."""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from scaffolding import _cli
from scaffolding.agents import raa3c
from scaffolding.agents.devices import Device
from scaffolding.experiments import _executor, _runs


@dataclass
class Raa3cTableArgs(_executor.ExecutionArgs):
    """The arguments every RAA3C table takes (defaults: §11.1)."""

    repeats: int = 4
    """runs per cell (thesis: 4)"""
    episodes: int = 8000
    """training episodes of each worker per run (§11.1: 8000)"""
    workers: int = 8
    """workers per run"""
    mode: Literal["lockstep", "async"] = "lockstep"
    """the workers in lockstep (batched, reproducible) or asynchronous (the thesis')"""
    device: Device = "auto"
    """where a lockstep run's network runs: auto (the GPU if torch sees one), cpu or cuda"""
    threads: int = 0
    """torch threads of a lockstep run (0: torch's default; the cores it takes: 2)"""
    seed: int = 1
    """seed of the first repeat (repeat r uses seed + r)"""
    out: Path | None = None
    """directory for the runs, table.md, results.json and the figure"""
    force: bool = False
    """replace the results of an earlier table in --out"""
    eval_points: int = 11
    """evaluations of ⟨R⟩ evenly over a run, the first before training (thesis: 11)"""
    eval_episodes: int = 100
    """episodes per evaluation (thesis: 100)"""


#: The files of a table in ``--out`` (beside its runs' logdirs).
OUTPUTS = ("table.md", "results.json", "curves.png")


def parse(argv: Sequence[str] | None, module: str, doc: str | None) -> Raa3cTableArgs:
    """The flags of a table's CLI, parsed by tyro; counts below 1 and an ``--out`` that
    cannot take the results raise :class:`scaffolding._cli.UsageError`."""
    options = _cli.parse(Raa3cTableArgs, argv, module=module, doc=doc, check=_check)
    _executor.check(options, options.out, OUTPUTS, force=options.force)
    return options


def _check(options: Raa3cTableArgs) -> str | None:
    for name in ("repeats", "episodes", "workers", "eval_points", "eval_episodes"):
        if getattr(options, name) < 1:
            return f"--{name.replace('_', '-')} must be at least 1"
    return None


@dataclass(frozen=True)
class Cell:
    """One cell: ``--repeats`` runs with the given :class:`raa3c.Args` fields."""

    tag: str
    label: str
    overrides: dict[str, Any] = field(default_factory=dict)


def run(options: Raa3cTableArgs, cells: Sequence[Cell]) -> dict[str, list[dict[str, Any]]]:
    """The runs of every cell, by tag, through the executor (an asynchronous run's workers
    are its cores; a lockstep run takes ``--threads`` cores, 2 by default)."""
    plan = [
        _executor.Run(
            f"{c.tag}-r{r}",
            f"{c.label}, repeat {r}",
            raa3c.Args(
                episodes=options.episodes,
                seed=options.seed + r,
                workers=options.workers,
                mode=options.mode,
                device=options.device,
                threads=options.threads,
                logdir=None if options.out is None else str(options.out / f"{c.tag}-r{r}"),
                eval_points=options.eval_points,
                eval_episodes=options.eval_episodes,
                progress=False,
                **c.overrides,
            ),
            cpus=options.workers if options.mode == "async" else options.threads or 2,
        )
        for c in cells
        for r in range(options.repeats)
    ]
    results = _executor.execute(raa3c.train, plan, options, out=options.out, describe=_best)
    n = options.repeats
    return {c.tag: results[i * n : (i + 1) * n] for i, c in enumerate(cells)}


def _best(result: dict[str, Any]) -> str:
    return (
        f"best ⟨R⟩ {result['best_mean_reward']:.3f} at episode {result['best_episode']}, "
        f"{result['env_steps_per_second']:.0f} env steps/s"
    )


def best_cell(runs: Sequence[dict[str, Any]]) -> str:
    """Best ⟨R⟩ as ``mean ± SEM (min–max)`` over the runs of a cell."""
    best = [float(r["best_mean_reward"]) for r in runs]
    mean, sem = _runs.mean_sem(best)
    return f"{mean:.3f} ± {sem:.3f} ({min(best):.2f}–{max(best):.2f})"


def report(
    options: Raa3cTableArgs,
    name: str,
    header: Sequence[str],
    rows: Sequence[Sequence[str]],
    runs: dict[str, list[dict[str, Any]]],
    panels: Sequence[tuple[str, Sequence[str]]],
) -> None:
    """Prints the table; with ``--out`` writes ``table.md``, ``results.json`` (the runs and
    the figure's panels: a title and the tags of its curves each) and ``curves.png``."""
    table = _runs.markdown(header, rows)
    results = {
        "raa3c": name,
        "episodes": options.episodes,
        "repeats": options.repeats,
        "runs": runs,
        "panels": [{"title": t, "tags": list(tags)} for t, tags in panels],
    }
    _runs.write_outputs(options.out, table, results)
    if options.out is None:
        return
    from scaffolding import plots

    try:
        plots.save(plots.raa3c_figure(results), options.out / "curves.png")
    except ImportError as e:
        print(f"{e}: no plot", file=sys.stderr)


def context_sweep(
    argv: Sequence[str] | None,
    module: str,
    doc: str | None,
    *,
    argument: str,
    values: Sequence[str],
    label: Callable[[str], str],
    header: Sequence[str],
    title: str,
    thesis: Mapping[str, str],
) -> None:
    """Figs. 11.5 and 11.6: one cell of 6-glimpse runs per value of the context network's
    ``argument`` of :class:`raa3c.Args`, its best ⟨R⟩ beside the thesis' and the curves in one
    panel. ``module`` is the figure's module name (``fig_11_5``)."""
    options = parse(argv, f"scaffolding.experiments {module.replace('_', '-')}", doc)
    tags = [f"context-{v}" for v in values]
    cells = [
        Cell(t, label(v), {"glimpses": 6, argument: v}) for t, v in zip(tags, values, strict=True)
    ]
    runs = run(options, cells)
    rows = [[v, best_cell(runs[t]), thesis[v]] for t, v in zip(tags, values, strict=True)]
    report(options, module.replace("_", "-"), header, rows, runs, [(title, tags)])
