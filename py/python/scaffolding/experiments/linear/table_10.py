"""Tab. 10.1/10.2 and Fig. 10.3/10.4: the linear learner's skill-transfer table, run by run
through the executor (local processes or a Ray cluster), next to the thesis' numbers.

    python -m scaffolding.experiments table-10 --learner fsr --runs 20 --jobs 2 --out DIR
    python -m scaffolding.experiments table-10 --learner rbf --ray auto --out DIR --resume

The table is `scaffolding experiment table-10`'s: its settings (``_native.Table10Config``,
whose defaults are the flags'), rows, every run and the report come from the Rust package, so
the two commands give the same numbers; this one spreads the runs over processes or machines
and keeps each finished run in ``DIR/runs``. With ``--out`` it writes ``table-10-LEARNER.md``,
``.json`` and ``.png`` (the fastest rows' curves).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from scaffolding import _cli, _native
from scaffolding.experiments import _executor
from scaffolding.experiments.linear import _rust_tables

#: The table's defaults, the Rust package's.
DEFAULTS = _native.Table10Config().arguments()


@dataclass
class TableArgs(_rust_tables.ProtocolArgs):
    """The flags of `scaffolding experiment table-10`, and how to run them."""

    learner: Literal["fsr", "rbf"] = DEFAULTS["learner"]
    """the learner's representation: fsr (Tab. 10.1) or rbf (Tab. 10.2)"""
    n_source: str = ",".join(map(str, DEFAULTS["n_sources"]))
    """numbers of source tasks, comma-separated"""
    strategies: str = ",".join(DEFAULTS["strategies"])
    """strategies, comma-separated"""
    metrics: str = ",".join(DEFAULTS["metrics"])
    """metrics of strategies 3 and 4, comma-separated"""
    cluster_samples: int = DEFAULTS["cluster_samples"]
    """source tasks sampled for the clustering of strategies 3 and 4"""
    out: Path | None = None
    """directory for the runs and table-10-LEARNER.md, .json and .png"""
    force: bool = False
    """replace the results of an earlier table in --out"""


@dataclass(frozen=True)
class Table10Run:
    """Run ``run`` of row ``row`` of the table ``spec``."""

    spec: _native.Table10Config
    row: int
    run: int


def train(args: Table10Run) -> dict[str, Any]:
    """One run, single-threaded, as `scaffolding experiment table-10` runs it."""
    return args.spec.run(args.row, args.run)


def spec(options: TableArgs) -> _native.Table10Config:
    """The table's settings, checked by the Rust package."""
    return _native.Table10Config(
        learner=options.learner,
        n_sources=_rust_tables.counts("--n-source", options.n_source),
        strategies=_rust_tables.names(options.strategies),
        metrics=_rust_tables.names(options.metrics),
        cluster_samples=options.cluster_samples,
        **_rust_tables.protocol(options),
    )


def _check(options: TableArgs) -> str | None:
    return _rust_tables.below_one(options, "cluster_samples")


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table."""
    args = list(sys.argv[1:] if argv is None else argv)
    module = "scaffolding.experiments table-10"
    options = _cli.parse(TableArgs, args, module=module, doc=__doc__, check=_check)
    stem = f"table-10-{options.learner}"
    _executor.check(options, options.out, _rust_tables.outputs(stem), force=options.force)
    settings = spec(options)
    rows = settings.rows()
    plan = _rust_tables.row_runs(rows, options.runs, lambda row, r: Table10Run(settings, row, r))
    started = time.monotonic()
    results = _executor.execute(
        train, plan, options, out=options.out, describe=lambda r: f"R_global {r['r_global']:.2f}"
    )
    by_row = _rust_tables.by_row(results, rows, options.runs)
    report = settings.report(
        by_row, time.monotonic() - started, _rust_tables.command("table-10", args)
    )
    _rust_tables.write(options.out, stem, report)


if __name__ == "__main__":
    _cli.run(main)
