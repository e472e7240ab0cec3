"""Fig. 11.6: RAA3C with 6 glimpses when the context network (40 × 40) starts LSTM 1, 2 or 3,
next to what §11.2 says of the thesis' figure.

    python -m scaffolding.experiments.fig_11_6 --repeats 4 --out DIR
"""

from __future__ import annotations

from collections.abc import Sequence

from scaffolding import _cli
from scaffolding.experiments import _raa3c, thesis

LSTMS = ("lstm1", "lstm2", "lstm3")


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the figure's experiment."""
    options = _raa3c.parse(argv, "scaffolding.experiments.fig_11_6", __doc__)
    cells = [
        _raa3c.Cell(f"context-{k}", f"context into {k}", {"glimpses": 6, "context_init": k})
        for k in LSTMS
    ]
    runs = _raa3c.run(options, cells)
    rows = [[k, _raa3c.best_cell(runs[f"context-{k}"]), thesis.FIG_11_6[k]] for k in LSTMS]
    header = ["context starts", "best ⟨R⟩ (ours)", "thesis (§11.2)"]
    panels = [
        ("Fig. 11.6: the LSTM the context starts, 6 glimpses", [f"context-{k}" for k in LSTMS])
    ]
    _raa3c.report(options, "fig-11-6", header, rows, runs, panels)


if __name__ == "__main__":
    _cli.run(main)
