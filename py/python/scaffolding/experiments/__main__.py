"""One entry point for every table: ``python -m scaffolding.experiments TABLE [options]``.

    python -m scaffolding.experiments table-12-1 --dataset grid.mcap --jobs 2 --out DIR
    python -m scaffolding.experiments table-10-3 --ray auto --out DIR
    python -m scaffolding.experiments table-10-3 --ray auto --out DIR --resume

TABLE is one of the names of :data:`TABLES`; ``python -m scaffolding.experiments TABLE
--help`` lists its options. Every table takes ``--jobs N`` (local processes), ``--ray
ADDRESS`` (a Ray cluster), ``--resume`` and ``--retries``
(:class:`scaffolding.experiments._executor.ExecutionArgs`).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from scaffolding import _cli

#: The tables by their command-line name, and the module that runs each (in its family's
#: package).
TABLES = {
    "table-9": "linear.table_9",
    "table-10": "linear.table_10",
    "table-10-3": "dqn.table_10_3",
    "table-11-1": "raa3c.table_11_1",
    "fig-11-5": "raa3c.fig_11_5",
    "fig-11-6": "raa3c.fig_11_6",
    "table-12-1": "ham.table_12_1",
    "table-c1": "ham.table_c1",
    "tune-linear": "linear.tune_linear",
}


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table named by the first argument with the rest of the arguments."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        raise _cli.UsageError(f"name a table: {', '.join(TABLES)}")
    if args[0] in ("-h", "--help"):
        print(_cli.plain(__doc__))
        print(f"tables: {', '.join(TABLES)}")
        return
    name, rest = args[0], args[1:]
    if name not in TABLES:
        raise _cli.UsageError(f"unknown table {name!r}: expected one of {', '.join(TABLES)}")
    module = importlib.import_module(f"scaffolding.experiments.{TABLES[name]}")
    module.main(rest)


if __name__ == "__main__":
    _cli.run(main)
