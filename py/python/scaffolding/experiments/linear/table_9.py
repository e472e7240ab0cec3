"""Tab. 9.1/9.2 and Fig. 9.2/9.3: every frame with FSR and RBF on Extension-of-Reach beside
the mutual-information ranking, run by run through the executor (local processes or a Ray
cluster), next to the thesis' numbers.

    python -m scaffolding.experiments table-9 --runs 20 --jobs 2 --out DIR
    python -m scaffolding.experiments table-9 --reprs rbf --ray auto --out DIR --resume

The table is `scaffolding experiment table-9`'s: its settings (``_native.Table9Config``, whose
defaults are the flags'), rows, every run, the ranking and the report come from the Rust
package, so the two commands give the same numbers. The ranking is one run of its
own, on every core of the process that runs it. With ``--out`` it writes ``table-9.md``,
``.json`` and ``.png`` (the learning curves of the first representation).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scaffolding import _cli, _native
from scaffolding.experiments import _executor
from scaffolding.experiments.linear import _rust_tables

#: The table's defaults, the Rust package's.
DEFAULTS = _native.Table9Config().arguments()


@dataclass
class TableArgs(_rust_tables.ProtocolArgs):
    """The flags of `scaffolding experiment table-9`, and how to run them."""

    frames: str = ",".join(DEFAULTS["frames"])
    """frames, comma-separated"""
    reprs: str = ",".join(DEFAULTS["reprs"])
    """representations, comma-separated"""
    mi_repeats: int = DEFAULTS["mi_repeats"]
    """repeats of the mutual-information ranking (0 skips it)"""
    mi_samples: int = DEFAULTS["mi_samples"]
    """placements sampled for the ranking's cells"""
    mi_transitions: int = DEFAULTS["mi_transitions"]
    """transitions counted per frame for the ranking"""
    out: Path | None = None
    """directory for the runs and table-9.md, .json and .png"""
    force: bool = False
    """replace the results of an earlier table in --out"""


@dataclass(frozen=True)
class Table9Run:
    """Run ``run`` of row ``row`` of the table ``spec``, or (``row`` ``None``) its ranking."""

    spec: _native.Table9Config
    row: int | None
    run: int = 0


def train(args: Table9Run) -> dict[str, Any]:
    """One run, single-threaded, or the ranking, as `scaffolding experiment table-9` runs
    them."""
    if args.row is None:
        started = time.monotonic()
        ranking = args.spec.ranking()
        return {"ranking": ranking, "wall_seconds": time.monotonic() - started}
    return args.spec.run(args.row, args.run)


def spec(options: TableArgs) -> _native.Table9Config:
    """The table's settings, checked by the Rust package."""
    return _native.Table9Config(
        frames=_rust_tables.names(options.frames),
        reprs=_rust_tables.names(options.reprs),
        mi_repeats=options.mi_repeats,
        mi_samples=options.mi_samples,
        mi_transitions=options.mi_transitions,
        **_rust_tables.protocol(options),
    )


def _check(options: TableArgs) -> str | None:
    if options.mi_repeats < 0:
        return "--mi-repeats must not be negative"
    return _rust_tables.below_one(options, "mi_samples", "mi_transitions")


def _describe(result: dict[str, Any]) -> str:
    if "ranking" in result:
        return "ranking done"
    return f"R_global {result['r_global']:.2f}"


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table."""
    args = list(sys.argv[1:] if argv is None else argv)
    module = "scaffolding.experiments table-9"
    options = _cli.parse(TableArgs, args, module=module, doc=__doc__, check=_check)
    _executor.check(options, options.out, _rust_tables.outputs("table-9"), force=options.force)
    settings = spec(options)
    rows = settings.rows()
    plan = _rust_tables.row_runs(rows, options.runs, lambda row, r: Table9Run(settings, row, r))
    if options.mi_repeats > 0:
        ranking_run = Table9Run(settings, None)
        plan.append(_executor.Run("ranking", "ranking", ranking_run, cpus=os.cpu_count() or 1))
    started = time.monotonic()
    results = _executor.execute(train, plan, options, out=options.out, describe=_describe)
    by_row = _rust_tables.by_row(results, rows, options.runs)
    ranking = results[-1]["ranking"] if options.mi_repeats > 0 else None
    report = settings.report(
        by_row, ranking, time.monotonic() - started, _rust_tables.command("table-9", args)
    )
    _rust_tables.write(options.out, "table-9", report)


if __name__ == "__main__":
    _cli.run(main)
