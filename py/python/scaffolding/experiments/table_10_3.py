"""The path ``docs/results/table-10-3.md`` once documented, kept as an alias:
``python -m scaffolding.experiments.table_10_3`` runs
:mod:`scaffolding.experiments.dqn.table_10_3` (better: ``python -m scaffolding.experiments
table-10-3``)."""

from scaffolding import _cli
from scaffolding.experiments.dqn.table_10_3 import main

if __name__ == "__main__":
    _cli.run(main)
