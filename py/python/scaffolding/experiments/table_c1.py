"""Tab. C.1: HAM on the floating-sensor dataset, learned locations (π_LSTM) vs random ones
(π_rloc), for 1, 2, 3, 4, 6, 8, 10 glances, next to the thesis' numbers.

    python -m scaffolding.experiments.table_c1 --dataset floating.mcap --repeats 3 --out DIR

Each cell is the mean ± SEM over ``--repeats`` runs of ``--steps`` steps, evaluated on 100
fresh batches of the dataset.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from scaffolding.experiments import _runs, thesis

GLANCES = (1, 2, 3, 4, 6, 8, 10)


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table."""
    options = _runs.parse_table_args(
        argv, "python -m scaffolding.experiments.table_c1", __doc__, GLANCES
    )
    rows: list[list[str]] = []
    results: dict[str, Any] = {}
    cells = [
        cell
        for g in options.glances
        for cell in (
            _runs.Cell(g, "tableC.1-learned"),
            _runs.Cell(g, "tableC.1-random", {"random_locations": True}),
        )
    ]
    runs = _runs.run_cells(options, cells)
    for g, learned, rand in zip(options.glances, runs[::2], runs[1::2], strict=True):
        results[str(g)] = {"learned": learned, "random": rand}
        rows.append(
            [
                str(g),
                _runs.cell([r["accuracy"] for r in learned]),
                _runs.thesis_cell(thesis.TABLE_C1_LEARNED, g),
                _runs.cell([r["accuracy"] for r in rand]),
                _runs.thesis_cell(thesis.TABLE_C1_RANDOM, g),
            ]
        )
    table = _runs.markdown(
        ["glances", "π_LSTM (ours)", "π_LSTM (thesis)", "π_rloc (ours)", "π_rloc (thesis)"], rows
    )
    summary = {"dataset": options.dataset, "runs": results}
    _runs.write_outputs(options.out, table, summary)
    _runs.plot(options.out, summary)


if __name__ == "__main__":
    main()
