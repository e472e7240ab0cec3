"""Tab. C.1: HAM on the floating-sensor dataset, learned locations (π_LSTM) vs random ones
(π_rloc), for 1, 2, 3, 4, 6, 8, 10 glances, next to the thesis' numbers.

    python -m scaffolding.experiments table-c1 --dataset floating.mcap --repeats 3 --out DIR

Each cell is the mean ± SEM over ``--repeats`` runs of ``--steps`` steps, evaluated on 100
fresh batches of the dataset. The thesis' columns are printed only for its setup
(``thesis.TABLE_C1_SETUP``: 10⁴ steps, 100 evaluation batches, the floating sensor's
dataset); otherwise a note says which setting differs.
"""

from __future__ import annotations

from collections.abc import Sequence

from scaffolding import _cli, thesis
from scaffolding.experiments import _runs

GLANCES = (1, 2, 3, 4, 6, 8, 10)


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table."""
    options = _runs.parse_table_args(
        argv, "python -m scaffolding.experiments table-c1", __doc__, GLANCES
    )
    cells = [
        cell
        for g in options.glances
        for cell in (
            _runs.Cell(g, "tableC.1-learned"),
            _runs.Cell(g, "tableC.1-random", {"random_locations": True}),
        )
    ]
    runs = _runs.run_cells(options, cells)
    learned, random = runs[::2], runs[1::2]
    differences = _runs.ham_differences(thesis.TABLE_C1_SETUP, options, runs)
    columns = [
        _runs.Column("π_LSTM", _runs.values(learned, "accuracy"), thesis.TABLE_C1_LEARNED),
        _runs.Column("π_rloc", _runs.values(random, "accuracy"), thesis.TABLE_C1_RANDOM),
    ]
    table = _runs.results_table("glances", options.glances, columns, differences, "Tab. C.1")
    summary = {
        "dataset": options.dataset,
        "thesis_differences": differences,
        "runs": {
            str(g): {"learned": a, "random": b}
            for g, a, b in zip(options.glances, learned, random, strict=True)
        },
    }
    _runs.write_outputs(options.out, table, summary)
    _runs.plot(options.out, summary)


if __name__ == "__main__":
    _cli.run(main)
