"""Fig. 11.5: RAA3C with 6 glimpses and a context image of 10 × 10, 20 × 20 or 40 × 40 pixels,
or without the context network (LSTM 3 starts from zeros), next to what §11.2 reads off the
thesis' figure.

    python -m scaffolding.experiments.fig_11_5 --repeats 4 --out DIR
"""

from __future__ import annotations

from collections.abc import Sequence

from scaffolding import _cli
from scaffolding.experiments import _raa3c, thesis

SIZES = ("10", "20", "40", "none")


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the figure's experiment."""
    options = _raa3c.parse(argv, "scaffolding.experiments.fig_11_5", __doc__)
    cells = [
        _raa3c.Cell(f"context-{s}", f"context {s}", {"glimpses": 6, "context_size": s})
        for s in SIZES
    ]
    runs = _raa3c.run(options, cells)
    rows = [[s, _raa3c.best_cell(runs[f"context-{s}"]), thesis.FIG_11_5[s]] for s in SIZES]
    header = ["context image", "best ⟨R⟩ (ours)", "⟨R⟩ (thesis, read off Fig. 11.5)"]
    panels = [("Fig. 11.5: context image size, 6 glimpses", [f"context-{s}" for s in SIZES])]
    _raa3c.report(options, "fig-11-5", header, rows, runs, panels)


if __name__ == "__main__":
    _cli.run(main)
