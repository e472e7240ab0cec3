"""Tab. 12.1 and Fig. 12.5: HAM accuracy for 1, 2, 3, 6, 8, 10 glances, trained on the grid
dataset, evaluated on it and on the live simulator, next to the thesis' numbers.

    python -m scaffolding.experiments table-12-1 --dataset grid.mcap --repeats 3 --out DIR

Each cell is the mean ± SEM over ``--repeats`` runs of ``--steps`` steps; the simulation
column evaluates every run's final model on the live simulator (the thesis evaluated its
best model in 4 trials). With ``--dataset synthetic`` both columns use the toy profiles. The
thesis' columns are printed only for its setup (``thesis.TABLE_12_1_SETUP``: 10⁴ steps, 100
evaluation batches, the arm sensor's 41 × 41 grid); otherwise a note says which setting
differs.
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Sequence

from scaffolding import _cli, thesis
from scaffolding.experiments import _runs

GLANCES = (1, 2, 3, 6, 8, 10)


def live_available(dataset: str) -> bool:
    """Whether the live simulator can run for this dataset."""
    if dataset == "synthetic":
        return True
    if importlib.util.find_spec("scaffolding.tactile") is None:
        return False
    from scaffolding import tactile  # type: ignore[attr-defined, unused-ignore]

    return hasattr(tactile, "Simulator")


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table."""
    options = _runs.parse_table_args(
        argv, "python -m scaffolding.experiments table-12-1", __doc__, GLANCES
    )
    live = live_available(options.dataset)
    if not live:
        print("scaffolding.tactile.Simulator is missing: no simulation column", file=sys.stderr)
    cells = [_runs.Cell(g, "table12.1", {"live_eval": live}) for g in options.glances]
    runs = _runs.run_cells(options, cells)
    differences = _runs.ham_differences(thesis.TABLE_12_1_SETUP, options, runs)
    columns = [
        _runs.Column("dataset", _runs.values(runs, "accuracy"), thesis.TABLE_12_1_DATASET),
        _runs.Column(
            "simulation", _runs.values(runs, "accuracy_live"), thesis.TABLE_12_1_SIMULATION
        ),
    ]
    table = _runs.results_table("glances", options.glances, columns, differences, "Tab. 12.1")
    summary = {
        "dataset": options.dataset,
        "thesis_differences": differences,
        "runs": {str(g): cell for g, cell in zip(options.glances, runs, strict=True)},
    }
    _runs.write_outputs(options.out, table, summary)
    _runs.plot(options.out, summary)


if __name__ == "__main__":
    _cli.run(main)
